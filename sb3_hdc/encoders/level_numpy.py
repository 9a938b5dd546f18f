"""The level encoding's numpy twin and file schema (kind ``"level"``, the paper's older HDC baseline). numpy only."""

from typing import Any

import numpy as np

from sb3_hdc.encoders.twin import NumpyEncoder, finite_frame, float_arrays


class NumpyLevelEncoder(NumpyEncoder):
    """
    ``H = sign(sum_i V_(q(f_i)) * B_i)`` of one frame, as :class:`sb3_hdc.encoders.LevelEncoder` quantises,
    binds and bundles it (ties to +1).

    File schema: the settings ``n_features``, ``levels``; the arrays ``low``, ``high`` ``(F,)``,
    ``level_hypervectors`` ``(levels, D)`` and ``position_hypervectors`` ``(F, D)``.

    :param low: ``(F,)`` lowest values (lower ones go to the first level)
    :param high: ``(F,)`` highest values (higher ones go to the last level)
    :param level_hypervectors: ``(levels, D)``
    :param position_hypervectors: ``(F, D)``
    """

    kind = "level"
    torch_class = "sb3_hdc.encoders.level:LevelEncoder"
    settings = ("n_features", "levels")

    def __init__(
        self, low: np.ndarray, high: np.ndarray, level_hypervectors: np.ndarray, position_hypervectors: np.ndarray
    ) -> None:
        self.low, self.high = np.asarray(low, np.float32), np.asarray(high, np.float32)
        self.level_hypervectors = np.asarray(level_hypervectors, np.float32)
        self.position_hypervectors = np.asarray(position_hypervectors, np.float32)
        self.levels, self.dim = self.level_hypervectors.shape
        self.n_features = len(self.low)
        self.frame_shape = (self.n_features,)

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        return float_arrays(
            low=encoder.low,
            high=encoder.high,
            level_hypervectors=encoder.level_hypervectors,
            position_hypervectors=encoder.position_hypervectors,
        )

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        n_features, levels, dim = header["n_features"], header["levels"], header["dim"]
        return {
            "low": (n_features,),
            "high": (n_features,),
            "level_hypervectors": (levels, dim),
            "position_hypervectors": (n_features, dim),
        }

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyLevelEncoder":
        return cls(arrays["low"], arrays["high"], arrays["level_hypervectors"], arrays["position_hypervectors"])

    def check(self, frame: Any) -> np.ndarray:
        """One frame: ``F`` finite numbers."""
        return finite_frame(frame, self.frame_shape, "observation")

    def quantise(self, frame: np.ndarray) -> np.ndarray:
        """Level index in ``[0, levels)`` of every feature (truncated, as the torch encoder's ``.long()``)."""
        unit = (frame - self.low) / (self.high - self.low)
        return np.clip(np.trunc(unit * np.float32(self.levels)), 0, self.levels - 1).astype(np.int64)

    def encode(self, frame: np.ndarray) -> np.ndarray:
        bound = self.level_hypervectors[self.quantise(frame)] * self.position_hypervectors
        return bound.sum(axis=0) >= 0
