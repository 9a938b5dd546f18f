"""
The driver behind ``sb3-hdc drive``: scans from a recorded log or a live RPLidar, a decision per
scan from a controller file, and the user's motor command called with each decision. numpy only
(the live sensor also needs the ``robot`` extra: ``pip install "sb3-hdc[robot]"``).

The motor command is named ``MODULE:FUNCTION`` and called as ``FUNCTION(action, name)`` with the
action's index and name (e.g. ``1, "forward"``) after every decision. When the drive ends (the log
runs out, Ctrl-C, or an error) the driver commands the ``"stop"`` action once, where the
controller has one, so the robot is not left moving, and stops the sensor's motor.
"""

import csv
import importlib
import importlib.util
import itertools
import math
import re
import sys
import time
from array import array
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from sb3_hdc.deploy.controller import HDCController
from sb3_hdc.deploy.lidar_adapters import from_rplidar

Command = Callable[[int, str], object]


# The CSV layouts replay_scans reads, named in its refusals.
CSV_FORMATS = (
    "an .npz with 'ranges' (scans, F) in metres, or a CSV of RPLidar measurements, one per row: a header naming the "
    "columns angle and distance (degrees and millimetres unless the header says rad, m or cm) and optionally quality, "
    "and scan (a revolution's index), new_scan (rplidar's start flag) or timestamp (revolutions are then split where the "
    "angle wraps around), e.g. 'scan,quality,angle,distance' or 'Timestamp,Quality,Angle (degrees),Distance (mm)'; "
    "without a header, 4 numeric columns (scan or timestamp, quality, angle, distance) or 3 (quality, angle, distance)"
)
_ROLES = {  # header names (lower case, units and punctuation stripped) -> what the column holds
    "scan": ("scan", "scan_index", "scan_id", "scan_no", "scan_nr", "scan_number", "revolution", "rev", "index", "idx"),
    "new_scan": ("new_scan", "newscan", "start_flag", "start"),
    "time": ("timestamp", "time", "time_stamp", "stamp", "ts", "t", "elapsed"),
    "quality": ("quality", "q", "intensity", "strength"),
    "angle": ("angle", "theta", "bearing"),
    "distance": ("distance", "dist", "range"),
}
_ROLE_OF = {name: role for role, names in _ROLES.items() for name in names}
_ANGLE_UNITS = {"": 1.0, "deg": 1.0, "degree": 1.0, "degrees": 1.0, "°": 1.0}
_ANGLE_UNITS.update({unit: 180.0 / math.pi for unit in ("rad", "radian", "radians")})
_DISTANCE_UNITS = {"": 1.0, "mm": 1.0, "millimetre": 1.0, "millimetres": 1.0, "millimeter": 1.0, "millimeters": 1.0}
_DISTANCE_UNITS.update({"cm": 10.0, "m": 1000.0, "metre": 1000.0, "metres": 1000.0, "meter": 1000.0, "meters": 1000.0})
_MAYBE_COMMENT = ("#", " ", "\t", "")
_TIME_UNITS = ("s", "ms", "us", "ns", "sec", "secs", "seconds")
_UNIT = re.compile(r"^(?P<name>.*?)\s*[(\[](?P<unit>[^)\]]*)[)\]]\s*$")
_FLAGS = {"1": True, "true": True, "t": True, "yes": True, "y": True, "0": False, "false": False, "f": False, "no": False}
_FLAGS.update({"n": False, "": False})
WRAP_DEG = 180.0  # a drop of the angle by more than this from one row to the next starts a revolution
MIN_RETURNS = 5  # a revolution split from the rows is kept with more returns than this, as rplidar's iter_scans(min_len=5)


