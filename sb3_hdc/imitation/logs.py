"""
Real robot logs as demonstrations: ROS bags (ROS 1 ``.bag``, ROS 2 ``.db3`` and ``.mcap``, read with the
pure-Python ``rosbags`` package, no ROS install) and CARMEN text logs (the Radish archive: Intel Lab, Freiburg,
ACES, MIT CSAIL) turned into the dict :func:`sb3_hdc.envs.demonstrations.record` returns, so that
``HDCImitation.learn``, the baselines and :func:`sb3_hdc.envs.demonstrations.save` take a person's driving
as they take the scripted experts'. Why: the simulator's scans are not a real LiDAR's (partial fields of view,
beams with no return, glass, people), and a model meant for the robot has to be trained, or at least
checked, on real scans.

Each sample is one scan of the log. Its observation is the env's layout, ``(history, n_beams)``: the scan and
the ``history - 1`` before it, newest first, each resampled onto the model's beam circle by
:func:`~sb3_hdc.deploy.lidar_adapters.from_laserscan` (beam ``i`` at ``i * 360 / n_beams`` degrees
counter-clockwise from ahead; REP 117 special values; beams outside the sensor's field of view get the fill,
``max_range`` by default) and clipped to ``max_range``. The first scan of the log stands in for the scans
before it, as the envs repeat their first scan at reset, and the whole log is one episode. Its action is the
robot velocity ``(vx, vy, omega)`` in force at the scan (robot frame: m/s forward, m/s to the left, rad/s
counter-clockwise) mapped to one of the nine actions of :mod:`sb3_hdc.envs.kinematics` by a drive table
(:func:`actions_from_velocities`). Scans that get no velocity (before the first command, outside the
odometry, the last one where labels come from the motion to the next scan) are dropped as samples, and
counted, but still serve as the history of the scans after them.

Labels lag what a person meant (a command takes effect a little later; odometry also carries slip, and a
scan matcher's corrections in a "corrected" log), so the thresholds of the tables are arguments and the
per-action counts are returned: look at them before training. Consecutive scans are near duplicates:
split logs by time (one log per episode), not by sample.

The dict holds what ``record`` returns (``observations`` ``(N, history, n_beams)`` float32, ``actions``
``(N,)`` int64, ``episode_starts`` ``(N,)`` bool, True at the first sample only, ``rewards`` zeros,
``env_id``, ``env_kwargs``, ``seed``, ``format_version``), plus ``timestamps`` ``(N,)`` float64 seconds
(the clock the scans were paired by), ``velocities`` ``(N, 3)`` float64 (the ``(vx, vy, omega)`` each
label came from, to try other thresholds), ``class_counts`` ``(9,)`` int64 (samples per action) and ``info``
(a dict: the source, what was dropped and why, which clock and no-return convention the log used, the drive
table and its thresholds, ``class_counts`` by action name). ``save`` keeps the arrays (``timestamps``,
``velocities`` and ``class_counts`` included) and leaves ``info`` out; ``env_id`` is not a gymnasium id but
``"rosbag:<file name>"`` or ``"carmen:<file name>"``; ``env_kwargs`` are the LiDAR env arguments
(``history``, ``n_beams``, ``max_range``) that give the same observation space; ``seed`` is -1 (a log has
no seed).

``from_rosbag`` needs ``rosbags`` (``pip install rosbags``); ``from_carmen`` needs nothing but numpy.
"""

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sb3_hdc.checks import InvalidTypeError, check_choice, check_int, check_real
from sb3_hdc.deploy.lidar_adapters import FILLS, from_laserscan
from sb3_hdc.envs.demonstrations import FORMAT_VERSION
from sb3_hdc.envs.kinematics import ACTION_NAMES, N_ACTIONS

#: a user's drive table: ``(vx, vy, omega) -> action`` (an integer in ``0..8``)
DriveFunction = Callable[[float, float, float], int]
DRIVES = ("mecanum", "differential")
ACTION_ACCEPTED = f"an action, an integer in 0..8 ({', '.join(f'{i} {name}' for i, name in enumerate(ACTION_NAMES))})"
DRIVE_ACCEPTED = f"'mecanum', 'differential' or a callable (vx, vy, omega) -> {ACTION_ACCEPTED}"
CLOCKS = ("header", "bag")
CLOCK_NAMES = {"header": "header stamps", "bag": "bag time"}
SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
COMMAND_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")
ODOMETRY_TYPES = ("nav_msgs/msg/Odometry",)
ROSBAG_FORMATS = "a ROS 1 .bag file, or a ROS 2 bag (its folder with metadata.yaml, or its .db3 or .mcap file)"
CARMEN_LASERS = ("auto", "FLASER", "ROBOTLASER1")
CARMEN_LABELS = ("motion", "velocity")
# the CARMEN lines read, for the refusals (fields after the message name)
CARMEN_LAYOUTS = {
    "FLASER": "FLASER num_readings r1..rn x y theta odom_x odom_y odom_theta timestamp [hostname logger_timestamp]",
    "ROBOTLASER1": (
        "ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode num_readings r1..rn "
        "num_remissions [remissions] laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety_dist "
        "side_safety_dist turn_axis timestamp [hostname logger_timestamp]"
    ),
    "ODOM": "ODOM x y theta tv rv accel timestamp [hostname logger_timestamp]",
}


# --- drive tables -----------------------------------------------------------------------------------


