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


A1M8_HEADER = "Timestamp,Quality,Angle (degrees),Distance (mm)"


def a1m8_revolutions(count: int = 3, seed: int = 0) -> list[np.ndarray]:
    """Revolutions as an A1M8 measures them: a few hundred points each, rising angles with jitter, some no-returns."""
    rng = np.random.default_rng(seed)
    revolutions = []
    for k in range(count):
        n = 700 + 7 * k  # the count per revolution varies with the motor's speed
        step = 360.0 / n
        angle = np.clip((np.arange(n) + 0.5) * step + rng.uniform(-0.6, 0.6, n) * step, 0.0, 359.99)
        distance = 1500.0 + 800.0 * np.cos(np.radians(angle) * (k + 1)) + rng.normal(0, 5, n)
        no_return = rng.random(n) < 0.1
        distance[no_return] = 0.0
        quality = np.where(no_return, 0, rng.integers(10, 16, n))
        revolutions.append(np.stack([quality, angle, distance], axis=1))
    assert any((np.diff(r[:, 1]) < 0).any() for r in revolutions)  # the jitter: the angle sometimes steps back
    return revolutions


def write_timestamped(path, revolutions, header=A1M8_HEADER, delimiter=",", rad=False, stamp=lambda t: f"{t:.6f}"):
    lines = [header] if header is not None else []
    t = 1_612_345_678.0
    for revolution in revolutions:
        for quality, angle, distance in revolution:
            t += 1 / 8000
            shown = np.radians(angle) if rad else angle
            lines.append(delimiter.join([stamp(t), f"{quality:.0f}", f"{shown:.6f}", f"{distance:.2f}"]))
    path.write_text("\n".join(lines) + "\n")
    return path


def assert_scans(got, revolutions, **kwargs):
    assert len(got) == len(revolutions)
    for scan, revolution in zip(got, revolutions):
        assert np.allclose(scan, from_rplidar(revolution, **kwargs), atol=1e-4)


def test_a_timestamped_log_of_one_measurement_per_row_is_split_where_the_angle_wraps(tmp_path):
    revolutions = a1m8_revolutions()
    log = write_timestamped(tmp_path / "a1m8.csv", revolutions)
    assert_scans(list(replay_scans(log, 720, 12.0)), revolutions)
    adapter = dict(min_quality=12, yaw_offset_deg=90.0, clockwise=False, fill="neighbours")
    assert_scans(list(replay_scans(log, 360, 6.0, **adapter)), revolutions, n_beams=360, max_range=6.0, **adapter)
    # the header's names in any case and spelling, other separators, units converted, no header at all
    for name, header, delimiter, rad in [
        ("lower.csv", "time,quality,angle,distance", ",", False),
        ("semicolon.csv", "TIME (s);Quality;angle_deg;Distance [mm]", ";", False),
        ("tabs.tsv", "stamp\tintensity\tAngle (rad)\tdist_mm", "\t", True),
        ("headerless.csv", None, ",", False),
    ]:
        scans = list(replay_scans(write_timestamped(tmp_path / name, revolutions, header, delimiter, rad), 720, 12.0))
        assert_scans(scans, revolutions)
    # without a header, whole milliseconds (8 rows each) or whole seconds (revolutions each) are no scan index either
    for stamp in (lambda t: f"{t * 1000:.0f}", lambda t: f"{t:.0f}"):
        scans = list(replay_scans(write_timestamped(tmp_path / "integers.csv", revolutions, None, stamp=stamp), 720, 12.0))
        assert_scans(scans, revolutions)


def test_wrap_splitting_keeps_partial_revolutions_and_drops_fragments(tmp_path):
    first, second, third = a1m8_revolutions()
    late_start = first[first[:, 1] >= 200.0]  # the log starts mid-revolution
    fragment = third[:4]  # and stops four points after a wrap
    rows = np.concatenate([late_start, second, third, fragment])
    log = write_timestamped(tmp_path / "partial.csv", [rows])
    assert_scans(list(replay_scans(log, 720, 12.0)), [late_start, second, third])
    # rplidar's own start flag, where the log has one, splits the revolutions instead of the angle
    lines = ["new_scan,quality,angle,distance"]
    for revolution in (first, second):
        lines += [f"{i == 0},{q:.0f},{a:.4f},{d:.1f}" for i, (q, a, d) in enumerate(revolution)]
    (tmp_path / "flags.csv").write_text("\n".join(lines) + "\n")
    assert_scans(list(replay_scans(tmp_path / "flags.csv", 720, 12.0)), [first, second])
    # a distance in metres, said in the header, is converted to the millimetres rplidar gives
    metres = [np.column_stack([r[:, :2], r[:, 2] / 1000.0]) for r in (first, second)]
    lines = ["quality,angle,distance (m)"] + [f"{q:.0f},{a:.4f},{d:.6f}" for r in metres for q, a, d in r]
    (tmp_path / "metres.csv").write_text("\n".join(lines) + "\n")
    assert_scans(list(replay_scans(tmp_path / "metres.csv", 720, 12.0)), [first, second])


