"""
A 2-D ray-cast LiDAR like the RPLidar A1, vectorized in numpy over a pymunk scene.

Beams: ``n_beams`` (default 720, 0.5 degrees apart) over 360 degrees in the robot frame, beam 0
straight ahead (the robot's +x axis), counter-clockwise. Ranges in metres from the sensor
centre, clipped to ``[min_range, max_range]`` (0.15 to 12 m); a beam that hits nothing, or drops
out, reads ``max_range`` (real drivers publish a no-return as +inf; the observation stays finite).
Readings closer than ``min_range`` are clamped to it (the real sensor reports them invalid; an
obstacle that close must not vanish). Gaussian range noise of standard deviation
``max(noise_floor, noise_fraction * range)`` and dropout probability ``dropout`` are drawn from
the env's seeded generator; both can be switched off.

The caster reads the geometry of every shape that passes the filter: segments (walls, with their
radius), polygons (boxes, as their edges) and circles (people, posts). A broad phase keeps only the
beams inside each object's angular extent, so the work grows with the number of (beam, object)
pairs that can hit rather than beams x objects. With numba installed (the extra ``fast``) the whole cast is one
compiled loop that does the numpy expressions' IEEE operations in their order, and calls the same C library for
``atan2``, ``hypot`` and ``asin``, so the ranges are the same bits as numpy's (tested, scene by scene and env by env);
it is 3-4x faster than the numpy cast, whose time goes to a few dozen small array calls per scan.
"""

import math

import numpy as np
import pymunk

from sb3_hdc.checks import check_choice, check_int, check_real
from sb3_hdc.compiled import available as compiled_loops_available
from sb3_hdc.compiled import compiled as compiled_loop

MAX_RANGE = 12.0  # the RPLidar A1's range (m)


