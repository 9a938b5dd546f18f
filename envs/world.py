"""
The shared robot world of the LiDAR tasks: a pymunk space in metres with the mecanum robot
(:mod:`sb3_hdc.envs.robot`), static walls and boxes, moving bodies, the LiDAR (:mod:`sb3_hdc.envs.lidar`),
the scan history observation, collision reporting, placement and rendering.

Each task (``avoid.py``, ``track.py``, ``nav1.py``, ``nav2.py``) subclasses :class:`LidarWorldEnv`
and says how its scene is built, how its bodies move and how it is scored.

Rules every task shares (:mod:`sb3_hdc.checks` words the errors):

- the constructor validates its arguments: a :class:`~sb3_hdc.checks.InvalidTypeError` (a ``TypeError``
  that is a ``ValueError`` too) for a wrong type, a ``ValueError`` for a value out of range, each
  naming the argument, the value and what is accepted;
- ``reset(options={"robot_pose": (x, y)})`` or ``(x, y, heading)`` places the robot at ``(x, y)`` m,
  turned ``heading`` rad counter-clockwise from the world's +x axis (default 0: facing +x); the
  turned footprint must lie inside the arena, clear of obstacles. The LiDAR and the eight moves turn
  with the robot (beam 0 and action 1 point along its heading), and ``info["robot_pose"]`` reports
  ``(x, y, heading)``. Other option keys are refused;
- ``step`` takes an integer action in ``0..8`` (Python int, numpy integer, 0-d or one-element
  integer array; bools and floats, whole ones like ``1.0`` included, are refused, as
  ``Discrete.contains`` refuses them);
- ``step`` before ``reset`` (or after a ``reset`` that raised) and ``step`` after the task's own
  termination (``terminated=True``) raise ``RuntimeError``: call ``reset()``. Truncation belongs to
  the ``TimeLimit`` wrapper, which the env does not see, so stepping on after ``truncated=True``
  goes on (gymnasium leaves it undefined: do not rely on it);
- ``max_range`` (12 m by default, the RPLidar A1's) limits the LiDAR: returns farther away read as
  ``max_range``, the no-return value, and the observation space's bound is ``max_range``. Added within
  v0 of every task; the default leaves every trajectory as it was.
"""

import math
from collections.abc import Mapping, Sequence
from numbers import Real
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from gymnasium.error import DependencyNotInstalled

from sb3_hdc.checks import (
    NO_EPISODE,
    TERMINATED,
    InvalidTypeError,
    check_bool,
    check_choice,
    check_env_action,
    check_int,
    check_options,
    check_real,
)
from sb3_hdc.envs.lidar import MAX_RANGE, Lidar
from sb3_hdc.envs.robot import (
    LENGTH,
    N_ACTIONS,
    OBSTACLE_CATEGORY,
    OBSTACLE_COLLISION_TYPE,
    ROBOT_CATEGORY,
    ROBOT_COLLISION_TYPE,
    STOP,
    WIDTH,
    MecanumRobot,
)

CONTROL_DT = 1 / 8.5  # one LiDAR scan per control step (about 8.5 Hz)
PHYSICS_SUBSTEPS = 10  # 12 ms: at 0.8 m/s the robot moves under 1 cm between contact checks
ROBOT_RADIUS = math.hypot(LENGTH, WIDTH) / 2  # circumscribed radius of the footprint
CLEARANCE_RANGE = MAX_RANGE  # the farthest clearance reported (m): the default LiDAR range, whatever the sensor's
OBSTACLE_FILTER = pymunk.ShapeFilter(categories=OBSTACLE_CATEGORY, mask=OBSTACLE_CATEGORY)  # obstacles only