def test_a_log_with_a_scan_index_column_still_works(recorded, tmp_path, capsys):
    folder, path, scans, points = recorded
    rows = [f"{k},{q},{a},{d}" for k, scan in enumerate(points) for q, a, d in scan]  # angles falling: no wrap to split at
    (tmp_path / "indexed.csv").write_text("scan,quality,angle,distance\n" + "\n".join(rows) + "\n")
    (tmp_path / "headerless.csv").write_text("\n".join(rows) + "\n")
    expected = [from_rplidar(p) for p in points]
    for name in ("indexed.csv", "headerless.csv"):
        assert_scans(list(replay_scans(tmp_path / name, 720, 12.0)), points)
        main(["drive", str(path), "--replay", str(tmp_path / name)])
        printed = [
            int(line.split("action ")[1].split()[0])
            for line in capsys.readouterr().out.splitlines()
            if line.startswith("scan")
        ]
        assert printed == expected_actions(path, expected)
    # the same scans, one measurement per row with a timestamp, rising angles as the sensor turns
    write_timestamped(tmp_path / "timestamped.csv", [np.array(sorted(p, key=lambda point: point[1])) for p in points])
    main(["drive", str(path), "--replay", str(tmp_path / "timestamped.csv")])
    printed = [
        int(line.split("action ")[1].split()[0]) for line in capsys.readouterr().out.splitlines() if line.startswith("scan")
    ]
    assert printed == expected_actions(path, expected)


def test_an_unreadable_csv_log_says_what_was_found(recorded, tmp_path):
    _, path, _, _ = recorded
    good = "1612345678.0,15,10.5,1000\n"
    formats = r"Expected an \.npz .*Timestamp,Quality,Angle \(degrees\),Distance \(mm\)"
    header_found = r"found the header 'Timestamp,Quality,Angle \(degrees\),Distance \(mm\)' \(4 columns\)"
    for content, message in [
        ("", rf"empty.csv is empty: no header and no measurements\. {formats}"),
        ("\n# a comment\n\n", r"holds only blank or comment lines \(3\): no header and no measurements"),
        (
            "when,how,where,what\n" + good,
            rf"found the header 'when,how,where,what' \(4 columns\), with no column for the angle and the distance.*{formats}",
        ),
        (
            "Time,Quality,Bearing,Reading\n" + good,
            r"no column for the distance \(names read as them: distance: distance, dist",
        ),
        (A1M8_HEADER + "\n", rf"{header_found} but no measurements"),
        (
            A1M8_HEADER + "\n" + good + "\n" + good + "1612345678.2,15,ten,1000\n",
            rf"bad.csv, line 5: column 3 \('Angle \(degrees\)'\) holds 'ten', not a number; {header_found}, 2 rows read",
        ),
        (
            A1M8_HEADER + "\n" + good + "1612345678.2,15,10.5\n",
            rf"line 3: 3 cells where the file has 4; {header_found}, 1 row read",
        ),
        (
            good + "1612345678.2,15,10.5,-\n",
            r"line 2: column 4 holds '-', not a number; found no header and 4 numbers on the first",
        ),
        ("15,1000\n", rf"found no header and 2 numbers on the first line, '15,1000'\. {formats}"),
        ("Angle (grad),Distance\n1,1000\n", r"the unit 'grad' of 'Angle \(grad\)' is none of deg"),
        ("scan,angle,index,distance\n", r"two columns read as the scan, 'scan' and 'index'"),
        (
            "new_scan,angle,distance\nyes,1,1000\nsometimes,2,1000\n",
            r"line 3: column 1 \('new_scan'\) holds 'sometimes', not a flag",
        ),
        (
            A1M8_HEADER + "\n" + good * 3 + "1612345678.2,15,5.0,0\n" * 9,
            r"12 rows read \(lines 2-13\), 3 of them returns \(distance > 0\), but no revolution with more than 5 returns",
        ),
    ]:
        name = "empty.csv" if not content else "bad.csv"
        (tmp_path / name).write_text(content)
        with pytest.raises(ValueError, match=message):
            list(replay_scans(tmp_path / name, 720, 12.0))
    (tmp_path / "binary.csv").write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(ValueError, match=r"binary.csv is not a text file .*Expected an \.npz"):
        list(replay_scans(tmp_path / "binary.csv", 720, 12.0))
    (tmp_path / "no_quality.csv").write_text("angle,distance\n" + "".join(f"{a},1000\n" for a in range(0, 360, 10)))
    assert len(list(replay_scans(tmp_path / "no_quality.csv", 720, 12.0))) == 1
    with pytest.raises(ValueError, match="no quality column, so min_quality=3 cannot be applied"):
        list(replay_scans(tmp_path / "no_quality.csv", 720, 12.0, min_quality=3))
    # a revolution from_rplidar refuses is named with its lines; the command line tells it in one line
    (tmp_path / "metres.csv").write_text(
        A1M8_HEADER + "\n" + "".join(f"{i},15,{a},1.5\n" for i, a in enumerate(range(0, 360, 10)))
    )
    with pytest.raises(SystemExit, match=r"metres.csv, revolution 1 \(lines 2-37\): .*look like metres"):
        main(["drive", str(path), "--replay", str(tmp_path / "metres.csv")])
