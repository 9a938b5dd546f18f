"""
Scan encoders that reduce each scan to a few numbers and map them to random Fourier features:
:class:`NearestReturnEncoder` (the nearest return) and :class:`CorridorEncoder` (the free corridors).
"""

import math
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.encoders.base import DEFAULT_DIM, ScanEncoder
from sb3_hdc.encoders.layout import bearing_cos_sin, corridor_factors
from sb3_hdc.encoders.scan_features_numpy import NumpyCorridorEncoder, NumpyNearestReturnEncoder
from sb3_hdc.hypervectors import bipolarize


class ScanFeatureEncoder(ScanEncoder):
    """
    Base of the scan encoders that reduce each scan to a few numbers ``z`` (:meth:`scan_features`) and map
    them to random Fourier features, in one place::

        H = sign(cos(bandwidth * z W + b)),     W ~ N(0, 1)^(n_scan_features x D),  b ~ U[0, 2 pi)^D

    so that ``<H, H'> / D`` falls with ``|z - z'|`` (the signs of random Fourier features of a Gaussian kernel).

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    :param n_scan_features: the size of ``z``
    :param bandwidth: inverse kernel length scale in units of ``z`` (finite and > 0)
    """

    def __init__(
        self, n_features: int, dim: int, history: int, max_range: float, n_scan_features: int, bandwidth: float
    ) -> None:
        super().__init__(n_features, dim, history, max_range)
        check_real("bandwidth", bandwidth, 0, low_open=True)
        self.bandwidth = float(bandwidth)
        self.register_buffer("projection_matrix", th.randn(n_scan_features, dim))
        self.register_buffer("phase", th.rand(dim) * 2 * math.pi)

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "ScanFeatureEncoder":
        """A Box ``(L, F)`` of scans (or ``(F,)``); ``max_range`` defaults to the space's largest finite bound."""
        cls._unused(kappa=kappa)
        n_features, history = cls._space_arguments(observation_space, cls.__name__, history, kwargs)
        return cls(n_features, dim=dim, history=history, **kwargs)

    def scan_features(self, frames: th.Tensor) -> th.Tensor:
        """``z`` of each scan: ``(N, F)`` ranges in ``[0, max_range]`` -> ``(N, n_scan_features)``."""
        raise NotImplementedError

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        z = self.scan_features(self._in_range(frames.float()))
        return bipolarize(th.add(self.phase, z @ self.projection_matrix, alpha=self.bandwidth).cos_())

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, bandwidth={self.bandwidth}"


class NearestReturnEncoder(ScanFeatureEncoder):
    """
    LiDAR scans encoded by where their nearest return is (not in the paper; see below for why).

    For each scan, the range ``r`` of its closest return and that beam's bearing ``theta``
    (beam ``i`` at ``2 pi i / F``: beam 0 ahead, counter-clockwise) are mapped to random Fourier
    features of ``z = (r / range_scale, cos theta, sin theta)``::

        H = sign(cos(bandwidth * z W + b)),     W ~ N(0, 1)^(3 x D),  b ~ U[0, 2 pi)^D

    so that ``<H, H'> / D`` falls with ``|z - z'|`` (the signs of random Fourier features of a
    Gaussian kernel): scans whose nearest returns lie at nearby ranges and bearings get similar
    hypervectors, and bearing is circular
    (beams ``0`` and ``F - 1`` are neighbours). Frames are bundled over time with permutation, as by
    every encoder. Ties of the minimum go to the lowest beam index; a scan with no return within
    ``max_range`` reads as its beam 0 at ``max_range``.

    Why: the circular encoding is a kernel over the whole scan, so two scans are similar when most
    of their 720 ranges agree, that is when the walls and the clutter agree. Where the right action
    hinges on one small object (TRA's expert follows the closest person), the walls dominate that
    similarity and the learners fall back to the majority action, while the same scans' nearest
    return alone makes the labels predictable (``benchmarks/expert_predictability.py``, RESULTS.md
    "Can the experts be imitated from the LiDAR?"). This encoder keeps only that.

    Ranges are checked and clipped as :class:`ScanEncoder` says.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: inverse kernel length scale in units of ``z`` (finite and > 0); the default 3.0
        resolves about a third of ``range_scale`` in range and about 20 degrees in bearing. With
        ``history=3`` it imitated AVO and TRA best among bandwidths 1, 3, 8 and histories 1, 2, 3, 7 on
        tuning seeds (``python -m benchmarks.nearest_return_tuning``)
    :param range_scale: metres that count as one unit of ``z`` (finite and > 0, default 1.0)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    """

    twin = NumpyNearestReturnEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(0.0, 12.0, (3, 72), np.float32)

    def __init__(
        self,
        n_features: int,
        dim: int = DEFAULT_DIM,
        history: int = 1,
        bandwidth: float = 3.0,
        range_scale: float = 1.0,
        max_range: float = 1.0,
    ) -> None:
        super().__init__(n_features, dim, history, max_range, 3, bandwidth)
        check_real("range_scale", range_scale, 0, low_open=True)
        self.range_scale = float(range_scale)
        self.register_buffer("bearings", th.as_tensor(bearing_cos_sin(n_features)))  # (F, 2)

    def nearest_returns(self, frames: th.Tensor) -> th.Tensor:
        """
        ``z`` of each scan: ``(r / range_scale, cos theta, sin theta)`` of its closest return.

        :param frames: ``(N, F)`` ranges, in ``[0, max_range]``
        :return: ``(N, 3)``
        """
        nearest = frames.argmin(dim=1)  # the first of equal minima
        ranges = frames.gather(1, nearest[:, None]) / self.range_scale
        return th.cat([ranges, self.bearings[nearest]], dim=1)

    scan_features = nearest_returns

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, range_scale={self.range_scale}"