class LidarWorldEnv(gym.Env):
    """
    Base class of the LiDAR tasks (see each task's module docstring for its rules).

    :param history: scans ``L`` in the observation, newest first (an integer >= 1; ``history=1``: one scan)
    :param n_beams: LiDAR beams per scan (an integer >= 1)
    :param speed: robot speed of the 8 moves (m/s, finite and > 0)
    :param noise: Gaussian range noise on (``True`` or ``False``; False: exact ranges)
    :param dropout: probability of a no-return per beam (in ``[0, 1]``)
    :param max_range: the LiDAR's range limit and no-return reading (m, finite and > its 0.15 m minimum;
        12, the RPLidar A1's): a shorter limit reads everything farther as a no-return, as a range-limited
        sensor setting does
    :param lidar_caster: ``"numpy"`` (vectorized) or ``"pymunk"`` (per-beam queries, slow reference)
    :param render_mode: ``"rgb_array"``, ``"human"`` or None
    """

    # task facts that scoring reads (sb3_hdc.evaluation.task_facts): what an episode's score counts,
    # and the action that does nothing
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 8, "score": "return", "stop_action": STOP}
    #: arena size (m): walls enclose [0, width] x [0, height]
    width: float = 6.0
    height: float = 6.0

    def __init__(
        self,
        history: int = 7,
        n_beams: int = 720,
        speed: float = 0.35,
        noise: bool = True,
        dropout: float = 0.002,
        max_range: float = MAX_RANGE,
        lidar_caster: str = "numpy",
        render_mode: str | None = None,
    ) -> None:
        history = check_int("history", history, minimum=1)
        n_beams = check_int("n_beams", n_beams, minimum=1)
        speed = check_real("speed", speed, low=0.0, low_open=True)
        noise = check_bool("noise", noise)
        dropout = check_real("dropout", dropout, low=0.0, high=1.0)
        lidar_caster = check_choice("lidar_caster", lidar_caster, ("numpy", "pymunk"))
        self.render_mode = check_choice("render_mode", render_mode, (*self.metadata["render_modes"], None))
        self.history, self.speed = history, speed
        noise_floor, noise_fraction = (0.005, 0.01) if noise else (0.0, 0.0)
        self.lidar = Lidar(
            n_beams,
            max_range=max_range,
            noise_floor=noise_floor,
            noise_fraction=noise_fraction,
            dropout=dropout,
            caster=lidar_caster,
        )
        self.observation_space = spaces.Box(0.0, self.lidar.max_range, (history, n_beams), np.float32)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.space: pymunk.Space | None = None
        self.robot: MecanumRobot | None = None
        self._screen: Any = None
        self._clock: Any = None
        self._static_geometry = None
        self._step_refusal: str | None = NO_EPISODE  # why step() must not run now; None while an episode runs

    # --- to be written by each task ------------------------------------------------------------

    def _build(self) -> tuple[float, float]:
        """Add the task's walls, obstacles and bodies to ``self.space``; return a default robot position."""
        raise NotImplementedError

    def _move_bodies(self, dt: float) -> None:
        """Move the task's moving bodies for ``dt`` seconds (before each physics substep)."""

    def _score(self, collided: bool) -> tuple[float, bool, dict[str, Any]]:
        """Reward, termination and task info after a control step."""
        raise NotImplementedError

    def _markers(self) -> list[tuple[tuple[float, float], tuple[int, int, int]]]:
        """Points to draw (checkpoints, goal) with their colours."""
        return []

    # --- world -----------------------------------------------------------------------------------

    def _new_space(self) -> None:
        self.space = pymunk.Space()
        self.space.collision_slop = 0.005  # metres: pymunk's pixel-scale default lets the robot pass through walls
        self.space.iterations = 20
        self._collided = False
        self._static_geometry: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

        def touched(arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
            self._collided = True

        self.space.on_collision(ROBOT_COLLISION_TYPE, OBSTACLE_COLLISION_TYPE, begin=touched, pre_solve=touched)

    def add_wall(self, a: tuple[float, float], b: tuple[float, float], radius: float = 0.02) -> pymunk.Segment:
        """A static wall segment."""
        wall = pymunk.Segment(self.space.static_body, a, b, radius)
        self._obstacle(wall)
        self.space.add(wall)
        return wall

    def add_box(self, centre: tuple[float, float], size: tuple[float, float], angle: float = 0.0) -> pymunk.Poly:
        """A static box."""
        body = pymunk.Body(body_type=pymunk.Body.STATIC)
        body.position, body.angle = centre, angle
        box = pymunk.Poly.create_box(body, size)
        self._obstacle(box)
        self.space.add(body, box)
        return box

    def add_post(self, centre: tuple[float, float], radius: float) -> pymunk.Circle:
        """A static round post."""
        post = pymunk.Circle(self.space.static_body, radius, offset=centre)
        self._obstacle(post)
        self.space.add(post)
        return post

    def add_mover(self, position: tuple[float, float], radius: float) -> pymunk.Body:
        """A kinematic disc (a moving obstacle or a person); the task sets its velocity."""
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        body.position = position
        disc = pymunk.Circle(body, radius)
        self._obstacle(disc)
        self.space.add(body, disc)
        return body

    @staticmethod
    def _obstacle(shape: pymunk.Shape) -> None:
        shape.collision_type = OBSTACLE_COLLISION_TYPE
        shape.filter = pymunk.ShapeFilter(categories=OBSTACLE_CATEGORY, mask=ROBOT_CATEGORY | OBSTACLE_CATEGORY)
        shape.friction = 0.0

    def add_arena_walls(self) -> None:
        w, h = self.width, self.height
        for a, b in (((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))):
            self.add_wall(a, b)

    def obstacle_shapes(self) -> list[pymunk.Shape]:
        """The shapes the LiDAR sees (everything but the robot and markers)."""
        return [s for s in self.space.shapes if s.collision_type == OBSTACLE_COLLISION_TYPE]

    def obstacle_outlines(self) -> list[list[list[float]]]:
        """Closed outlines (lists of ``[x, y]``) of the static obstacles, for drawing: polygons, circles, segments."""
        outlines = []
        for shape in self.obstacle_shapes():
            if shape.body.body_type != pymunk.Body.STATIC:
                continue
            if isinstance(shape, pymunk.Poly):
                points = [shape.body.local_to_world(v) for v in shape.get_vertices()]
                outlines.append([[p.x, p.y] for p in points + points[:1]])
            elif isinstance(shape, pymunk.Circle):
                centre = shape.body.local_to_world(shape.offset)
                angles = np.linspace(0, 2 * np.pi, 25)
                outlines.append([[centre.x + shape.radius * np.cos(a), centre.y + shape.radius * np.sin(a)] for a in angles])
            elif isinstance(shape, pymunk.Segment):
                a, b = shape.body.local_to_world(shape.a), shape.body.local_to_world(shape.b)
                outlines.append([[a.x, a.y], [b.x, b.y]])
        return outlines

    def is_free(self, position: tuple[float, float], margin: float = 0.0, heading: float = 0.0) -> bool:
        """
        Whether the robot's footprint (plus ``margin``) fits at ``position`` inside the arena.

        :param position: the robot's centre (m)
        :param margin: added to each side of the footprint (m)
        :param heading: the robot's heading (rad): the footprint turns with it
        """
        x, y = position
        half_l, half_w = LENGTH / 2 + margin, WIDTH / 2 + margin
        reach_x, reach_y = half_l, half_w  # half extents of the turned footprint's bounding box
        if heading != 0.0:
            cos, sin = abs(math.cos(heading)), abs(math.sin(heading))
            reach_x, reach_y = cos * half_l + sin * half_w, sin * half_l + cos * half_w
        if not (reach_x <= x <= self.width - reach_x and reach_y <= y <= self.height - reach_y):
            return False
        probe = pymunk.Poly.create_box(pymunk.Body(body_type=pymunk.Body.KINEMATIC), (2 * half_l, 2 * half_w))
        probe.body.position = position
        probe.body.angle = heading
        probe.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=OBSTACLE_CATEGORY)
        probe.cache_bb()
        return not self.space.shape_query(probe)

    def clearance(self, position: np.ndarray | None = None) -> float:
        """Distance from a point (default: the robot's centre) to the nearest obstacle surface."""
        point = self.robot.position if position is None else position
        nearest = self.space.point_query_nearest(tuple(point), CLEARANCE_RANGE, OBSTACLE_FILTER)
        return float(nearest.distance) if nearest is not None else CLEARANCE_RANGE

    def clearances(self, points: np.ndarray, near: float | None = None) -> np.ndarray:
        """
        :meth:`clearance` of many points at once (e.g. a planning grid), equal to it point by point:
        the distances are computed in numpy, and the points whose distance lies within ``1e-6`` m of
        ``near`` (the threshold the caller compares with) are asked of pymunk, so a comparison with
        ``near`` decides as :meth:`clearance` would.

        :param points: ``(N, 2)`` positions (m)
        :param near: the caller's threshold, or None to ask pymunk nothing
        :return: ``(N,)`` distances to the nearest obstacle surface, at most ``CLEARANCE_RANGE``
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        distance = np.full(len(points), CLEARANCE_RANGE)
        for shape in self.obstacle_shapes():
            distance = np.minimum(distance, _surface_distance(shape, points))
        if near is not None:
            for i in np.flatnonzero(np.abs(distance - near) < 1e-6):
                distance[i] = self.clearance(points[i])
        return distance

    def _scan(self) -> np.ndarray:
        rng = self.np_random if (self.lidar.noise_floor > 0 or self.lidar.dropout > 0) else None
        shapes = self.obstacle_shapes()
        if self._static_geometry is None:  # walls and boxes do not move during an episode
            self._static_geometry = Lidar.scene([s for s in shapes if s.body.body_type == pymunk.Body.STATIC])
        moving = Lidar.scene([s for s in shapes if s.body.body_type != pymunk.Body.STATIC])
        geometry = tuple(np.concatenate([fixed, new]) for fixed, new in zip(self._static_geometry, moving))
        return self.lidar.scan(tuple(self.robot.position), self.robot.heading, shapes, rng, geometry)

    # --- gymnasium API -------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """
        Start an episode: build the task's scene and place the robot.

        :param seed: seed of the env's generator (None: go on from its state)
        :param options: None, or a dict with ``"robot_pose"``: ``(x, y)`` or ``(x, y, heading)`` in
            metres and radians, where the robot starts instead of the task's start (None: the task's)
        :return: the observation (the first scan repeated ``history`` times) and the info
        """
        given = check_options(options, ("robot_pose",)).get("robot_pose")
        pose = self._robot_pose(given)
        self._step_refusal = NO_EPISODE  # until this reset has succeeded
        super().reset(seed=seed)
        self._new_space()
        position, heading = self._build(), 0.0
        if pose is not None:
            position, heading = pose[:2], pose[2]
            if not self.is_free(position, heading=heading):
                raise ValueError(
                    f"robot_pose {given!r} is not a free place for the robot: it must lie inside the "
                    f"{self.width} x {self.height} m arena with the {LENGTH} x {WIDTH} m footprint "
                    f"(turned by the heading) clear of obstacles"
                )
        self.robot = MecanumRobot(self.space, position, heading=heading, speed=self.speed)
        self.steps = 0
        self._after_reset()
        scan = self._scan()
        self._stack = np.repeat(scan[None], self.history, axis=0)
        self._step_refusal = None
        if self.render_mode == "human":
            self.render()
        return self._stack.copy(), self._info(collided=False)

    def _robot_pose(self, pose: Any) -> tuple[float, float, float] | None:
        """The ``robot_pose`` option as ``(x, y, heading)`` floats (None: the task's start), or a clear error."""
        if pose is None:
            return None
        accepted = (
            "robot_pose must be (x, y) or (x, y, heading): finite numbers, in metres and radians, with the "
            f"robot inside the {self.width} x {self.height} m arena"
        )
        if (
            isinstance(pose, (str, bytes, Mapping))
            or not isinstance(pose, (Sequence, np.ndarray))
            or (isinstance(pose, np.ndarray) and pose.ndim != 1)
        ):
            raise InvalidTypeError(f"{accepted}; got {pose!r} ({type(pose).__name__})")
        if any(isinstance(v, (bool, np.bool_)) or not isinstance(v, Real) for v in pose):
            raise InvalidTypeError(f"{accepted}; got {pose!r}, which holds something other than numbers")
        if len(pose) not in (2, 3):
            raise ValueError(f"{accepted}; got {pose!r}, of {len(pose)} numbers")
        x, y, heading = (float(v) for v in (*pose, 0.0)[:3])
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(heading)):
            raise ValueError(f"{accepted}; got {pose!r}, which is not finite")
        return x, y, heading

    def _after_reset(self) -> None:
        """Hook for tasks that need the robot placed (e.g. to aim obstacles at it)."""

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """
        One control step (one LiDAR scan period): drive, move the task's bodies, score, scan.

        :param action: an integer in ``0..8`` (see :func:`sb3_hdc.checks.check_env_action` for the forms accepted)
        :return: observation, reward, terminated, truncated (always False: the step limit is the
            ``TimeLimit`` wrapper's), info
        """
        if self._step_refusal is not None:
            raise RuntimeError(self._step_refusal)
        self.robot.act(check_env_action(action, N_ACTIONS))
        self._collided = False
        dt = CONTROL_DT / PHYSICS_SUBSTEPS
        for _ in range(PHYSICS_SUBSTEPS):
            self._move_bodies(dt)
            self.space.step(dt)
        self.steps += 1
        collided = self._collided
        reward, terminated, task_info = self._score(collided)
        if terminated:
            self._step_refusal = TERMINATED
        scan = self._scan()
        self._stack = np.concatenate([scan[None], self._stack[:-1]], axis=0)
        if self.render_mode == "human":
            self.render()
        info = self._info(collided)
        info.update(task_info)
        return self._stack.copy(), float(reward), bool(terminated), False, info

    def _info(self, collided: bool) -> dict[str, Any]:
        return {"collision": collided, "robot_pose": (*self.robot.position.tolist(), self.robot.heading)}

    # --- rendering -----------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human' to make()")
            return None
        if self.robot is None:
            raise RuntimeError("Call reset() before render(): there is no scene to draw yet")
        try:
            import pygame
        except ImportError as error:
            raise DependencyNotInstalled('pygame is needed for rendering: pip install "sb3-hdc[render]"') from error
        scale = 80  # pixels per metre
        size = (int(self.width * scale), int(self.height * scale))
        if self._screen is None:
            pygame.init()
            if self.render_mode == "human":
                pygame.display.init()
                self._screen = pygame.display.set_mode(size)
                self._clock = pygame.time.Clock()
            else:
                self._screen = pygame.Surface(size)
        surface = pygame.Surface(size)
        surface.fill((250, 250, 250))

        def px(point: Any) -> tuple[int, int]:
            return int(point[0] * scale), int(size[1] - point[1] * scale)

        for shape in self.obstacle_shapes():
            if isinstance(shape, pymunk.Segment):
                a, b = shape.body.local_to_world(shape.a), shape.body.local_to_world(shape.b)
                pygame.draw.line(surface, (40, 40, 40), px(a), px(b), max(2, int(2 * shape.radius * scale)))
            elif isinstance(shape, pymunk.Poly):
                pygame.draw.polygon(surface, (120, 120, 140), [px(shape.body.local_to_world(v)) for v in shape.get_vertices()])
            elif isinstance(shape, pymunk.Circle):
                colour = (220, 120, 60) if shape.body.body_type == pymunk.Body.KINEMATIC else (120, 120, 140)
                centre = shape.body.local_to_world(shape.offset)
                pygame.draw.circle(surface, colour, px(centre), int(shape.radius * scale))
        for point, colour in self._markers():
            pygame.draw.circle(surface, colour, px(point), 6, 2)
        # LiDAR hits of the newest scan
        ranges = self._stack[0]
        angles = self.lidar.angles + self.robot.heading
        hits = self.robot.position + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        for hit, r in zip(hits[::2], ranges[::2]):
            if r < self.lidar.max_range:
                surface.set_at(px(hit), (220, 30, 30))
        pygame.draw.polygon(
            surface, (30, 90, 200), [px(self.robot.body.local_to_world(v)) for v in self.robot.shape.get_vertices()]
        )
        self._screen.blit(surface, (0, 0))
        if self.render_mode == "human":
            pygame.event.pump()
            pygame.display.flip()
            self._clock.tick(self.metadata["render_fps"])
            return None
        return np.transpose(pygame.surfarray.array3d(self._screen), (1, 0, 2)).copy()

    def close(self) -> None:
        if self._screen is not None:
            import pygame

            if self.render_mode == "human":
                pygame.display.quit()
            pygame.quit()
            self._screen = None


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each point to the segment ``a-b``."""
    edge = b - a
    u = np.clip(((points - a) @ edge) / max(float(edge @ edge), 1e-24), 0.0, 1.0)
    return np.hypot(*(points - a - u[:, None] * edge).T)


def _surface_distance(shape: pymunk.Shape, points: np.ndarray) -> np.ndarray:
    """Distance from each point to a shape's surface (negative inside), as pymunk's point queries measure it."""
    if isinstance(shape, pymunk.Circle):
        centre = np.array(shape.body.local_to_world(shape.offset))
        return np.hypot(*(points - centre).T) - shape.radius
    if isinstance(shape, pymunk.Segment):
        a, b = (np.array(shape.body.local_to_world(v)) for v in (shape.a, shape.b))
        return _segment_distance(points, a, b) - shape.radius
    if isinstance(shape, pymunk.Poly):
        vertices = np.array([shape.body.local_to_world(v) for v in shape.get_vertices()])
        edges = [_segment_distance(points, vertices[i], vertices[(i + 1) % len(vertices)]) for i in range(len(vertices))]
        outside = np.min(edges, axis=0)
        # convex polygon, counter-clockwise: inside where every edge has the point on its left
        edge_vectors = np.roll(vertices, -1, axis=0) - vertices
        to_point = points[:, None, :] - vertices[None]
        left = edge_vectors[None, :, 0] * to_point[..., 1] - edge_vectors[None, :, 1] * to_point[..., 0]
        inside = np.all(left >= 0, axis=1) | np.all(left <= 0, axis=1)
        return np.where(inside, -outside, outside) - shape.radius
    raise TypeError(f"No distance for {type(shape).__name__} shapes")
