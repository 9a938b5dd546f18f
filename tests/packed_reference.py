"""
Reference forms of the packed-hypervector operations, for the tests only: each is the plain
unpacked computation that the fast integer path in :mod:`sb3_hdc.hypervectors` must equal.
"""

import numpy as np
import torch as th

from sb3_hdc.hypervectors import bipolar_sums, twice_positive_counts


def unpack_bipolar(packed: np.ndarray) -> np.ndarray:
    """
    Inverse of :func:`pack_bipolar`.

    :param packed: ``uint8`` array of shape ``(..., D // 8)``
    :return: float32 bipolar array of shape ``(..., D)``
    """
    bipolar = np.unpackbits(packed, axis=-1).astype(np.float32)
    bipolar *= 2.0
    bipolar -= 1.0
    return bipolar


def permute_packed(packed: np.ndarray, shifts: int) -> np.ndarray:
    """
    ``rho^shifts`` applied to bit-packed hypervectors, without unpacking them.

    Equal to ``pack_bipolar(permute(unpack_bipolar(packed), shifts))``: the byte part of the
    shift is a byte roll, the remaining ``r < 8`` bits carry over from the neighbouring byte.

    :param packed: ``uint8`` array of shape ``(..., D // 8)``
    :param shifts: cyclic shift in components (any integer, negative shifts left)
    :return: ``uint8`` array of the same shape
    """
    n_bytes = packed.shape[-1]
    shifts %= n_bytes * 8
    byte_shift, bit_shift = divmod(shifts, 8)
    rolled = np.roll(packed, byte_shift, axis=-1) if byte_shift else packed
    if bit_shift == 0:
        return rolled.copy() if rolled is packed else rolled
    carry = np.roll(rolled, 1, axis=-1)
    return (rolled >> bit_shift) | (carry << (8 - bit_shift))


def bundle_packed(packed: np.ndarray, shifts: list[int] | None = None, scale: float = 1.0) -> th.Tensor:
    """
    ``sum_l rho^(shifts[l])(H_l)`` of bit-packed bipolar hypervectors, computed without unpacking
    each one: the permuted packed vectors go through a bit-sliced counter (a carry-save adder on
    64-bit words), and only the ``ceil(log2(L + 1))`` bit planes of the count are unpacked.

    :param packed: ``uint8`` array ``(B, L, D // 8)``
    :param shifts: permutation applied to each of the ``L`` vectors (default ``0, 1, ..., L - 1``)
    :param scale: factor applied to the sum (folded into the conversion to float)
    :return: float32 tensor ``(B, D)``: ``scale`` times integers in ``[-L, L]``
    """
    return bipolar_sums(twice_positive_counts(packed, shifts), packed.shape[1], scale)
