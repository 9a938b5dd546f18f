"""
A trained HDC policy as one file that a robot loads with numpy alone, and the controller that acts on it.

The file (``.hdc``) is a numpy ``.npz`` read with ``allow_pickle=False``: a JSON header (format version,
the encoder's kind and settings, ``L``, ``D``, the action count and names, the decision rule's stop margin
and negative action), the arrays (the encoder's, as its file schema declares them, and the action
hypervectors) and a SHA-256 checksum of the header and the arrays, so a truncated or edited file is
refused. What a kind's header and arrays hold is declared once, by its numpy twin
(:mod:`sb3_hdc.encoders.registry`); this module keeps only the file I/O and the checksum.
"""

import hashlib
import json
import os
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from sb3_hdc.deploy.lidar_adapters import FILLS
from sb3_hdc.deploy.runtime import NumpyStreamingActor, check_decision_rule, decision_rule
from sb3_hdc.encoders.registry import REGISTRY, twin_class, twin_of
from sb3_hdc.tensors import to_numpy

FORMAT, VERSION = "sb3-hdc-controller", 1
TIE_TOLERANCE = 1e-5  # relative: scores this close are a tie (float32 rounding differs between numpy and torch)
#: header keys of every kind (each kind's twin adds its settings)
COMMON_KEYS = ("history", "dim", "n_actions")


def _checksum(header: bytes, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(header)
    for name in sorted(arrays):
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(arrays[name]).tobytes())
    return digest.hexdigest()


