"""
The whole loop from a robot's log to a robot's controller, on the simulator: ``sb3-hdc record --rosbag`` writes an
expert's drive as a ROS bag, ``sb3-hdc imitate-log`` trains HDC-IL on it and writes a controller file,
``sb3-hdc drive --replay`` runs that file on the bag's scans, and back in the simulator the controller drives on
episodes it never saw, where it must survive longer than standing still.
"""

import gymnasium as gym
import numpy as np
import pytest

from sb3_hdc.cli import main
from sb3_hdc.deploy import HDCController
from sb3_hdc.deploy.driver import drive, replay_scans
from sb3_hdc.envs.kinematics import STOP
from sb3_hdc.imitation import from_rosbag

pytest.importorskip("rosbags")

TASK = "LidarAvoid-v0"
CLOSED_LOOP_SEEDS = range(50, 60)  # not the recording's 0..7; below 100 (sealed for the report)


def steps_survived(act, seed: int) -> int:
    """AVO's score: steps before a collision or the step limit, acting on the newest scan of each observation."""
    env = gym.make(TASK)
    observation, _ = env.reset(seed=seed)
    steps = 0
    while True:
        observation, _, terminated, truncated, _ = env.step(act(observation[0]))
        steps += 1
        if terminated or truncated:
            return steps


def test_simulator_to_bag_to_controller_to_simulator(tmp_path, capsys):
    bag, controller_file = tmp_path / "avo.bag", tmp_path / "avo.hdc"
    main(["record", TASK, "--episodes", "8", "--seed", "0", "--rosbag", str(bag)])
    main(["imitate-log", str(bag), "--out", str(controller_file)])
    printed = capsys.readouterr().out
    assert "| HDC-IL |" in printed and "| majority class (stop) |" in printed and "stop 1" in printed

    # drive --replay on the bag's scans decides as the controller does, scan by scan
    scans = from_rosbag(bag)["observations"][:, 0]
    np.savez(tmp_path / "scans.npz", ranges=scans)
    controller = HDCController.load(controller_file)
    assert controller.scan_fill == "neighbours"  # recorded, so that drive fills the robot's scans as the log's were
    replayed = drive(controller, replay_scans(tmp_path / "scans.npz", 720, 12.0), out=None).actions
    controller.reset()
    assert replayed == [controller.act(scan) for scan in scans]
    main(["drive", str(controller_file), "--replay", str(tmp_path / "scans.npz"), "--quiet"])

    # back in the simulator, on new episodes: it survives longer than always-stop, episode by episode on the whole
    def act(scan: np.ndarray) -> int:
        return controller.act(scan)

    learned, standing = [], []
    for seed in CLOSED_LOOP_SEEDS:
        controller.reset()
        learned.append(steps_survived(act, seed))
        standing.append(steps_survived(lambda scan: STOP, seed))
    gains = np.array(learned) - np.array(standing)
    assert gains.mean() > 0 and np.median(gains) > 0, (learned, standing)


def test_record_refuses_to_overwrite_a_bag(tmp_path):
    bag = tmp_path / "avo.bag"
    bag.write_bytes(b"")
    with pytest.raises(SystemExit):
        main(["record", TASK, "--episodes", "1", "--rosbag", str(bag)])


def test_imitate_log_refuses_a_log_too_short_to_hold_out(tmp_path, capsys):
    bag = tmp_path / "short.bag"
    main(["record", TASK, "--episodes", "1", "--rosbag", str(bag)])
    with pytest.raises(SystemExit):
        main(["imitate-log", str(bag), "--out", str(tmp_path / "x.hdc"), "--test-fraction", "0.999"])
    assert "too few to hold out" in capsys.readouterr().err


def test_imitate_log_takes_the_encodings_bandwidth_into_the_controller_file(tmp_path, capsys):
    bag = tmp_path / "avo.bag"
    main(["record", TASK, "--episodes", "2", "--rosbag", str(bag)])
    main(["imitate-log", str(bag), "--out", str(tmp_path / "smooth.hdc"), "--bandwidth", "0.05", "--epochs", "2"])
    assert HDCController.load(tmp_path / "smooth.hdc").header["bandwidth"] == 0.05
    with pytest.raises(SystemExit):
        main(["imitate-log", str(bag), "--out", str(tmp_path / "x.hdc"), "--bandwidth", "0"])
    assert "bandwidth" in capsys.readouterr().err
