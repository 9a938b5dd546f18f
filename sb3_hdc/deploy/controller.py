"""
A trained HDC policy as one file that a robot loads with numpy alone, and the controller that acts on it.

The file (``.hdc``) is a numpy ``.npz`` read with ``allow_pickle=False``: a JSON header (format
version, the encoder and its settings, ``F``, ``L``, ``D``, max range, action count and names, the
decision rule's stop margin and negative action), the
arrays (the encoder's: pivots or the permuted structure and phase for ``"circular"``, projection
matrix and phase for ``"nearest"``, both for ``"nearest+circular"`` with the parts' phases end to
end; the action hypervectors) and a SHA-256 checksum of the header
and the arrays, so a truncated or edited file is refused.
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

from sb3_hdc.deploy.runtime import (
    NumpyCircularEncoder,
    NumpyNearestAndCircularEncoder,
    NumpyNearestReturnEncoder,
    NumpyStreamingActor,
    _as_array,
    check_decision_rule,
    decision_rule,
)

FORMAT, VERSION = "sb3-hdc-controller", 1
TIE_TOLERANCE = 1e-5  # relative: scores this close are a tie (float32 rounding differs between numpy and torch)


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


#: the encoders a controller file can hold: the torch class's name -> the header's ``"encoder"``
FILE_ENCODERS = {
    "CircularEncoder": "circular",
    "NearestReturnEncoder": "nearest",
    "NearestAndCircularEncoder": "nearest+circular",
}
COMMON_KEYS = ("n_features", "history", "dim", "max_range", "n_actions")
ENCODER_KEYS = {
    "circular": ("kappa", "bandwidth", "pivot_structure"),
    "nearest": ("bandwidth", "range_scale"),
    "nearest+circular": ("kappa", "bandwidth", "scan_bandwidth", "range_scale", "pivot_structure", "nearest_dim"),
}


def _circular_arrays(encoder: Any) -> dict[str, np.ndarray]:
    """A circular encoder's pivots (or their permuted structure)."""
    if encoder.pivot_structure == "permuted":
        return dict(
            pivot_block=_as_array(encoder.pivot_block),
            pivot_signs=_as_array(encoder.pivot_signs),
            pivot_permutations=_as_array(encoder.pivot_permutations, np.int64),
        )
    return {"pivots": _as_array(encoder.pivots)}


def export(model: Any, path: str | Path) -> Path:
    """
    Write a trained ``HDCQ`` or ``HDCImitation`` (circular, nearest-return or nearest-and-circular encoder) as a
    controller file.

    :param model: the model (its ``policy`` holds the encoder and the action hypervectors)
    :param path: the file to write (conventionally ``.hdc``)
    :return: the path
    """
    policy = getattr(model, "policy", None)
    encoder = getattr(policy, "encoder", None)
    kind = FILE_ENCODERS.get(type(encoder).__name__)
    if encoder is None:
        raise ValueError(f"export needs an HDCQ or HDCImitation model; got {type(model).__name__}, which has no HDC encoder")
    if kind is None:
        raise ValueError(
            "export needs a model with a LiDAR scan encoder, the circular encoder (CircularEncoder), the "
            "nearest-return encoder (NearestReturnEncoder) or both (NearestAndCircularEncoder); "
            f"got {type(encoder).__name__}"
        )
    n_actions = int(policy.action_hypervectors.shape[0])
    from sb3_hdc.envs.robot import ACTION_NAMES  # exporting runs beside the simulator; the file carries the names to the robot

    header = {
        "format": FORMAT,
        "version": VERSION,
        "encoder": kind,
        "n_features": encoder.n_features,
        "history": encoder.history,
        "dim": encoder.dim,
        "max_range": encoder.max_range,
        "n_actions": n_actions,
        "action_names": list(ACTION_NAMES) if n_actions == len(ACTION_NAMES) else [str(a) for a in range(n_actions)],
        "correction_rate": float(getattr(model, "learning_rate", 1.0)) if type(model).__name__ == "HDCImitation" else 1.0,
    }
    # the decision rule: an imitation policy's stop_when_unsure, or the argmax (margin 0)
    header["stop_margin"], header["negative_action"] = decision_rule(policy)
    header.update({key: getattr(encoder, key) for key in ENCODER_KEYS[kind]})
    arrays = {"action_hypervectors": _as_array(policy.action_hypervectors)}
    if kind == "circular":
        arrays.update(phase=_as_array(encoder.phase), **_circular_arrays(encoder))
    else:
        nearest = encoder if kind == "nearest" else encoder.nearest
        arrays.update(phase=_as_array(nearest.phase), projection_matrix=_as_array(nearest.projection_matrix))
        if kind == "nearest+circular":  # the circular part's arrays, its phase after the nearest part's
            arrays.update(_circular_arrays(encoder.circular))
            arrays["phase"] = np.concatenate([arrays["phase"], _as_array(encoder.circular.phase)])
    _write(path, header, arrays)
    return Path(path)


