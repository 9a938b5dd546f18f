"""The paper's circular encoding of LiDAR scans (section IV-A): :class:`CircularEncoder`."""

import math
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from torch import nn

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.encoders.base import DEFAULT_DIM, ScanEncoder
from sb3_hdc.encoders.circular_numpy import NumpyCircularEncoder
from sb3_hdc.encoders.layout import n_pivots, pivot_cuts
from sb3_hdc.hypervectors import bipolarize, random_bipolar

#: the circular encoding's pivot structures (:class:`CircularEncoder`'s ``pivot_structure``), and the default
PIVOT_STRUCTURES = ("dense", "permuted")
DEFAULT_PIVOT_STRUCTURE = "permuted"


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
    half the time). It is the default (``benchmarks/dim_sweep.py``: level with dense pivots in imitation and RL on tuning
    seeds); ``"dense"`` draws every pivot independently, as the paper does.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a positive multiple of 8)
    :param kappa: beams per pivot segment (an integer in ``[1, n_features]``)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: multiplies the projection (inverse kernel length scale, in units of ``max_range``;
        finite and > 0). The default 0.2 was chosen on imitation of the tracking task: at 1.0 the
        encodings of nearby scans are already nearly orthogonal and the learners memorise instead of generalising.
    :param max_range: range that maps to 1 before projecting (finite and > 0); scans are clipped to ``[0, max_range]``
    :param pivot_structure: ``"permuted"`` (default: one Gaussian block shared by the component intervals through
        signed permutations, see above) or ``"dense"`` (independent Gaussian pivots, the paper's)
    """

    twin = NumpyCircularEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(0.0, 12.0, (3, 72), np.float32)

    def __init__(
        self,
        n_features: int,
        dim: int = DEFAULT_DIM,
        kappa: int = 10,
        history: int = 1,
        bandwidth: float = 0.2,
        max_range: float = 1.0,
        pivot_structure: str = DEFAULT_PIVOT_STRUCTURE,
    ) -> None:
        super().__init__(n_features, dim, history, max_range)
        check_int("kappa", kappa, 1, n_features, accepted=f"an integer in [1, n_features={n_features}]")
        check_real("bandwidth", bandwidth, 0, low_open=True)
        self.kappa = int(kappa)
        self.n_pivots = n_pivots(n_features, kappa)
        self.bandwidth = float(bandwidth)
        if pivot_structure not in PIVOT_STRUCTURES:
            raise ValueError(f"pivot_structure must be 'dense' or 'permuted', got {pivot_structure!r}")
        self.pivot_structure = pivot_structure
        # Component d of beam j*kappa + lambda comes from pivot j iff d < cuts[lambda], so the
        # components fall into kappa intervals [cuts[k+1], cuts[k]) with one weight per pivot each.
        self._cuts = pivot_cuts(kappa, dim)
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
        dim: int = DEFAULT_DIM,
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
