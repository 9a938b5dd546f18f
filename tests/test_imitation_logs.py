"""
Real logs as demonstrations (sb3_hdc.imitation.logs): ROS 1 and ROS 2 bags written here with rosbags, and
small CARMEN text logs, read back into record()'s dict; the drive tables; and every refusal by its message.
"""

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

from sb3_hdc.deploy.lidar_adapters import from_laserscan
from sb3_hdc.envs import demonstrations
from sb3_hdc.imitation.hdc_imitation import HDCImitation
from sb3_hdc.imitation.logs import actions_from_velocities, from_carmen, from_rosbag

KINDS = ("ros1", "db3", "mcap")
SEC = 1_000_000_000
T0 = 10 * SEC  # the logs start at 10 s
N_READINGS = 360
ANGLE_MIN = -3 * math.pi / 4  # 270 degrees of field of view, 0.75 degrees apart
ANGLE_INCREMENT = math.radians(0.75)
RANGE_MIN, RANGE_MAX = 0.15, 25.0
# what the message holds: LaserScan's angles and ranges are float32
AS_SENT = tuple(float(np.float32(v)) for v in (ANGLE_MIN, ANGLE_INCREMENT, RANGE_MIN, RANGE_MAX))


# --- writing bags --------------------------------------------------------------------------------------


class Bag:
    """Messages for one bag, built with the typestore of its ROS version and written in time order."""

    def __init__(self, kind: str) -> None:
        typesys = pytest.importorskip("rosbags.typesys")
        self.kind = kind
        self.ts = typesys.get_typestore(typesys.Stores.ROS1_NOETIC if kind == "ros1" else typesys.Stores.ROS2_HUMBLE)
        self.types = self.ts.types
        self.messages: list[tuple[str, str, int, Any]] = []  # topic, type, bag time, message
        self.topics: dict[str, str] = {}

    def _header(self, stamp_ns: int) -> Any:
        time = self.types["builtin_interfaces/msg/Time"](sec=stamp_ns // SEC, nanosec=stamp_ns % SEC)
        header = self.types["std_msgs/msg/Header"]
        if "seq" in header.__dataclass_fields__:  # ROS 1
            return header(seq=0, stamp=time, frame_id="laser")
        return header(stamp=time, frame_id="laser")

    def _vector(self, x: float, y: float, z: float) -> Any:
        return self.types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def add(self, topic: str, msgtype: str, bag_ns: int, message: Any) -> None:
        self.topics.setdefault(topic, msgtype)
        self.messages.append((topic, msgtype, bag_ns, message))

    def scan(self, bag_ns: int, ranges: np.ndarray, stamp_ns: int | None = None, topic: str = "/scan") -> None:
        message = self.types["sensor_msgs/msg/LaserScan"](
            header=self._header(bag_ns if stamp_ns is None else stamp_ns),
            angle_min=ANGLE_MIN,
            angle_max=ANGLE_MIN + ANGLE_INCREMENT * (len(ranges) - 1),
            angle_increment=ANGLE_INCREMENT,
            time_increment=0.0,
            scan_time=0.1,
            range_min=RANGE_MIN,
            range_max=RANGE_MAX,
            ranges=np.asarray(ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32),
        )
        self.add(topic, "sensor_msgs/msg/LaserScan", bag_ns, message)

    def twist(self, bag_ns: int, vx: float, vy: float, wz: float, topic: str = "/cmd_vel") -> None:
        message = self.types["geometry_msgs/msg/Twist"](linear=self._vector(vx, vy, 0.0), angular=self._vector(0, 0, wz))
        self.add(topic, "geometry_msgs/msg/Twist", bag_ns, message)

    def twist_stamped(self, bag_ns: int, stamp_ns: int, vx: float, vy: float, wz: float) -> None:
        twist = self.types["geometry_msgs/msg/Twist"](linear=self._vector(vx, vy, 0.0), angular=self._vector(0, 0, wz))
        message = self.types["geometry_msgs/msg/TwistStamped"](header=self._header(stamp_ns), twist=twist)
        self.add("/cmd_vel", "geometry_msgs/msg/TwistStamped", bag_ns, message)

    def odometry(self, bag_ns: int, x: float, y: float, yaw: float) -> None:
        t = self.types
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
        )
        twist = t["geometry_msgs/msg/Twist"](linear=self._vector(0, 0, 0), angular=self._vector(0, 0, 0))
        message = t["nav_msgs/msg/Odometry"](
            header=self._header(bag_ns),
            child_frame_id="base_link",
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
        )
        self.add("/odom", "nav_msgs/msg/Odometry", bag_ns, message)

    def write(self, folder: Path, name: str = "log") -> Path:
        if self.kind == "ros1":
            from rosbags.rosbag1 import Writer

            path, writer, serialize = folder / f"{name}.bag", Writer(folder / f"{name}.bag"), self.ts.serialize_ros1
        else:
            from rosbags.rosbag2 import StoragePlugin, Writer

            storage = StoragePlugin.SQLITE3 if self.kind == "db3" else StoragePlugin.MCAP
            path, serialize = folder / name, self.ts.serialize_cdr
            writer = Writer(path, version=9, storage_plugin=storage)
        with writer:
            connections = {
                topic: writer.add_connection(topic, msgtype, typestore=self.ts) for topic, msgtype in self.topics.items()
            }
            for topic, msgtype, bag_ns, message in sorted(self.messages, key=lambda m: m[2]):
                writer.write(connections[topic], bag_ns, serialize(message, msgtype))
        return path


