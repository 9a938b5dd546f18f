"""benchmarks/real_logs.py: its BreezySLAM and RORB readers, the tuning parts it reports on, the sealed seeds it refuses."""

import subprocess
import sys

import numpy as np
import pytest

from benchmarks.real_logs import RORB_SPACE, URG_BEAMS, from_breezyslam, from_rorb, tuning_part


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


def rorb_file(path, n=900, seed=0):
    """n rows as Menon et al.'s game_dat.out: four flags, goal offsets -9..9, the last move, the move toward the goal."""
    rng = np.random.default_rng(seed)
    flags, offsets, last = rng.integers(0, 2, (n, 4)), rng.integers(-9, 10, (n, 2)), rng.integers(0, 4, (n, 1))
    move = np.where(offsets[:, 0] < 0, 0, np.where(offsets[:, 0] > 0, 1, np.where(offsets[:, 1] < 0, 2, 3)))
    rows = np.concatenate([flags, offsets, last, move[:, None]], axis=1)
    path.write_text("\n".join(", ".join(map(str, row)) for row in rows) + "\n")
    return path, rows


def test_rorb_rows_become_categories_and_their_tuning_part_is_the_first_800(tmp_path):
    path, rows = rorb_file(tmp_path / "game_dat.out")
    data = from_rorb(path)
    assert data["observations"].shape == (900, 7) and RORB_SPACE.contains(data["observations"][0])
    assert np.array_equal(data["observations"][:, 4:6], rows[:, 4:6] + 9)
    assert np.array_equal(data["actions"], rows[:, 7])
    train, test = tuning_part(data)
    assert len(train["actions"]) == 640 and len(test["actions"]) == 160  # rows 800 on are never seen
    assert np.array_equal(test["actions"], rows[640:800, 7])


def test_a_file_that_is_not_rorb_is_refused_with_what_was_found(tmp_path):
    (tmp_path / "short.out").write_text("0, 1, 0, 1, 3\n1, 0, 0, 0, 2\n")
    with pytest.raises(ValueError, match="rows of 5 numbers, expected 8"):
        from_rorb(tmp_path / "short.out")
    (tmp_path / "far.out").write_text("0, 1, 0, 1, 12, 0, 1, 2\n")
    with pytest.raises(ValueError, match="outside the RORB categories"):
        from_rorb(tmp_path / "far.out")
    (tmp_path / "text.out").write_text("left, right\n")
    with pytest.raises(ValueError, match="not a RORB demonstration file"):
        from_rorb(tmp_path / "text.out")


def test_the_script_scores_every_learner_on_rorb(tmp_path):
    path, _ = rorb_file(tmp_path / "game_dat.out")
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.real_logs", "--rorb", str(path), "--seeds", "0"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    row = next(line for line in result.stdout.splitlines() if line.startswith("| RORB"))
    cells = row.split("|")
    assert cells[2].strip() == "640 / 160"
    hdc_il = float(cells[4].split()[0])
    assert hdc_il >= 0.9  # the moves follow the goal offset, which the categories carry
