"""
The encoders' shared geometry, in numpy only, written once for the torch encoders and their numpy twins.

- The circular encoding's pivot layout (paper IV-A): beam ``i = j * kappa + lambda`` takes component ``d``
  from pivot ``j`` iff ``d < cuts[lambda]``, else from pivot ``j + 1`` (wrapping to pivot 0), so the
  components fall into ``kappa`` intervals in each of which every pivot has one weight.
- The bearing of each beam (beam 0 ahead, counter-clockwise), and the corridors' along/across factors.
- How the nearest-and-circular encoder shares ``D`` between its parts.
"""

import math

import numpy as np


def n_pivots(n_features: int, kappa: int) -> int:
    """``C = ceil(F / kappa)``: the circular encoding's pivots for ``F`` beams."""
    return math.ceil(n_features / kappa)


def pivot_cuts(kappa: int, dim: int) -> list[int]:
    """``cuts[lambda] = floor((1 - lambda / kappa) * D)`` for ``lambda = 0..kappa``: where beam ``lambda`` of a
    segment switches from its pivot to the next one."""
    return [((kappa - lam) * dim) // kappa for lam in range(kappa + 1)]


def pivot_intervals(kappa: int, dim: int) -> list[tuple[int, int]]:
    """The ``kappa`` component intervals ``[lo, hi)``, in component order (block ``q`` is interval ``kappa - 1 - q``)."""
    cuts = pivot_cuts(kappa, dim)
    return [(cuts[k + 1], cuts[k]) for k in reversed(range(kappa))]


def pivot_block_length(kappa: int, dim: int) -> int:
    """The longest component interval: the width of the pivot blocks (shorter intervals are padded to it)."""
    return max(hi - lo for lo, hi in pivot_intervals(kappa, dim))


def beam_bearings(n_features: int) -> np.ndarray:
    """``theta_i = 2 pi i / F`` (float64): beam 0 ahead, counter-clockwise."""
    return 2 * math.pi * np.arange(n_features, dtype=np.float64) / n_features


def bearing_cos_sin(n_features: int) -> np.ndarray:
    """``(cos theta_i, sin theta_i)`` of every beam, ``(F, 2)`` float32."""
    bearings = beam_bearings(n_features)
    return np.stack([np.cos(bearings), np.sin(bearings)], axis=1).astype(np.float32)


def corridor_factors(n_features: int, n_directions: int) -> tuple[np.ndarray, np.ndarray]:
    """
    For corridor ``k`` along ``phi_k = 2 pi k / K`` and beam ``i``: ``cos(theta_i - phi_k)`` (how far along the
    corridor a return of range 1 lies) and ``|sin(theta_i - phi_k)|`` (how far across), ``(K, F)`` float32 each.
    """
    directions = 2 * math.pi * np.arange(n_directions, dtype=np.float64) / n_directions
    offset = beam_bearings(n_features)[None, :] - directions[:, None]
    return np.cos(offset).astype(np.float32), np.abs(np.sin(offset)).astype(np.float32)


def nearest_part_dim(dim: int, nearest_share: float) -> int:
    """The nearest-return part's ``D_n``: ``nearest_share * D`` rounded to a multiple of 8 (halves to even), at
    least 8 and leaving at least 8 for the circular part."""
    return min(max(8 * round(dim * nearest_share / 8), 8), dim - 8)