def _check_drive(drive: Any) -> str | DriveFunction:
    """``"mecanum"``, ``"differential"`` or a callable, else a clear error."""
    if callable(drive):
        return drive
    if not isinstance(drive, str):
        raise InvalidTypeError(f"drive must be {DRIVE_ACCEPTED}; got {drive!r} ({type(drive).__name__})")
    if drive not in DRIVES:
        raise ValueError(f"Unknown drive {drive!r}; drive must be {DRIVE_ACCEPTED}")
    return drive


def _drive_name(drive: str | DriveFunction) -> str:
    return drive if isinstance(drive, str) else getattr(drive, "__qualname__", repr(drive))


def actions_from_velocities(
    velocities: np.ndarray,
    drive: str | DriveFunction = "mecanum",
    stop_speed: float = 0.05,
    turn_rate: float = 0.2,
) -> np.ndarray:
    """
    The drive tables: robot velocities to the nine actions of :mod:`sb3_hdc.envs.kinematics`
    (0 stop, ``k = 1..8`` a move in direction ``(k - 1) * 45`` degrees in the robot frame).

    ``"mecanum"`` (a robot that strafes, like ours): stop when the speed ``hypot(vx, vy)`` is below
    ``stop_speed``, else the direction nearest ``atan2(vy, vx)``: 1 forward, 2 forward-left, 3 left, ...,
    8 forward-right. ``omega`` is not used: the actions do not rotate, so a turn on the spot is a stop.

    ``"differential"`` (a robot that drives ``v = vx`` and turns ``omega``; ``vy`` is not used). Moving:
    ``|v| >= stop_speed``; turning: ``|omega| >= turn_rate``. The arcs go to the diagonal towards which the
    arc carries the robot, in its frame at the scan (the side is the sign of ``v * omega``); the turns on the
    spot go to the sideways moves, on the side the robot turns to:

    ==============================  ====================  ====================  ====================
    v \\ omega                       ``<= -turn_rate``     in between            ``>= turn_rate``
    ==============================  ====================  ====================  ====================
    ``>= stop_speed`` (forward)     8 forward-right       1 forward             2 forward-left
    in between (standing)           7 right (turn)        0 stop                3 left (turn)
    ``<= -stop_speed`` (backward)   4 backward-left       5 backward            6 backward-right
    ==============================  ====================  ====================  ====================

    (reversing while turning counter-clockwise carries the robot behind and to its right: 6.)

    A callable ``drive(vx, vy, omega)`` is called once per sample, with Python floats, and must return an
    integer in ``0..8`` (a Python or numpy integer, not a bool or a float).

    :param velocities: ``(N, 3)`` ``(vx, vy, omega)``: m/s forward, m/s to the left, rad/s counter-clockwise
    :param drive: ``"mecanum"`` (default), ``"differential"`` or a callable ``(vx, vy, omega) -> action``
    :param stop_speed: speed below which the robot stands (m/s, >= 0; default 0.05)
    :param turn_rate: turn rate from which a differential robot turns (rad/s, >= 0; default 0.2)
    :return: ``(N,)`` int64 actions
    :raises ValueError: for an unknown drive, bad thresholds, a velocity that is not finite, or a callable that
        returns no action
    """
    drive = _check_drive(drive)
    stop_speed = check_real("stop_speed", stop_speed, 0.0)
    turn_rate = check_real("turn_rate", turn_rate, 0.0)
    velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 3)
    not_finite = np.flatnonzero(~np.isfinite(velocities).all(axis=1))
    if not_finite.size:
        i = int(not_finite[0])
        raise ValueError(f"Velocity {i} (vx, vy, omega) = {tuple(velocities[i].tolist())} is not finite: it maps to no action")
    vx, vy, omega = velocities.T
    if callable(drive):
        actions = np.empty(len(velocities), dtype=np.int64)
        for i, (x, y, w) in enumerate(velocities.tolist()):
            actions[i] = check_int(f"drive({x:.4g}, {y:.4g}, {w:.4g})", drive(x, y, w), 0, N_ACTIONS - 1, ACTION_ACCEPTED)
        return actions
    if drive == "mecanum":
        direction = np.rint(np.arctan2(vy, vx) / (math.pi / 4)).astype(np.int64) % 8 + 1
        return np.where(np.hypot(vx, vy) < stop_speed, 0, direction).astype(np.int64)
    side = np.where(omega >= turn_rate, 2, np.where(omega <= -turn_rate, 0, 1))  # 0 clockwise, 1 straight, 2 counter
    gear = np.where(vx >= stop_speed, 0, np.where(vx <= -stop_speed, 2, 1))  # 0 forward, 1 standing, 2 backward
    table = np.array([[8, 1, 2], [7, 0, 3], [4, 5, 6]], dtype=np.int64)
    return table[gear, side]


# --- what both readers share --------------------------------------------------------------------------


def _check_common(
    history: Any, n_beams: Any, max_range: Any, fill: Any, stop_speed: Any, turn_rate: Any
) -> tuple[int, int, float, str, float, float]:
    return (
        check_int("history", history, 1),
        check_int("n_beams", n_beams, 1),
        check_real("max_range", max_range, 0.0, low_open=True),
        check_choice("fill", fill, FILLS),
        check_real("stop_speed", stop_speed, 0.0),
        check_real("turn_rate", turn_rate, 0.0),
    )


def _log_path(path: Any, accepted: str) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidTypeError(f"path must be a str or a path to {accepted}, got {path!r} ({type(path).__name__})")
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"Log {path} does not exist; expected {accepted}")
    return path


