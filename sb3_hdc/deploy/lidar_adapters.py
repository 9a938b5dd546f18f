"""
Real LiDAR scans to the model's input: ``n_beams`` ranges in metres, beam ``i`` at ``i * 360 / n_beams``
degrees counter-clockwise from the robot's forward (beam 0 ahead), as the simulated sensor gives them.
numpy only.

Missing readings (no return, a reading the sensor marks invalid) become ``max_range`` by default, as
the simulated sensor reports a beam that hits nothing or drops out, so a model sees real gaps as it saw
simulated ones. ``fill="neighbours"`` instead interpolates them from the nearest valid bins on either
side (around the circle), which hides a single lost beam but can also hide a thin obstacle.
"""

import math
from collections.abc import Iterable

import numpy as np

FILLS = ("max_range", "neighbours")


def _fill(ranges: np.ndarray, missing: np.ndarray, fill: str, max_range: float) -> np.ndarray:
    """Give the ``missing`` bins ``max_range`` or circular linear interpolation between valid bins."""
    if fill not in FILLS:
        raise ValueError(f"fill must be one of {FILLS}, got {fill!r}")
    out = ranges.copy()
    if not missing.any():
        return out
    if fill == "max_range" or missing.all():
        out[missing] = max_range
        return out
    n = len(ranges)
    valid = np.flatnonzero(~missing)
    out[missing] = np.interp(np.flatnonzero(missing), valid, ranges[valid], period=n)
    return out


def from_rplidar(
    measurements: Iterable[tuple[float, float, float]],
    n_beams: int = 720,
    max_range: float = 12.0,
    yaw_offset_deg: float = 0.0,
    clockwise: bool = True,
    min_quality: int = 0,
    fill: str = "max_range",
) -> np.ndarray:
    """
    One scan as the ``rplidar`` package's ``iter_scans()`` yields it, as the model's ranges.

    Each measurement's angle is turned into the robot's frame (``-angle`` for a clockwise sensor,
    plus ``yaw_offset_deg``, the angle of the sensor's 0 degrees counter-clockwise from the robot's
    forward) and binned to the nearest beam; several points in one bin keep the nearest. Points with
    distance 0 (no return) or quality below ``min_quality`` are dropped; empty bins are filled (see
    the module docstring).

    Checked: at least one point; angles in ``[0, 360)``; distances finite and non-negative; and the
    unit: the median return must be at least 50 (mm), since an RPLidar A1 sees nothing closer than
    150 mm (a scan in metres would have a median of a few units).

    :param measurements: ``(quality, angle_deg, distance_mm)`` points of one revolution
    :param n_beams: bins per revolution (720: 0.5 degrees, the model's ``F``)
    :param max_range: metres; longer returns are clipped to it, missing bins get it by default
    :param yaw_offset_deg: mounting yaw of the sensor's 0 degrees, counter-clockwise from forward
    :param clockwise: the sensor's angles grow clockwise (the RPLidar's do)
    :param min_quality: points of lower quality are dropped
    :param fill: ``"max_range"`` or ``"neighbours"`` for bins with no point
    :return: ``(n_beams,)`` float32 metres
    """
    points = np.asarray(list(measurements), dtype=np.float64)
    if points.size == 0:
        raise ValueError("The scan holds no measurements: expected (quality, angle_deg, distance_mm) points")
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"Expected (quality, angle_deg, distance_mm) points, got an array of shape {points.shape}")
    quality, angle, distance = points.T
    if not (np.isfinite(angle).all() and (angle >= 0).all() and (angle < 360).all()):
        raise ValueError(f"Angles must be degrees in [0, 360), got values in [{angle.min()}, {angle.max()}]")
    if not (np.isfinite(distance).all() and (distance >= 0).all()):
        raise ValueError("Distances must be finite and >= 0 (millimetres; 0 means no return)")
    keep = (distance > 0) & (quality >= min_quality)
    if not keep.any():
        raise ValueError(f"No usable point: every distance is 0 or every quality is below min_quality={min_quality}")
    if np.median(distance[keep]) < 50:
        raise ValueError(
            f"The returns' median is {np.median(distance[keep]):.3g}: the rplidar package gives millimetres, "
            "these look like metres (an RPLidar A1 sees nothing closer than 150 mm)"
        )
    robot_angle = ((-angle if clockwise else angle) + yaw_offset_deg)[keep] % 360.0
    bins = np.rint(robot_angle / (360.0 / n_beams)).astype(np.int64) % n_beams
    ranges = np.full(n_beams, np.inf)
    np.minimum.at(ranges, bins, distance[keep] / 1000.0)
    missing = ~np.isfinite(ranges)
    return np.minimum(_fill(ranges, missing, fill, max_range), max_range).astype(np.float32)