class CorridorEncoder(ScanFeatureEncoder):
    """
    LiDAR scans encoded by how far the robot could move in each direction (not in the paper; see below for why).

    For each of ``n_directions`` directions ``phi_k = 2 pi k / n_directions`` (robot frame, counter-clockwise
    from beam 0: with 8, the robot's 8 moves), the free corridor length ``f_k``: how far a corridor of
    half-width ``half_width`` along ``phi_k`` runs before a scan point falls inside it, capped at ``cap``.
    A return at range ``r`` and bearing ``theta`` lies ``r cos(theta - phi_k)`` along the corridor and
    ``|r sin(theta - phi_k)|`` across it. ``z = f / cap`` in ``[0, 1]^K`` is mapped to random Fourier features::

        H = sign(cos(bandwidth * z W + b)),     W ~ N(0, 1)^(K x D),  b ~ U[0, 2 pi)^D

    and frames are bundled over time with permutation, as by every encoder.

    Why: on drawn-map NAV2 a rule that moves towards a fixed bearing along the freest of these corridors
    scores 1.13, but HDC-IL with the circular encoding, a kernel over the whole scan, fits 93-97% of that
    rule's actions on the maps it trained on and 49-50% on new ones, with 12 or 48 episodes alike
    (``benchmarks/nav2_ceiling.py``): two scans of different maps are dissimilar even where the same moves
    are free. These features are what such a rule reads, so they are alike wherever the same moves are free.

    Ranges are checked and clipped as :class:`ScanEncoder` says.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: inverse kernel length scale in units of ``z`` (finite and > 0, default 1.0)
    :param n_directions: corridors per scan (an integer >= 1, default 8: the robot's moves)
    :param half_width: the corridor's half-width in metres (finite and > 0; default 0.224: the robot's
        half-diagonal, 0.174 m, plus 5 cm)
    :param cap: metres beyond which a corridor counts as free (finite and > 0, default 3.0)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    """

    twin = NumpyCorridorEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(0.0, 12.0, (2, 72), np.float32)

    def __init__(
        self,
        n_features: int,
        dim: int = DEFAULT_DIM,
        history: int = 1,
        bandwidth: float = 1.0,
        n_directions: int = 8,
        half_width: float = 0.224,
        cap: float = 3.0,
        max_range: float = 1.0,
    ) -> None:
        check_int("n_directions", n_directions, 1)
        super().__init__(n_features, dim, history, max_range, n_directions, bandwidth)
        for name, value in (("half_width", half_width), ("cap", cap)):
            check_real(name, value, 0, low_open=True)
        self.half_width, self.cap = float(half_width), float(cap)
        self.n_directions = int(n_directions)
        along, across = corridor_factors(n_features, self.n_directions)  # (K, F) each
        self.register_buffer("along", th.as_tensor(along))
        self.register_buffer("across", th.as_tensor(across))

    def free_corridors(self, frames: th.Tensor) -> th.Tensor:
        """
        ``f_k`` of each scan: the free corridor length in each direction, capped at ``cap``.

        :param frames: ``(N, F)`` ranges, in ``[0, max_range]``
        :return: ``(N, K)`` metres
        """
        along = frames[:, None, :] * self.along  # (N, K, F)
        blocking = (along > 0) & (frames[:, None, :] * self.across < self.half_width)
        return along.masked_fill(~blocking, math.inf).amin(dim=2).clamp(max=self.cap)

    def scan_features(self, frames: th.Tensor) -> th.Tensor:
        return self.free_corridors(frames) / self.cap

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, n_directions={self.n_directions}, half_width={self.half_width}, cap={self.cap}"
