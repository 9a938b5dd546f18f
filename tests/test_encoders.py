import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_hdc.encoders import (
    CircularEncoder,
    DiscreteEncoder,
    HDEncoder,
    LevelEncoder,
    RFFEncoder,
    make_encoder,
)
from sb3_hdc.hypervectors import cosine_similarity


@pytest.mark.parametrize(("n_features", "dim", "kappa"), [(720, 10_000, 10), (725, 1000, 7), (50, 96, 50), (16, 64, 1)])
def test_fast_projection_matches_dense_reference(n_features, dim, kappa):
    th.manual_seed(0)
    encoder = CircularEncoder(n_features, dim, kappa=kappa, max_range=12.0)
    scans = th.rand(4, n_features) * 12
    fast, dense = encoder.projection(scans), encoder.reference_projection(scans)
    assert th.allclose(fast, dense, atol=1e-3 * dense.abs().max().item())


def test_base_hypervectors_interpolate_between_pivots_and_wrap_around():
    th.manual_seed(0)
    encoder = CircularEncoder(720, 10_000, kappa=10)
    bases = encoder.reference_base_hypervectors()
    sim_to_first = cosine_similarity(bases[:1], bases)
    # within a segment, similarity falls as the beams move apart
    assert th.all(sim_to_first[1:10] < sim_to_first[:9])
    assert sim_to_first[5] == pytest.approx(0.5, abs=0.05)
    # beyond the neighbouring pivot, nearly orthogonal
    assert sim_to_first[20:700].abs().max() < 0.06
    # circular: the last beams are close to beam 0 again
    assert sim_to_first[719] > 0.85 and sim_to_first[715] == pytest.approx(0.5, abs=0.05)
    # the pivots are exactly the bases of beams j * kappa
    assert th.equal(bases[::10], encoder.pivots)


def test_similar_scans_give_similar_encodings():
    th.manual_seed(0)
    encoder = CircularEncoder(720, 10_000, kappa=10, max_range=12.0, bandwidth=1.0)
    scans = th.Generator().manual_seed(1)  # the scans drawn from a seed of their own: the test repeats exactly
    scan = th.rand(1, 720, generator=scans) * 12
    nearby = (scan + 0.01 * th.randn(1, 720, generator=scans)).clamp(0, 12)
    other = th.rand(1, 720, generator=scans) * 12
    h, h_near, h_other = (encoder.encode_frames(s) for s in (scan, nearby, other))
    assert set(h.unique().tolist()) == {-1.0, 1.0}
    assert cosine_similarity(h, h_near) > 0.9
    assert cosine_similarity(h, h_other).abs() < 0.2


def test_bandwidth_sets_how_fast_similarity_falls():
    scans = th.Generator().manual_seed(2)
    scan = th.rand(1, 720, generator=scans) * 12
    moved = (scan + 0.3 * th.randn(1, 720, generator=scans)).clamp(0, 12)
    similarities = []
    for bandwidth in (0.05, 0.2, 1.0, 4.0):
        th.manual_seed(0)
        encoder = CircularEncoder(720, 10_000, kappa=10, max_range=12.0, bandwidth=bandwidth)
        similarities.append(float(cosine_similarity(encoder.encode_frames(scan), encoder.encode_frames(moved))))
    assert similarities == sorted(similarities, reverse=True) and similarities[0] > 0.9 > similarities[-1]


def test_streaming_window_equals_batched_encoding():
    th.manual_seed(0)
    encoder = CircularEncoder(72, 1000, kappa=6, history=4, max_range=3.0)
    scans = th.rand(12, 72) * 3
    stacks = [th.stack([scans[max(t - lag, 0)] for lag in range(4)]) for t in range(12)]  # newest first, padded
    batched = encoder(th.stack(stacks))
    window = encoder.stream()
    streamed = [window.reset(stacks[0].numpy())] + [window.push(scans[t].numpy()) for t in range(1, 12)]
    assert th.allclose(th.stack(streamed), batched, atol=1e-6)
    assert th.equal(th.stack(streamed) / encoder.scale, (batched / encoder.scale).round())


def test_temporal_bundle_tells_order_apart():
    th.manual_seed(0)
    encoder = CircularEncoder(72, 2000, kappa=6, history=2, max_range=3.0, bandwidth=1.0)  # a, b dissimilar
    a, b = th.rand(72) * 3, th.rand(72) * 3
    ab, ba = encoder(th.stack([th.stack([a, b]), th.stack([b, a])]))
    assert cosine_similarity(ab, ba) < 0.3


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_scans_are_rejected(bad):
    encoder = CircularEncoder(72, 96, kappa=6)
    scan = th.ones(1, 72)
    scan[0, 3] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        encoder.encode_frames(scan)


