"""
The driver behind ``sb3-hdc drive``: scans from a recorded log or a live RPLidar, a decision per
scan from a controller file, and the user's motor command called with each decision. numpy only
(the live sensor also needs the ``robot`` extra: ``pip install "sb3-hdc[robot]"``).

The motor command is named ``MODULE:FUNCTION`` and called as ``FUNCTION(action, name)`` with the
action's index and name (e.g. ``1, "forward"``) after every decision. When the drive ends (the log
runs out, Ctrl-C, or an error) the driver commands the ``"stop"`` action once, where the
controller has one, so the robot is not left moving, and stops the sensor's motor.
"""

import importlib
import importlib.util
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from sb3_hdc.deploy.controller import HDCController
from sb3_hdc.deploy.lidar_adapters import from_rplidar

Command = Callable[[int, str], object]


def replay_scans(path: str | Path, n_beams: int, max_range: float, **rplidar_kwargs) -> Iterator[np.ndarray]:
    """
    The scans of a recorded log: an ``.npz`` with ``ranges`` ``(T, F)`` in metres, or a CSV of rplidar
    measurements with the columns ``scan, quality, angle, distance`` (one row per point; degrees,
    millimetres; a header row is skipped), turned into ranges by :func:`sb3_hdc.deploy.lidar_adapters.from_rplidar`.

    :param path: the log
    :param n_beams: the controller's ``F`` (CSV logs are binned to it)
    :param max_range: the controller's max range (m)
    :param rplidar_kwargs: passed to ``from_rplidar`` for CSV logs (``yaw_offset_deg``, ``min_quality``, ...)
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"No scan log {path}")
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            if "ranges" not in data.files:
                raise ValueError(f"{path} has no 'ranges' array (found {data.files})")
            ranges = np.asarray(data["ranges"], dtype=np.float32)
        if ranges.ndim != 2:
            raise ValueError(f"{path}: 'ranges' must be (scans, {n_beams}), got shape {ranges.shape}")
        yield from ranges
        return
    rows = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=np.float64, ndmin=2)
    if rows.size == 0 or rows.shape[1] != 4:
        raise ValueError(f"{path}: expected the columns scan, quality, angle, distance; got {rows.shape[-1]} columns")
    for index in np.unique(rows[:, 0]):
        yield from_rplidar(rows[rows[:, 0] == index][:, 1:], n_beams=n_beams, max_range=max_range, **rplidar_kwargs)


def live_scans(port: str, n_beams: int, max_range: float, **rplidar_kwargs) -> Iterator[np.ndarray]:
    """
    Scans of an RPLidar on a serial port, through the ``rplidar`` module (``rplidar-roboticia``),
    each turned into ranges by ``from_rplidar``. The sensor's motor is stopped when the iteration ends.

    :param port: the serial port, e.g. ``/dev/ttyUSB0``
    """
    try:
        from rplidar import RPLidar
    except ImportError as error:
        raise RuntimeError(
            'Reading a live RPLidar needs the rplidar module: pip install "sb3-hdc[robot]" (rplidar-roboticia)'
        ) from error
    try:
        lidar = RPLidar(port)
    except Exception as error:  # rplidar raises RPLidarException around the serial error
        raise RuntimeError(f"No RPLidar on {port}: {error}. Check the cable and the port (ls /dev/ttyUSB*)") from error
    try:
        for scan in lidar.iter_scans():
            yield from_rplidar(scan, n_beams=n_beams, max_range=max_range, **rplidar_kwargs)
    finally:
        lidar.stop()
        lidar.stop_motor()
        lidar.disconnect()


def load_command(spec: str) -> Command:
    """
    The user's motor command from ``MODULE:FUNCTION`` (a module on ``sys.path`` or the current
    folder, or a ``path/to/file.py``), called as ``FUNCTION(action, name)``.
    """
    module_name, sep, function_name = spec.partition(":")
    if not sep or not module_name or not function_name:
        raise ValueError(f"--command takes MODULE:FUNCTION (e.g. motors:drive), got {spec!r}")
    if module_name.endswith(".py"):
        file = Path(module_name)
        file_spec = importlib.util.spec_from_file_location(file.stem, file)
        if file_spec is None or not file.exists():
            raise ValueError(f"--command {spec!r}: no file {file}")
        module = importlib.util.module_from_spec(file_spec)
        file_spec.loader.exec_module(module)  # type: ignore[union-attr]
    else:
        if "" not in sys.path:
            sys.path.insert(0, "")  # the folder the driver runs in, as `python -m` would
        try:
            module = importlib.import_module(module_name)
        except ImportError as error:
            raise ValueError(f"--command {spec!r}: cannot import {module_name}: {error}") from error
    function = getattr(module, function_name, None)
    if not callable(function):
        raise ValueError(f"--command {spec!r}: {module_name} has no function {function_name}")
    return function


@dataclass
class DriveSummary:
    """What a drive did: each decision's action and time (s)."""

    actions: list[int] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)


def drive(
    controller: HDCController,
    scans: Iterator[np.ndarray],
    command: Command | None = None,
    out: TextIO | None = sys.stdout,
    max_scans: int | None = None,
) -> DriveSummary:
    """
    One decision per scan; the command (if any) gets each; a line per scan and a summary go to ``out``.
    A decision's time covers the checks, the encoding and the scores, not the command.

    :param controller: the loaded controller (``reset()`` is called first)
    :param scans: ranges in metres, one scan at a time
    :param command: ``command(action, name)`` after each decision
    :param out: where the lines go (``None``: nowhere)
    :param max_scans: stop after this many scans (default: when the scans end)
    """
    names = controller.action_names
    summary = DriveSummary()
    controller.reset()
    try:
        for i, ranges in enumerate(scans):
            if max_scans is not None and i >= max_scans:
                break
            start = time.perf_counter()
            action = controller.act(ranges)
            summary.seconds.append(time.perf_counter() - start)
            summary.actions.append(action)
            if command is not None:
                command(action, names[action])
            if out is not None:
                print(f"scan {i:5d}: action {action} ({names[action]}), decision {summary.seconds[-1] * 1e6:.0f} us", file=out)
    finally:
        if command is not None and "stop" in names:
            command(names.index("stop"), "stop")
    if out is not None and summary.actions:
        counts = np.bincount(summary.actions, minlength=controller.n_actions)
        print(
            f"{len(summary.actions)} scans: decision median {np.median(summary.seconds) * 1e6:.0f} us, "
            f"max {max(summary.seconds) * 1e6:.0f} us; actions "
            + ", ".join(f"{names[a]} {c}" for a, c in enumerate(counts) if c),
            file=out,
        )
    return summary