def _reading_counts(ranges: np.ndarray, range_min: float, range_max: float, counts: dict[str, int]) -> None:
    """Count a scan's readings by kind (REP 117's special values, the older conventions, valid)."""
    finite = np.isfinite(ranges)
    zero = finite & (ranges == 0)
    out = finite & ~zero & ((ranges < range_min) | (ranges > range_max))
    counts["readings"] += int(ranges.size)
    counts["+inf"] += int(np.isposinf(ranges).sum())
    counts["-inf"] += int(np.isneginf(ranges).sum())
    counts["nan"] += int(np.isnan(ranges).sum())
    counts["zero"] += int(zero.sum())
    counts["outside_range"] += int(out.sum())
    counts["valid"] += int((finite & ~zero & ~out).sum())


def _new_counts() -> dict[str, int]:
    return dict.fromkeys(("readings", "valid", "+inf", "-inf", "nan", "zero", "outside_range"), 0)


def _convention(counts: dict[str, int]) -> str:
    """Which no-return convention the readings follow: REP 117's infinities and NaN, or 0 / beyond range_max."""
    rep117 = counts["+inf"] + counts["-inf"] + counts["nan"] > 0
    legacy = counts["zero"] + counts["outside_range"] > 0
    if rep117 and legacy:
        return "both: REP 117 (inf, NaN) and older (0 or outside [range_min, range_max])"
    if rep117:
        return "REP 117 (+inf no return, -inf too close, NaN invalid)"
    if legacy:
        return "older (0 or outside [range_min, range_max]), read as missing"
    return "none seen: every reading was valid"


def _model_scan(
    ranges: np.ndarray,
    angle_min: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    n_beams: int,
    max_range: float,
    fill: str,
) -> np.ndarray:
    """One scan onto the model's beam circle; a clockwise scan (negative increment) is reversed first."""
    if angle_increment < 0 and len(ranges) > 0:
        angle_min, angle_increment = angle_min + angle_increment * (len(ranges) - 1), -angle_increment
        ranges = ranges[::-1]
    return from_laserscan(ranges, angle_min, angle_increment, range_min, range_max, n_beams, max_range, fill)


def _motion(times: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """``(vx, vy, omega)`` from each pose to the next, in the robot frame at the first: ``(T - 1, 3)``."""
    dt = np.diff(times)
    dx, dy = np.diff(x), np.diff(y)
    cos, sin = np.cos(yaw[:-1]), np.sin(yaw[:-1])
    turn = (np.diff(yaw) + math.pi) % (2 * math.pi) - math.pi
    return np.stack([(cos * dx + sin * dy) / dt, (-sin * dx + cos * dy) / dt, turn / dt], axis=1)


def _demonstrations(
    scans: np.ndarray,
    times: np.ndarray,
    rows: np.ndarray,
    velocities: np.ndarray,
    history: int,
    drive: str | DriveFunction,
    stop_speed: float,
    turn_rate: float,
    env_id: str,
    max_range: float,
    info: dict[str, Any],
) -> dict[str, Any]:
    """The dict of ``record`` (and the extras) from all the log's scans and the rows that have a velocity."""
    actions = actions_from_velocities(velocities, drive, stop_speed, turn_rate)
    frames = np.maximum(rows[:, None] - np.arange(history)[None, :], 0)  # newest first, the first scan repeated
    starts = np.zeros(len(rows), dtype=bool)
    starts[0] = True
    counts = np.bincount(actions, minlength=N_ACTIONS).astype(np.int64)
    info.update(
        n_samples=len(rows),
        drive=_drive_name(drive),
        stop_speed=stop_speed,
        turn_rate=turn_rate,
        n_turning=int((np.abs(velocities[:, 2]) >= turn_rate).sum()),
        class_counts=dict(zip(ACTION_NAMES, counts.tolist())),
    )
    return {
        "observations": scans[frames],
        "actions": actions,
        "episode_starts": starts,
        "rewards": np.zeros(len(rows), dtype=np.float32),
        "env_id": env_id,
        "env_kwargs": {"history": history, "n_beams": scans.shape[1], "max_range": max_range},
        "seed": -1,
        "format_version": FORMAT_VERSION,
        "timestamps": times[rows].astype(np.float64),
        "velocities": velocities.astype(np.float64),
        "class_counts": counts,
        "info": info,
    }


# --- ROS bags -----------------------------------------------------------------------------------------


def _stamp_ns(message: Any) -> int:
    """A message's header stamp in nanoseconds (0 where it has no header or the stamp is unset)."""
    header = getattr(message, "header", None)
    if header is None:
        return 0
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _pick_clock(stamps: list[int], bag_times: list[int], clock: str) -> tuple[np.ndarray, str]:
    """Header stamps where every message has one (and ``clock="header"``), else the bag's record times."""
    if clock == "header" and stamps and all(stamps):
        return np.asarray(stamps, dtype=np.int64), "header"
    return np.asarray(bag_times, dtype=np.int64), "bag"


def _first_step_back(times: np.ndarray) -> int | None:
    """The index of the first time earlier than the one before it, or None where the times never go back."""
    back = np.flatnonzero(np.diff(times) < 0)
    return int(back[0]) + 1 if back.size else None


def _check_time_order(path: Path, times_ns: np.ndarray, topic: str, clock: str) -> None:
    i = _first_step_back(times_ns)
    if i is not None:
        raise ValueError(
            f"{path}: the timestamps on {topic} go backwards: message {i} is stamped {times_ns[i] / 1e9:.9f} s, "
            f"before message {i - 1} at {times_ns[i - 1] / 1e9:.9f} s ({CLOCK_NAMES[clock]}); "
            "a log must be in time order (clock='bag' pairs by the time the bag recorded each message instead)"
        )


def _topic_list(connections: list[Any]) -> str:
    seen: dict[str, list[Any]] = {}
    for connection in connections:
        seen.setdefault(connection.topic, []).append(connection)
    if not seen:
        return "none"
    return ", ".join(
        f"{topic} ({'/'.join(sorted({c.msgtype for c in conns}))}, {sum(c.msgcount for c in conns)} messages)"
        for topic, conns in sorted(seen.items())
    )


def _connections(path: Path, reader: Any, topic: str, types: tuple[str, ...], argument: str) -> list[Any]:
    """The connections of ``topic``, refused with the log's topics if it is missing or of a type not read."""
    if not isinstance(topic, str):
        raise InvalidTypeError(f"{argument} must be a topic name (a str), got {topic!r} ({type(topic).__name__})")
    found = [c for c in reader.connections if c.topic == topic]
    if not found:
        raise ValueError(
            f"{path} has no topic {topic!r} ({argument}); its topics: {_topic_list(reader.connections)}. "
            f"Name the topic of {' or '.join(types)} messages with {argument}="
        )
    wrong = sorted({c.msgtype for c in found if c.msgtype not in types})
    if wrong:
        raise ValueError(
            f"{path}: topic {topic!r} ({argument}) carries {', '.join(wrong)}, which from_rosbag cannot read there; "
            f"accepted on {argument}: {', '.join(types)}. The log's topics: {_topic_list(reader.connections)}"
        )
    return found


def _open_bag(path: Path) -> Any:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as error:  # pragma: no cover - the test extra installs it
        raise ImportError("from_rosbag needs the rosbags package (pure Python): pip install rosbags") from error
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.LATEST))
        reader.open()
    except FileNotFoundError:
        raise
    except Exception as error:  # rosbags' reader errors, a truncated or foreign file
        raise ValueError(f"{path} is not a log from_rosbag can read ({error}); it reads {ROSBAG_FORMATS}") from error
    return reader


