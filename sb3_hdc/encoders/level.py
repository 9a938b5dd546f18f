"""The older HDC robot work's encoding (the paper's baseline, [13]): :class:`LevelEncoder`."""

import math
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_hdc.checks import check_int
from sb3_hdc.encoders.base import DEFAULT_DIM, FrameArray, HDEncoder, _box_rows, _check_finite
from sb3_hdc.encoders.level_numpy import NumpyLevelEncoder
from sb3_hdc.hypervectors import bipolarize, random_bipolar


class LevelEncoder(HDEncoder):
    """
    The baseline encoding of the older HDC robot work (paper IV-A, [13]):
    ``H = sign(sum_i V_(q(f_i)) * B_i)``, with ``q`` quantising each feature into ``levels`` bins
    over ``[low, high]``, ``V`` an independent random hypervector per level and ``B_i`` a random
    hypervector per feature position. Features are treated as independent.

    Frames are the rows of a ``(rows, F)`` observation (newest ``history`` of them) or the whole
    flat observation.

    :param n_features: features per frame ``F`` (an integer >= 1)
    :param low: lowest value (per feature or scalar, finite); lower values go to the first level
    :param high: highest value (finite, > low); higher values go to the last level
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param levels: number of quantisation levels (an integer >= 2)
    :param history: frames bundled per observation (an integer >= 1)
    """

    twin = NumpyLevelEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(-1.0, 1.0, (2, 6), np.float32)

    def __init__(
        self,
        n_features: int,
        low: float | np.ndarray,
        high: float | np.ndarray,
        dim: int = DEFAULT_DIM,
        levels: int = 16,
        history: int = 1,
    ) -> None:
        check_int("n_features", n_features, 1)
        super().__init__(dim, history, (n_features,))
        low_arr = np.broadcast_to(np.asarray(low, dtype=np.float32), (n_features,))
        high_arr = np.broadcast_to(np.asarray(high, dtype=np.float32), (n_features,))
        fits = np.isfinite(low_arr) & np.isfinite(high_arr) & (high_arr > low_arr)
        if not fits.all():
            bad = int(np.flatnonzero(~fits)[0])
            raise ValueError(
                f"LevelEncoder needs finite bounds with high > low for every feature; {int((~fits).sum())} feature(s) "
                f"have none (first: feature {bad}, low={low_arr[bad]}, high={high_arr[bad]})"
            )
        check_int("levels", levels, 2)
        self.n_features = int(n_features)
        self.levels = int(levels)
        self.register_buffer("low", th.as_tensor(low_arr.copy()))
        self.register_buffer("high", th.as_tensor(high_arr.copy()))
        self.register_buffer("level_hypervectors", random_bipolar(levels, dim))
        self.register_buffer("position_hypervectors", random_bipolar(n_features, dim))

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "LevelEncoder":
        """A Box ``(L, F)`` or ``(F,)``; ``low`` and ``high`` default to the bounds of its first row."""
        cls._unused(kappa=kappa)
        rows, n_features, history = _box_rows(observation_space, cls.__name__, history)
        kwargs.setdefault("low", observation_space.low.reshape(rows, n_features)[0])  # type: ignore[attr-defined]
        kwargs.setdefault("high", observation_space.high.reshape(rows, n_features)[0])  # type: ignore[attr-defined]
        return cls(n_features, dim=dim, history=history, **kwargs)

    def frames(self, obs: FrameArray) -> FrameArray:
        if obs.ndim == 3 and obs.shape[-1] == self.n_features and obs.shape[1] >= self.history:
            return obs[:, : self.history]
        if self.history == 1 and math.prod(obs.shape[1:]) == self.n_features:
            return obs.reshape(obs.shape[0], 1, self.n_features)
        raise ValueError(
            f"LevelEncoder expects (B, {self.n_features}) or (B, rows>={self.history}, {self.n_features}), "
            f"got {tuple(obs.shape)}"
        )

    def quantise(self, frames: th.Tensor) -> th.Tensor:
        """Level index in ``[0, levels)`` of every feature."""
        unit = (frames - self.low) / (self.high - self.low)
        return (unit * self.levels).long().clamp_(0, self.levels - 1)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        frames = frames.float()
        _check_finite(frames, "Observation")
        levels = self.quantise(frames)
        # sum_i V[q_i] * B_i = sum_v V_v * (sum of the B_i at level v): one matmul per level,
        # instead of materialising the (N, F, D) bound vectors
        out = frames.new_zeros(len(frames), self.dim)
        for level in range(self.levels):
            at_level = (levels == level).float()
            out += (at_level @ self.position_hypervectors) * self.level_hypervectors[level]
        out = bipolarize(out)
        return out
