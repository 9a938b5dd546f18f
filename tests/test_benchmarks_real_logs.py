"""benchmarks/real_logs.py: its BreezySLAM reader, the tuning part it reports on, and the sealed seeds it refuses."""

import subprocess
import sys

import numpy as np

from benchmarks.real_logs import URG_BEAMS, from_breezyslam, tuning_part


def breezyslam_log(path, n=12):
    """n lines: timestamp (us), a token, left and right wheel ticks, 20 more, then 682 ranges (mm, 0 = no reading)."""
    lines = []
    for i in range(n):
        ranges = np.full(URG_BEAMS, 2000, dtype=int)
        ranges[::3] = 0  # dropouts
        ticks = (1000 + 100 * i, 1000 + 100 * i + max(0, 100 * (i - 5)))  # 0.12 m/s straight, then turning left
        lines.append(" ".join(map(str, [100_000 * i, 0, *ticks, *([0] * 20), *ranges])))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_reader_labels_wheel_odometry_and_interpolates_dropouts(tmp_path):
    data = from_breezyslam(breezyslam_log(tmp_path / "exp.dat"), history=3)
    assert data["observations"].shape == (11, 3, 720) and data["episode_starts"].tolist() == [True] + [False] * 10
    assert data["actions"][:5].tolist() == [1] * 5  # 0.12 m/s ahead, no turn: forward
    assert data["actions"][5:].tolist() == [2] * 6  # ahead and turning counter-clockwise (0.37 rad/s): forward-left
    ahead = data["observations"][0, 0][:60]  # beams ahead, inside the 240-degree field of view
    assert np.allclose(ahead, 2.0, atol=1e-6)  # the dropped readings took their neighbours' 2 m
    behind = data["observations"][0, 0][360]
    assert 2.0 <= behind <= 12.0


def test_the_tuning_part_is_the_first_half_split_in_time(tmp_path):
    data = {"observations": np.arange(100)[:, None], "actions": np.arange(100), "episode_starts": np.zeros(100, bool)}
    train, test = tuning_part(data)
    assert train["actions"].tolist() == list(range(40)) and test["actions"].tolist() == list(range(40, 50))
    assert test["episode_starts"][0]


def test_sealed_seeds_are_refused(tmp_path):
    log = breezyslam_log(tmp_path / "exp.dat")
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.real_logs", "--breezyslam", str(log), "--seeds", "0,100"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2 and "sealed" in result.stderr