def _write(path: str | Path, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Write atomically: a temporary file beside ``path``, then a rename."""
    header_bytes = json.dumps(header, sort_keys=True).encode()
    payload = {**arrays, "header": np.frombuffer(header_bytes, dtype=np.uint8)}
    payload["checksum"] = np.frombuffer(_checksum(header_bytes, arrays).encode(), dtype=np.uint8)
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **payload)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def export(model: Any, path: str | Path, scan_fill: str | None = None) -> Path:
    """
    Write a trained ``HDCQ`` or ``HDCImitation`` (any registered encoder) as a controller file.

    :param model: the model (its ``policy`` holds the encoder and the action hypervectors)
    :param path: the file to write (conventionally ``.hdc``)
    :param scan_fill: how the scans the model learned from filled beams without a valid reading, ``"max_range"`` or
        ``"neighbours"``, recorded so that ``sb3-hdc drive`` fills the robot's scans alike (default: not recorded,
        which reads as ``"max_range"``, the simulator's)
    :return: the path
    """
    if scan_fill is not None and scan_fill not in FILLS:
        raise ValueError(f"scan_fill must be None or one of {FILLS}, got {scan_fill!r}")
    policy = getattr(model, "policy", None)
    encoder = getattr(policy, "encoder", None)
    if encoder is None:
        raise ValueError(f"export needs an HDCQ or HDCImitation model; got {type(model).__name__}, which has no HDC encoder")
    twin = twin_of(encoder)
    n_actions = int(policy.action_hypervectors.shape[0])
    from sb3_hdc.envs.kinematics import ACTION_NAMES  # the robot's action names, which the file carries (no pymunk)

    header = {
        "format": FORMAT,
        "version": VERSION,
        "encoder": twin.kind,
        "n_actions": n_actions,
        "action_names": list(ACTION_NAMES) if n_actions == len(ACTION_NAMES) else [str(a) for a in range(n_actions)],
        "correction_rate": float(getattr(model, "learning_rate", 1.0)) if type(model).__name__ == "HDCImitation" else 1.0,
    }
    # the decision rule: an imitation policy's stop_when_unsure, or the argmax (margin 0)
    header["stop_margin"], header["negative_action"] = decision_rule(policy)
    if scan_fill is not None:
        header["scan_fill"] = scan_fill
    header.update(twin.header_of(encoder))
    arrays = twin.arrays_of(encoder) | {"action_hypervectors": to_numpy(policy.action_hypervectors, np.float32, copy=True)}
    _write(path, header, arrays)
    return Path(path)


def _encoder_kind(header: dict[str, Any]) -> str:
    """The header's encoder (files of the first release named none: they are all circular)."""
    return header.get("encoder", "circular")


def _validate(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Refuse a header and arrays that do not make one controller (encoder, shapes, counts, finite values)."""
    kind = _encoder_kind(header)
    if kind not in REGISTRY:
        raise ValueError(f"The controller's encoder is {kind!r}; this runtime reads {', '.join(map(repr, REGISTRY))}")
    twin = twin_class(kind)
    missing = [key for key in (*COMMON_KEYS, *twin.settings, "action_names") if key not in header]
    if missing:
        raise ValueError(f"The controller header lacks {missing}")
    n_actions, dim = header["n_actions"], header["dim"]
    expected = twin.array_shapes(header) | {"action_hypervectors": (n_actions, dim)}
    for name, shape in expected.items():
        if name not in arrays:
            raise ValueError(f"The controller file lacks the array {name!r}")
        if arrays[name].shape != shape:
            names = {"n_features": "F", "dim": "D", "kappa": "kappa"}
            settings = ", ".join(f"{short}={header[key]}" for key, short in names.items() if key in header)
            raise ValueError(f"The array {name!r} has shape {arrays[name].shape}; {settings} need {shape}")
        if arrays[name].dtype.kind == "f" and not np.isfinite(arrays[name]).all():
            raise ValueError(f"The array {name!r} holds NaN or inf")
    if len(header["action_names"]) != n_actions or n_actions < 1:
        raise ValueError(f"{n_actions} actions but {len(header['action_names'])} action names")
    check_decision_rule(*_decision_rule(header), n_actions)


def _decision_rule(header: dict[str, Any]) -> tuple[Any, Any]:
    """The header's stop margin and negative action (files written before the rule was stored act by argmax)."""
    return header.get("stop_margin", 0.0), header.get("negative_action")


class HDCController:
    """
    Acts on one scan at a time from a controller file: ``reset()`` at the start of an episode, then
    ``act(ranges)`` with each newest scan (``F`` ranges in metres, beam 0 ahead, counter-clockwise).
    The first scan after ``reset()`` fills the temporal window (as the simulated envs repeat it), so
    every decision costs one scan encoding plus ``O(D)``. Ranges beyond the max range read as the
    max range (the simulated sensor reports nothing farther).

    The tie rule: among equal scores the lowest action index wins, as torch's and numpy's argmax
    choose. Scores within ``TIE_TOLERANCE * max(1, max |score|)`` of each other count as tied: numpy
    and torch round float32 sums differently (by about 1e-6 of the scores), so where the best two
    scores are that close the controller and the torch model may pick different ones of them, and
    only there.

    :param header: the file's header
    :param arrays: the file's arrays
    """

    def __init__(self, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        _validate(header, arrays)
        self.header = dict(header)
        self.n_features, self.history, self.n_actions = header.get("n_features"), header["history"], header["n_actions"]
        self.correction_rate = float(header.get("correction_rate", 1.0))
        kind = _encoder_kind(header)
        encoder = twin_class(kind).from_file({**header, "encoder": kind}, arrays)
        self._arrays = dict(arrays)
        self.action_hypervectors = np.array(arrays["action_hypervectors"], dtype=np.float32)
        self.actor = NumpyStreamingActor(encoder, self.action_hypervectors, self.history, *_decision_rule(header))
        self._started = False
        self._last_action: int | None = None

    @property
    def scan_fill(self) -> str:
        """How the scans it learned from filled beams without a valid reading (``"max_range"`` unless recorded)."""
        return str(self.header.get("scan_fill", "max_range"))

    @property
    def action_names(self) -> list[str]:
        """The actions' names (``"stop"``, ``"forward"``, ...), as the exporting env named them."""
        return list(self.header["action_names"])

    @classmethod
    def load(cls, path: str | Path, n_features: int | None = None) -> "HDCController":
        """
        Load a controller file; refuses another format or version, a truncated or edited file, and
        (with ``n_features``) a controller for another beam count.

        :param path: a file written by :func:`export` or :meth:`save`
        :param n_features: the beam count the robot's adapter gives (``None``: accept the file's ``F``)
        """
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except (zipfile.BadZipFile, zlib.error, ValueError, OSError, EOFError) as error:
            raise ValueError(f"{path} is not a readable controller file (truncated or not one): {error}") from error
        if "header" not in arrays or "checksum" not in arrays:
            raise ValueError(f"{path} is not a controller file: no header or checksum")
        header_bytes, checksum = arrays.pop("header").tobytes(), arrays.pop("checksum").tobytes().decode()
        try:
            header = json.loads(header_bytes)
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise ValueError(f"{path} has an unreadable header: {error}") from error
        if not isinstance(header, dict):
            raise ValueError(f"{path} is not a controller file: its header is not a JSON object")
        if header.get("format") != FORMAT or header.get("version") != VERSION:
            raise ValueError(
                f"{path} is format {header.get('format')!r} version {header.get('version')!r}; "
                f"this runtime reads {FORMAT!r} version {VERSION}"
            )
        if _checksum(header_bytes, arrays) != checksum:
            raise ValueError(f"{path} fails its checksum: the file was changed or damaged after export")
        if n_features is not None and header.get("n_features") != n_features:
            raise ValueError(
                f"{path} is a controller for F={header['n_features']} beams; this robot's scans have {n_features}. "
                f"Export a model trained on {n_features} beams, or resample the scans to {header['n_features']} "
                "(sb3_hdc.deploy.lidar_adapters's n_beams)"
            )
        return cls(header, arrays)

    def reset(self) -> None:
        """Start an episode: the next scan fills the temporal window."""
        self._started = False
        self._last_action = None

    def act(self, ranges: np.ndarray) -> int:
        """The action for the newest scan (for a non-scan encoder: the newest frame of the observation)."""
        if not self._started:
            frame = self.actor.encoder.check(ranges)  # refused here, before it is repeated into a stack
            action = self.actor.reset(np.repeat(frame[None], self.history, axis=0))
            self._started = True
        else:
            action = self.actor.act(ranges)  # the actor checks the scan (shape, NaN, inf, negative) and clips it
        self._last_action = int(action)
        return self._last_action

    def scores(self) -> np.ndarray:
        """The last decision's similarities to each action hypervector."""
        return self.actor.scores()

    def encoding(self) -> np.ndarray:
        """The last decision's encoding ``E`` (scaled as the torch model's), ``(D,)``."""
        return self.actor.encoding()

    def correct(self, action: int) -> None:
        """
        An operator's correction of the last decision (HDC-IL's update): ``A_true += lr E`` and, if the
        controller had chosen another action, ``A_chosen -= lr E``. One ``D``-vector update.

        :param action: the right action for the last scan
        """
        if self._last_action is None:
            raise RuntimeError("correct(action) needs a decision to correct: call act(ranges) first")
        if not (isinstance(action, (int, np.integer)) and 0 <= int(action) < self.n_actions):
            raise ValueError(f"action must be an integer in [0, {self.n_actions - 1}], got {action!r}")
        step = self.correction_rate * self.encoding().astype(np.float32)
        self._update(int(action), step)
        if self._last_action != int(action):
            self._update(self._last_action, -step)

    def _update(self, action: int, step: np.ndarray) -> None:
        self.action_hypervectors[action] += step
        self.actor.set_action_hypervector(action, self.action_hypervectors[action])

    def save(self, path: str | Path) -> Path:
        """Write the controller (with its corrections) as a controller file."""
        arrays = {**self._arrays, "action_hypervectors": self.action_hypervectors.copy()}
        _write(path, self.header, arrays)
        return Path(path)