def from_rosbag(
    path: str | os.PathLike[str],
    scan_topic: str = "/scan",
    command_topic: str | None = "/cmd_vel",
    odom_topic: str | None = None,
    drive: str | DriveFunction = "mecanum",
    history: int = 7,
    n_beams: int = 720,
    max_range: float = 12.0,
    *,
    stop_speed: float = 0.05,
    turn_rate: float = 0.2,
    clock: str = "header",
    fill: str = "neighbours",
) -> dict[str, Any]:
    """
    A ROS bag of ``sensor_msgs/LaserScan`` and velocity commands (or odometry) as demonstrations: one sample
    per scan, one episode per log (see the module docstring for the dict).

    Labels from commands (``command_topic``, the default): each scan gets the latest
    ``geometry_msgs/Twist`` or ``TwistStamped`` on ``command_topic`` at or before its stamp (``linear.x``,
    ``linear.y``, ``angular.z``); scans before the first command are dropped and counted
    (``info["dropped"]``). Labels from odometry (``command_topic=None`` and ``odom_topic``): the motion from
    each scan to the next, from ``nav_msgs/Odometry`` poses interpolated at the two scans' stamps (the pose
    difference over the time difference, rotated into the robot frame at the first scan); the last scan and
    the scans outside the odometry's time span are dropped. Stamps: a message's header stamp where every
    message of its topic has one (``clock="header"``, the default), else the time the bag recorded it; a
    ``Twist`` has no header, so it is paired by bag time.

    Scans go through :func:`~sb3_hdc.deploy.lidar_adapters.from_laserscan`: any beam count and field of
    view (a negative ``angle_increment`` is read as a clockwise scan), REP 117 (``+inf`` no return becomes
    ``max_range``, ``-inf`` becomes ``range_min``, NaN is missing) and the older conventions (0 or a
    reading outside ``[range_min, range_max]``: missing); missing beams and beams outside the field of
    view get ``fill``. ``info["readings"]`` counts each kind, ``info["no_return_convention"]`` says which
    the log used.

    :param path: a ROS 1 ``.bag`` file, or a ROS 2 bag: its folder (with ``metadata.yaml``) or its ``.db3``
        or ``.mcap`` file
    :param scan_topic: the topic of ``sensor_msgs/LaserScan`` (default ``"/scan"``)
    :param command_topic: the topic of ``geometry_msgs/Twist`` or ``TwistStamped`` commands (default
        ``"/cmd_vel"``); None to label from odometry
    :param odom_topic: the topic of ``nav_msgs/Odometry``, used with ``command_topic=None`` (default None)
    :param drive: the drive table, ``"mecanum"`` (default), ``"differential"`` or a callable
        ``(vx, vy, omega) -> action`` (see :func:`actions_from_velocities`)
    :param history: scans per observation, newest first (default 7, the envs')
    :param n_beams: the model's beams per scan (default 720)
    :param max_range: the model's range limit and no-return reading (m, > 0; default 12)
    :param stop_speed: the drive table's speed below which the robot stands (m/s, >= 0; default 0.05)
    :param turn_rate: the differential table's turn rate from which the robot turns (rad/s, >= 0; default 0.2)
    :param clock: ``"header"`` (default: header stamps where a topic has them) or ``"bag"`` (record times)
    :param fill: ``"neighbours"`` (default) or ``"max_range"``, for invalid readings (NaN, 0, out of range) and beams
        outside the field of view (see ``from_laserscan``; a no-return, +inf, reads as ``max_range`` either way). Real
        scanners drop readings from one scan to the next: filled with ``max_range``, a beam that flickers between a
        wall and 12 m makes consecutive scans a few centimetres apart nearly orthogonal once encoded (median cosine
        0.08 on a Hokuyo URG log with 52% dropouts, against 0.86 in the simulator), and HDC-IL memorises them;
        interpolated from their neighbours, 0.65 (``python -m benchmarks.real_logs``)
    :return: the demonstrations dict (``record``'s keys plus ``timestamps``, ``velocities``,
        ``class_counts``, ``info``)
    :raises FileNotFoundError: if ``path`` does not exist
    :raises ValueError: naming what is wrong: a file that is not a bag, a missing topic (with the log's topics
        and types), a message type that cannot be read on a topic, no scans or no commands, timestamps that
        go backwards, no scan with a label, a bad scan, an unknown drive, a callable that returns no action
    """
    path = _log_path(path, ROSBAG_FORMATS)
    history, n_beams, max_range, fill, stop_speed, turn_rate = _check_common(
        history, n_beams, max_range, fill, stop_speed, turn_rate
    )
    drive = _check_drive(drive)
    clock = check_choice("clock", clock, CLOCKS)
    if command_topic is not None and odom_topic is not None:
        raise ValueError(
            f"Give one label source: command_topic={command_topic!r} (labels from the commands) or "
            f"command_topic=None with odom_topic={odom_topic!r} (labels from the odometry's motion), not both"
        )
    if command_topic is None and odom_topic is None:
        raise ValueError(
            "No label source: give command_topic (Twist or TwistStamped commands) or, with command_topic=None, "
            "odom_topic (nav_msgs/Odometry)"
        )
    label_topic, label_types, label_argument = (
        (command_topic, COMMAND_TYPES, "command_topic")
        if command_topic is not None
        else (odom_topic, ODOMETRY_TYPES, "odom_topic")
    )
    if label_topic == scan_topic:
        raise ValueError(f"scan_topic and {label_argument} are both {scan_topic!r}: scans and labels come from two topics")
    reader = _open_bag(path)
    try:
        scan_connections = _connections(path, reader, scan_topic, SCAN_TYPES, "scan_topic")
        label_connections = _connections(path, reader, label_topic, label_types, label_argument)
        scan_ids = {id(c) for c in scan_connections}
        scan_stamps: list[int] = []
        scan_bag: list[int] = []
        scans: list[np.ndarray] = []
        geometry: set[tuple[int, float]] = set()
        counts = _new_counts()
        label_stamps: list[int] = []
        label_bag: list[int] = []
        label_values: list[tuple[float, ...]] = []
        for connection, bag_ns, raw in reader.messages(connections=scan_connections + label_connections):
            try:
                message = reader.deserialize(raw, connection.msgtype)
            except Exception as error:
                raise ValueError(
                    f"{path}: cannot read message {len(scans) if id(connection) in scan_ids else len(label_values)} "
                    f"on {connection.topic} ({connection.msgtype}): {error}"
                ) from error
            if id(connection) in scan_ids:
                ranges = np.asarray(message.ranges, dtype=np.float64)
                try:
                    scans.append(
                        _model_scan(
                            ranges,
                            float(message.angle_min),
                            float(message.angle_increment),
                            float(message.range_min),
                            float(message.range_max),
                            n_beams,
                            max_range,
                            fill,
                        )
                    )
                except ValueError as error:
                    raise ValueError(
                        f"{path}: scan {len(scans)} on {scan_topic} (bag time {bag_ns / 1e9:.9f} s): {error}"
                    ) from error
                _reading_counts(ranges, float(message.range_min), float(message.range_max), counts)
                geometry.add((len(ranges), round(math.degrees(abs(float(message.angle_increment)) * len(ranges)), 3)))
                scan_stamps.append(_stamp_ns(message))
                scan_bag.append(int(bag_ns))
                continue
            label_stamps.append(_stamp_ns(message))
            label_bag.append(int(bag_ns))
            if connection.msgtype == "nav_msgs/msg/Odometry":
                pose = message.pose.pose
                q = pose.orientation
                yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                label_values.append((float(pose.position.x), float(pose.position.y), yaw))
            else:
                twist = message.twist if connection.msgtype.endswith("TwistStamped") else message
                label_values.append((float(twist.linear.x), float(twist.linear.y), float(twist.angular.z)))
    finally:
        reader.close()
    if not scans:
        raise ValueError(f"{path}: topic {scan_topic!r} holds no scans (0 LaserScan messages)")
    if not label_values:
        what = "commands" if command_topic is not None else "odometry messages"
        raise ValueError(f"{path}: topic {label_topic!r} ({label_argument}) holds no {what}")
    scan_ns, scan_clock = _pick_clock(scan_stamps, scan_bag, clock)
    label_ns, label_clock = _pick_clock(label_stamps, label_bag, clock)
    _check_time_order(path, scan_ns, scan_topic, scan_clock)
    _check_time_order(path, label_ns, label_topic, label_clock)
    origin = int(min(scan_ns[0], label_ns[0]))
    scan_times = (scan_ns - origin) / 1e9  # relative seconds for the arithmetic, absolute in the result
    values = np.asarray(label_values, dtype=np.float64)
    info: dict[str, Any] = {
        "source": str(path),
        "format": "rosbag",
        "scan_topic": scan_topic,
        "label_topic": label_topic,
        "labels": "commands" if command_topic is not None else "odometry motion",
        "clock": {"scans": scan_clock, "labels": label_clock},
        "n_scans": len(scans),
        "readings": counts,
        "no_return_convention": _convention(counts),
        "scans_seen": [{"beams": n, "field_of_view_deg": fov} for n, fov in sorted(geometry)],
    }
    span = (
        f"the scans span {scan_ns[0] / 1e9:.3f}..{scan_ns[-1] / 1e9:.3f} s ({scan_clock}), "
        f"{label_topic} {label_ns[0] / 1e9:.3f}..{label_ns[-1] / 1e9:.3f} s ({label_clock})"
    )
    if command_topic is not None:
        latest = np.searchsorted(label_ns, scan_ns, side="right") - 1
        rows = np.flatnonzero(latest >= 0)
        info["dropped"] = {"before_first_command": int(len(scans) - len(rows))}
        if not rows.size:
            raise ValueError(f"{path}: no scan has a command at or before its stamp: {span}; clock='bag' may pair them")
        velocities = values[latest[rows]]
    else:
        if len(values) < 2:
            raise ValueError(f"{path}: {label_topic!r} holds {len(values)} odometry message; the motion needs at least two")
        odom_times = (label_ns - origin) / 1e9
        inside = np.flatnonzero((scan_ns >= label_ns[0]) & (scan_ns <= label_ns[-1]))
        info["dropped"] = {"outside_odometry": int(len(scans) - len(inside)), "last_scan": 1}
        if len(inside) < 2:
            raise ValueError(f"{path}: fewer than two scans lie within the odometry's time span: {span}")
        repeated = np.flatnonzero(np.diff(scan_ns[inside]) == 0)
        if repeated.size:
            i = int(inside[repeated[0]])
            raise ValueError(
                f"{path}: scans {i} and {i + 1} on {scan_topic} share the stamp {scan_ns[i] / 1e9:.9f} s, "
                "so the motion between them is undefined"
            )
        t = scan_times[inside]
        yaw = np.interp(t, odom_times, np.unwrap(values[:, 2]))
        x, y = np.interp(t, odom_times, values[:, 0]), np.interp(t, odom_times, values[:, 1])
        velocities = _motion(t, x, y, yaw)
        rows = inside[:-1]
    return _demonstrations(
        np.stack(scans).astype(np.float32),
        scan_ns / 1e9,
        rows,
        velocities,
        history,
        drive,
        stop_speed,
        turn_rate,
        f"rosbag:{path.name}",
        max_range,
        info,
    )


