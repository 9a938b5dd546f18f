import numpy as np
import pytest
import torch as th

from sb3_hdc.hypervectors import (
    MAX_BUNDLED,
    bipolarize,
    cosine_similarity,
    pack_bipolar,
    permute,
    random_bipolar,
    slide_twice_counts,
    twice_positive_counts,
)
from tests.packed_reference import bundle_packed, permute_packed, unpack_bipolar

D = 10_000


def test_random_hypervectors_are_nearly_orthogonal():
    th.manual_seed(0)
    hvs = random_bipolar(20, D)
    sims = cosine_similarity(hvs[:, None], hvs[None])
    off_diagonal = sims[~th.eye(20, dtype=th.bool)]
    assert th.allclose(sims.diagonal(), th.ones(20))
    # std of the cosine of two random bipolar vectors is 1/sqrt(D) = 0.01
    assert off_diagonal.abs().max() < 0.05


def test_permutation_is_invertible_and_decorrelates():
    th.manual_seed(1)
    h = random_bipolar(3, D)
    for shift in (1, 7, 123):
        assert th.equal(permute(permute(h, shift), -shift), h)
        assert cosine_similarity(h, permute(h, shift)).abs().max() < 0.05


def test_bipolarize_breaks_ties_to_plus_one():
    assert th.equal(bipolarize(th.tensor([-2.0, 0.0, 3.0])), th.tensor([-1.0, 1.0, 1.0]))


def test_pack_roundtrip_and_bad_dimension():
    h = random_bipolar(4, 64)
    assert np.array_equal(unpack_bipolar(pack_bipolar(h)), h.numpy())
    with pytest.raises(ValueError, match="multiple of 8"):
        pack_bipolar(random_bipolar(1, 12))


@pytest.mark.parametrize("shift", [0, 1, 3, 8, 13, 70, -5, 1000])
def test_permute_packed_matches_permute(shift):
    h = random_bipolar(5, 96)
    assert np.array_equal(unpack_bipolar(permute_packed(pack_bipolar(h), shift)), permute(h, shift).numpy())


@pytest.mark.parametrize("n_vectors", [1, 2, 3, 7, 8, 9, 16])
def test_bundle_packed_matches_unpacked_bundling(n_vectors):
    h = random_bipolar(6 * n_vectors, 200).reshape(6, n_vectors, 200)
    expected = sum(permute(h[:, lag], lag) for lag in range(n_vectors))
    assert th.equal(bundle_packed(pack_bipolar(h)), expected)


@pytest.mark.parametrize("dim", [8, 64, 200, 512, 10000])  # whole 64-bit words or not, one byte
def test_bundle_packed_with_any_shifts_and_scale(dim):
    shifts = [0, 1, 7, 8, 13, 70, -5, 1000, dim - 1]
    h = random_bipolar(4 * len(shifts), dim).reshape(4, len(shifts), dim)
    expected = sum(permute(h[:, i], shift) for i, shift in enumerate(shifts)) * 0.25
    assert th.equal(bundle_packed(pack_bipolar(h), shifts, scale=0.25), expected)


def test_packed_counts_refuse_windows_whose_uint8_counts_would_wrap():
    packed = pack_bipolar(random_bipolar(MAX_BUNDLED, 64)).reshape(1, MAX_BUNDLED, 8)
    twice = twice_positive_counts(packed)  # L = 127: 2L = 254 still fits
    assert twice.dtype == np.uint8 and twice.max() <= 2 * MAX_BUNDLED
    too_many = np.concatenate([packed, packed[:, :1]], axis=1)  # L = 128 would wrap 256 to 0
    with pytest.raises(ValueError, match="L <= 127"):
        twice_positive_counts(too_many)
    with pytest.raises(ValueError, match="L=128"):
        slide_twice_counts(twice, packed[:, 0], packed[:, 1], window=128)