def test_wrong_scan_shape_is_rejected():
    encoder = CircularEncoder(72, 96, kappa=6, history=3)
    with pytest.raises(ValueError, match="F=72"):
        encoder(th.ones(2, 3, 70))
    with pytest.raises(ValueError, match="rows>=3"):
        encoder(th.ones(2, 2, 72))


def test_make_encoder_picks_by_space():
    lidar = make_encoder(spaces.Box(0, 12, (7, 720)), dim=96, kappa=8)
    assert isinstance(lidar, CircularEncoder) and lidar.history == 7 and lidar.max_range == 12 and lidar.kappa == 8
    assert make_encoder(spaces.Box(0, 12, (7, 720)), dim=96, history=3).history == 3
    flat = make_encoder(spaces.Box(-1, 1, (4,)), dim=96)
    assert isinstance(flat, RFFEncoder) and flat.history == 1
    discrete = make_encoder(spaces.Discrete(5, start=2), dim=96)
    assert isinstance(discrete, DiscreteEncoder)
    assert make_encoder(spaces.Box(0, 12, (7, 720)), "level", dim=96, history=1).__class__ is LevelEncoder


@pytest.mark.parametrize(
    "space",
    [
        spaces.Dict({"a": spaces.Discrete(2)}),
        spaces.MultiDiscrete([[2, 3], [4, 5]]),  # 1-D MultiDiscrete is supported (categorical features)
        spaces.MultiBinary(4),
        spaces.Box(0, 255, (3, 8, 8), np.uint8),
    ],
)
def test_unsupported_spaces_raise_clear_errors(space):
    with pytest.raises(ValueError, match="Unsupported observation space.*accept"):
        make_encoder(space, dim=96)


def test_make_encoder_rejects_unused_and_unknown_arguments():
    with pytest.raises(ValueError, match="kappa=4 is not used by RFFEncoder"):
        make_encoder(spaces.Box(-1, 1, (4,)), dim=96, kappa=4)
    with pytest.raises(ValueError, match="Unknown encoder 'foo'"):
        make_encoder(spaces.Box(-1, 1, (4,)), "foo", dim=96)


def test_rff_scales_bounded_features_and_keeps_similarity():
    th.manual_seed(0)
    encoder = make_encoder(spaces.Box(np.array([-10.0, -np.inf]), np.array([10.0, np.inf])), dim=4096)
    assert th.allclose(encoder.input_scale, th.tensor([0.1, 1.0]))
    h = encoder.encode_frames(th.tensor([[0.0, 0.0], [0.1, 0.0], [10.0, 3.0]]))
    assert cosine_similarity(h[0], h[1]) > 0.9 > cosine_similarity(h[0], h[2])


def test_discrete_encoder_codebook_and_range_error():
    encoder = DiscreteEncoder(4, 96, start=1)
    h = encoder(th.tensor([1, 4, 1]))
    assert th.allclose(h[0], h[2]) and not th.allclose(h[0], h[1])
    with pytest.raises(ValueError, match="accepted 1..4"):
        encoder(th.tensor([5]))


def test_level_encoder_treats_features_independently():
    th.manual_seed(0)
    encoder = LevelEncoder(8, low=0.0, high=1.0, dim=4096, levels=4)
    x = th.full((1, 8), 0.1)
    one_changed = x.clone()
    one_changed[0, 0] = 0.9
    assert encoder.quantise(th.tensor([[0.0, 0.3, 0.99, 5.0, -1.0, 0.5, 0.74, 0.76]])).tolist() == [[0, 1, 3, 3, 0, 2, 2, 3]]
    sim = cosine_similarity(encoder.encode_frames(x), encoder.encode_frames(one_changed))
    assert 0.5 < sim < 0.95


def test_level_encoder_matches_its_definition():
    th.manual_seed(0)
    encoder = LevelEncoder(12, low=0.0, high=3.0, dim=256, levels=5)
    frames = th.rand(7, 12) * 3
    bound = encoder.level_hypervectors[encoder.quantise(frames)] * encoder.position_hypervectors  # (7, 12, D)
    expected = th.where(bound.sum(dim=1) >= 0, 1.0, -1.0)
    assert th.equal(encoder.encode_frames(frames), expected)


def test_encode_sequence_encodes_each_scan_once_and_equals_forward():
    th.manual_seed(0)
    encoder = CircularEncoder(72, 512, kappa=6, history=4, max_range=3.0)
    scans = th.rand(30, 72) * 3
    stacks = []
    for t in range(30):  # two episodes, each padded by repeating its first scan
        start = 0 if t < 12 else 12
        stacks.append(th.stack([scans[max(t - lag, start)] for lag in range(4)]))
    stacks = th.stack(stacks)
    calls = []
    encode_frames = encoder.encode_frames
    encoder.encode_frames = lambda frames: (calls.append(len(frames)), encode_frames(frames))[1]
    fast = encoder.encode_sequence(stacks.numpy(), batch_size=8)
    assert th.allclose(fast, encoder.forward(stacks), atol=1e-6)
    assert sum(calls[:-1]) <= 30 + 2 * 4  # one frame per step, plus the first stack of each episode