def replay_scans(path: str | Path, n_beams: int, max_range: float, **rplidar_kwargs) -> Iterator[np.ndarray]:
    """
    The scans of a recorded log: an ``.npz`` with ``ranges`` ``(T, F)`` in metres, or a CSV of RPLidar
    measurements, one per row, turned into ranges by :func:`sb3_hdc.deploy.lidar_adapters.from_rplidar`
    one revolution at a time (rows with distance 0 are no-returns).

    The CSV's header names its columns, in any order and case, units in brackets or as a suffix
    (``angle_deg``): ``angle`` and ``distance`` (degrees and millimetres, as rplidar gives them;
    ``rad``, ``m`` and ``cm`` are converted), optionally ``quality``, and what tells the revolutions
    apart: a ``scan`` index (rows of one value are one revolution), rplidar's ``new_scan`` flag (a
    revolution starts at each true row), or neither (a ``timestamp`` column, e.g.
    ``Timestamp,Quality,Angle (degrees),Distance (mm)``, is read as neither): a revolution then starts
    where the angle drops by more than 180 degrees from one row to the next. Revolutions split from the
    rows are kept when they hold more than 5 returns, as ``iter_scans()`` keeps them. A file without a
    header has the columns ``scan, quality, angle, distance`` (a first column that does not look like
    a scan index, see :func:`_looks_like_scan_index`, is read as a timestamp) or ``quality, angle, distance``.
    Other columns are ignored; ``,``, ``;`` or tabs separate the cells; blank lines and ``#`` lines are skipped.

    :param path: the log
    :param n_beams: the controller's ``F`` (CSV logs are binned to it)
    :param max_range: the controller's max range (m)
    :param rplidar_kwargs: passed to ``from_rplidar`` for CSV logs (``yaw_offset_deg``, ``min_quality``, ...)
    :raises ValueError: a log that cannot be read, naming the file, what was found and the formats accepted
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
    columns, lines = _read_rplidar_csv(path)
    if "quality" not in columns:
        if rplidar_kwargs.get("min_quality", 0) > 0:
            raise ValueError(f"{path} has no quality column, so min_quality={rplidar_kwargs['min_quality']} cannot be applied")
        columns["quality"] = np.zeros_like(columns["angle"])
    points = np.stack([columns["quality"], columns["angle"], columns["distance"]], axis=1)
    number = 0
    for number, rows in enumerate(_revolutions(columns), start=1):
        try:
            yield from_rplidar(points[rows], n_beams=n_beams, max_range=max_range, **rplidar_kwargs)
        except ValueError as error:
            where = f"revolution {number} (lines {lines[rows].min()}-{lines[rows].max()})"
            raise ValueError(f"{path}, {where}: {error}") from error
    if number == 0:
        returns = np.count_nonzero(columns["distance"] > 0)
        raise ValueError(
            f"{path}: {len(lines)} rows read (lines {lines.min()}-{lines.max()}), {returns} of them returns (distance > 0), "
            f"but no revolution with more than {MIN_RETURNS} returns"
        )


def _revolutions(columns: dict[str, np.ndarray]) -> Iterator[np.ndarray]:
    """Each revolution's row indices: by the scan index, at rplidar's start flags, or where the angle wraps around."""
    if "scan" in columns:  # in the order of the index, as rows of one value may be apart
        order = np.argsort(columns["scan"], kind="stable")
        _, starts = np.unique(columns["scan"][order], return_index=True)
        yield from np.split(order, starts[1:])
        return
    n = len(columns["angle"])
    if "new_scan" in columns:
        starts = np.flatnonzero(columns["new_scan"])
    else:
        starts = np.flatnonzero(np.diff(columns["angle"]) < -WRAP_DEG) + 1
    bounds = np.unique(np.concatenate([[0], starts, [n]]))
    for begin, end in zip(bounds[:-1], bounds[1:]):
        if np.count_nonzero(columns["distance"][begin:end] > 0) > MIN_RETURNS:
            yield np.arange(begin, end)


def _looks_like_scan_index(first: np.ndarray, angle: np.ndarray) -> bool:
    """
    Whether a headerless log's first column is a scan index rather than a timestamp: integers, never
    decreasing, each value held for a revolution (10 rows or more on average, and the angle wrapping
    around at most once within one value).
    """
    if not (np.all(first == np.round(first)) and np.all(np.diff(first) >= 0)):
        return False
    values, counts = np.unique(first, return_counts=True)
    if counts.mean() < 10:
        return False
    wraps = (np.diff(angle) < -WRAP_DEG) & (np.diff(first) == 0)
    return bool(np.bincount(np.searchsorted(values, first[1:][wraps]), minlength=len(values)).max(initial=0) <= 1)


def _column_name(cell: str) -> tuple[str, str]:
    """A header cell's name and unit: ``'Angle (degrees)'`` -> ``('angle', 'degrees')``, ``'dist_mm'`` -> ``('dist', 'mm')``"""
    text = cell.strip().lower()
    match = _UNIT.match(text)
    name, unit = (match["name"], match["unit"].strip()) if match else (text, "")
    name = re.sub(r"[^a-z0-9]+", "_", name).strip("_")
    head, _, tail = name.rpartition("_")
    if not unit and head and (tail in _ANGLE_UNITS or tail in _DISTANCE_UNITS or tail in _TIME_UNITS):
        name, unit = head, tail
    return name, unit