# --- CARMEN logs --------------------------------------------------------------------------------------


def _numbers(path: Path, number: int, tokens: list[str], start: int, stop: int) -> np.ndarray:
    """Fields ``start..stop-1`` of a line as floats, or an error naming the line and the field."""
    try:
        return np.array([float(token) for token in tokens[start:stop]], dtype=np.float64)
    except ValueError:
        for k in range(start, stop):
            try:
                float(tokens[k])
            except ValueError:
                raise ValueError(
                    f"{path}, line {number}: field {k} of {tokens[0]} is {tokens[k]!r}, not a number; "
                    f"expected {CARMEN_LAYOUTS[tokens[0]]}"
                ) from None
        raise


def _count(path: Path, number: int, tokens: list[str], k: int) -> int:
    """A count field (``num_readings``, ``num_remissions``): a whole number >= 0."""
    if k >= len(tokens):
        raise ValueError(
            f"{path}, line {number}: malformed {tokens[0]} line: it ends before its count field {k}; "
            f"expected {CARMEN_LAYOUTS[tokens[0]]}"
        )
    value = _numbers(path, number, tokens, k, k + 1)[0]
    if not (math.isfinite(value) and value >= 0 and value == int(value)):
        raise ValueError(
            f"{path}, line {number}: {tokens[0]}'s count field {k} is {tokens[k]!r}, not a whole number >= 0; "
            f"expected {CARMEN_LAYOUTS[tokens[0]]}"
        )
    return int(value)