def from_laserscan(
    ranges: Iterable[float],
    angle_min: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    n_beams: int = 720,
    max_range: float | None = None,
    fill: str = "max_range",
) -> np.ndarray:
    """
    A ROS ``sensor_msgs/LaserScan`` (angles in radians, counter-clockwise, 0 ahead: REP 103) as the
    model's ranges, resampled to ``n_beams`` whatever its beam count.

    Readings follow REP 117: ``+inf`` (nothing within range) becomes ``max_range``; ``-inf``
    (an object closer than ``range_min``) becomes ``range_min``; NaN, 0 and finite values outside
    ``[range_min, range_max]`` are invalid and count as missing. Each reading goes to the nearest bin
    (several in one bin keep the nearest); a bin no beam points at takes the linear interpolation of
    the readings beside it when they are at most one ``angle_increment`` away (a coarser scanner),
    else (outside the scanner's field of view), like a bin whose readings were all missing, the fill.

    Checked: at least one reading, ``0 <= range_min < range_max < inf`` and a positive, finite
    ``angle_increment``. There is no unit check: REP 103 fixes metres and radians, and the message's
    own ``range_min``/``range_max`` decide which readings are valid.

    :param ranges: the message's ``ranges``
    :param angle_min: angle of the first reading (rad)
    :param angle_increment: angle between readings (rad, positive: counter-clockwise)
    :param range_min: the message's ``range_min`` (m)
    :param range_max: the message's ``range_max`` (m)
    :param n_beams: the model's ``F``
    :param max_range: the model's max range (default ``range_max``)
    :param fill: ``"max_range"`` or ``"neighbours"`` for missing bins
    :return: ``(n_beams,)`` float32 metres
    """
    readings = np.asarray(list(ranges), dtype=np.float64)
    if readings.size == 0:
        raise ValueError("The LaserScan holds no ranges")
    if not (math.isfinite(angle_increment) and angle_increment > 0):
        raise ValueError(f"angle_increment must be positive and finite (counter-clockwise), got {angle_increment}")
    if not (0 <= range_min < range_max and math.isfinite(range_max)):
        raise ValueError(f"Need 0 <= range_min < range_max < inf, got {range_min}, {range_max}")
    max_range = float(range_max if max_range is None else max_range)
    value = readings.copy()
    value[np.isposinf(readings)] = max_range
    value[np.isneginf(readings)] = range_min
    finite = np.isfinite(readings)
    valid = ~np.isnan(readings) & ~(finite & ((readings <= 0) | (readings < range_min) | (readings > range_max)))
    resolution = 2 * math.pi / n_beams
    angles = (angle_min + angle_increment * np.arange(len(readings))) % (2 * math.pi)
    bins = np.rint(angles / resolution).astype(np.int64) % n_beams
    binned = np.full(n_beams, np.inf)
    np.minimum.at(binned, bins[valid], value[valid])
    covered = np.zeros(n_beams, dtype=bool)
    covered[bins] = True
    out = _fill(binned, ~np.isfinite(binned), fill, max_range)
    # bins no beam points at, beside covered ones: interpolate when the scanner is coarser than the model
    uncovered = ~covered
    if uncovered.any() and covered.any() and angle_increment > resolution:
        centres = np.arange(n_beams) * resolution
        covered_bins = np.flatnonzero(covered)
        gap = np.abs((centres[:, None] - centres[covered_bins][None, :] + math.pi) % (2 * math.pi) - math.pi).min(axis=1)
        near = uncovered & (gap <= angle_increment + 1e-9)
        has_reading = np.flatnonzero(np.isfinite(binned))
        if len(has_reading) and near.any():
            out[near] = np.interp(np.flatnonzero(near), has_reading, binned[has_reading], period=n_beams)
    return np.minimum(out, max_range).astype(np.float32)
