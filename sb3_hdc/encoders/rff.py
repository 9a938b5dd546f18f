"""Random Fourier features of a flat ``Box`` observation: :class:`RFFEncoder`."""

import math
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.encoders.base import DEFAULT_DIM, FrameArray, HDEncoder, _check_finite, _input_scale
from sb3_hdc.encoders.rff_numpy import NumpyRFFEncoder
from sb3_hdc.hypervectors import bipolarize


class RFFEncoder(HDEncoder):
    """
    Random Fourier features for a flat ``Box`` observation: ``H = sign(cos(bandwidth * (x * s) W + b))``.

    ``W`` is Gaussian, ``b ~ U[0, 2 pi)``, ``s`` scales bounded features by the inverse of their
    half-range (unbounded features are left as they are). ``history`` is 1: the whole
    observation is one frame. Values outside the space's bounds are encoded as they are (the
    kernel extends beyond the bounds; classic-control spaces bound some features loosely).

    :param n_features: size of the flattened observation (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param bandwidth: inverse kernel length scale (in scaled units; finite and > 0)
    :param input_scale: per-feature scale ``s``, ``(n_features,)`` finite values (default 1)
    """

    twin = NumpyRFFEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(-1.0, 1.0, (5,), np.float32)

    def __init__(
        self,
        n_features: int,
        dim: int = DEFAULT_DIM,
        bandwidth: float = 1.0,
        input_scale: np.ndarray | None = None,
    ) -> None:
        check_int("n_features", n_features, 1)
        super().__init__(dim, 1, (n_features,))
        check_real("bandwidth", bandwidth, 0, low_open=True)
        self.n_features = int(n_features)
        self.bandwidth = float(bandwidth)
        scale = th.ones(n_features) if input_scale is None else th.as_tensor(input_scale, dtype=th.float32)
        if scale.numel() != n_features or not bool(th.isfinite(scale).all()):
            raise ValueError(
                f"input_scale must hold n_features={n_features} finite values, got {scale.numel()} values "
                f"{'with NaN or inf' if not bool(th.isfinite(scale).all()) else ''}".rstrip()
            )
        self.register_buffer("input_scale", scale.reshape(n_features))
        self.register_buffer("projection_matrix", th.randn(n_features, dim))
        self.register_buffer("phase", th.rand(dim) * 2 * math.pi)

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "RFFEncoder":
        """A Box, flattened; ``input_scale`` defaults to the inverse half-width of finite bounds."""
        cls._unused(kappa=kappa, history=history)
        if not isinstance(observation_space, spaces.Box):
            raise ValueError(f"{cls.__name__} needs a Box observation space, got {observation_space}")
        low, high = observation_space.low.reshape(-1), observation_space.high.reshape(-1)
        kwargs.setdefault("input_scale", _input_scale(low, high))
        return cls(int(np.prod(observation_space.shape)), dim=dim, **kwargs)

    def frames(self, obs: FrameArray) -> FrameArray:
        return obs.reshape(obs.shape[0], 1, self.n_features)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        frames = frames.float()
        _check_finite(frames, "Observation")
        return bipolarize(th.cos(self.bandwidth * (frames * self.input_scale) @ self.projection_matrix + self.phase))
