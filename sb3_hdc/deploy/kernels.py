"""
The circular encoding's single-scan decision compiled (numba, the extra ``fast``), for
:class:`~sb3_hdc.deploy.NumpyStreamingActor`. The numpy path spends most of a decision outside the projection, in
a dozen small array calls (the scan's check, the pivot weights, the gather, ``cos``, the window's four slice updates,
the scores), so these run as two compiled loops around the one product numpy's BLAS does fastest:

- :func:`scan_weights`: check and clip the scan, the pivot weights (one running sum over the wrapped scan) and each
  block's signed weights;
- the projection, ``weights @ pivot block`` (numpy, :meth:`~sb3_hdc.deploy.NumpyCircularEncoder.project_blocks`,
  read in place by the window);
- :func:`window`: the sign and the window update;
- the scores, one matrix-vector product (numpy, as the numpy path: numba's own reduction ran 7x slower).

They compute what the numpy path computes, from the same arrays, to float rounding (tested; the frame bits and the
window are the same bits): where numpy takes ``cos`` of every angle ``a`` (summed in float32, as numpy sums it), the
kernel reads its sign from the angle's phase, ``cos(a) >= 0`` iff ``frac(a / 2 pi + 1/4) <= 1/2``, in float64.
Without numba the actor keeps the numpy path. numba is imported at the first compiled call, not with this module.
"""

import math
from typing import Any

import numpy as np

from sb3_hdc.compiled import compiled

#: :func:`scan_weights`' return codes: the scan was taken, or why it was refused (nothing is changed then)
OK, NOT_FINITE, NEGATIVE = 0, 1, 2


def _scan_weights(
    scan: np.ndarray,
    max_range: float,
    kappa: int,
    circular: np.ndarray,
    weight_index: np.ndarray,
    signs: np.ndarray,
    per_block: np.ndarray,
) -> int:
    """
    Check the scan (finite, >= 0), clip it to ``max_range`` and write each block's pivot weights into
    ``per_block`` ``(kappa, C)``, as ``NumpyCircularEncoder.angles`` computes them before its product.

    :param circular: ``(kappa + C * kappa,)`` float64 work array: the scan wrapped around and zero-padded
    :param weight_index: ``(kappa * C,)`` where each block's weights come from in the flat ``(C, kappa)`` window sums
    :param signs: ``(kappa, C)`` the permuted structure's signs (ones for dense pivots)
    :return: :data:`OK`, :data:`NOT_FINITE` or :data:`NEGATIVE`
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
    # window sums W[j, k] (flat m = j * kappa + k) = circular beams m+1 .. m+kappa, by one running sum
    sums = np.empty(n_pivots * kappa)
    window = 0.0
    for i in range(kappa):
        window += circular[i + 1]
    sums[0] = window
    for m in range(1, n_pivots * kappa):
        window += circular[m + kappa] - circular[m]
        sums[m] = window
    for q in range(kappa):
        for j in range(n_pivots):
            per_block[q, j] = sums[weight_index[q * n_pivots + j]] * signs[q, j]
    return OK


def _window(
    angles: np.ndarray,
    source: np.ndarray,
    phase: np.ndarray,
    old: np.ndarray,
    new: np.ndarray,
    time: int,
    history: int,
    count: np.ndarray,
) -> None:
    """
    The new frame's bits (``cos(angle + phase) >= 0``, component ``d``'s angle read at ``angles[source[d]]``: the
    products of :meth:`~sb3_hdc.deploy.NumpyCircularEncoder.project_blocks` as they lie) into ``new`` and the window
    update: the oldest frame ``old``
    (its bit ``d`` stored at ``(d - time + history) mod D``) leaves, the new one arrives at ``time``; ``old`` and
    ``new`` may be the same ring slot (each bit is read before it is written).
    """
    dim = phase.shape[0]
    leaving = (time - history) % dim
    arriving = time % dim
    for d in range(leaving, dim):  # split ranges, no modulo in the loops
        count[d - leaving] -= np.float32(old[d])
    for d in range(leaving):
        count[d - leaving + dim] -= np.float32(old[d])
    inverse_two_pi = 1.0 / (2.0 * math.pi)
    for d in range(dim):
        # the angle summed in float32, as the numpy path's `angle += phase`, so that both take the cosine of the
        # same number (summed in float64, a few bits a thousand scans differed at D = 4096)
        angle = angles[source[d]] + phase[d]
        turns = np.float64(angle) * inverse_two_pi + 0.25
        new[d] = turns - np.floor(turns) <= 0.5
    for d in range(arriving, dim):
        count[d - arriving] += np.float32(new[d])
    for d in range(arriving):
        count[d - arriving + dim] += np.float32(new[d])


def scan_weights(*arguments: Any) -> int:
    """:func:`_scan_weights`, compiled on first use (about a second, once per process)."""
    return compiled(_scan_weights)(*arguments)


def window(*arguments: Any) -> None:
    """:func:`_window`, compiled on first use."""
    compiled(_window)(*arguments)
