import math

import numpy as np
import pytest

from sb3_hdc.deploy.lidar_adapters import from_laserscan, from_rplidar

RNG = np.random.default_rng(0)
RANGES = RNG.uniform(0.3, 8.0, 720).astype(np.float32)  # a scan in the model's convention


def rplidar_points(ranges: np.ndarray, yaw_offset_deg: float = 0.0, quality: int = 15) -> list[tuple[float, float, float]]:
    """What an RPLidar would report for these ranges: clockwise angles from its own 0, millimetres."""
    robot_angles = np.arange(len(ranges)) * 360.0 / len(ranges)
    sensor_angles = (yaw_offset_deg - robot_angles) % 360.0
    return [(quality, float(a), float(r) * 1000.0) for a, r in zip(sensor_angles, ranges)]


@pytest.mark.parametrize("yaw", [0.0, 90.0, -37.5])
def test_rplidar_scan_comes_back_in_the_models_frame(yaw):
    got = from_rplidar(rplidar_points(RANGES, yaw), yaw_offset_deg=yaw)
    assert got.shape == (720,) and got.dtype == np.float32
    assert np.allclose(got, RANGES, atol=1e-5)


def test_rplidar_keeps_the_nearest_point_drops_bad_ones_and_fills_gaps():
    points = rplidar_points(RANGES)
    points[10] = (15, points[10][1], 0.0)  # no return at beam 10
    points.append((15, points[20][1], 250.0))  # a second, nearer point in beam 20's bin
    points[30] = (2, points[30][1], 100.0)  # a low-quality point at beam 30
    default = from_rplidar(points, min_quality=5)
    assert default[10] == 12.0 and default[30] == 12.0  # missing bins: max range
    assert default[20] == pytest.approx(0.25)
    filled = from_rplidar(points, min_quality=5, fill="neighbours")
    assert filled[10] == pytest.approx((RANGES[9] + RANGES[11]) / 2, abs=1e-5)
    assert from_rplidar([(15, 0.0, 20_000.0)] * 3 + rplidar_points(RANGES)[1:]).max() == 12.0  # clipped to max range


def test_rplidar_input_errors_name_what_is_wrong():
    with pytest.raises(ValueError, match="no measurements"):
        from_rplidar([])
    with pytest.raises(ValueError, match=r"\[0, 360\)"):
        from_rplidar([(15, 360.0, 1000.0)])
    with pytest.raises(ValueError, match=r"\[0, 360\)"):
        from_rplidar([(15, -1.0, 1000.0)])
    with pytest.raises(ValueError, match="look like metres"):
        from_rplidar([(15, a, r / 1000.0) for _, a, r in rplidar_points(RANGES)])
    with pytest.raises(ValueError, match="No usable point"):
        from_rplidar([(15, 1.0, 0.0)])
    with pytest.raises(ValueError, match="fill"):
        from_rplidar(rplidar_points(RANGES), fill="zeros")


def test_laserscan_of_the_models_own_layout_is_unchanged_whatever_angle_min():
    inc = 2 * math.pi / 720
    assert np.allclose(from_laserscan(RANGES, 0.0, inc, 0.15, 12.0), RANGES)
    # ROS scans often start behind the robot: the reading at angle 0 must land in beam 0
    rolled = np.roll(RANGES, 360)
    assert np.allclose(from_laserscan(rolled, -math.pi, inc, 0.15, 12.0), RANGES)


@pytest.mark.parametrize("count", [360, 1080, 1147])
def test_laserscan_is_resampled_to_the_models_beams(count):
    angles = np.arange(count) * 2 * math.pi / count
    smooth = 3.0 + np.cos(angles)  # a scan whose resampling is easy to predict
    got = from_laserscan(smooth, 0.0, 2 * math.pi / count, 0.15, 12.0)
    expected = 3.0 + np.cos(np.arange(720) * 2 * math.pi / 720)
    assert got.shape == (720,)
    assert np.abs(got - expected).max() < 0.02


def test_laserscan_special_values_follow_rep_117():
    inc = 2 * math.pi / 720
    scan = RANGES.astype(np.float64).copy()
    scan[[0, 1, 2, 3, 4, 5]] = [np.inf, -np.inf, np.nan, 0.0, 30.0, 0.05]
    got = from_laserscan(scan, 0.0, inc, 0.15, 12.0)
    assert got[0] == 12.0  # +inf: nothing within range
    assert got[1] == pytest.approx(0.15)  # -inf: closer than range_min
    assert (got[2:6] == 12.0).all()  # NaN, 0, beyond range_max, below range_min: invalid, missing
    assert np.isfinite(got).all() and np.allclose(got[6:], RANGES[6:])


def test_laserscan_outside_the_field_of_view_is_missing_and_errors_are_clear():
    inc = math.radians(0.5)
    front = np.full(540, 2.0)  # a 270-degree scanner centred ahead
    got = from_laserscan(front, -math.radians(135), inc, 0.1, 10.0, max_range=12.0)
    assert got[0] == pytest.approx(2.0) and got[360] == 12.0  # ahead seen, behind not
    with pytest.raises(ValueError, match="no ranges"):
        from_laserscan([], 0.0, inc, 0.1, 10.0)
    with pytest.raises(ValueError, match="angle_increment"):
        from_laserscan(front, 0.0, -inc, 0.1, 10.0)
    with pytest.raises(ValueError, match="range_min"):
        from_laserscan(front, 0.0, inc, 5.0, 1.0)