def _encoder_kind(header: dict[str, Any]) -> str:
    """The header's encoder (files of the first release named none: they are all circular)."""
    return header.get("encoder", "circular")


def _expected_arrays(header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
    """The shape of every array a controller with this header holds."""
    n_features, dim, n_actions = (header[key] for key in ("n_features", "dim", "n_actions"))
    expected = {"phase": (dim,), "action_hypervectors": (n_actions, dim)}
    if header["encoder"] == "nearest":
        expected["projection_matrix"] = (3, dim)
        return expected
    if header["encoder"] == "nearest+circular":
        nearest_dim = header["nearest_dim"]
        if not isinstance(nearest_dim, int) or nearest_dim % 8 or not 8 <= nearest_dim <= dim - 8:
            raise ValueError(f"nearest_dim must be a multiple of 8 in [8, D - 8] (D={dim}), got {nearest_dim!r}")
        expected["projection_matrix"] = (3, nearest_dim)
        dim -= nearest_dim  # the circular part's
    kappa = header["kappa"]
    n_pivots = -(-n_features // kappa)
    cuts = [((kappa - lam) * dim) // kappa for lam in range(kappa + 1)]
    block_length = max(cuts[k] - cuts[k + 1] for k in range(kappa))  # as CircularEncoder lays the blocks out
    if header["pivot_structure"] == "permuted":
        expected.update(
            pivot_block=(n_pivots, block_length), pivot_signs=(kappa, n_pivots), pivot_permutations=(kappa, n_pivots)
        )
    elif header["pivot_structure"] == "dense":
        expected["pivots"] = (n_pivots, dim)
    else:
        raise ValueError(f"pivot_structure must be 'dense' or 'permuted', got {header['pivot_structure']!r}")
    return expected


def _validate(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Refuse a header and arrays that do not make one controller (encoder, shapes, counts, finite values)."""
    kind = _encoder_kind(header)
    if kind not in ENCODER_KEYS:
        raise ValueError(f"The controller's encoder is {kind!r}; this runtime reads {' or '.join(map(repr, ENCODER_KEYS))}")
    missing = [key for key in (*COMMON_KEYS, *ENCODER_KEYS[kind], "action_names") if key not in header]
    if missing:
        raise ValueError(f"The controller header lacks {missing}")
    n_actions = header["n_actions"]
    for name, shape in _expected_arrays({**header, "encoder": kind}).items():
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


def _numpy_encoder(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> Any:
    """The numpy scan encoder a validated controller file describes."""
    kind, phase = _encoder_kind(header), arrays["phase"]
    if kind != "circular":
        nearest_dim = header["nearest_dim"] if kind == "nearest+circular" else header["dim"]
        nearest = NumpyNearestReturnEncoder(
            arrays["projection_matrix"],
            phase[:nearest_dim],
            header["n_features"],
            header["bandwidth"],
            header["range_scale"],
            header["max_range"],
        )
        if kind == "nearest":
            return nearest
        phase = phase[nearest_dim:]  # the circular part's
    permuted = None
    if header["pivot_structure"] == "permuted":
        permuted = (arrays["pivot_block"], arrays["pivot_signs"], arrays["pivot_permutations"])
        pivots = np.empty((arrays["pivot_block"].shape[0], len(phase)), dtype=np.float32)
    else:
        pivots = arrays["pivots"]
    bandwidth = header["scan_bandwidth" if kind == "nearest+circular" else "bandwidth"]
    n_features, kappa, max_range = header["n_features"], header["kappa"], header["max_range"]
    circular = NumpyCircularEncoder(pivots, phase, n_features, kappa, bandwidth, max_range, permuted)
    return circular if kind == "circular" else NumpyNearestAndCircularEncoder(nearest, circular)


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
        self.n_features, self.history, self.n_actions = header["n_features"], header["history"], header["n_actions"]
        self.correction_rate = float(header.get("correction_rate", 1.0))
        self._max_range = np.float32(header["max_range"])
        encoder = _numpy_encoder(header, arrays)
        self._arrays = dict(arrays)
        self.action_hypervectors = np.array(arrays["action_hypervectors"], dtype=np.float32)
        self.actor = NumpyStreamingActor(encoder, self.action_hypervectors, self.history, *_decision_rule(header))
        self._started = False
        self._last_action: int | None = None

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
        if n_features is not None and header["n_features"] != n_features:
            raise ValueError(
                f"{path} is a controller for F={header['n_features']} beams; this robot's scans have {n_features}. "
                f"Export a model trained on {n_features} beams, or resample the scans to {header['n_features']} "
                "(sb3_hdc.deploy.lidar's n_beams)"
            )
        return cls(header, arrays)

    def reset(self) -> None:
        """Start an episode: the next scan fills the temporal window."""
        self._started = False
        self._last_action = None

    def _check(self, ranges: np.ndarray) -> np.ndarray:
        ranges = np.asarray(ranges, dtype=np.float32)
        if ranges.shape != (self.n_features,):
            raise ValueError(f"act expects {self.n_features} ranges (this controller's F), got shape {ranges.shape}")
        if not np.isfinite(ranges).all():
            raise ValueError("The scan has NaN or inf: pass it through sb3_hdc.deploy.lidar (missing -> max range)")
        if (ranges < 0).any():
            raise ValueError(f"The scan has negative ranges (min {ranges.min()}); ranges are metres >= 0")
        # the simulated sensor reports nothing farther than max_range, so a farther return reads as max_range
        return np.minimum(ranges, self._max_range)

    def act(self, ranges: np.ndarray) -> int:
        """The action for the newest scan."""
        ranges = self._check(ranges)
        if not self._started:
            action = self.actor.reset(np.repeat(ranges[None], self.history, axis=0))
            self._started = True
        else:
            action = self.actor.act(ranges)
        self._last_action = int(action)
        return self._last_action

    def scores(self) -> np.ndarray:
        """The last decision's similarities to each action hypervector."""
        return self.actor.scores()

    def encoding(self) -> np.ndarray:
        """The last decision's encoding ``E`` (scaled as the torch model's), ``(D,)``."""
        actor = self.actor
        stored = 2.0 * actor._count - self.history  # component d of E is stored at (d - t) mod D
        return np.roll(stored, actor._time % actor.dim) * actor._scale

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
        actor = self.actor
        actor._twice[action, : actor.dim] = self.action_hypervectors[action]
        actor._twice[action, actor.dim :] = self.action_hypervectors[action]
        actor._offset_term[action] = self.history * self.action_hypervectors[action].sum()

    def save(self, path: str | Path) -> Path:
        """Write the controller (with its corrections) as a controller file."""
        arrays = {**self._arrays, "action_hypervectors": self.action_hypervectors.copy()}
        _write(path, self.header, arrays)
        return Path(path)
