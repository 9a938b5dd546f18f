"""
The base of the torch encoders: frames, temporal bundling with permutation (paper IV-A), streaming
(:class:`TemporalWindow`), and the scan encoders' shared range checks (:class:`ScanEncoder`).
"""

import math
import warnings
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from torch import nn

from sb3_hdc.checks import check_dim, check_int, check_real
from sb3_hdc.hypervectors import permute
from sb3_hdc.tensors import to_numpy

#: the hypervector dimension ``D`` every encoder and :class:`~sb3_hdc.HDCPolicy` default to (the paper's example is
#: 10,000; ``benchmarks/dim_sweep.py`` measures the choice)
DEFAULT_DIM = 4_096

FrameArray = TypeVar("FrameArray", th.Tensor, np.ndarray)


def _check_finite(x: th.Tensor, what: str) -> None:
    if x.is_floating_point() and not bool(th.isfinite(x).all()):
        bad = (~th.isfinite(x)).nonzero()[0].tolist()
        raise ValueError(
            f"{what} contains NaN or inf (first at index {bad}). HDC encoders need finite values: "
            "replace LiDAR no-returns by the maximum range before encoding."
        )


#: observations bundled at a time by encode_sequence: a few MB of hypervectors, so that a chunk stays in cache
BUNDLE_CHUNK = 256


class HDEncoder(nn.Module):
    """
    Base class of the hypervector encoders.

    :param dim: hypervector dimension ``D`` (a positive multiple of 8, so frames can be stored bit-packed)
    :param history: number of frames ``L`` bundled into one encoding (an integer >= 1)
    :param frame_shape: shape of one frame (one row of the observation)
    """

    #: the numpy twin (:class:`sb3_hdc.encoders.twin.NumpyEncoder`): the runtime's form and the file schema
    twin: ClassVar[Any] = None

    @classmethod
    def example_space(cls) -> spaces.Space:
        """A small observation space this encoder takes: the registry's agreement tests build it on this."""
        raise NotImplementedError(f"{cls.__name__} must implement example_space()")

    @property
    def kind(self) -> str:
        """The registry's name of this encoder (what ``make_encoder`` takes and files record)."""
        if self.twin is None:
            raise ValueError(f"{type(self).__name__} has no numpy twin, so no registered kind")
        return self.twin.kind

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
        dim: int = DEFAULT_DIM,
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
            shifted[1:] = to_numpy((frames[1:, 1:] == frames[:-1, :-1]).reshape(n - 1, -1).all(dim=1))
        # A run starts at each observation that is not the previous one shifted: its L frames, oldest first, are
        # the run's first rows of distinct frames, and each later observation of the run adds its newest frame.
        # The rows are then in time order, and frame l of observation i is row newest_row[i] - l.
        new = np.where(shifted, 1, history)
        first = np.concatenate([[0], np.cumsum(new)[:-1]])  # observation i's first new row
        run_start = np.maximum.accumulate(np.where(shifted, 0, np.arange(n)))
        obs_of_row = np.repeat(np.arange(n), new)
        rows = np.arange(len(obs_of_row))
        lag_of_row = np.where(shifted[obs_of_row], 0, history - 1 - (rows - first[obs_of_row]))
        newest_row = th.as_tensor(first[run_start] + history - 1 + (np.arange(n) - run_start), device=device)
        distinct = frames[th.as_tensor(obs_of_row), th.as_tensor(lag_of_row)]
        # the frame hypervectors are bipolar, and a bundle of L <= 127 of them fits int8: a quarter of float32's
        # memory traffic for the gathers below, and exact
        counts = th.int8 if history <= th.iinfo(th.int8).max else th.float32
        frame_hvs = th.empty(len(distinct), self.dim, dtype=counts, device=device)
        for i in range(0, len(distinct), batch_size):
            frame_hvs[i : i + batch_size] = self.encode_frames(distinct[i : i + batch_size].to(device))
        # temporal_sum's bundle, sum_l rho^l(H_l) in the same order, one lag at a time over a few hundred
        # observations (so that the work stays in cache): integer sums, so the same bits as temporal_sum
        sums = th.empty(n, self.dim, dtype=th.float32, device=device)
        for chunk in range(0, n, BUNDLE_CHUNK):
            newest = newest_row[chunk : chunk + BUNDLE_CHUNK]
            total = frame_hvs.index_select(0, newest)
            for lag in range(1, history):
                lagged = frame_hvs.index_select(0, newest - lag)
                total[:, lag:] += lagged[:, :-lag]  # rho^lag: component d takes component d - lag
                total[:, :lag] += lagged[:, -lag:]
            sums[chunk : chunk + BUNDLE_CHUNK] = total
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
