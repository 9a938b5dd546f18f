"""
Hypervector encoders: observation -> encoded hypervector ``E``.

Every encoder splits an observation into ``history`` *frames* (newest first), maps each frame to
a bipolar hypervector ``H`` (:meth:`HDEncoder.encode_frames`) and bundles the frames with
permutation (paper IV-A, last paragraph)::

    E_t = H^t + rho^1(H^(t-1)) + ... + rho^(L-1)(H^(t-L+1)),     rho = cyclic shift by one

``E`` is returned scaled by ``1 / sqrt(L * D)`` so that ``<E, E>`` is about 1 whatever ``D`` and
``L``: the learning rates of HDCQ and HDCImitation then do not depend on the dimension.

Encoders:

- :class:`CircularEncoder`: the paper's circular encoding of LiDAR scans (IV-A).
- :class:`NearestReturnEncoder`: LiDAR scans by the range and bearing of their nearest return
  (ours, for tasks that hinge on one object, such as following a person).
- :class:`NearestAndCircularEncoder`: both of the above side by side (ours: the nearest object plus
  the walls, for avoiding one obstacle in a walled room).
- :class:`CorridorEncoder`: LiDAR scans by the free corridor length in each move direction (ours, for
  navigating maps the learner never saw). It and :class:`NearestReturnEncoder` share
  :class:`ScanFeatureEncoder`: a few numbers per scan, as random Fourier features.
- :class:`RFFEncoder`: random Fourier features for any flat ``Box`` observation.
- :class:`DiscreteEncoder`: one random hypervector per value of a ``Discrete`` observation.
- :class:`LevelEncoder`: the encoding of the older HDC robot work the paper compares against
  (random value hypervector per quantised level, bound to a random position hypervector,
  bundled over features).

The frame hypervectors are what the HDC replay buffers store (bit-packed), and the buffers
rebuild ``E`` from them (:func:`sb3_hdc.hypervectors.twice_positive_counts`). :class:`TemporalWindow`
updates ``E`` incrementally when one new scan arrives (the robot's inference path).
"""

import math
import re
import warnings
from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space
from torch import nn

from sb3_hdc.checks import check_dim, check_int, check_real
from sb3_hdc.hypervectors import bipolarize, permute, random_bipolar
from sb3_hdc.serialization import register_safe_class

FrameArray = TypeVar("FrameArray", th.Tensor, np.ndarray)


def _check_finite(x: th.Tensor, what: str) -> None:
    if x.is_floating_point() and not bool(th.isfinite(x).all()):
        bad = (~th.isfinite(x)).nonzero()[0].tolist()
        raise ValueError(
            f"{what} contains NaN or inf (first at index {bad}). HDC encoders need finite values: "
            "replace LiDAR no-returns by the maximum range before encoding."
        )