class Lidar:
    """
    :param n_beams: beams per scan (720 for the RPLidar A1 at 0.5 degrees)
    :param min_range: closest reading (m)
    :param max_range: farthest reading and the no-return value (m)
    :param noise_floor: minimum standard deviation of the range noise (m)
    :param noise_fraction: standard deviation as a fraction of the range
    :param dropout: probability that a beam returns nothing (reads ``max_range``)
    :param caster: ``"numpy"`` (vectorized, default) or ``"pymunk"`` (one ``segment_query_first`` per
        beam: the slow reference, kept for checks and benchmarks)
    :param compiled: for ``"numpy"``, cast in one compiled loop (:func:`_compiled_ranges`): ``None`` (default)
        where numba is installed, ``True`` always (an error without numba), ``False`` never. The ranges are the
        same bits either way (tested).
    """

    def __init__(
        self,
        n_beams: int = 720,
        min_range: float = 0.15,
        max_range: float = MAX_RANGE,
        noise_floor: float = 0.005,
        noise_fraction: float = 0.01,
        dropout: float = 0.002,
        caster: str = "numpy",
        compiled: bool | None = None,
    ) -> None:
        n_beams = check_int("n_beams", n_beams, minimum=1)
        min_range = check_real("min_range", min_range, low=0.0, low_open=True)
        max_range = check_real("max_range", max_range, low=min_range, low_open=True)  # must be > min_range
        self.caster = check_choice("caster", caster, ("numpy", "pymunk"))
        if compiled not in (None, True, False):
            raise TypeError(f"compiled must be None, True or False, got {compiled!r}")
        if compiled and not compiled_loops_available():
            raise RuntimeError("compiled=True needs numba: pip install sb3-hdc[fast]")
        self.compiled = compiled_loops_available() if compiled is None else bool(compiled)
        self.n_beams = n_beams
        self.min_range, self.max_range = min_range, max_range
        self.noise_floor = check_real("noise_floor", noise_floor, low=0.0)
        self.noise_fraction = check_real("noise_fraction", noise_fraction, low=0.0)
        self.dropout = check_real("dropout", dropout, low=0.0, high=1.0)
        self.angles = np.arange(n_beams) * (2 * np.pi / n_beams)
        self.resolution = 2 * np.pi / n_beams

    # --- geometry ------------------------------------------------------------------------------

    @staticmethod
    def scene(shapes: list[pymunk.Shape]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        World-frame geometry of shapes: segments ``(S, 2, 2)`` with radii ``(S,)`` and circles ``(K, 3)``
        (x, y, radius). Polygon edges are segments of radius 0 (plus the polygon's own radius).
        """
        segments, radii, circles = [], [], []
        for shape in shapes:
            if isinstance(shape, pymunk.Segment):
                body = shape.body
                segments.append((body.local_to_world(shape.a), body.local_to_world(shape.b)))
                radii.append(shape.radius)
            elif isinstance(shape, pymunk.Poly):
                vertices = [shape.body.local_to_world(v) for v in shape.get_vertices()]
                for i, vertex in enumerate(vertices):
                    segments.append((vertex, vertices[(i + 1) % len(vertices)]))
                    radii.append(shape.radius)
            elif isinstance(shape, pymunk.Circle):
                centre = shape.body.local_to_world(shape.offset)
                circles.append((centre[0], centre[1], shape.radius))
        return (
            np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2),
            np.asarray(radii, dtype=np.float64),
            np.asarray(circles, dtype=np.float64).reshape(-1, 3),
        )

    def _beam_windows(self, centre_angle: np.ndarray, half_width: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
        """Each object's angular extent as beams: the first (unwrapped) beam and the number of beams from it."""
        first = np.floor((centre_angle - half_width - heading) / self.resolution).astype(np.int64)
        count = np.minimum(
            np.ceil((centre_angle + half_width - heading) / self.resolution).astype(np.int64) - first + 1, self.n_beams
        )
        return first, count

    def _beams_in(self, centre_angle: np.ndarray, half_width: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
        """(object index, beam index) pairs for beams within each object's angular extent."""
        first, count = self._beam_windows(centre_angle, half_width, heading)
        owner = np.repeat(np.arange(len(first)), count)
        offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        return owner, (np.repeat(first, count) + offsets) % self.n_beams

    def true_ranges(
        self,
        origin: tuple[float, float],
        heading: float,
        segments: np.ndarray,
        segment_radii: np.ndarray,
        circles: np.ndarray,
    ) -> np.ndarray:
        """
        Exact distance along each beam to the first hit, ``inf`` where nothing is hit.

        :param origin: sensor position (m)
        :param heading: robot heading (rad); beam ``i`` points at ``heading + i * 2 pi / n_beams``
        :param segments: ``(S, 2, 2)`` segment end points
        :param segment_radii: ``(S,)`` segment radii (thick walls)
        :param circles: ``(K, 3)`` circles ``(x, y, r)``
        :return: ``(n_beams,)``
        """
        ox, oy = origin
        ranges = np.full(self.n_beams, np.inf)
        theta = self.angles + heading
        directions = (np.cos(theta), np.sin(theta))  # of every beam, once per scan
        if self.compiled:
            cast = compiled_loop(_compiled_ranges, exact=True)
            cast(float(ox), float(oy), float(heading), self.resolution, *directions, segments, segment_radii, circles, ranges)
            return ranges
        if len(segments):
            # thick segments: cast against the two offset edges and the two end caps
            a, b = segments[:, 0] - (ox, oy), segments[:, 1] - (ox, oy)
            edge = b - a
            length = np.hypot(edge[:, 0], edge[:, 1])
            normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1) / np.maximum(length, 1e-12)[:, None]
            thick = segment_radii > 0
            offset = normal[thick] * segment_radii[thick, None]
            lines_a = np.concatenate([a, a[thick] + offset, a[thick] - offset])
            lines_b = np.concatenate([b, b[thick] + offset, b[thick] - offset])
            self._cast_segments(lines_a, lines_b, heading, directions, ranges)
            if thick.any():
                caps = np.concatenate([a[thick], b[thick]])
                cap_radii = np.concatenate([segment_radii[thick]] * 2)
                self._cast_circles(caps, cap_radii, heading, directions, ranges)
        if len(circles):
            self._cast_circles(circles[:, :2] - (ox, oy), circles[:, 2], heading, directions, ranges)
        return ranges

    def _cast_segments(
        self, a: np.ndarray, b: np.ndarray, heading: float, directions: tuple[np.ndarray, np.ndarray], ranges: np.ndarray
    ) -> None:
        angle_a, angle_b = np.arctan2(a[:, 1], a[:, 0]), np.arctan2(b[:, 1], b[:, 0])
        span = np.angle(np.exp(1j * (angle_b - angle_a)))  # signed angle from a to b, in (-pi, pi]
        centre = angle_a + span / 2
        # a segment passing (nearly) through the sensor covers every direction
        touching = _point_segment_distance(a, b) < 1e-9
        half = np.where(touching, np.pi, np.abs(span) / 2)
        owner, beam = self._beams_in(centre, half, heading)
        dx, dy = directions[0][beam], directions[1][beam]
        ax, ay = a[owner, 0], a[owner, 1]
        ex, ey = b[owner, 0] - ax, b[owner, 1] - ay
        # solve t * d = a + u * e: t = (a x e) / (d x e), u = (a x d) / (d x e)
        denom = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ax * ey - ay * ex) / denom
            u = (ax * dy - ay * dx) / denom
        hit = (np.abs(denom) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        np.minimum.at(ranges, beam[hit], t[hit])

    def _cast_circles(
        self,
        centres: np.ndarray,
        radii: np.ndarray,
        heading: float,
        directions: tuple[np.ndarray, np.ndarray],
        ranges: np.ndarray,
    ) -> None:
        distance = np.hypot(centres[:, 0], centres[:, 1])
        inside = distance <= radii
        half = np.where(inside, np.pi, np.arcsin(np.clip(radii / np.maximum(distance, 1e-12), 0, 1)))
        owner, beam = self._beams_in(np.arctan2(centres[:, 1], centres[:, 0]), half, heading)
        cx, cy, r = centres[owner, 0], centres[owner, 1], radii[owner]
        along = cx * directions[0][beam] + cy * directions[1][beam]
        perpendicular_sq = cx * cx + cy * cy - along * along
        chord = r * r - perpendicular_sq
        root = np.sqrt(np.maximum(chord, 0))
        t = np.where(inside[owner], along + root, along - root)
        hit = (chord >= 0) & (t >= 0)
        np.minimum.at(ranges, beam[hit], t[hit])

    def pymunk_ranges(self, origin: tuple[float, float], heading: float, space: pymunk.Space | None) -> np.ndarray:
        """The same ranges from one pymunk ``segment_query_first`` per beam (obstacle shapes only)."""
        from sb3_hdc.envs.robot import OBSTACLE_CATEGORY

        ranges = np.full(self.n_beams, np.inf)
        if space is None:
            return ranges
        query_filter = pymunk.ShapeFilter(categories=OBSTACLE_CATEGORY, mask=OBSTACLE_CATEGORY)
        reach = 2 * self.max_range
        for i, angle in enumerate(self.angles + heading):
            end = (origin[0] + reach * np.cos(angle), origin[1] + reach * np.sin(angle))
            hit = space.segment_query_first(origin, end, 0, query_filter)
            if hit is not None:
                ranges[i] = hit.alpha * reach
        return ranges

    # --- the sensor ----------------------------------------------------------------------------

    def scan(
        self,
        origin: tuple[float, float],
        heading: float,
        shapes: list[pymunk.Shape],
        rng: np.random.Generator | None = None,
        geometry: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """
        One scan, as the sensor reports it (float32, noise and dropout drawn from ``rng``; none without it).

        :param origin: sensor position (m)
        :param heading: robot heading (rad)
        :param shapes: the shapes the beams can hit
        :param rng: the env's generator (``None``: noise-free)
        :param geometry: :meth:`scene` of ``shapes`` if the caller has it already (static shapes
            do not move, so the world caches theirs)
        :return: ``(n_beams,)`` ranges in ``[min_range, max_range]``
        """
        if self.caster == "pymunk":
            ranges = self.pymunk_ranges(origin, heading, shapes[0].space if shapes else None)
        else:
            ranges = self.true_ranges(origin, heading, *(geometry if geometry is not None else self.scene(shapes)))
        if rng is not None:
            if self.noise_floor > 0 or self.noise_fraction > 0:
                sigma = np.maximum(self.noise_floor, self.noise_fraction * np.minimum(ranges, self.max_range))
                ranges = ranges + rng.normal(0.0, 1.0, self.n_beams) * sigma
            if self.dropout > 0:
                ranges = np.where(rng.random(self.n_beams) < self.dropout, np.inf, ranges)
        ranges = np.where(ranges > self.max_range, self.max_range, ranges)
        return np.maximum(ranges, self.min_range).astype(np.float32)


def _point_segment_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from the origin to each segment ``a-b``."""
    edge = b - a
    length_sq = np.maximum((edge * edge).sum(axis=1), 1e-24)
    u = np.clip(-(a * edge).sum(axis=1) / length_sq, 0, 1)
    closest = a + u[:, None] * edge
    return np.hypot(closest[:, 0], closest[:, 1])


def _compiled_ranges(
    ox: float,
    oy: float,
    heading: float,
    resolution: float,
    direction_x: np.ndarray,
    direction_y: np.ndarray,
    segments: np.ndarray,
    segment_radii: np.ndarray,
    circles: np.ndarray,
    ranges: np.ndarray,
) -> None:
    """
    :meth:`Lidar.true_ranges` as one loop (compiled with ``exact=True``): every expression below is the numpy
    path's, operation for operation, so each range is the same float64 (a minimum does not depend on the order of
    the hits). Thick segments become their line and two offset edges (``lines``) and two end caps (``discs``).
    """
    n_beams = ranges.shape[0]
    n_segments, n_circles = segments.shape[0], circles.shape[0]
    lines = np.empty((3 * n_segments, 4))
    discs = np.empty((2 * n_segments + n_circles, 3))
    n_lines = n_discs = 0
    for i in range(n_segments):
        ax, ay = segments[i, 0, 0] - ox, segments[i, 0, 1] - oy
        bx, by = segments[i, 1, 0] - ox, segments[i, 1, 1] - oy
        lines[n_lines, 0] = ax
        lines[n_lines, 1] = ay
        lines[n_lines, 2] = bx
        lines[n_lines, 3] = by
        n_lines += 1
        radius = segment_radii[i]
        if radius > 0:
            ex, ey = bx - ax, by - ay
            length = max(math.hypot(ex, ey), 1e-12)
            offset_x, offset_y = (-ey / length) * radius, (ex / length) * radius
            lines[n_lines, 0] = ax + offset_x
            lines[n_lines, 1] = ay + offset_y
            lines[n_lines, 2] = bx + offset_x
            lines[n_lines, 3] = by + offset_y
            lines[n_lines + 1, 0] = ax - offset_x
            lines[n_lines + 1, 1] = ay - offset_y
            lines[n_lines + 1, 2] = bx - offset_x
            lines[n_lines + 1, 3] = by - offset_y
            n_lines += 2
            discs[n_discs, 0] = ax
            discs[n_discs, 1] = ay
            discs[n_discs, 2] = radius
            discs[n_discs + 1, 0] = bx
            discs[n_discs + 1, 1] = by
            discs[n_discs + 1, 2] = radius
            n_discs += 2
    for k in range(n_circles):
        discs[n_discs, 0] = circles[k, 0] - ox
        discs[n_discs, 1] = circles[k, 1] - oy
        discs[n_discs, 2] = circles[k, 2]
        n_discs += 1

    for i in range(n_lines):
        ax, ay, bx, by = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        angle_a = math.atan2(ay, ax)
        turn = math.atan2(by, bx) - angle_a
        span = math.atan2(math.sin(turn), math.cos(turn))  # np.angle(np.exp(1j * turn)): the turn in (-pi, pi]
        centre = angle_a + span / 2
        ex, ey = bx - ax, by - ay
        # _point_segment_distance: a segment passing (nearly) through the sensor covers every direction
        u = min(max(-(ax * ex + ay * ey) / max(ex * ex + ey * ey, 1e-24), 0.0), 1.0)
        touching = math.hypot(ax + u * ex, ay + u * ey) < 1e-9
        half = math.pi if touching else abs(span) / 2
        first = int(math.floor((centre - half - heading) / resolution))
        count = min(int(math.ceil((centre + half - heading) / resolution)) - first + 1, n_beams)
        for k in range(count):
            beam = (first + k) % n_beams
            dx, dy = direction_x[beam], direction_y[beam]
            # solve t * d = a + u * e: t = (a x e) / (d x e), u = (a x d) / (d x e)
            denom = dx * ey - dy * ex
            if not abs(denom) > 1e-12:
                continue
            t = (ax * ey - ay * ex) / denom
            along_edge = (ax * dy - ay * dx) / denom
            if t >= 0 and along_edge >= 0 and along_edge <= 1 and t < ranges[beam]:
                ranges[beam] = t

    for i in range(n_discs):
        cx, cy, r = discs[i, 0], discs[i, 1], discs[i, 2]
        distance = math.hypot(cx, cy)
        inside = distance <= r
        half = math.pi if inside else math.asin(min(max(r / max(distance, 1e-12), 0.0), 1.0))
        centre = math.atan2(cy, cx)
        first = int(math.floor((centre - half - heading) / resolution))
        count = min(int(math.ceil((centre + half - heading) / resolution)) - first + 1, n_beams)
        for k in range(count):
            beam = (first + k) % n_beams
            along = cx * direction_x[beam] + cy * direction_y[beam]
            chord = r * r - (cx * cx + cy * cy - along * along)
            if not chord >= 0:
                continue
            root = math.sqrt(chord)
            t = along + root if inside else along - root
            if t >= 0 and t < ranges[beam]:
                ranges[beam] = t