@pytest.mark.parametrize("history", [1, 2, 5, 130])  # 130: past int8, the bundle is summed in float32
def test_encode_sequence_bundles_exactly_as_temporal_sum(history):
    # frames are looked up by the scan's index (its first beam), so that any difference is the bundling's own
    encoder = CircularEncoder(16, 256, kappa=4, history=history, max_range=1e4)
    table = th.where(th.rand(800, 256, generator=th.Generator().manual_seed(0)) < 0.5, -1.0, 1.0)
    encoder.encode_frames = lambda frames: table[frames[:, 0].long()]
    rng = np.random.default_rng(history)
    stacks, scan, since_start = [], 0, 0
    for t in range(700):  # episodes of random lengths, some steps that break the shift (a sensor glitch)
        if t == 0 or rng.random() < 0.01:
            window, since_start = [scan] * history, 0
        elif rng.random() < 0.02:
            window = list(rng.integers(0, 800, history))
        else:
            window = [scan] + window[:-1]
        stacks.append(np.stack([np.full(16, index, dtype=np.float32) for index in window]))
        scan, since_start = (scan + 1) % 800, since_start + 1
    stacks = np.stack(stacks)  # (700, history, 16): more than one chunk of BUNDLE_CHUNK observations
    expected = encoder.bundle(table[th.as_tensor(stacks[:, :, 0]).long()])
    for batch_size in (3, 4096):
        assert th.equal(encoder.encode_sequence(stacks, batch_size=batch_size), expected)


@pytest.mark.parametrize("dim, kappa", [(1000, 10), (1008, 7), (96, 72)])
def test_permuted_pivots_project_like_their_dense_form(dim, kappa):
    th.manual_seed(0)
    encoder = CircularEncoder(72, dim, kappa=kappa, max_range=3.0, pivot_structure="permuted")
    scans = th.rand(6, 72) * 3.0
    assert th.allclose(encoder.projection(scans), encoder.reference_projection(scans), atol=1e-4)
    # each interval's pivot components are a signed permutation of the one shared Gaussian block
    lo, hi = encoder._cuts[1], encoder._cuts[0]  # the last interval in component order
    block = encoder.pivot_block[:, : hi - lo]
    signed = encoder.pivots[:, lo:hi] * encoder.pivot_signs[kappa - 1, :, None]
    assert th.equal(signed, block[encoder.pivot_permutations[kappa - 1]])
    assert sorted(encoder.pivot_permutations[0].tolist()) == list(range(encoder.n_pivots))


def test_pivot_structure_is_checked_and_survives_save_and_load(tmp_path):
    with pytest.raises(ValueError, match="pivot_structure"):
        CircularEncoder(72, 800, pivot_structure="fastfood")
    from sb3_hdc import HDCQ
    from tests.lidar_stub import StubLidarEnv

    kwargs = dict(dim=800, encoder_kwargs=dict(pivot_structure="permuted"))
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=kwargs, seed=0)
    model.save(tmp_path / "m.zip")
    loaded = HDCQ.load(tmp_path / "m.zip")
    obs = th.rand(4, 3, 72) * 3.0
    assert loaded.policy.encoder.pivot_structure == "permuted"
    assert th.equal(loaded.policy.encode(obs), model.policy.encode(obs))


class ClippedRFF(RFFEncoder):
    """A user's encoder: it inherits from_space, so HDCQ builds it like the built-in ones."""

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        return super().encode_frames(frames.clamp(-1.0, 1.0))


class NoFromSpace(HDEncoder):
    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        return frames


def test_a_custom_encoder_class_is_built_from_the_space_like_the_built_in_ones():
    from sb3_hdc import HDCQ

    kwargs = dict(encoder=ClippedRFF, dim=256, encoder_kwargs=dict(bandwidth=0.5))
    model = HDCQ("HDCPolicy", "CartPole-v1", policy_kwargs=kwargs)
    encoder = model.policy.encoder
    assert type(encoder) is ClippedRFF and encoder.n_features == 4 and encoder.bandwidth == 0.5
    model.learn(60)
    built = ClippedRFF.from_space(spaces.Box(-2, 2, (3,)), dim=64)
    assert built.n_features == 3 and th.allclose(built.input_scale, th.full((3,), 0.5))
    with pytest.raises(NotImplementedError, match="NoFromSpace must implement from_space"):
        make_encoder(spaces.Box(-1, 1, (4,)), NoFromSpace, dim=64)
    with pytest.raises(ValueError, match="an HDEncoder subclass"):
        make_encoder(spaces.Box(-1, 1, (4,)), dict, dim=64)