class HDEncoder(nn.Module):
    """
    Base class of the hypervector encoders.

    :param dim: hypervector dimension ``D`` (a positive multiple of 8, so frames can be stored bit-packed)
    :param history: number of frames ``L`` bundled into one encoding (an integer >= 1)
    :param frame_shape: shape of one frame (one row of the observation)
    """

    def __init__(self, dim: int, history: int, frame_shape: tuple[int, ...]) -> None:
        super().__init__()
        check_dim(dim)
        check_int("history (L)", history, 1)
        self.dim = int(dim)
        self.history = int(history)
        self.frame_shape = tuple(frame_shape)

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = 10_000,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "HDEncoder":
        """
        Build the encoder for an observation space, as SB3's feature extractors take
        ``observation_space`` first: the space gives the sizes (features, rows, values, bounds)
        and the keyword arguments the rest. :func:`make_encoder` and ``HDCPolicy`` build every
        encoder, built-in or a user's subclass, through this.

        :param observation_space: the env's observation space
        :param dim: hypervector dimension ``D``
        :param kappa: beams per pivot (the circular encoder's; others refuse a value)
        :param history: frames ``L`` to bundle (default: all rows of the observation, where the encoder stacks)
        :param kwargs: the encoder's own arguments (e.g. ``bandwidth``)
        """
        raise NotImplementedError(
            f"{cls.__name__} must implement from_space(observation_space, dim, kappa, history, **kwargs)"
        )

    @classmethod
    def _unused(cls, **values: Any) -> None:
        """Refuse ``from_space`` arguments this encoder has no use for (given, i.e. not None)."""
        for name, value in values.items():
            if value is not None:
                raise ValueError(f"{name}={value} is not used by {cls.__name__}")

    @property
    def scale(self) -> float:
        """Factor applied to the bundled encoding so that ``<E, E>`` is about 1."""
        return 1.0 / math.sqrt(self.history * self.dim)

    def frames(self, obs: FrameArray) -> FrameArray:
        """
        Split a batch of observations into frames, newest first (a view: only reshaping and
        slicing, so it takes a numpy array as well as a tensor and returns the same kind).

        :param obs: batch of observations ``(B, *obs_shape)``
        :return: ``(B, L, *frame_shape)``
        """
        return obs.reshape(obs.shape[0], 1, *self.frame_shape)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        """
        Encode frames into bipolar hypervectors ``H``.

        :param frames: ``(N, *frame_shape)``
        :return: float32 tensor of +1/-1, ``(N, D)``
        """
        raise NotImplementedError

    @staticmethod
    def temporal_sum(frame_hvs: th.Tensor) -> th.Tensor:
        """
        Temporal bundling with permutation, unscaled: ``sum_l rho^l(H_l)`` (integer-valued).

        :param frame_hvs: ``(B, L, D)`` frame hypervectors, newest first
        :return: ``(B, D)``
        """
        total = frame_hvs[:, 0].clone()
        for lag in range(1, frame_hvs.shape[1]):
            total += permute(frame_hvs[:, lag], lag)
        return total

    def bundle(self, frame_hvs: th.Tensor) -> th.Tensor:
        """
        The encoding ``E``: :meth:`temporal_sum` scaled by :attr:`scale`.

        :param frame_hvs: ``(B, L, D)`` frame hypervectors, newest first
        :return: ``(B, D)`` encodings
        """
        return self.temporal_sum(frame_hvs) * self.scale

    def slide(self, temporal_sum: th.Tensor, newest: th.Tensor, oldest: th.Tensor) -> th.Tensor:
        """
        Streaming update of a bundle when a new frame arrives and the oldest leaves the window::

            E_(t+1) = H_(t+1) + rho(E_t) - rho^L(H_(t-L+1))

        It works on unscaled (integer-valued) sums, so that a long stream accumulates no rounding.

        :param temporal_sum: unscaled ``E_t`` (:meth:`temporal_sum`), ``(B, D)``
        :param newest: frame hypervectors ``H_(t+1)``, ``(B, D)``
        :param oldest: frame hypervectors ``H_(t-L+1)`` (the oldest frame of ``E_t``), ``(B, D)``
        :return: unscaled ``E_(t+1)``
        """
        return newest + permute(temporal_sum, 1) - permute(oldest, self.history)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """
        Encode a batch of observations.

        :param obs: ``(B, *obs_shape)``
        :return: ``(B, D)`` encodings ``E``
        """
        frames = self.frames(obs)
        batch = frames.shape[0]
        if batch == 0:  # an empty batch: no encodings (and nothing to check)
            return th.zeros(0, self.dim, device=self._device)
        frame_hvs = self.encode_frames(frames.reshape(batch * self.history, *self.frame_shape))
        return self.bundle(frame_hvs.reshape(batch, self.history, self.dim))

    @th.no_grad()
    def encode_sequence(self, observations: np.ndarray | th.Tensor, batch_size: int = 4096) -> th.Tensor:
        """
        Encodings of a time-ordered sequence of observations (e.g. a demonstration dataset), encoding
        each distinct frame once: where an observation is the previous one shifted by one new scan
        (the usual case within an episode), only its newest scan is encoded. The same encodings as
        :meth:`forward` (to float rounding of the batched products), which takes a batch of
        unrelated observations.

        :param observations: ``(N, *obs_shape)``, in time order (``N = 0``, or ``[]``, gives ``(0, D)``)
        :param batch_size: frames encoded at a time (an integer >= 1)
        :return: ``(N, D)``
        """
        check_int("batch_size", batch_size, 1)
        device = self._device
        array = np.asarray(observations)
        if array.size == 0 and array.ndim == 1:  # [] (no observations, so no shape to check)
            return th.zeros(0, self.dim, device=device)
        frames = self.frames(th.as_tensor(array))  # (N, L, *frame_shape), on the CPU
        n, history = frames.shape[:2]
        if n == 0:
            return th.zeros(0, self.dim, device=device)
        shifted = np.zeros(n, dtype=bool)
        if history > 1 and n > 1:
            shifted[1:] = (frames[1:, 1:] == frames[:-1, :-1]).reshape(n - 1, -1).all(dim=1).numpy()
        # Observation i adds its newest frame to the list of distinct frames when it is the previous
        # one shifted (1 new row), else all its frames (L new rows), at rows [first[i], first[i] + new[i]).
        new = np.where(shifted, 1, history)
        first = np.concatenate([[0], np.cumsum(new)[:-1]])
        obs_of_row = np.repeat(np.arange(n), new)
        lag_of_row = np.arange(len(obs_of_row)) - first[obs_of_row]
        distinct = frames[th.as_tensor(obs_of_row), th.as_tensor(lag_of_row)]
        # frame l of observation i: the newest frame of observation i - l while inside i's shifted run
        # (which starts at observation start[i], p[i] = i - start[i] steps in), else frame l - p[i] of the start
        start = np.maximum.accumulate(np.where(shifted, 0, np.arange(n)))
        p = np.arange(n) - start
        lags = np.arange(history)
        inside = lags[None, :] <= p[:, None]
        index = np.where(
            inside,
            first[np.maximum(np.arange(n)[:, None] - lags[None, :], 0)],
            first[start][:, None] + lags[None, :] - p[:, None],
        )
        frame_hvs = th.cat(
            [self.encode_frames(distinct[i : i + batch_size].to(device)) for i in range(0, len(distinct), batch_size)]
        )
        # Bundle: a shifted observation slides the previous sum (one frame in, one out: O(D), exact in
        # integers), any other is summed from its L frames.
        sums = frame_hvs.new_empty(n, self.dim)
        index_t = th.as_tensor(index, device=device)
        for i in range(n):
            if shifted[i]:
                oldest = frame_hvs[index_t[i - 1, -1]]
                sums[i] = self.slide(sums[i - 1 : i], frame_hvs[index_t[i, :1]], oldest[None])[0]
            else:
                sums[i] = self.temporal_sum(frame_hvs[index_t[i]][None])[0]
        return sums.mul_(self.scale)

    @property
    def _device(self) -> th.device:
        """The device of the encoder's bases (its first buffer or parameter; the CPU if it has none)."""
        tensor = next(iter(self.buffers()), None)
        tensor = next(iter(self.parameters()), None) if tensor is None else tensor
        return th.device("cpu") if tensor is None else tensor.device

    def stream(self) -> "TemporalWindow":
        """A :class:`TemporalWindow` for encoding one new frame at a time."""
        return TemporalWindow(self)

    def extra_repr(self) -> str:
        return f"dim={self.dim}, history={self.history}, frame_shape={self.frame_shape}"


