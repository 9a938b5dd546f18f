"""
The circular encoding's single-scan decision as one compiled loop nest (numba, the extra ``fast``), for
:class:`~sb3_hdc.deploy.NumpyStreamingActor`: check and clip the scan, the pivot weights (one running sum),
the projection, ``sign(cos)``, the window update and the scores, in one call with no temporary arrays. It
computes what the numpy path computes, from the same arrays, to float rounding (tested): where numpy takes
``cos`` of every angle, the kernel reads the sign from the angle's phase, ``cos(a) >= 0`` iff
``frac(a / 2 pi + 1/4) <= 1/2``, in float64. Without numba the actor keeps the numpy path.
"""

import importlib.util
import math
from typing import Any

import numpy as np

#: the kernel's return codes for a scan it refuses (the actor raises the numpy path's error for it)
OK, NOT_FINITE, NEGATIVE = 0, 1, 2


def available() -> bool:
    """Whether numba is installed (the extra ``fast``), so that :func:`circular_decision` can be compiled; numba
    itself is imported at the first compiled decision, not with this module."""
    return importlib.util.find_spec("numba") is not None


def _circular_decision(
    scan: np.ndarray,
    max_range: float,
    kappa: int,
    circular: np.ndarray,
    weight_index: np.ndarray,
    signs: np.ndarray,
    blocks: np.ndarray,
    block_of: np.ndarray,
    starts: np.ndarray,
    lengths: np.ndarray,
    phase: np.ndarray,
    angles: np.ndarray,
    old: np.ndarray,
    new: np.ndarray,
    time: int,
    history: int,
    count: np.ndarray,
    twice: np.ndarray,
    offset_term: np.ndarray,
    scores: np.ndarray,
) -> int:
    """
    One decision: writes the new frame's bits into ``new`` (the ring's slot of ``old``, read first), updates
    ``count`` (the window's +1 counts at offset ``time``) and ``scores``; returns :data:`OK` or why the scan
    was refused (nothing is changed then).

    :param circular: ``(kappa + C * kappa,)`` float64 work array: the scan wrapped around and padded
    :param weight_index: ``(kappa * C,)`` where each block's pivot weights come from in the flat ``(C, kappa)``
        window sums (permuted pivots: already gathered to their rows of the shared block)
    :param signs: ``(kappa, C)`` the permuted structure's signs (ones for dense pivots)
    :param blocks: ``(n_blocks, C, length)`` pivots times ``bandwidth / max_range`` (one shared block when permuted)
    :param block_of: ``(kappa,)`` the block each interval reads
    :param starts: ``(kappa,)`` first component of each interval; ``lengths``: its length
    """
    n_features, n_pivots = scan.shape[0], signs.shape[1]
    for i in range(n_features):
        value = scan[i]
        if not math.isfinite(value):
            return NOT_FINITE
        if value < 0:
            return NEGATIVE
    padded = circular.shape[0]
    for i in range(n_features):
        circular[kappa + i] = min(scan[i], max_range)
    for i in range(kappa):  # the wrap-around: the last segment's beams before the first
        circular[i] = circular[padded - kappa + i]
    dim = phase.shape[0]
    # window sums W[j, k] = beams k+1 .. k+kappa of the circular scan (as one cumulative sum would give them)
    window = 0.0
    sums = np.empty(n_pivots * kappa)
    for i in range(kappa):
        window += circular[i + 1]
    sums[0] = window
    for m in range(1, n_pivots * kappa):
        window += circular[m + kappa] - circular[m]
        sums[m] = window
    weights = np.empty(n_pivots, dtype=np.float32)
    for q in range(kappa):
        block = blocks[block_of[q]]
        out = angles[starts[q] : starts[q] + lengths[q]]  # a view: the inner loop is a plain axpy, vectorised
        out[:] = 0.0
        for j in range(n_pivots):
            weights[j] = sums[weight_index[q * n_pivots + j]] * signs[q, j]
        for j in range(n_pivots):
            weight, row = weights[j], block[j]
            for p in range(out.shape[0]):
                out[p] += weight * row[p]
    # the window: the oldest frame leaves (it arrived at time - history: its bit d sits at (d - leaving) mod D),
    # then the new frame's bits are written to its slot and arrive (bit d at (d - arriving) mod D); split ranges,
    # no modulo in the loops
    leaving = (time - history) % dim
    arriving = time % dim
    for d in range(leaving, dim):
        count[d - leaving] -= np.float32(old[d])
    for d in range(leaving):
        count[d - leaving + dim] -= np.float32(old[d])
    inverse_two_pi = 1.0 / (2.0 * math.pi)
    for d in range(dim):
        phase_turns = (np.float64(angles[d]) + np.float64(phase[d])) * inverse_two_pi + 0.25
        new[d] = phase_turns - np.floor(phase_turns) <= 0.5
    for d in range(arriving, dim):
        count[d - arriving] += np.float32(new[d])
    for d in range(arriving):
        count[d - arriving + dim] += np.float32(new[d])
    # <A, E> = 2 sum_i A[(i + t) mod D] count[i] - L sum(A)
    for a in range(twice.shape[0]):
        total = np.float32(0.0)
        row = twice[a]
        for i in range(dim):
            total += row[i + arriving] * count[i]
        scores[a] = 2.0 * total - offset_term[a]
    return OK


_compiled: Any = None


def circular_decision(*arguments: Any) -> int:
    """:func:`_circular_decision`, compiled on first use (about a second, once per process)."""
    global _compiled
    if _compiled is None:
        if not available():
            raise RuntimeError("circular_decision needs numba: pip install sb3-hdc[fast]")
        import numba

        # reassociation lets the sums vectorise (the scores' rounding changes, not their meaning); no flag that
        # assumes finite values, so the kernel's own check of the scan stays
        _compiled = numba.njit(cache=False, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})(
            _circular_decision
        )
    return _compiled(*arguments)