def _check_fields(path: Path, number: int, tokens: list[str], needed: int) -> None:
    """A line must hold ``needed`` fields, or those plus hostname and logger_timestamp."""
    if len(tokens) not in (needed, needed + 2):
        raise ValueError(
            f"{path}, line {number}: malformed {tokens[0]} line: {len(tokens) - 1} fields after {tokens[0]}, expected "
            f"{needed + 1} (with hostname and logger_timestamp) or {needed - 1} (without); "
            f"the layout: {CARMEN_LAYOUTS[tokens[0]]}"
        )


def _parse_flaser(path: Path, number: int, tokens: list[str], fov: float, no_return: float) -> dict[str, Any]:
    n = _count(path, number, tokens, 1)
    _check_fields(path, number, tokens, n + 9)
    values = _numbers(path, number, tokens, 2, n + 9)
    increment = fov / (n - 1) if n > 1 else 1.0
    return {
        "ranges": values[:n],
        "angle_min": -fov / 2 if n > 1 else 0.0,
        "angle_increment": increment,
        "range_max": no_return,
        "pose": values[n + 3 : n + 6],  # the odometry pose, not the (possibly corrected) x y theta
        "velocity": None,
        "time": values[n + 6],
    }


def _parse_robotlaser(path: Path, number: int, tokens: list[str], no_return: float) -> dict[str, Any]:
    n = _count(path, number, tokens, 8)
    m = _count(path, number, tokens, 9 + n)
    needed = n + m + 22
    _check_fields(path, number, tokens, needed)
    head = _numbers(path, number, tokens, 1, 8)
    ranges = _numbers(path, number, tokens, 9, 9 + n)
    tail = _numbers(path, number, tokens, 10 + n + m, needed)  # laser pose, robot pose, tv rv, 3 distances, timestamp
    start_angle, angular_res, sensor_max = head[1], head[3], head[4]
    mount_yaw = (tail[2] - tail[5] + math.pi) % (2 * math.pi) - math.pi
    return {
        "ranges": ranges,
        "angle_min": start_angle + mount_yaw,
        "angle_increment": angular_res,
        "range_max": sensor_max if math.isfinite(sensor_max) and sensor_max > 0 else no_return,
        "pose": tail[3:6],
        "velocity": (tail[6], 0.0, tail[7]),
        "time": tail[11],
    }