def scan_ranges(k: int) -> np.ndarray:
    """Scan ``k``: 1 + 0.1 k metres everywhere, with REP 117's special values and the older ones at the start."""
    ranges = np.full(N_READINGS, 1.0 + 0.1 * k, dtype=np.float32)
    ranges[0], ranges[1], ranges[2], ranges[3] = np.inf, np.nan, -np.inf, 0.0  # no return, invalid, too close, old
    ranges[-1] = 30.0  # beyond range_max: missing
    ranges[200] = 20.0  # valid, beyond the model's 12 m
    return ranges


def command_bag(kind: str) -> Bag:
    """Ten scans stamped 10.0, 10.1, ... s, recorded 50 ms later, and Twist commands (bag time) between them."""
    bag = Bag(kind)
    for k in range(10):
        stamp = T0 + k * SEC // 10
        bag.scan(stamp + SEC // 20, scan_ranges(k), stamp_ns=stamp)
    for at, vx, vy, wz in [
        (10.05, 0.3, 0.0, 0.0),  # forward
        (10.25, 0.0, 0.3, 0.0),  # left
        (10.45, -0.3, 0.0, 0.0),  # backward
        (10.65, 0.01, 0.0, 0.5),  # below stop_speed, turning: stop for a mecanum robot
        (10.75, 0.2, -0.2, 0.0),  # forward-right
        (10.90, 0.0, -0.3, 0.0),  # right, exactly at the last scan's stamp
    ]:
        bag.twist(round(at * SEC), vx, vy, wz)
    return bag


# --- ROS bags ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_commands_label_scans_by_header_stamp(kind, tmp_path):
    path = command_bag(kind).write(tmp_path)
    data = from_rosbag(path, fill="max_range")  # the per-beam conventions below, with the simulator's fill
    n = 9  # the scan at 10.0 s comes before the first command (10.05 s): dropped
    assert data["observations"].shape == (n, 7, 720) and data["observations"].dtype == np.float32
    assert data["actions"].tolist() == [1, 1, 3, 3, 5, 5, 0, 8, 7]
    assert data["actions"].dtype == np.int64
    assert data["episode_starts"].tolist() == [True] + [False] * (n - 1)
    assert data["rewards"].shape == (n,) and not data["rewards"].any()
    np.testing.assert_allclose(data["timestamps"], 10.0 + 0.1 * np.arange(1, 10), atol=1e-9)
    assert data["class_counts"].tolist() == [1, 2, 0, 2, 0, 2, 0, 1, 1]
    assert data["info"]["class_counts"]["forward"] == 2 and data["info"]["dropped"] == {"before_first_command": 1}
    assert data["info"]["clock"] == {"scans": "header", "labels": "bag"}
    np.testing.assert_allclose(data["velocities"][6], [0.01, 0.0, 0.5])
    assert data["env_kwargs"] == {"history": 7, "n_beams": 720, "max_range": 12.0} and data["seed"] == -1
    assert data["env_id"] == f"rosbag:{path.name}" and data["format_version"] == demonstrations.FORMAT_VERSION
    # newest first; the dropped first scan is still history, and stands in for the scans before it
    first, third = (from_laserscan(scan_ranges(k), *AS_SENT, 720, 12.0) for k in (0, 2))
    np.testing.assert_array_equal(data["observations"][1, 0], third)
    np.testing.assert_array_equal(data["observations"][1, 2:], np.repeat(first[None], 5, axis=0))
    # REP 117 and the older conventions, per beam: bins of readings 0 (+inf), 1 (NaN), 2 (-inf), 3 (0), 200 (20 m)
    scan = data["observations"][1, 0]
    bin_of = [round(((AS_SENT[0] + AS_SENT[1] * i) % (2 * math.pi)) / (math.pi / 360)) % 720 for i in range(N_READINGS)]
    assert scan[bin_of[0]] == 12.0 and scan[bin_of[1]] == 12.0 and scan[bin_of[2]] == pytest.approx(RANGE_MIN)
    assert scan[bin_of[3]] == 12.0 and scan[bin_of[200]] == 12.0 and scan[bin_of[100]] == pytest.approx(1.2)
    assert scan[360] == 12.0  # behind the robot, outside the 270-degree field of view
    readings = data["info"]["readings"]
    assert readings["+inf"] == readings["nan"] == readings["-inf"] == readings["zero"] == readings["outside_range"] == 10
    assert data["info"]["no_return_convention"].startswith("both")
    assert data["info"]["scans_seen"] == [{"beams": 360, "field_of_view_deg": 270.0}]


def test_pairing_clock_and_stamped_commands(tmp_path):
    bag_path = command_bag("ros1").write(tmp_path)
    by_bag = from_rosbag(bag_path, clock="bag")  # scans recorded 50 ms after their stamp: each meets a later command
    assert by_bag["actions"].tolist() == [1, 1, 3, 3, 5, 5, 0, 8, 8, 7]
    np.testing.assert_allclose(by_bag["timestamps"], 10.05 + 0.1 * np.arange(10), atol=1e-9)
    # TwistStamped: paired by its header stamp, not by when the bag got it (0.3 s later)
    bag = Bag("db3")
    for k in range(10):
        bag.scan(T0 + k * SEC // 10, scan_ranges(k))
    bag.twist_stamped(T0 + 35 * SEC // 100, T0 + 5 * SEC // 100, 0.3, 0.0, 0.0)
    bag.twist_stamped(T0 + 75 * SEC // 100, T0 + 45 * SEC // 100, 0.0, 0.3, 0.0)
    data = from_rosbag(bag.write(tmp_path / "stamped"))
    assert data["actions"].tolist() == [1, 1, 1, 1, 3, 3, 3, 3, 3]
    assert data["info"]["clock"] == {"scans": "header", "labels": "header"}
    assert from_rosbag(bag.write(tmp_path / "stamped_bag"), clock="bag")["actions"].tolist() == [1] * 4 + [3] * 2
    # scans without header stamps (a driver that leaves them 0) are paired by bag time
    unstamped = Bag("ros1")
    for k in range(3):
        unstamped.scan(T0 + k * SEC, scan_ranges(k), stamp_ns=0)
    unstamped.twist(T0 + SEC // 2, 0.0, 0.3, 0.0)
    data = from_rosbag(unstamped.write(tmp_path, "unstamped"))
    assert data["actions"].tolist() == [3, 3] and data["info"]["clock"]["scans"] == "bag"


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_odometry_motion_labels(kind, tmp_path):
    bag = Bag(kind)
    yaw = math.pi / 2  # facing world +y
    for i in range(51):  # 50 Hz, 10.0 to 11.0 s: 0.3 m/s along +y (ahead), then 0.2 m/s along -x (the robot's left)
        t = i / 50
        x, y = (0.0, 0.3 * t) if t <= 0.5 else (-0.2 * (t - 0.5), 0.15)
        bag.odometry(T0 + i * SEC // 50, x, y, yaw)
    for k in range(-1, 13):  # 9.9 .. 11.2 s: 9.9, 11.1 and 11.2 lie outside the odometry
        bag.scan(T0 + k * SEC // 10, scan_ranges(max(k, 0)))
    data = from_rosbag(bag.write(tmp_path), command_topic=None, odom_topic="/odom")
    assert data["actions"].tolist() == [1] * 5 + [3] * 5  # the last scan within the odometry has no next one
    np.testing.assert_allclose(data["velocities"][:5], [[0.3, 0.0, 0.0]] * 5, atol=1e-6)
    np.testing.assert_allclose(data["velocities"][5:], [[0.0, 0.2, 0.0]] * 5, atol=1e-6)
    np.testing.assert_allclose(data["timestamps"], 10.0 + 0.1 * np.arange(10), atol=1e-9)
    assert data["info"]["dropped"] == {"outside_odometry": 3, "last_scan": 1}
    assert data["info"]["labels"] == "odometry motion" and data["observations"].shape == (10, 7, 720)


def test_differential_table_and_arcs():
    v, w = 0.3, 0.5
    cases = {
        (0.0, 0.0): 0,
        (0.04, 0.19): 0,  # under both thresholds
        (v, 0.0): 1,
        (v, w): 2,
        (0.0, w): 3,
        (-v, -w): 4,
        (-v, 0.0): 5,
        (-v, w): 6,
        (0.0, -w): 7,
        (v, -w): 8,
        (0.05, 0.2): 2,  # the thresholds themselves count as moving and turning
    }
    velocities = np.array([(vx, 0.7, wz) for vx, wz in cases])  # vy is not used by a differential robot
    assert actions_from_velocities(velocities, "differential").tolist() == list(cases.values())
    assert actions_from_velocities(velocities, "differential", stop_speed=0.5, turn_rate=1.0).tolist() == [0] * len(cases)
    # each arc maps to the diagonal it carries the robot to: the chord of one second of it, by the mecanum table
    for vx, wz in [(v, 1.0), (v, -1.0), (-v, 1.0), (-v, -1.0)]:
        chord = (vx / wz) * np.array([math.sin(wz), 1 - math.cos(wz)])
        assert actions_from_velocities([(vx, 0, wz)], "differential")[0] == actions_from_velocities([(*chord, 0)])[0]
    # the mecanum table: stop under stop_speed whatever the turn, else the nearest of the 8 directions
    mecanum = [
        (0.3, 0.0, 0),
        (0.3, 0.29, 0),
        (0.0, 0.3, 0),
        (-0.3, 0.3, 0),
        (-0.3, -0.01, 0),
        (0.01, -0.3, 0),
        (0.0, 0.04, 2.0),
    ]
    assert actions_from_velocities(mecanum).tolist() == [1, 2, 3, 4, 5, 7, 0]


def test_differential_drive_and_a_user_callable_on_a_bag(tmp_path):
    bag = Bag("ros1")
    for k in range(5):
        bag.scan(T0 + k * SEC, scan_ranges(k))
    for k, (vx, wz) in enumerate([(0.3, 0.0), (0.0, 0.6), (0.3, -0.6), (-0.3, 0.6), (0.0, 0.0)]):
        bag.twist(T0 + k * SEC - SEC // 2, vx, 0.0, wz)
    path = bag.write(tmp_path)
    assert from_rosbag(path, drive="differential")["actions"].tolist() == [1, 3, 8, 6, 0]
    assert from_rosbag(path, drive="differential", turn_rate=1.0)["actions"].tolist() == [1, 0, 1, 5, 0]
    seen = []

    def backwards_left(vx: float, vy: float, omega: float) -> np.int64:
        seen.append((vx, vy, omega))
        return np.int64(4)

    data = from_rosbag(path, drive=backwards_left)
    assert data["actions"].tolist() == [4] * 5 and seen[1] == pytest.approx((0.0, 0.0, 0.6))
    assert data["info"]["drive"].endswith("backwards_left")
    for wrong, message in [(9, "got 9"), (1.0, r"got 1\.0 \(float\)"), (True, "bool"), (None, "NoneType")]:
        with pytest.raises(ValueError, match=rf"drive\(0\.3, 0, 0\) must be an action, an integer in 0\.\.8 .*{message}"):
            from_rosbag(path, drive=lambda vx, vy, omega, wrong=wrong: wrong)
    with pytest.raises(ValueError, match="Unknown drive 'tank'; drive must be 'mecanum', 'differential' or a callable"):
        from_rosbag(path, drive="tank")
    with pytest.raises(TypeError, match="drive must be"):
        from_rosbag(path, drive=3)


def test_rosbag_refusals_name_what_is_wrong(tmp_path):
    path = command_bag("db3").write(tmp_path)
    with pytest.raises(FileNotFoundError, match="does not exist; expected a ROS 1 .bag file, or a ROS 2 bag"):
        from_rosbag(tmp_path / "missing.bag")
    (tmp_path / "notes.txt").write_text("not a bag")
    with pytest.raises(ValueError, match="not a log from_rosbag can read"):
        from_rosbag(tmp_path / "notes.txt")
    topics = r"its topics: /cmd_vel \(geometry_msgs/msg/Twist, 6 messages\), /scan \(sensor_msgs/msg/LaserScan, 10 messages\)"
    with pytest.raises(ValueError, match=f"has no topic '/laser' \\(scan_topic\\); {topics}"):
        from_rosbag(path, scan_topic="/laser")
    with pytest.raises(ValueError, match="has no topic '/cmd' \\(command_topic\\)"):
        from_rosbag(path, command_topic="/cmd")
    with pytest.raises(
        ValueError, match="'/cmd_vel' \\(scan_topic\\) carries geometry_msgs/msg/Twist.*accepted on scan_topic: "
    ):
        from_rosbag(path, scan_topic="/cmd_vel", command_topic="/scan")
    with pytest.raises(ValueError, match="'/cmd_vel' \\(odom_topic\\) carries geometry_msgs/msg/Twist.*nav_msgs/msg/Odometry"):
        from_rosbag(path, command_topic=None, odom_topic="/cmd_vel")
    with pytest.raises(ValueError, match="Give one label source"):
        from_rosbag(path, odom_topic="/odom")
    with pytest.raises(ValueError, match="No label source"):
        from_rosbag(path, command_topic=None)
    with pytest.raises(ValueError, match="clock must be 'header' or 'bag'"):
        from_rosbag(path, clock="wall")
    with pytest.raises(ValueError, match="history must be an integer >= 1"):
        from_rosbag(path, history=0)
    with pytest.raises(ValueError, match="stop_speed must be a finite number >= 0"):
        from_rosbag(path, stop_speed=-1)
    # no scans; commands only after the scans; stamps going backwards; one odometry message
    empty = Bag("ros1")
    empty.topics["/scan"] = "sensor_msgs/msg/LaserScan"
    empty.twist(T0, 0.3, 0.0, 0.0)
    with pytest.raises(ValueError, match="topic '/scan' holds no scans"):
        from_rosbag(empty.write(tmp_path, "empty"))
    late = Bag("ros1")
    late.scan(T0, scan_ranges(0))
    late.twist(T0 + SEC, 0.3, 0.0, 0.0)
    with pytest.raises(ValueError, match="no scan has a command at or before its stamp: the scans span 10.000..10.000 s"):
        from_rosbag(late.write(tmp_path, "late"))
    backwards = Bag("mcap")
    backwards.twist(T0, 0.3, 0.0, 0.0)
    for k, stamp in enumerate([1.0, 1.1, 1.05, 1.2]):
        backwards.scan(T0 + (k + 1) * SEC, scan_ranges(k), stamp_ns=T0 + round(stamp * SEC))
    with pytest.raises(
        ValueError, match="timestamps on /scan go backwards: message 2 is stamped 11.050000000 s.*header stamps"
    ):
        from_rosbag(backwards.write(tmp_path, "backwards"))
    single = Bag("ros1")
    single.scan(T0, scan_ranges(0))
    single.odometry(T0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="holds 1 odometry message; the motion needs at least two"):
        from_rosbag(single.write(tmp_path, "single"), command_topic=None, odom_topic="/odom")


def test_a_bag_trains_hdc_imitation_and_saves(tmp_path):
    data = from_rosbag(command_bag("ros1").write(tmp_path), n_beams=72, history=3)
    assert data["observations"].shape == (9, 3, 72)
    model = HDCImitation(
        observation_space=spaces.Box(0.0, 12.0, (3, 72), np.float32),
        action_space=spaces.Discrete(9),
        validation_fraction=0.0,
        policy_kwargs=dict(dim=256, kappa=6),
        seed=0,
    ).learn(data, epochs=2)
    assert model.predict(data["observations"][:2])[0].shape == (2,)
    saved = demonstrations.save(tmp_path / "real.npz", data)  # info (a dict) is left out, the arrays kept
    loaded = demonstrations.load(saved)
    np.testing.assert_array_equal(loaded["observations"], data["observations"])
    assert loaded["actions"].tolist() == data["actions"].tolist() and loaded["env_id"] == data["env_id"]
    with np.load(saved) as arrays:
        assert arrays["class_counts"].tolist() == data["class_counts"].tolist() and "info" not in arrays.files
        np.testing.assert_array_equal(arrays["timestamps"], data["timestamps"])


# --- CARMEN logs ---------------------------------------------------------------------------------------

FLASER_BEAMS = 180


def flaser_line(t: float, odom: tuple[float, float, float], ranges: np.ndarray | None = None) -> str:
    ranges = np.linspace(1.0, 2.79, FLASER_BEAMS) if ranges is None else ranges
    readings = " ".join(f"{r:.3f}" for r in ranges)
    pose = " ".join(f"{v:.6f}" for v in odom)
    return f"FLASER {len(ranges)} {readings} {pose} {pose} {t:.6f} nohost {t + 0.001:.6f}"


def odom_line(t: float, tv: float, rv: float) -> str:
    return f"ODOM 0.0 0.0 0.0 {tv} {rv} 0.0 {t:.6f} nohost {t + 0.001:.6f}"


def carmen_log(folder: Path) -> Path:
    """Scans at 10 Hz: 5 forward at 0.3 m/s, 3 turning on the spot at 0.5 rad/s, 2 standing, plus ODOM lines."""
    lines = ["# a synthetic CARMEN log", "PARAM robot_front_laser_max 81.9", odom_line(9.95, 0.3, 0.0)]
    x = theta = 0.0
    for k in range(10):
        t = 10.0 + 0.1 * k
        ranges = np.linspace(1.0, 2.79, FLASER_BEAMS)
        ranges[0], ranges[1] = 81.9, 0.0  # no return, missing
        lines.append(flaser_line(t, (x, 0.0, theta), ranges))
        tv, rv = (0.3, 0.0) if k < 5 else (0.0, 0.5) if k < 8 else (0.0, 0.0)
        lines.append(odom_line(t + 0.05, tv, rv))
        x, theta = x + 0.1 * tv, theta + 0.1 * rv
    lines.append("SYNC tag")
    path = folder / "log.clf"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_carmen_flaser_with_motion_and_velocity_labels(tmp_path):
    path = carmen_log(tmp_path)
    data = from_carmen(path, fill="max_range")
    assert data["observations"].shape == (9, 7, 720)
    assert data["actions"].tolist() == [1] * 5 + [3] * 3 + [0]  # differential: forward, turn left on the spot, stop
    np.testing.assert_allclose(data["velocities"][0], [0.3, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(data["timestamps"], 10.0 + 0.1 * np.arange(9), atol=1e-9)
    assert data["episode_starts"][0] and data["env_id"] == "carmen:log.clf" and data["info"]["laser"] == "FLASER"
    assert data["info"]["dropped"] == {"last_scan": 1} and data["info"]["lines_ignored"] == {"PARAM": 1, "SYNC": 1}
    assert data["info"]["labels"] == "odometry motion"
    assert data["info"]["readings"]["no_return"] == 10 and data["info"]["readings"]["zero"] == 10
    scan = data["observations"][0, 0]
    ranges = np.linspace(1.0, 2.79, FLASER_BEAMS).round(3)
    ranges[0], ranges[1] = np.inf, 0.0
    np.testing.assert_allclose(scan, from_laserscan(ranges, -math.pi / 2, math.pi / 179, 0.0, 80.0, 720, 12.0), atol=1e-6)
    assert scan[540] == 12.0 and scan[180] == pytest.approx(2.79) and scan[360] == 12.0  # right (no return), left, behind
    # velocity labels: the latest ODOM line's tv/rv at or before each scan (each scan sees the one 50 ms before it)
    by_velocity = from_carmen(path, labels="velocity", history=2, n_beams=90)
    assert by_velocity["actions"].tolist() == [1] * 6 + [3] * 3 + [0] and by_velocity["observations"].shape == (10, 2, 90)
    assert from_carmen(path, drive="mecanum")["actions"].tolist() == [1] * 5 + [0] * 4  # a turn is no mecanum move


def test_carmen_robotlaser_reads_its_own_angles_and_velocities(tmp_path):
    lines = []
    for k, (tv, rv) in enumerate([(0.3, 0.0), (0.0, -0.5), (0.3, 0.5)]):
        ranges = " ".join(["4.000"] + ["2.000"] * 180)
        # 181 readings from -90 degrees in the laser frame, the laser mounted turned 90 degrees left: ahead to behind
        lines.append(
            f"ROBOTLASER1 0 {-math.pi / 2} {math.pi} {math.pi / 180} 81.9 0.01 0 181 {ranges} 0 "
            f"0.0 0.0 {math.pi / 2} 0.0 0.0 0.0 {tv} {rv} 0.5 0.3 0.0 {10 + k:.6f} nohost {10 + k:.6f}"
        )
    lines.append(flaser_line(10.5, (0.0, 0.0, 0.0)))  # a FLASER line beside them: ignored
    path = tmp_path / "robotlaser.log"
    path.write_text("\n".join(lines) + "\n")
    data = from_carmen(path, labels="velocity", fill="max_range")
    assert data["actions"].tolist() == [1, 7, 2] and data["info"]["laser"] == "ROBOTLASER1"
    assert data["info"]["lines_ignored"] == {"FLASER": 1}
    scan = data["observations"][0, 0]
    assert scan[0] == pytest.approx(4.0) and scan[180] == pytest.approx(2.0) and scan[540] == 12.0  # ahead, left, right
    with pytest.raises(ValueError, match="holds one FLASER line; labels='motion' needs at least two"):
        from_carmen(path, laser="FLASER")


def test_carmen_refusals_name_the_line(tmp_path):
    def log(*lines: str) -> Path:
        path = tmp_path / "bad.log"
        path.write_text("\n".join(lines) + "\n")
        return path

    with pytest.raises(FileNotFoundError, match="does not exist; expected a CARMEN text log"):
        from_carmen(tmp_path / "missing.log")
    with pytest.raises(ValueError, match=r"holds no FLASER or ROBOTLASER1 line; the lines it holds: ODOM \(1\), PARAM \(1\)"):
        from_carmen(log("PARAM a 1", odom_line(1.0, 0.0, 0.0)))
    good = flaser_line(1.0, (0, 0, 0))
    short = flaser_line(1.1, (0, 0, 0), np.ones(FLASER_BEAMS)).replace("FLASER 180", "FLASER 181")
    with pytest.raises(ValueError, match="line 3: malformed FLASER line: 190 fields after FLASER, expected 191 .* or 189"):
        from_carmen(log("# comment", good, short))
    with pytest.raises(ValueError, match="line 2: field 5 of FLASER is 'abc', not a number"):
        from_carmen(log(good, good.replace(" 1.030 ", " abc ", 1)))
    with pytest.raises(ValueError, match="line 2: field 1 of FLASER is 'many', not a number"):
        from_carmen(log(good, good.replace("FLASER 180", "FLASER many")))
    with pytest.raises(ValueError, match="line 2: FLASER's count field 1 is '180.5', not a whole number"):
        from_carmen(log(good, good.replace("FLASER 180", "FLASER 180.5")))
    with pytest.raises(ValueError, match="line 1: malformed ROBOTLASER1 line: it ends before its count field 8"):
        from_carmen(log("ROBOTLASER1 0 -1.57 3.14 0.017 81.9 0.01 0"))
    with pytest.raises(ValueError, match="line 3: FLASER timestamp 0.900000 s is earlier than line 2's 1.000000 s"):
        from_carmen(log("", good, flaser_line(0.9, (0, 0, 0))))
    with pytest.raises(ValueError, match="lines 1 and 2: two FLASER scans share the timestamp 1.000000 s"):
        from_carmen(log(good, good))
    with pytest.raises(ValueError, match="holds no ODOM line: labels='velocity'"):
        from_carmen(log(good, flaser_line(1.1, (0, 0, 0))), labels="velocity")
    with pytest.raises(ValueError, match="line 3: ODOM timestamp 0.500000 s is earlier than line 2's"):
        from_carmen(log(good, odom_line(0.9, 0, 0), odom_line(0.5, 0, 0)), labels="velocity")
    with pytest.raises(ValueError, match="Unknown drive 'tank'"):
        from_carmen(log(good, flaser_line(1.1, (0, 0, 0))), drive="tank")
    with pytest.raises(ValueError, match="labels must be 'motion' or 'velocity'"):
        from_carmen(log(good), labels="odometry")


@pytest.mark.parametrize("name", ["drive.bag", "drive_ros2"])
def test_a_simulated_drive_written_as_a_bag_reads_back_exactly(tmp_path, name):
    """save_rosbag (the simulator's drive as a robot's log) and from_rosbag are inverse: same scans, same actions."""
    pytest.importorskip("rosbags")
    from sb3_hdc.envs import demonstrations

    data = demonstrations.record("LidarAvoid-v0", 1, seed=3)
    path = demonstrations.save_rosbag(tmp_path / name, data)
    read = from_rosbag(path)
    assert np.array_equal(read["actions"], data["actions"])
    assert np.array_equal(read["observations"], data["observations"])  # no-returns go out as +inf and come back
    assert np.allclose(np.diff(read["timestamps"]), 1 / 8.5)


def test_by_default_dropped_readings_are_interpolated_and_no_returns_read_as_max_range(tmp_path):
    """A reading that drops out (NaN, 0) takes its neighbours' range; +inf (nothing within range) stays max_range."""
    pytest.importorskip("rosbags")
    path = command_bag(KINDS[0]).write(tmp_path)
    interpolated, constant = from_rosbag(path)["observations"][1, 0], from_rosbag(path, fill="max_range")["observations"][1, 0]
    bin_of = [round(((AS_SENT[0] + AS_SENT[1] * i) % (2 * math.pi)) / (math.pi / 360)) % 720 for i in range(N_READINGS)]
    assert interpolated[bin_of[0]] == constant[bin_of[0]] == 12.0  # +inf: no return
    assert constant[bin_of[1]] == 12.0 and interpolated[bin_of[1]] < 12.0  # NaN: invalid, from its neighbours
    assert constant[bin_of[3]] == 12.0 and interpolated[bin_of[3]] < 12.0  # 0: invalid, from its neighbours