def _read_rplidar_csv(path: Path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """
    The columns of an RPLidar CSV log by what they hold (``angle`` in degrees, ``distance`` in mm,
    ``quality``, and ``scan`` or ``new_scan`` where the log tells the revolutions apart) and each
    row's line number in the file.
    """
    skipped = 0  # the lines before the first the csv reader reads
    try:
        with open(path, encoding="utf-8-sig", newline="") as file:
            for first in file:
                if first.strip() and not first.lstrip().startswith("#"):
                    break
                skipped += 1
            else:
                what = "is empty" if skipped == 0 else f"holds only blank or comment lines ({skipped})"
                raise ValueError(f"{path} {what}: no header and no measurements. Expected {CSV_FORMATS}")
            shown = first.strip()
            reader = csv.reader(itertools.chain([first], file), delimiter=max(",;\t", key=first.count))
            header = _strip_trailing(next(reader))
            layout = _Layout.of(path, header, shown)
            numbers, flags, line_numbers = array("d"), array("b"), array("l")
            extend, add_line, indices, flag_index, width = numbers.extend, line_numbers.append, *layout.parse
            for row in itertools.chain([header] if layout.headerless else [], reader):
                if not row or not row[-1].strip():
                    row = _strip_trailing(row)
                    if not row:
                        continue  # a blank line
                if row[0][:1] in _MAYBE_COMMENT and row[0].lstrip().startswith("#"):
                    continue
                try:
                    if len(row) != width:
                        raise IndexError
                    extend([float(row[index]) for index in indices])
                    if flag_index is not None:
                        flags.append(_FLAGS[row[flag_index].strip().lower()])
                except (ValueError, IndexError, KeyError):
                    raise layout.refusal(skipped + reader.line_num, row, len(line_numbers)) from None
                add_line(reader.line_num)
    except UnicodeDecodeError as error:
        raise ValueError(f"{path} is not a text file ({error.reason} at byte {error.start}). Expected {CSV_FORMATS}") from None
    except csv.Error as error:
        raise ValueError(f"{path}, line {skipped + reader.line_num}: {error}. Expected {CSV_FORMATS}") from None
    if not line_numbers:
        raise ValueError(f"{path}: {layout.found} but no measurements after it")
    table = np.asarray(numbers, dtype=np.float64).reshape(len(line_numbers), len(indices))
    columns = {role: table[:, i] * layout.factors.get(role, 1.0) for i, role in enumerate(layout.numeric)}
    if flag_index is not None:
        columns["new_scan"] = np.asarray(flags, dtype=bool)
    if "first" in columns:
        first_column = columns.pop("first")
        if _looks_like_scan_index(first_column, columns["angle"]):
            columns["scan"] = first_column
    return columns, np.asarray(line_numbers) + skipped


@dataclass
class _Layout:
    """What a CSV log's columns hold, from its header or, without one, its first line's count of numbers."""

    path: Path
    header: list[str]
    found: str  # the header or first line, for messages
    roles: dict[str, int]  # what -> column index
    factors: dict[str, float]  # what -> factor to degrees or millimetres
    headerless: bool

    @classmethod
    def of(cls, path: Path, header: list[str], shown: str) -> "_Layout":
        if all(_is_number(cell) for cell in header):
            found = f"found no header and {len(header)} numbers on the first line, {shown!r}"
            if len(header) not in (3, 4):
                raise ValueError(f"{path}: {found}. Expected {CSV_FORMATS}")
            names = ["first", "quality", "angle", "distance"][4 - len(header) :]
            return cls(path, header, found, {name: i for i, name in enumerate(names)}, {}, True)
        found = f"found the header {shown!r} ({len(header)} columns)"
        roles: dict[str, int] = {}
        factors: dict[str, float] = {}
        for index, cell in enumerate(header):
            name, unit = _column_name(cell)
            role = _ROLE_OF.get(name)
            if role is None:
                continue  # a column the reader does not need
            if role in roles:
                raise ValueError(f"{path}: {found}: two columns read as the {role}, {header[roles[role]]!r} and {cell!r}")
            units = {"angle": _ANGLE_UNITS, "distance": _DISTANCE_UNITS}.get(role)
            if units is not None:
                if unit not in units:
                    known = ", ".join(u for u in units if u)
                    raise ValueError(f"{path}: {found}: the unit {unit!r} of {cell!r} is none of {known}")
                factors[role] = units[unit]
            roles[role] = index
        missing = [role for role in ("angle", "distance") if role not in roles]
        if missing:
            named = "; ".join(f"{role}: {', '.join(_ROLES[role])}" for role in missing)
            raise ValueError(
                f"{path}: {found}, with no column for the {' and the '.join(missing)} (names read as them: {named}). "
                f"Expected {CSV_FORMATS}"
            )
        return cls(path, header, found, roles, factors, False)

    @property
    def numeric(self) -> list[str]:
        """The columns read as numbers (a timestamp is not read: it may be a date)."""
        return [role for role in self.roles if role not in ("time", "new_scan")]

    @property
    def parse(self) -> tuple[list[int], int | None, int]:
        """The numeric columns' indices, the start flag's index and the row width."""
        return [self.roles[role] for role in self.numeric], self.roles.get("new_scan"), len(self.header)

    def refusal(self, line: int, row: list[str], read: int) -> ValueError:
        """The error that says what is wrong with a row: its cell count, or a cell that is no number or no flag."""
        where = f"{self.path}, line {line}"
        context = f"{self.found}, {read} row{'' if read == 1 else 's'} read before it"
        if len(row) != len(self.header):
            return ValueError(f"{where}: {len(row)} cells where the file has {len(self.header)}; {context}")
        for index in self.parse[0]:
            if not _is_number(row[index]):
                return ValueError(f"{where}: {self._column(index)} holds {row[index]!r}, not a number; {context}")
        index = self.roles["new_scan"]
        return ValueError(f"{where}: {self._column(index)} holds {row[index]!r}, not a flag (1/0, true/false); {context}")

    def _column(self, index: int) -> str:
        return f"column {index + 1}" + ("" if self.headerless else f" ({self.header[index]!r})")


def _strip_trailing(row: list[str]) -> list[str]:
    """A row without its trailing empty cells (a line ending with the delimiter)."""
    end = len(row)
    while end and not row[end - 1].strip():
        end -= 1
    return row[:end]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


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