def _input_scale(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Per-feature scale 1/half-range for bounded features, 1 for unbounded ones."""
    half_range = (high.astype(np.float64) - low.astype(np.float64)) / 2.0
    finite = np.isfinite(half_range) & (half_range > 0)
    return np.where(finite, 1.0 / np.where(finite, half_range, 1.0), 1.0).astype(np.float32)


def _box_rows(observation_space: spaces.Space, encoder: str, history: int | None) -> tuple[int, int, int]:
    """``(rows, features, L)`` of a 1-D ``(F,)`` or 2-D ``(L, F)`` Box, with ``L`` checked against the rows."""
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) not in (1, 2):
        raise ValueError(f"{encoder} needs a Box observation space of shape (F,) or (L, F), got {observation_space}")
    shape = observation_space.shape
    rows, n_features = (1, shape[0]) if len(shape) == 1 else shape
    history = rows if history is None else history
    if not 1 <= history <= rows:
        raise ValueError(f"history must be in [1, {rows}] for observations of shape {shape}, got {history}")
    return rows, n_features, history


class ScanEncoder(HDEncoder):
    """
    Base of the encoders of LiDAR scan stacks, ``(L, F)`` Box observations (newest scan first) or
    single ``(F,)`` scans: their frames, the ``max_range`` default and the range checks, in one place.

    Ranges outside ``[0, max_range]`` are clipped to it, with a ``UserWarning`` the first time
    (once per encoder): a range above ``max_range`` is encoded as ``max_range``, as the robot's
    runtime controller (:mod:`sb3_hdc.deploy.controller`) does (a sensor reports nothing farther),
    and a negative range as 0 (noise on a near return; the controller refuses negative ranges
    instead). A value far out, such as ``1e30`` or ``-1``, usually means a wrong unit or a
    no-return code: the warning says so. NaN and inf are refused with a ``ValueError`` (replace
    no-returns by ``max_range``).

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    """

    def __init__(self, n_features: int, dim: int, history: int, max_range: float) -> None:
        check_int("n_features", n_features, 1)
        super().__init__(dim, history, (n_features,))
        check_real("max_range", max_range, 0, low_open=True)
        self.n_features = int(n_features)
        self.max_range = float(max_range)
        self._warned_clip = False  # ranges outside [0, max_range]: warned once

    @staticmethod
    def _space_arguments(observation_space: spaces.Space, name: str, history: int | None, kwargs: dict) -> tuple[int, int]:
        """``(F, L)`` of a scan space, and ``max_range`` (into ``kwargs``) defaulting to its largest finite bound."""
        _, n_features, history = _box_rows(observation_space, name, history)
        if "max_range" not in kwargs:
            high = observation_space.high  # type: ignore[attr-defined]
            finite_high = high[np.isfinite(high)]
            kwargs["max_range"] = float(finite_high.max()) if finite_high.size and finite_high.max() > 0 else 1.0
        return n_features, history

    def frames(self, obs: FrameArray) -> FrameArray:
        if obs.ndim == 2:  # (B, F): one scan per observation
            obs = obs[:, None]
        if obs.ndim != 3 or obs.shape[-1] != self.n_features or obs.shape[1] < self.history:
            raise ValueError(
                f"{type(self).__name__} expects scans of shape (B, F={self.n_features}) or stacks "
                f"(B, rows>={self.history}, F={self.n_features}), got {tuple(obs.shape)}"
            )
        return obs[:, : self.history]

    def _in_range(self, frames: th.Tensor) -> th.Tensor:
        """The scans checked (finite) and clipped to ``[0, max_range]`` (see the class docstring)."""
        _check_finite(frames, "LiDAR scan")
        if frames.numel() == 0:
            return frames
        lowest, highest = (float(x) for x in th.aminmax(frames))
        if lowest >= 0 and highest <= self.max_range:
            return frames
        if not getattr(self, "_warned_clip", False):
            self._warned_clip = True
            warnings.warn(
                f"LiDAR scan has ranges outside [0, max_range={self.max_range:g}] (min {lowest:g}, max {highest:g}); "
                "they are clipped to it (ranges above max_range are encoded as max_range, as the runtime controller "
                "does; negative ones as 0). Values far out usually mean a wrong unit or a no-return code. "
                "Warned once per encoder.",
                stacklevel=3,
            )
        return frames.clamp(0.0, self.max_range)


class CircularEncoder(ScanEncoder):
    """
    The paper's circular encoding of LiDAR scans (section IV-A).

    A scan of ``F`` beams ``f`` (beam 0 ahead, counter-clockwise) is scaled to ``x = f / max_range``
    and projected on base hypervectors ``B_i``; then ``H = sign(cos(bandwidth * sum_i x_i B_i + b))``.

    Base hypervectors come from ``C = ceil(F / kappa)`` Gaussian *pivots* ``P_j``
    (random Fourier features): beam ``i = j * kappa + lambda`` takes its first
    ``floor((1 - lambda / kappa) * D)`` components from pivot ``j`` and the rest from pivot ``j + 1``;
    the last segment interpolates to pivot 0, so beams ``0`` and ``F - 1`` are similar (the scan is
    circular). Beams ``kappa`` apart share nothing but their pivot.

    Choices the paper leaves open: the phase offset ``b ~ U[0, 2 pi)`` per component (without it
    ``cos`` is even and nearly always positive), the input scaling by ``max_range`` and
    ``bandwidth``, and the tie-break ``sign(0) = +1``.

    Ranges are checked and clipped as :class:`ScanEncoder` says.

    The projection uses the pivot structure (:meth:`projection`): per scan it costs ``C * D + F``
    instead of the ``F * D`` of the dense form (:meth:`reference_projection`).

    ``pivot_structure="permuted"`` draws the pivots with structure, so that the projection reads
    ``kappa`` times less memory: one Gaussian block ``G`` of ``C x D / kappa`` serves every
    component interval, each interval ``q`` through its own random signed permutation of the
    pivots, ``P[j, d] = s_q[j] G[pi_q[j], d - start_q]``. Every pivot column is still exactly
    ``N(0, I_C)`` and the interpolation and wrap-around are unchanged; columns of different
    intervals at the same offset are signed permutations of one Gaussian vector instead of
    independent ones. The projection is then one ``(kappa, C) @ (C, D / kappa)`` product per scan
    on a block that stays in cache (on this machine's CPU the robot's numpy decision took about
    half the time). The default ``"dense"`` draws every pivot independently, as the paper does.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param kappa: beams per pivot segment (an integer in ``[1, n_features]``)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: multiplies the projection (inverse kernel length scale, in units of ``max_range``;
        finite and > 0). The default 0.2 was chosen on imitation of the tracking task: at 1.0 the
        encodings of nearby scans are already nearly orthogonal and the learners memorise instead of generalising.
    :param max_range: range that maps to 1 before projecting (finite and > 0); scans are clipped to ``[0, max_range]``
    :param pivot_structure: ``"dense"`` (independent Gaussian pivots, the paper's) or ``"permuted"``
        (one Gaussian block shared by the component intervals through signed permutations, see above)
    """

    def __init__(
        self,
        n_features: int,
        dim: int = 10_000,
        kappa: int = 10,
        history: int = 1,
        bandwidth: float = 0.2,
        max_range: float = 1.0,
        pivot_structure: str = "dense",
    ) -> None:
        super().__init__(n_features, dim, history, max_range)
        check_int("kappa", kappa, 1, n_features, accepted=f"an integer in [1, n_features={n_features}]")
        check_real("bandwidth", bandwidth, 0, low_open=True)
        self.kappa = int(kappa)
        self.n_pivots = math.ceil(n_features / kappa)
        self.bandwidth = float(bandwidth)
        if pivot_structure not in ("dense", "permuted"):
            raise ValueError(f"pivot_structure must be 'dense' or 'permuted', got {pivot_structure!r}")
        self.pivot_structure = pivot_structure
        # Component d of beam j*kappa + lambda comes from pivot j iff d < cuts[lambda], so the
        # components fall into kappa intervals [cuts[k+1], cuts[k]) with one weight per pivot each.
        self._cuts = [((kappa - lam) * dim) // kappa for lam in range(kappa + 1)]
        self._block_cache: tuple[tuple, th.Tensor] | None = None
        lengths = [self._cuts[k] - self._cuts[k + 1] for k in range(kappa)]
        self._block_length = max(lengths)
        if pivot_structure == "dense":
            self.register_buffer("pivots", th.randn(self.n_pivots, dim))
        else:
            # block q (component order) takes pivot j's components from row pi_q[j] of G, signed by s_q[j]
            self.register_buffer("pivot_block", th.randn(self.n_pivots, self._block_length))
            self.register_buffer("pivot_signs", random_bipolar(kappa, self.n_pivots))
            self.register_buffer("pivot_permutations", th.stack([th.randperm(self.n_pivots) for _ in range(kappa)]))
            self.register_buffer("pivots", self._permuted_pivots())
        self.register_buffer("phase", th.rand(dim) * 2 * math.pi)
        # interval k sits in block kappa-1-k (blocks ordered by component), padded to _block_length
        positions = [(kappa - 1 - k) * self._block_length + i for k in reversed(range(kappa)) for i in range(lengths[k])]
        self._component_index = None if len(set(lengths)) == 1 else th.tensor(positions)

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = 10_000,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "CircularEncoder":
        """A Box ``(L, F)`` of scans (or ``(F,)``); ``max_range`` defaults to the space's largest finite bound."""
        n_features, history = cls._space_arguments(observation_space, cls.__name__, history, kwargs)
        return cls(n_features, dim=dim, kappa=10 if kappa is None else kappa, history=history, **kwargs)

    def _segment_sums(self, x: th.Tensor) -> th.Tensor:
        """``W[b, j, k]``: weight of pivot ``j`` on the components of interval ``k``."""
        n_padded = self.n_pivots * self.kappa
        x = nn.functional.pad(x, (0, n_padded - self.n_features)).reshape(x.shape[0], self.n_pivots, self.kappa)
        prefix = x.cumsum(dim=-1)  # prefix[b, j, k]: beams lambda <= k of segment j (use pivot j)
        total = prefix[..., -1:]
        # beams lambda > k of segment j-1 use pivot j as their "next" pivot (wraps: C-1 -> 0)
        return prefix + th.roll(total - prefix, shifts=1, dims=1)

    def _permuted_pivots(self) -> th.Tensor:
        """The ``(C, D)`` pivots that the permuted structure stands for (kept as a buffer, for the dense code paths)."""
        pivots = self.pivot_block.new_empty(self.n_pivots, self.dim)
        for k in range(self.kappa):
            q, lo, hi = self.kappa - 1 - k, self._cuts[k + 1], self._cuts[k]
            pivots[:, lo:hi] = self.pivot_signs[q, :, None] * self.pivot_block[self.pivot_permutations[q], : hi - lo]
        return pivots

    def _pivot_blocks(self) -> th.Tensor:
        """
        The pivots cut into the kappa component intervals, ``(kappa, C, block_length)``, contiguous
        for one batched matmul. Derived from :attr:`pivots` and rebuilt whenever they change
        (loading, ``.to(device)``).
        """
        key = (self.pivots.data_ptr(), self.pivots._version, self.pivots.device)
        if self._block_cache is None or self._block_cache[0] != key:
            blocks = self.pivots.new_zeros(self.kappa, self.n_pivots, self._block_length)
            for k in range(self.kappa):
                lo, hi = self._cuts[k + 1], self._cuts[k]
                blocks[self.kappa - 1 - k, :, : hi - lo] = self.pivots[:, lo:hi]
            self._block_cache = (key, blocks)
        return self._block_cache[1]

    def projection(self, scans: th.Tensor) -> th.Tensor:
        """
        ``sum_i x_i B_i`` through the pivots, in ``C * D + F`` operations per scan: in each of the
        ``kappa`` component intervals every pivot has one weight (a sum of beams), so the projection
        is one batched ``(B, C) @ (C, D / kappa)`` matmul per interval.

        :param scans: ``(N, F)`` ranges
        :return: ``(N, D)``
        """
        weights = self._segment_sums(scans / self.max_range)  # (N, C, kappa)
        if self.pivot_structure == "permuted":
            # sum_j W[j] s_q[j] G[pi_q[j]] = (signed W scattered to rows pi_q) @ G: one product for all blocks
            signed = weights.flip(-1).transpose(1, 2) * self.pivot_signs  # (N, kappa, C), blocks ordered by component
            permuted = th.zeros_like(signed).scatter_(2, self.pivot_permutations.expand_as(signed), signed)
            out = (permuted.reshape(-1, self.n_pivots) @ self.pivot_block).reshape(scans.shape[0], -1)
        else:
            per_block = weights.flip(-1).permute(2, 0, 1).contiguous()  # (kappa, N, C), blocks ordered by component
            out = th.bmm(per_block, self._pivot_blocks())  # (kappa, N, block_length)
            out = out.permute(1, 0, 2).reshape(scans.shape[0], -1)
        if self._component_index is not None:
            out = out.index_select(1, self._component_index.to(out.device))
        return out

    def reference_base_hypervectors(self) -> th.Tensor:
        """The ``F`` base hypervectors ``B_i`` written out densely, ``(F, D)`` (for tests and docs)."""
        bases = self.pivots.new_empty(self.n_features, self.dim)
        for i in range(self.n_features):
            j, lam = divmod(i, self.kappa)
            cut = self._cuts[lam]
            bases[i, :cut] = self.pivots[j, :cut]
            bases[i, cut:] = self.pivots[(j + 1) % self.n_pivots, cut:]
        return bases

    def reference_projection(self, scans: th.Tensor) -> th.Tensor:
        """Dense ``x @ B`` in ``F * D`` operations; :meth:`projection` must match it."""
        return (scans / self.max_range) @ self.reference_base_hypervectors()

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        frames = self._in_range(frames.float())
        return bipolarize(th.add(self.phase, self.projection(frames), alpha=self.bandwidth).cos_())

    def extra_repr(self) -> str:
        return (
            f"{super().extra_repr()}, kappa={self.kappa}, pivots={self.n_pivots}, bandwidth={self.bandwidth}, "
            f"pivot_structure={self.pivot_structure!r}"
        )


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
        dim: int = 10_000,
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

    def __init__(
        self,
        n_features: int,
        dim: int = 10_000,
        history: int = 1,
        bandwidth: float = 3.0,
        range_scale: float = 1.0,
        max_range: float = 1.0,
    ) -> None:
        super().__init__(n_features, dim, history, max_range, 3, bandwidth)
        check_real("range_scale", range_scale, 0, low_open=True)
        self.range_scale = float(range_scale)
        bearings = 2 * math.pi * th.arange(n_features, dtype=th.float64) / n_features
        self.register_buffer("bearings", th.stack([bearings.cos(), bearings.sin()], dim=1).float())  # (F, 2)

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

    def __init__(
        self,
        n_features: int,
        dim: int = 10_000,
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
        beams = 2 * math.pi * th.arange(n_features, dtype=th.float64) / n_features
        directions = 2 * math.pi * th.arange(n_directions, dtype=th.float64) / n_directions
        offset = beams[None, :] - directions[:, None]  # (K, F)
        self.register_buffer("along", offset.cos().float())
        self.register_buffer("across", offset.sin().abs().float())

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


class NearestAndCircularEncoder(ScanEncoder):
    """
    Each scan encoded twice, side by side (not in the paper): its nearest return
    (:class:`NearestReturnEncoder`) in the first ``D_n`` components and the whole scan by the
    paper's circular encoding (:class:`CircularEncoder`) in the other ``D - D_n``::

        H = [H_nearest ; H_circular],     <H, H'> = <H_nearest, H_nearest'> + <H_circular, H_circular'>

    Side by side, the two similarities add, so the action hypervectors (a linear read-out) score
    each action as a term of where the closest return is plus a term of the whole scan. That is the
    shape of AVO's expert's choice (:class:`sb3_hdc.envs.experts.AvoidExpert`: the obstacle's closest
    approach plus the room left to the walls), which neither part holds alone: the whole scan's
    similarity is dominated by the walls, and the nearest return alone does not say where the walls
    are (RESULTS.md, "Imitation").

    Ranges are checked and clipped as :class:`ScanEncoder` says.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a multiple of 8, at least 16)
    :param kappa: beams per pivot of the circular part (an integer in ``[1, F]``, default 10)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: the nearest-return part's bandwidth (finite and > 0, default 3.0, as :class:`NearestReturnEncoder`)
    :param scan_bandwidth: the circular part's bandwidth (finite and > 0, default 0.2, as :class:`CircularEncoder`)
    :param range_scale: the nearest-return part's metres per unit of range (finite and > 0, default 1.0)
    :param nearest_share: the share of ``D`` for the nearest-return part (in ``(0, 1)``, default 0.5; ``D_n`` is
        rounded to the nearest multiple of 8, halves to even, and keeps at least 8 components for each part)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    :param pivot_structure: the circular part's pivots, ``"dense"`` (default) or ``"permuted"`` (:class:`CircularEncoder`)
    """

    def __init__(
        self,
        n_features: int,
        dim: int = 10_000,
        kappa: int = 10,
        history: int = 1,
        bandwidth: float = 3.0,
        scan_bandwidth: float = 0.2,
        range_scale: float = 1.0,
        nearest_share: float = 0.5,
        max_range: float = 1.0,
        pivot_structure: str = "dense",
    ) -> None:
        super().__init__(n_features, dim, history, max_range)
        if self.dim < 16:
            raise ValueError(f"{type(self).__name__} needs dim >= 16 (8 components for each part), got {dim}")
        check_real("nearest_share", nearest_share, 0, 1, low_open=True, high_open=True)
        check_real("scan_bandwidth", scan_bandwidth, 0, low_open=True)  # by its own name, before the part checks it
        self.nearest_share = float(nearest_share)
        nearest_dim = min(max(8 * round(self.dim * self.nearest_share / 8), 8), self.dim - 8)
        self.nearest = NearestReturnEncoder(
            n_features, dim=nearest_dim, history=history, bandwidth=bandwidth, range_scale=range_scale, max_range=max_range
        )
        self.circular = CircularEncoder(
            n_features,
            dim=self.dim - nearest_dim,
            kappa=kappa,
            history=history,
            bandwidth=scan_bandwidth,
            max_range=max_range,
            pivot_structure=pivot_structure,
        )

    # the parts' settings under this class's argument names (a controller file's header reads them), read from the parts
    @property
    def nearest_dim(self) -> int:
        return self.nearest.dim

    @property
    def kappa(self) -> int:
        return self.circular.kappa

    @property
    def pivot_structure(self) -> str:
        return self.circular.pivot_structure

    @property
    def bandwidth(self) -> float:
        return self.nearest.bandwidth

    @property
    def scan_bandwidth(self) -> float:
        return self.circular.bandwidth

    @property
    def range_scale(self) -> float:
        return self.nearest.range_scale

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = 10_000,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "NearestAndCircularEncoder":
        """A Box ``(L, F)`` of scans (or ``(F,)``); ``max_range`` defaults to the space's largest finite bound."""
        n_features, history = cls._space_arguments(observation_space, cls.__name__, history, kwargs)
        if kappa is not None:
            kwargs["kappa"] = kappa
        return cls(n_features, dim=dim, history=history, **kwargs)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        frames = self._in_range(frames.float())  # clipped once, with one warning, for both parts
        return th.cat([self.nearest.encode_frames(frames), self.circular.encode_frames(frames)], dim=1)

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, nearest_dim={self.nearest.dim}"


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

    def __init__(
        self,
        n_features: int,
        dim: int = 10_000,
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
        dim: int = 10_000,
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

    def __init__(self, n_values: int, dim: int = 10_000, start: int = 0) -> None:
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
        dim: int = 10_000,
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

    def __init__(self, nvec: Any, dim: int = 10_000, start: Any = None) -> None:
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
        dim: int = 10_000,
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
        bound = self.values[index] * self.positions  # (N, n, D): V_(x_i) * P_i
        return bipolarize(bound.sum(dim=1))

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, nvec={self.nvec.tolist()}"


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

    def __init__(
        self,
        n_features: int,
        low: float | np.ndarray,
        high: float | np.ndarray,
        dim: int = 10_000,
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
        dim: int = 10_000,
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


class TemporalWindow:
    """
    Incremental temporal bundling for a stream of frames (a robot receiving one scan at a time).

    With a ring of the last ``L`` frame hypervectors, a new frame updates the bundle exactly in
    ``O(D)`` work without re-encoding old frames (:meth:`HDEncoder.slide`)::

        E_t = H_t + rho(E_(t-1)) - rho^L(H_(t-L))

    The result always equals the batched :meth:`HDEncoder.forward` of the stacked observation.

    :param encoder: the encoder whose frames are bundled
    """

    def __init__(self, encoder: HDEncoder) -> None:
        self.encoder = encoder
        self._ring: th.Tensor | None = None  # (L, D) frame hypervectors; _ring[_oldest] is the oldest
        self._oldest = 0
        self._sum: th.Tensor | None = None  # unscaled bundle, integer-valued, so streaming stays exact

    @property
    def encoder_device(self) -> th.device:
        return next(iter(self.encoder.buffers())).device

    def reset(self, observation: np.ndarray | th.Tensor) -> th.Tensor:
        """
        Start the window from a full observation (e.g. the first stacked scan of an episode).

        :param observation: one observation, ``obs_shape``
        :return: the scaled encoding ``(D,)``
        """
        obs = th.as_tensor(np.asarray(observation), device=self.encoder_device).unsqueeze(0)
        frames = self.encoder.encode_frames(self.encoder.frames(obs)[0])  # newest first
        self._sum = self.encoder.temporal_sum(frames[None])[0]
        self._ring = frames.flip(0).contiguous()  # oldest first
        self._oldest = 0
        return self._sum * self.encoder.scale

    def push(self, frame: np.ndarray | th.Tensor) -> th.Tensor:
        """
        Add the newest frame (one scan) and drop the oldest.

        :param frame: one frame, ``frame_shape``
        :return: the scaled encoding ``(D,)``
        """
        if self._ring is None or self._sum is None:
            raise RuntimeError("Call reset(observation) before push(frame)")
        frame_tensor = th.as_tensor(np.asarray(frame), device=self._ring.device)
        if frame_tensor.shape != self.encoder.frame_shape:
            raise ValueError(f"push expects one frame of shape {self.encoder.frame_shape}, got {tuple(frame_tensor.shape)}")
        new = self.encoder.encode_frames(frame_tensor[None])
        self._sum = self.encoder.slide(self._sum[None], new, self._ring[self._oldest][None])[0]
        self._ring[self._oldest] = new[0]
        self._oldest = (self._oldest + 1) % self.encoder.history
        return self._sum * self.encoder.scale


#: what ``encoder="auto"`` picks for a Box of each rank
AUTO_BY_RANK = {1: "rff", 2: "circular"}
ENCODERS: dict[str, type[HDEncoder]] = {
    "circular": CircularEncoder,
    "nearest": NearestReturnEncoder,
    "nearest+circular": NearestAndCircularEncoder,
    "corridors": CorridorEncoder,
    "rff": RFFEncoder,
    "discrete": DiscreteEncoder,
    "level": LevelEncoder,
    "multidiscrete": MultiDiscreteEncoder,
}
for _encoder_class in ENCODERS.values():
    register_safe_class(_encoder_class, f"sb3_hdc.encoders.{_encoder_class.__name__}")


def check_observation_space(space: spaces.Space) -> None:
    """
    Raise a clear error for observation spaces the HDC encoders cannot take.

    A 2-D ``Box`` of ``uint8`` (a grayscale image such as ``Box(0, 255, (64, 64), uint8)``) is
    refused too: the encoders would take its rows for a stack of LiDAR scans. So is anything
    SB3's :func:`~stable_baselines3.common.preprocessing.is_image_space` calls an image.

    :param space: an observation space
    :raises ValueError: naming the space and the supported ones
    """
    if isinstance(space, spaces.Box) and (
        (len(space.shape) == 2 and space.dtype == np.uint8) or is_image_space(space, check_channels=False)
    ):
        raise ValueError(
            f"Unsupported observation space {space}: it looks like an image (uint8 pixels), which the HDC encoders "
            "would take for a stack of LiDAR scans. HDC encoders accept: Box of shape (F,) (random Fourier "
            "features) or (L, F) of float ranges (LiDAR scan history, circular encoding), and Discrete. For a "
            "scan stack stored as uint8, cast the observations to float32 with a wrapper."
        )
    if isinstance(space, spaces.Discrete) or (isinstance(space, spaces.Box) and len(space.shape) in (1, 2)):
        return
    if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
        return
    shown = " ".join(str(space).split())  # one line, for a multi-dimensional space too
    raise ValueError(
        f"Unsupported observation space {shown}. HDC encoders accept: Box of shape (F,) (random Fourier "
        "features) or (L, F) (LiDAR scan history, circular encoding), Discrete, and 1-D MultiDiscrete (categorical "
        "features). Dict, Tuple, MultiBinary, multi-dimensional MultiDiscrete and image spaces are not supported; "
        "flatten them with a wrapper."
    )


def make_encoder(
    observation_space: spaces.Space,
    encoder: str | type[HDEncoder] = "auto",
    dim: int = 10_000,
    kappa: int | None = None,
    history: int | None = None,
    **encoder_kwargs: Any,
) -> HDEncoder:
    """
    Build the encoder for an observation space: the class's :meth:`HDEncoder.from_space`.

    ``"auto"`` picks :class:`CircularEncoder` for a 2-D ``Box`` ``(L, F)`` (a stack of LiDAR scans,
    newest first), :class:`RFFEncoder` for a 1-D ``Box``, :class:`DiscreteEncoder` for ``Discrete`` and
    :class:`MultiDiscreteEncoder` for a 1-D ``MultiDiscrete`` (categorical features).

    :param observation_space: the environment's observation space
    :param encoder: ``"auto"``, a name from :data:`ENCODERS` or an :class:`HDEncoder` subclass (a user's
        class is built the same way, through its ``from_space``)
    :param dim: hypervector dimension ``D``
    :param kappa: beams per pivot (circular encoder only; default 10)
    :param history: frames ``L`` to bundle (circular/level encoders; default all rows of the observation)
    :param encoder_kwargs: further keyword arguments of the encoder class (e.g. ``bandwidth``)
    :return: the encoder
    """
    check_observation_space(observation_space)
    if encoder == "auto":
        if isinstance(observation_space, spaces.Discrete):
            encoder = "discrete"
        elif isinstance(observation_space, spaces.MultiDiscrete):
            encoder = "multidiscrete"
        else:
            encoder = AUTO_BY_RANK[len(observation_space.shape)]
    encoder_class = ENCODERS.get(encoder) if isinstance(encoder, str) else encoder
    if not (isinstance(encoder_class, type) and issubclass(encoder_class, HDEncoder)):
        raise ValueError(
            f"Unknown encoder {encoder!r}; accepted: 'auto', {', '.join(map(repr, ENCODERS))} or an HDEncoder subclass"
        )
    try:
        return encoder_class.from_space(observation_space, dim=dim, kappa=kappa, history=history, **encoder_kwargs)
    except TypeError as error:
        unexpected = re.search(r"unexpected keyword argument '(\w+)'", str(error))
        if unexpected is None:
            raise
        raise ValueError(
            f"{encoder_class.__name__} does not take [{unexpected.group(1)!r}] in encoder_kwargs; "
            f"see help({encoder_class.__name__}) for the arguments it takes"
        ) from error
