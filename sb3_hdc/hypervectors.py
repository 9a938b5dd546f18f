"""
Hypervector primitives (paper section III), in one place.

Hypervectors are bipolar (+1/-1) torch tensors whose last axis is the dimension ``D``.

- bundling (``+``): element-wise addition, written in place where it happens (``sum``, matrix products)
- binding (``*``): element-wise multiplication (the level encoder binds value to position)
- permutation ``rho^n``: cyclic shift of the components by ``n``, :func:`permute`
- similarity: dot product (``encodings @ action_hypervectors.T``) or :func:`cosine_similarity`

The replay buffers store bipolar hypervectors bit-packed (one bit per component, numpy
``uint8``, :func:`pack_bipolar`) and rebuild a temporal bundle from the packed frames in integers:
:func:`twice_positive_counts` counts the ``+1`` components of the permuted frames,
:func:`slide_twice_counts` slides that count along an episode, :func:`bipolar_sums` turns it into
the float bundle.
"""

import numpy as np
import torch as th

from sb3_hdc.tensors import to_numpy


def random_bipolar(n: int, dim: int, generator: th.Generator | None = None) -> th.Tensor:
    """
    Draw ``n`` random bipolar hypervectors, i.i.d. uniform over {-1, +1}.

    :param n: number of hypervectors
    :param dim: dimension ``D``
    :param generator: torch random generator (for reproducible bases)
    :return: float32 tensor of shape ``(n, dim)``
    """
    bits = th.randint(0, 2, (n, dim), generator=generator, dtype=th.int8)
    return bits.float() * 2.0 - 1.0


def bipolarize(x: th.Tensor) -> th.Tensor:
    """
    ``sign(x)`` with the tie-break ``sign(0) = +1``, so the result is always bipolar.

    :param x: a real tensor (NaN is not accepted upstream: the encoders reject non-finite input)
    :return: float tensor of +1/-1, same shape
    """
    x = x if x.is_floating_point() else x.float()
    # sign gives -1, 0, +1; shifting by 1/2 before a second sign sends 0 (and -0) to +1
    return th.sign(x).add_(0.5).sign_()


def permute(hypervector: th.Tensor, shifts: int = 1) -> th.Tensor:
    """
    Permutation ``rho^shifts``: cyclic shift of the components (last axis) by ``shifts``.

    ``permute(permute(h, n), -n) == h``, and ``<h, permute(h, n)>`` is about 0 for random ``h``.
    """
    return th.roll(hypervector, shifts=shifts, dims=-1)


def cosine_similarity(a: th.Tensor, b: th.Tensor) -> th.Tensor:
    """Cosine similarity along the last axis: 1 for equal hypervectors, about 0 for random ones."""
    return th.nn.functional.cosine_similarity(a, b, dim=-1)


# --- bit-packed bipolar hypervectors (storage form) -------------------------------------------


MAX_BUNDLED = 127  # twice a count of +1 components is stored in uint8: 2 L <= 254


def check_countable(n_vectors: int) -> None:
    """Refuse bundles whose doubled ``+1`` counts would wrap around in ``uint8`` (``L > 127``)."""
    if not 1 <= n_vectors <= MAX_BUNDLED:
        raise ValueError(
            f"The packed bundle counts hold L <= {MAX_BUNDLED} frames (twice the count in uint8); got L={n_vectors}"
        )


def check_packable(dim: int) -> None:
    """Raise a clear error if ``dim`` cannot be bit-packed into whole bytes."""
    if dim <= 0 or dim % 8 != 0:
        raise ValueError(f"Hypervector dimension must be a positive multiple of 8 to be stored bit-packed, got {dim}.")


def pack_bipolar(hypervectors: th.Tensor | np.ndarray) -> np.ndarray:
    """
    Pack bipolar hypervectors into bits (+1 -> 1, -1 -> 0) along the last axis.

    :param hypervectors: bipolar array of shape ``(..., D)`` with ``D % 8 == 0``
    :return: ``uint8`` array of shape ``(..., D // 8)``
    """
    if isinstance(hypervectors, th.Tensor):
        hypervectors = to_numpy(hypervectors)
    check_packable(hypervectors.shape[-1])
    return np.packbits(hypervectors > 0, axis=-1)