def from_carmen(
    path: str | os.PathLike[str],
    history: int = 7,
    n_beams: int = 720,
    max_range: float = 12.0,
    fov: float = math.pi,
    drive: str | DriveFunction = "differential",
    *,
    labels: str = "motion",
    laser: str = "auto",
    no_return: float = 80.0,
    stop_speed: float = 0.05,
    turn_rate: float = 0.2,
    fill: str = "neighbours",
) -> dict[str, Any]:
    """
    A CARMEN text log (one message per line, ``#`` comments) as demonstrations: one sample per front-laser
    line, one episode per log (see the module docstring for the dict). Read:

    - ``FLASER num_readings r1..rn x y theta odom_x odom_y odom_theta timestamp hostname logger_timestamp``:
      ranges in metres over ``fov`` centred ahead, evenly from ``-fov/2`` (first reading, on the right) to
      ``+fov/2`` (last reading, on the left), the CARMEN convention
    - ``ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode num_readings
      r1..rn num_remissions [remissions] laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv
      forward_safety_dist side_safety_dist turn_axis timestamp hostname logger_timestamp``: its own angles,
      turned by the laser's mounting yaw ``laser_theta - robot_theta``
    - ``ODOM x y theta tv rv accel timestamp hostname logger_timestamp`` (for ``labels="velocity"`` with
      FLASER)

    Other lines (``PARAM``, ``SYNC``, ``RLASER``, ``ROBOTLASER2``, ``TRUEPOS``, ...) are ignored; hostname and
    logger_timestamp may be absent; the (IPC) ``timestamp`` orders and pairs the lines. A reading of
    ``no_return`` metres or more (80-82 m in these logs), or beyond ROBOTLASER1's ``max_range``, is a no return
    (``max_range``); 0 is missing (the fill).

    Labels (``labels``): ``"motion"`` (default) the odometry motion from each scan to the next (FLASER's
    ``odom_x odom_y odom_theta``, ROBOTLASER1's robot pose), in the robot frame at the scan, the last scan
    dropped: corrected logs often carry ``tv = rv = 0``; ``"velocity"``: ROBOTLASER1's own ``tv rv``, or for
    FLASER the latest ODOM line's ``tv rv`` at or before the scan (earlier scans dropped). Either goes through
    the drive table as ``(tv, 0, rv)``.

    :param path: the log file
    :param history: scans per observation, newest first (default 7, the envs')
    :param n_beams: the model's beams per scan (default 720)
    :param max_range: the model's range limit and no-return reading (m, > 0; default 12)
    :param fov: FLASER's field of view (rad, in (0, 2 pi]; default pi, 180 degrees centred ahead)
    :param drive: the drive table, ``"differential"`` (default: the robots of these logs), ``"mecanum"`` or a
        callable ``(vx, vy, omega) -> action`` (see :func:`actions_from_velocities`)
    :param labels: ``"motion"`` (default) or ``"velocity"`` (see above)
    :param laser: the scans read: ``"auto"`` (default: ROBOTLASER1 where the log has it, else FLASER),
        ``"FLASER"`` or ``"ROBOTLASER1"``
    :param no_return: readings at or beyond it are no returns (m, > 0; default 80)
    :param stop_speed: the drive table's speed below which the robot stands (m/s, >= 0; default 0.05)
    :param turn_rate: the differential table's turn rate from which the robot turns (rad/s, >= 0; default 0.2)
    :param fill: ``"neighbours"`` (default) or ``"max_range"``, for invalid readings and beams outside the field of
        view, as :func:`from_rosbag`'s (which says why dropped readings are interpolated by default)
    :return: the demonstrations dict (``record``'s keys plus ``timestamps``, ``velocities``,
        ``class_counts``, ``info``)
    :raises FileNotFoundError: if ``path`` does not exist
    :raises ValueError: naming what is wrong: no laser line, a malformed line (with its line number),
        timestamps that go backwards, scans sharing a timestamp (no motion between them), no ODOM line for
        ``labels="velocity"``, an unknown drive, a callable that returns no action
    """
    path = _log_path(path, "a CARMEN text log (FLASER, ROBOTLASER1 and ODOM lines)")
    history, n_beams, max_range, fill, stop_speed, turn_rate = _check_common(
        history, n_beams, max_range, fill, stop_speed, turn_rate
    )
    fov = check_real("fov", fov, 0.0, 2 * math.pi, low_open=True)
    no_return = check_real("no_return", no_return, 0.0, low_open=True)
    drive = _check_drive(drive)
    labels = check_choice("labels", labels, CARMEN_LABELS)
    laser = check_choice("laser", laser, CARMEN_LASERS)
    lines: dict[str, list[tuple[int, list[str]]]] = {"FLASER": [], "ROBOTLASER1": [], "ODOM": []}
    others: dict[str, int] = {}
    with path.open(encoding="utf-8", errors="replace") as file:
        for number, line in enumerate(file, 1):
            tokens = line.split()
            if not tokens or tokens[0].startswith("#"):
                continue
            if tokens[0] in lines:
                lines[tokens[0]].append((number, tokens))
            else:
                others[tokens[0]] = others.get(tokens[0], 0) + 1
    kind = laser if laser != "auto" else ("ROBOTLASER1" if lines["ROBOTLASER1"] else "FLASER")
    if not lines[kind]:
        seen = {key: len(value) for key, value in lines.items() if value} | others
        raise ValueError(
            f"{path} holds no {'FLASER or ROBOTLASER1' if laser == 'auto' else kind} line; the lines it holds: "
            f"{', '.join(f'{key} ({count})' for key, count in seen.items()) or 'none'}. Read: {CARMEN_LAYOUTS[kind]}"
        )
    records = [
        _parse_flaser(path, number, tokens, fov, no_return)
        if kind == "FLASER"
        else _parse_robotlaser(path, number, tokens, no_return)
        for number, tokens in lines[kind]
    ]
    numbers = np.array([number for number, _ in lines[kind]])
    times = np.array([record["time"] for record in records])
    i = _first_step_back(times)
    if i is not None:
        raise ValueError(
            f"{path}, line {numbers[i]}: {kind} timestamp {times[i]:.6f} s is earlier than line {numbers[i - 1]}'s "
            f"{times[i - 1]:.6f} s; the scans of a log must be in time order"
        )
    counts = _new_counts()
    scans = []
    for number, record in zip(numbers, records):
        ranges = record["ranges"].copy()
        ranges[ranges >= no_return] = np.inf  # REP 117's no return
        try:
            scans.append(
                _model_scan(
                    ranges, record["angle_min"], record["angle_increment"], 0.0, record["range_max"], n_beams, max_range, fill
                )
            )
        except ValueError as error:
            raise ValueError(f"{path}, line {number}: {kind}: {error}") from error
        _reading_counts(ranges, 0.0, record["range_max"], counts)
    counts["no_return"] = counts.pop("+inf")
    info: dict[str, Any] = {
        "source": str(path),
        "format": "carmen",
        "laser": kind,
        "labels": "odometry motion" if labels == "motion" else f"{'ROBOTLASER1' if kind == 'ROBOTLASER1' else 'ODOM'} tv/rv",
        "n_scans": len(records),
        "readings": counts,
        "lines_ignored": others | ({"FLASER": len(lines["FLASER"])} if kind == "ROBOTLASER1" and lines["FLASER"] else {}),
    }
    if labels == "motion":
        if len(records) < 2:
            raise ValueError(f"{path} holds one {kind} line; labels='motion' needs at least two (the motion to the next)")
        repeated = np.flatnonzero(np.diff(times) == 0)
        if repeated.size:
            i = int(repeated[0])
            raise ValueError(
                f"{path}, lines {numbers[i]} and {numbers[i + 1]}: two {kind} scans share the timestamp {times[i]:.6f} s, "
                "so the motion between them is undefined (labels='velocity' reads tv/rv instead)"
            )
        poses = np.array([record["pose"] for record in records])
        velocities = _motion(times - times[0], poses[:, 0], poses[:, 1], np.unwrap(poses[:, 2]))
        rows = np.arange(len(records) - 1)
        info["dropped"] = {"last_scan": 1}
    elif kind == "ROBOTLASER1":
        velocities = np.array([record["velocity"] for record in records], dtype=np.float64)
        rows = np.arange(len(records))
        info["dropped"] = {}
    else:
        if not lines["ODOM"]:
            raise ValueError(
                f"{path} holds no ODOM line: labels='velocity' pairs FLASER scans with ODOM's tv/rv "
                "(labels='motion' uses FLASER's own odometry poses)"
            )
        odometry = []
        for number, tokens in lines["ODOM"]:
            _check_fields(path, number, tokens, 8)
            odometry.append(_numbers(path, number, tokens, 1, 8))
        odometry_array = np.array(odometry)
        odom_numbers = [number for number, _ in lines["ODOM"]]
        back = np.flatnonzero(np.diff(odometry_array[:, 6]) < 0)
        if back.size:
            i = int(back[0]) + 1
            raise ValueError(
                f"{path}, line {odom_numbers[i]}: ODOM timestamp {odometry_array[i, 6]:.6f} s is earlier than line "
                f"{odom_numbers[i - 1]}'s {odometry_array[i - 1, 6]:.6f} s; a log must be in time order"
            )
        latest = np.searchsorted(odometry_array[:, 6], times, side="right") - 1
        rows = np.flatnonzero(latest >= 0)
        info["dropped"] = {"before_first_odom": int(len(records) - len(rows))}
        if not rows.size:
            raise ValueError(
                f"{path}: no FLASER scan has an ODOM line at or before its timestamp "
                f"(scans {times[0]:.3f}..{times[-1]:.3f} s, ODOM from {odometry_array[0, 6]:.3f} s)"
            )
        chosen = odometry_array[latest[rows]]
        velocities = np.stack([chosen[:, 3], np.zeros(len(rows)), chosen[:, 4]], axis=1)
    return _demonstrations(
        np.stack(scans).astype(np.float32),
        times,
        rows,
        velocities,
        history,
        drive,
        stop_speed,
        turn_rate,
        f"carmen:{path.name}",
        max_range,
        info,
    )
