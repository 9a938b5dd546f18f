"""
Numpy twins and file schemas of the categorical encoders: ``Discrete`` (kind ``"discrete"``) and
``MultiDiscrete`` (kind ``"multidiscrete"``) observations. numpy only.
"""

from typing import Any

import numpy as np

from sb3_hdc.encoders.twin import NumpyEncoder, float_arrays


def _whole(frame: Any, what: str) -> np.ndarray:
    """Integer values (whole floats, ``2.0``, taken as the integer), else a ``ValueError``."""
    values = np.asarray(frame)
    if values.dtype.kind == "f":
        whole = np.isfinite(values) & (values == np.round(values))
        if not whole.all():
            raise ValueError(f"{what}: {values[~whole].reshape(-1)[0]:g} is not an integer")
    elif values.dtype.kind not in "iub":
        raise ValueError(f"{what} must hold integers, got {values.dtype}")
    return values.astype(np.int64)


class NumpyDiscreteEncoder(NumpyEncoder):
    """
    One random bipolar hypervector per value of a ``Discrete(n, start)`` observation, as
    :class:`sb3_hdc.encoders.DiscreteEncoder` looks it up.

    File schema: the settings ``n_values``, ``start``; the array ``codebook`` ``(n, D)``.

    :param codebook: ``(n, D)`` bipolar hypervectors
    :param start: the space's lowest value
    """

    kind = "discrete"
    torch_class = "sb3_hdc.encoders.categorical:DiscreteEncoder"
    settings = ("n_values", "start")
    frame_shape = ()

    def __init__(self, codebook: np.ndarray, start: int) -> None:
        self.codebook = np.asarray(codebook, np.float32) > 0
        self.n_values, self.dim = self.codebook.shape
        self.start = int(start)

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        return float_arrays(codebook=encoder.codebook)

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        return {"codebook": (header["n_values"], header["dim"])}

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyDiscreteEncoder":
        return cls(arrays["codebook"], header["start"])

    def check(self, frame: Any) -> np.ndarray:
        """One value, an integer in ``start..start + n - 1``."""
        accepted = f"accepted {self.start}..{self.start + self.n_values - 1}"
        value = _whole(frame, f"Discrete observation ({accepted})").reshape(-1)
        if value.size != 1 or not self.start <= int(value[0]) < self.start + self.n_values:
            raise ValueError(f"Discrete observation out of range: {accepted}, got {np.asarray(frame).tolist()!r}")
        return value.reshape(())

    def encode(self, frame: np.ndarray) -> np.ndarray:
        return self.codebook[int(frame) - self.start]


class NumpyMultiDiscreteEncoder(NumpyEncoder):
    """
    ``H = sign(sum_i V_(x_i - start_i) * P_i)`` (ties to +1) of a ``MultiDiscrete`` observation, as
    :class:`sb3_hdc.encoders.MultiDiscreteEncoder` binds and bundles it.

    File schema: the settings ``nvec``, ``start`` (lists, one entry per feature); the arrays ``values``
    ``(max nvec, D)`` and ``positions`` ``(n, D)``.

    :param values: ``(max nvec, D)`` value hypervectors, shared by the features
    :param positions: ``(n, D)`` position hypervectors, one per feature
    :param nvec: values of each feature
    :param start: lowest value of each feature
    """

    kind = "multidiscrete"
    torch_class = "sb3_hdc.encoders.categorical:MultiDiscreteEncoder"

    def __init__(self, values: np.ndarray, positions: np.ndarray, nvec: Any, start: Any) -> None:
        self.values, self.positions = np.asarray(values, np.float32), np.asarray(positions, np.float32)
        self.nvec, self.start = np.asarray(nvec, np.int64), np.asarray(start, np.int64)
        self.dim = self.values.shape[1]
        self.frame_shape = (len(self.nvec),)

    @classmethod
    def header_of(cls, encoder: Any) -> dict[str, Any]:
        return super().header_of(encoder) | {"nvec": encoder.nvec.tolist(), "start": encoder.start.tolist()}

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        return float_arrays(values=encoder.values, positions=encoder.positions)

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        nvec, start = header["nvec"], header["start"]
        if not (isinstance(nvec, list) and nvec and all(isinstance(n, int) and n >= 1 for n in nvec)):
            raise ValueError(f"nvec must be a non-empty list of integers >= 1, got {nvec!r}")
        if not (isinstance(start, list) and len(start) == len(nvec) and all(isinstance(s, int) for s in start)):
            raise ValueError(f"start must be {len(nvec)} integers, one per feature, got {start!r}")
        return {"values": (max(nvec), header["dim"]), "positions": (len(nvec), header["dim"])}

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyMultiDiscreteEncoder":
        return cls(arrays["values"], arrays["positions"], header["nvec"], header["start"])

    def check(self, frame: Any) -> np.ndarray:
        """One observation: an integer per feature, each in ``start_i..start_i + nvec_i - 1``."""
        values = _whole(frame, "MultiDiscrete observation").reshape(-1)
        if values.shape != self.frame_shape:
            raise ValueError(f"Expected a MultiDiscrete observation of {self.frame_shape[0]} features, got {np.shape(frame)}")
        outside = (values < self.start) | (values >= self.start + self.nvec)
        if outside.any():
            feature = int(np.flatnonzero(outside)[0])
            low, high = int(self.start[feature]), int(self.start[feature] + self.nvec[feature] - 1)
            raise ValueError(f"MultiDiscrete observation: feature {feature} is {int(values[feature])}, outside {low}..{high}")
        return values

    def encode(self, frame: np.ndarray) -> np.ndarray:
        bound = self.values[frame - self.start] * self.positions  # V_(x_i) * P_i
        return bound.sum(axis=0) >= 0