def twice_positive_counts(packed: np.ndarray, shifts: list[int] | None = None) -> np.ndarray:
    """
    Twice the number of ``+1`` components among ``rho^(shifts[l])(H_l)``, per component: the
    integer form of the bundle ``sum_l rho^(shifts[l])(H_l)`` (see :func:`bipolar_sums`), in which
    a bundle can be slid along a stream exactly (:func:`slide_twice_counts`). The permuted packed
    vectors go through a bit-sliced counter (a carry-save adder on 64-bit words), and only the
    ``ceil(log2(L + 1))`` bit planes of the count are unpacked.

    :param packed: ``uint8`` array ``(B, L, D // 8)`` with ``L <= 127``
    :param shifts: permutation applied to each of the ``L`` vectors (default ``0, 1, ..., L - 1``)
    :return: ``uint8`` array ``(B, D)`` of even values in ``[0, 2L]``
    """
    batch, n_vectors, n_bytes = packed.shape
    check_countable(n_vectors)
    shifts_arr = (np.arange(n_vectors) if shifts is None else np.asarray(shifts)) % (n_bytes * 8)
    byte_shift, bit_shift = np.divmod(shifts_arr, 8)
    if byte_shift.any():
        packed = np.stack([np.roll(packed[:, i], byte_shift[i], axis=-1) for i in range(n_vectors)], axis=1)
    # Vector-major, padded to whole 64-bit words (the padding is dropped after unpacking) and read
    # as big-endian words: component j is then bit 63 - j % 64 of word j // 64, and the remaining
    # bit shift of each vector is a shift across words, with one word's low bits entering the next.
    n_words = -(-n_bytes // 8)
    padded = np.zeros((n_vectors, batch, n_words * 8), dtype=np.uint8)
    padded[:, :, :n_bytes] = packed.transpose(1, 0, 2)
    words = padded.view(">u8").astype(np.uint64)
    permuted = []
    for i, bits in enumerate(bit_shift.tolist()):  # one vector at a time: scalar shifts are much faster
        vector = words[i]
        if bits:
            shifted = vector >> np.uint64(bits)
            shifted[:, 1:] |= vector[:, :-1] << np.uint64(64 - bits)
            # the last `bits` components (low bits of the last real byte) wrap around to the front
            shifted[:, 0] |= packed[:, i, n_bytes - 1].astype(np.uint64) << np.uint64(64 - bits)
            vector = shifted
        permuted.append(vector)
    planes = _count_planes(permuted)
    plane_bits = np.unpackbits(np.stack(planes).astype(">u8").view(np.uint8)[:, :, :n_bytes], axis=-1)
    # twice the count of +1 components, by Horner's rule with additions (numpy's uint8 shifts are slow)
    twice_count = plane_bits[-1] + plane_bits[-1]
    for bits_of_weight in plane_bits[-2::-1]:
        twice_count += bits_of_weight
        twice_count += twice_count
    return twice_count


def slide_twice_counts(twice_counts: np.ndarray, newest: np.ndarray, oldest: np.ndarray, window: int) -> np.ndarray:
    """
    The streaming update ``E_(t+1) = H_(t+1) + rho(E_t) - rho^L(H_(t-L+1))`` (temporal bundling
    with permutation) on :func:`twice_positive_counts`, exact in integers.

    :param twice_counts: of ``E_t``, ``uint8`` ``(B, D)``
    :param newest: ``H_(t+1)`` bit-packed, ``(B, D // 8)``
    :param oldest: ``H_(t-L+1)``, the oldest frame of ``E_t``, bit-packed, ``(B, D // 8)``
    :param window: ``L``, the number of frames in the bundle
    :return: of ``E_(t+1)``, ``uint8`` ``(B, D)``
    """
    check_countable(window)
    newest_bits, oldest_bits = np.unpackbits(newest, axis=-1), np.unpackbits(oldest, axis=-1)
    slid = np.roll(twice_counts, 1, axis=-1)
    # rho(E_t) holds rho^L(H_(t-L+1)), so the count never goes below zero
    leaving = np.roll(oldest_bits, window, axis=-1)
    slid -= leaving
    slid -= leaving
    slid += newest_bits
    slid += newest_bits
    return slid


def bipolar_sums(twice_counts: np.ndarray, n_vectors: int, scale: float = 1.0) -> th.Tensor:
    """
    ``scale`` times the sums of ``n_vectors`` bipolar values from :func:`twice_positive_counts`:
    a sum of ``L`` values of +-1 is twice the number of +1 minus ``L``.

    :return: float32 tensor of the counts' shape
    """
    # cast first, then scale and shift in place: torch's mixed uint8/float add takes a path 2-4x slower
    total = th.from_numpy(twice_counts).to(th.float32)
    return th.add(th.tensor(-n_vectors * scale, dtype=th.float32), total, alpha=scale, out=total)


def _count_planes(vectors: list[np.ndarray]) -> list[np.ndarray]:
    """
    Bit-sliced population count: add bit-vectors (machine words) with a tree of full adders.

    :param vectors: equally shaped unsigned integer arrays, each bit one item
    :return: planes ``p_0, p_1, ...`` with ``count = sum_i 2^i p_i`` per bit position
    """
    columns = [list(vectors)]  # columns[i]: bit-vectors of weight 2^i still to add
    planes = []
    while columns:
        column = columns.pop(0)
        carries: list[np.ndarray] = []
        while len(column) > 1:
            if len(column) >= 3:  # full adder
                a, b, c = column.pop(), column.pop(), column.pop()
                a_xor_b = a ^ b
                column.append(a_xor_b ^ c)
                carries.append((a & b) | (a_xor_b & c))
            else:  # half adder
                a, b = column.pop(), column.pop()
                column.append(a ^ b)
                carries.append(a & b)
        planes.append(column[0] if column else np.zeros_like(vectors[0]))
        if carries:
            if columns:
                columns[0].extend(carries)
            else:
                columns.append(carries)
    return planes
