import subprocess
import sys
import types

import numpy as np
import pytest

from sb3_hdc.cli import main
from sb3_hdc.deploy import HDCController, export
from sb3_hdc.deploy.driver import drive, load_command, replay_scans
from sb3_hdc.deploy.lidar_adapters import from_rplidar
from sb3_hdc.envs.robot import ACTION_NAMES
from tests.test_deploy_controller import small_model


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A controller file and five sim scans of LidarAvoid-v0, as an .npz log and as rplidar points."""
    folder = tmp_path_factory.mktemp("drive")
    model = small_model("LidarAvoid-v0")
    path = export(model, folder / "c.hdc")
    env = model.get_env().envs[0]
    obs, _ = env.reset(seed=0)
    scans = [obs[0]] + [env.step(a)[0][0] for a in (1, 1, 3, 5)]
    np.savez(folder / "log.npz", ranges=np.stack(scans))
    points = [[(15, (-i * 0.5) % 360, r * 1000.0) for i, r in enumerate(scan)] for scan in scans]
    return folder, path, scans, points


def expected_actions(path, scans):
    controller = HDCController.load(path)
    controller.reset()
    return [controller.act(scan) for scan in scans]


MOTORS = """
calls = []
def drive(action, name):
    calls.append((action, name))
    print(f"motor {action} {name}")
"""


def test_command_gets_every_decision_then_stop(recorded, tmp_path, capsys):
    folder, path, scans, _ = recorded
    (tmp_path / "motors.py").write_text(MOTORS)
    main(["drive", str(path), "--replay", str(folder / "log.npz"), "--command", f"{tmp_path / 'motors.py'}:drive", "--quiet"])
    motor = [line.split()[1:] for line in capsys.readouterr().out.splitlines() if line.startswith("motor")]
    expected = expected_actions(path, scans)
    assert motor == [[str(a), ACTION_NAMES[a]] for a in expected] + [["0", "stop"]]


def test_stop_is_commanded_when_a_scan_is_refused(recorded):
    _, path, scans, _ = recorded
    calls = []
    bad = [scans[0], np.full(720, np.nan)]
    with pytest.raises(ValueError, match="NaN"):
        drive(HDCController.load(path), iter(bad), lambda a, n: calls.append(n), out=None)
    assert calls[-1] == "stop" and len(calls) == 2


class FakeRPLidar:
    """The rplidar module's RPLidar as the driver uses it, replaying recorded revolutions."""

    revolutions: list = []
    events: list = []

    def __init__(self, port: str) -> None:
        if port != "/dev/ttyUSB0":
            raise RuntimeError(f"Failed to connect to the sensor due to: could not open port {port}")
        self.events.append("connect")

    def iter_scans(self):
        yield from self.revolutions

    def stop(self) -> None:
        self.events.append("stop")

    def stop_motor(self) -> None:
        self.events.append("stop_motor")

    def disconnect(self) -> None:
        self.events.append("disconnect")


def test_live_lidar_is_read_through_the_rplidar_module(recorded, monkeypatch, capsys):
    _, path, scans, points = recorded
    FakeRPLidar.revolutions, FakeRPLidar.events = points, []
    monkeypatch.setitem(sys.modules, "rplidar", types.SimpleNamespace(RPLidar=FakeRPLidar))
    main(["drive", str(path), "--lidar", "/dev/ttyUSB0"])
    out = capsys.readouterr().out
    printed = [int(line.split("action ")[1].split()[0]) for line in out.splitlines() if line.startswith("scan")]
    assert printed == expected_actions(path, [from_rplidar(p) for p in points])
    assert FakeRPLidar.events == ["connect", "stop", "stop_motor", "disconnect"]
    with pytest.raises(SystemExit, match="No RPLidar on /dev/ttyUSB7: Failed to connect"):
        main(["drive", str(path), "--lidar", "/dev/ttyUSB7"])


def test_live_lidar_without_the_package_or_the_sensor_says_what_to_do(recorded, monkeypatch):
    _, path, _, _ = recorded
    monkeypatch.setitem(sys.modules, "rplidar", None)
    with pytest.raises(SystemExit, match=r'pip install "sb3-hdc\[robot\]"'):
        main(["drive", str(path), "--lidar", "/dev/ttyUSB0"])
    monkeypatch.undo()
    pytest.importorskip("rplidar")  # the robot extra (rplidar-roboticia), in the test extra too
    with pytest.raises(SystemExit, match="No RPLidar on /dev/no-such-port"):
        main(["drive", str(path), "--lidar", "/dev/no-such-port"])


def test_bad_command_specs_and_logs_are_named(recorded, tmp_path):
    folder, path, _, _ = recorded
    (tmp_path / "motors.py").write_text(MOTORS)
    for spec, message in [
        ("motors", "MODULE:FUNCTION"),
        ("no_such_module_xyz:drive", "cannot import no_such_module_xyz"),
        (f"{tmp_path / 'motors.py'}:steer", "has no function steer"),
        (f"{tmp_path / 'absent.py'}:drive", "no file"),
    ]:
        with pytest.raises(ValueError, match=message):
            load_command(spec)
    with pytest.raises(SystemExit, match="No scan log"):
        main(["drive", str(path), "--replay", str(tmp_path / "absent.npz")])
    np.savez(tmp_path / "wrong.npz", scans=np.ones((2, 720)))
    with pytest.raises(ValueError, match="no 'ranges'"):
        list(replay_scans(tmp_path / "wrong.npz", 720, 12.0))
    with pytest.raises(SystemExit):  # argparse: one scan source is required
        main(["drive", str(path)])


def test_the_robot_side_needs_numpy_only(recorded, tmp_path):
    """``import sb3_hdc.deploy`` and ``sb3-hdc drive`` in an interpreter where the training stack cannot be imported."""
    folder, path, scans, _ = recorded
    (tmp_path / "motors.py").write_text(MOTORS)
    blocked = ("torch", "stable_baselines3", "gymnasium", "pymunk", "sb3_hdc.envs")
    code = (
        "import sys\n"
        f"for name in {blocked!r}: sys.modules[name] = None  # importing any of them now fails\n"
        "import sb3_hdc.deploy\n"
        "from sb3_hdc.cli import main\n"
        f"main(['drive', {str(path)!r}, '--replay', {str(folder / 'log.npz')!r}, '--command', "
        f"{str(tmp_path / 'motors.py') + ':drive'!r}, '--quiet'])\n"
        f"assert not [name for name in {blocked!r} if sys.modules.get(name) is not None]\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    motor = [int(line.split()[1]) for line in result.stdout.splitlines() if line.startswith("motor")]
    assert motor == expected_actions(path, scans) + [0]
