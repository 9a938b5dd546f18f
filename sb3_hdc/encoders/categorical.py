"""Categorical observations: :class:`DiscreteEncoder` (``Discrete``) and :class:`MultiDiscreteEncoder`."""

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_hdc.checks import check_int
from sb3_hdc.encoders.base import DEFAULT_DIM, HDEncoder
from sb3_hdc.encoders.categorical_numpy import NumpyDiscreteEncoder, NumpyMultiDiscreteEncoder
from sb3_hdc.hypervectors import bipolarize, random_bipolar


class DiscreteEncoder(HDEncoder):
    """
    ``Discrete(n)`` observations: one random bipolar hypervector per value (a codebook).

    An observation must be one of the space's values, ``start..start + n - 1``: a value out of
    range, or a float that is not a whole number (``2.7``), is refused with a ``ValueError``
    (whole floats, ``2.0``, are taken as the integer).

    :param n_values: number of observation values ``n`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param start: the space's ``start`` (lowest value, an integer)
    """

    twin = NumpyDiscreteEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Discrete(7, start=-2)

    def __init__(self, n_values: int, dim: int = DEFAULT_DIM, start: int = 0) -> None:
        check_int("n_values", n_values, 1)
        check_int("start", start)
        super().__init__(dim, 1, ())
        self.n_values = int(n_values)
        self.start = int(start)
        self.register_buffer("codebook", random_bipolar(n_values, dim))

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "DiscreteEncoder":
        """A ``Discrete`` space: one codebook row per value."""
        cls._unused(kappa=kappa, history=history)
        if not isinstance(observation_space, spaces.Discrete):
            raise ValueError(f"{cls.__name__} needs a Discrete observation space, got {observation_space}")
        return cls(int(observation_space.n), dim=dim, start=int(observation_space.start), **kwargs)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        values = frames.reshape(-1)
        if values.is_floating_point():
            whole = th.isfinite(values) & (values == values.round())
            if not bool(whole.all()):
                bad = values[~whole][0].item()
                raise ValueError(
                    f"Discrete observation {bad:g} is not an integer: accepted {self.start}..{self.start + self.n_values - 1}"
                )
        index = values.long() - self.start
        if index.numel() and (int(index.min()) < 0 or int(index.max()) >= self.n_values):
            raise ValueError(
                f"Discrete observation out of range: accepted {self.start}..{self.start + self.n_values - 1}, "
                f"got values in [{int(index.min()) + self.start}, {int(index.max()) + self.start}]"
            )
        return self.codebook[index]


class MultiDiscreteEncoder(HDEncoder):
    """
    ``MultiDiscrete(nvec, start)`` observations, categorical features (the "discrete" sensor
    encoding of the older HDC robot work): feature ``i`` with value ``v`` is the binding
    ``V_(v - start_i) * P_i`` of a value hypervector from a codebook shared by all features and a
    position hypervector of the feature, and the observation bundles them over the features,
    ``H = sign(sum_i V_(x_i - start_i) * P_i)`` (ties to +1). Equal observations give equal
    hypervectors; observations that differ in a few features stay similar (the fewer, the more),
    and unrelated ones are nearly orthogonal.

    Each value must be an integer in its feature's ``start_i..start_i + nvec_i - 1``; anything else
    (2.7, NaN, out of range) is refused with a ``ValueError`` naming the feature.

    :param nvec: number of values of each feature (integers >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param start: lowest value of each feature (default 0)
    """

    twin = NumpyMultiDiscreteEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.MultiDiscrete([3, 4, 2])

    def __init__(self, nvec: Any, dim: int = DEFAULT_DIM, start: Any = None) -> None:
        nvec_arr = np.asarray(nvec)
        if nvec_arr.ndim != 1 or nvec_arr.size == 0 or not np.issubdtype(nvec_arr.dtype, np.integer) or (nvec_arr < 1).any():
            raise ValueError(f"nvec must be a non-empty 1-D sequence of integers >= 1, got {nvec!r}")
        start_arr = np.zeros_like(nvec_arr) if start is None else np.asarray(start)
        if start_arr.shape != nvec_arr.shape or not np.issubdtype(start_arr.dtype, np.integer):
            raise ValueError(f"start must be {len(nvec_arr)} integers, one per feature, got {start!r}")
        super().__init__(dim, 1, (len(nvec_arr),))
        self.register_buffer("nvec", th.as_tensor(nvec_arr, dtype=th.long))
        self.register_buffer("start", th.as_tensor(start_arr, dtype=th.long))
        self.register_buffer("values", random_bipolar(int(nvec_arr.max()), dim))  # V: one per value, shared
        self.register_buffer("positions", random_bipolar(len(nvec_arr), dim))  # P: one per feature

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "MultiDiscreteEncoder":
        """A 1-D ``MultiDiscrete`` space: its ``nvec`` and ``start``."""
        cls._unused(kappa=kappa, history=history)
        if not isinstance(observation_space, spaces.MultiDiscrete) or observation_space.nvec.ndim != 1:
            raise ValueError(f"{cls.__name__} needs a 1-D MultiDiscrete observation space, got {observation_space}")
        return cls(observation_space.nvec, dim=dim, start=observation_space.start, **kwargs)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        values = frames.reshape(-1, len(self.nvec))
        if values.is_floating_point():
            whole = th.isfinite(values) & (values == values.round())
            if not bool(whole.all()):
                feature = int(th.nonzero(~whole)[0, 1])
                raise ValueError(
                    f"MultiDiscrete observation: feature {feature} is {values[~whole][0].item():g}, not an integer"
                )
        index = values.long() - self.start
        outside = (index < 0) | (index >= self.nvec)
        if bool(outside.any()):
            feature = int(th.nonzero(outside)[0, 1])
            low, high = int(self.start[feature]), int(self.start[feature] + self.nvec[feature] - 1)
            raise ValueError(
                f"MultiDiscrete observation: feature {feature} is {int(index[outside][0] + self.start[feature])}, "
                f"outside its values {low}..{high}"
            )
        # sum_i V_(x_i) * P_i, one feature at a time: no (N, n, D) intermediate (exact: integer-valued sums)
        total = self.values[index[:, 0]] * self.positions[0]
        for feature in range(1, index.shape[1]):
            total.addcmul_(self.values[index[:, feature]], self.positions[feature])
        return bipolarize(total)

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, nvec={self.nvec.tolist()}"
