"""The nearest-and-circular encoder: its parts, the rule it learns, checks, numpy twin, controller file and save/load."""

import json
import warnings

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_hdc import HDCQ, CircularEncoder, HDCImitation, NearestAndCircularEncoder, NearestReturnEncoder, make_encoder
from sb3_hdc.deploy import HDCController, NumpyNearestAndCircularEncoder, NumpyStreamingActor, export
from sb3_hdc.envs import demonstrations
from tests.lidar_stub import StubLidarEnv, assert_stub_rollout_decides_alike


def test_the_frame_is_the_nearest_return_part_then_the_circular_part():
    th.manual_seed(0)
    encoder = NearestAndCircularEncoder(72, dim=1000, kappa=6, bandwidth=2.0, scan_bandwidth=0.5, nearest_share=0.3)
    assert isinstance(encoder.nearest, NearestReturnEncoder) and isinstance(encoder.circular, CircularEncoder)
    assert (encoder.nearest.dim, encoder.circular.dim) == (304, 696)  # 0.3 * 1000 to the nearest multiple of 8
    assert (encoder.nearest.bandwidth, encoder.circular.bandwidth, encoder.circular.kappa) == (2.0, 0.5, 6)
    scans = th.rand(20, 72)
    frames = encoder.encode_frames(scans)
    parts = th.cat([encoder.nearest.encode_frames(scans), encoder.circular.encode_frames(scans)], dim=1)
    assert frames.shape == (20, 1000) and th.equal(frames, parts)
    # side by side, the similarities add: the two parts' dot products sum to the whole's
    whole = frames @ frames.T
    assert th.allclose(whole, frames[:, :304] @ frames[:, :304].T + frames[:, 304:] @ frames[:, 304:].T)


def test_make_encoder_builds_it_by_name_with_kappa_and_the_spaces_range():
    space = spaces.Box(0.0, 12.0, (3, 720), np.float32)
    encoder = make_encoder(space, "nearest+circular", dim=64, kappa=20, history=2, scan_bandwidth=0.4)
    assert isinstance(encoder, NearestAndCircularEncoder)
    assert (encoder.history, encoder.max_range, encoder.kappa, encoder.scan_bandwidth) == (2, 12.0, 20, 0.4)
    assert encoder.nearest.max_range == encoder.circular.max_range == 12.0


@pytest.mark.parametrize(
    ("build", "words"),
    [
        (lambda: NearestAndCircularEncoder(72, 64, nearest_share=0.0), ("nearest_share", "(0, 1)")),
        (lambda: NearestAndCircularEncoder(72, 64, nearest_share=1.0), ("nearest_share", "(0, 1)")),
        (lambda: NearestAndCircularEncoder(72, 8), ("dim >= 16",)),
        (lambda: NearestAndCircularEncoder(72, 64, scan_bandwidth=0.0), ("scan_bandwidth", "> 0")),
        (lambda: NearestAndCircularEncoder(72, 64, bandwidth=-1.0), ("bandwidth", "> 0")),
        (lambda: NearestAndCircularEncoder(72, 64, kappa=0), ("kappa",)),
        (lambda: make_encoder(spaces.Discrete(3), "nearest+circular", dim=64), ("Box", "(L, F)")),
    ],
)
def test_bad_arguments_are_refused_by_name(build, words):
    with pytest.raises(ValueError) as caught:
        build()
    assert all(word in str(caught.value) for word in words), str(caught.value)


def test_bad_scans_are_refused_or_clipped_once_with_one_warning():
    encoder = NearestAndCircularEncoder(72, 64, history=2, max_range=3.0)
    with pytest.raises(ValueError, match="NaN or inf"):
        encoder(th.full((1, 2, 72), float("nan")))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        clipped = encoder.encode_frames(th.full((1, 72), 50.0))
    assert len([w for w in caught if "clipped" in str(w.message)]) == 1
    assert th.equal(clipped, encoder.encode_frames(th.full((1, 72), 3.0)))


def test_hdc_imitation_learns_a_rule_of_the_nearest_return_and_the_walls_that_neither_part_learns_alone():
    # the label is where a small object is (left or right half) and, added to it, how far the cluttered walls are
    rng = np.random.default_rng(0)
    n, beams = 1500, 72
    walls = rng.uniform(1.8, 3.0, n)
    scans = (walls[:, None] + rng.uniform(-0.5, 0.5, (n, beams)))[:, None].astype(np.float32)
    beam = rng.integers(0, beams, n)
    scans[np.arange(n), 0, beam] = rng.uniform(0.3, 1.0, n)
    labels = 2 * (beam >= beams // 2) + (walls > 2.4)  # four classes: object side x walls near or far
    space, actions = spaces.Box(0.0, 3.5, (1, beams), np.float32), spaces.Discrete(4)
    data = dict(observations=scans[:1200], actions=labels[:1200], episode_starts=np.arange(1200) % 100 == 0)
    accuracy = {}
    for encoder in ("nearest+circular", "nearest", "circular"):
        model = HDCImitation(
            observation_space=space, action_space=actions, negative_action=None, seed=0,
            policy_kwargs=dict(encoder=encoder, dim=4000),
        ).learn(data, epochs=8)  # fmt: skip
        accuracy[encoder] = float(np.mean(model.predict(scans[1200:])[0] == labels[1200:]))
    assert accuracy["nearest+circular"] > 0.9, accuracy  # measured 0.97; nearest 0.52, circular 0.72
    assert accuracy["nearest+circular"] > max(accuracy["nearest"], accuracy["circular"]) + 0.15, accuracy


def test_numpy_twin_equals_the_torch_encoder():
    th.manual_seed(0)
    encoder = NearestAndCircularEncoder(72, dim=808, kappa=8, max_range=3.0, pivot_structure="permuted")
    twin = NumpyNearestAndCircularEncoder.from_encoder(encoder)
    assert twin.dim == 808
    scans = th.rand(50, 72) * 3.0
    expected = encoder.encode_frames(scans).numpy() > 0
    got = np.stack([twin.encode(scan.numpy()) for scan in scans])
    assert (got != expected).mean() < 1e-3  # float rounding at sign(cos) = 0 only
    with pytest.raises(ValueError, match="72 ranges"):
        twin.check(np.ones(71))
    with pytest.raises(ValueError, match="Expected a NearestAndCircularEncoder"):
        NumpyNearestAndCircularEncoder.from_encoder(encoder.nearest)


@pytest.mark.parametrize("pivot_structure", ["dense", "permuted"])
def test_numpy_actor_and_controller_file_decide_as_the_torch_model(tmp_path, pivot_structure):
    kwargs = dict(dim=1000, encoder="nearest+circular", encoder_kwargs=dict(pivot_structure=pivot_structure))
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=kwargs, seed=3)
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(0))
    numpy_actor = NumpyStreamingActor.from_policy(model.policy)
    controller = HDCController.load(export(model, tmp_path / "both.hdc"))
    header = controller.header
    assert header["encoder"] == "nearest+circular" and header["nearest_dim"] == 496 and header["scan_bandwidth"] == 0.2
    assert_stub_rollout_decides_alike(model, numpy_actor, controller)


def test_controller_file_refuses_a_bad_split_or_missing_part(tmp_path):
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256, encoder="nearest+circular"), seed=0)
    arrays = dict(np.load(export(model, tmp_path / "both.hdc"), allow_pickle=False))
    header = json.loads(arrays.pop("header").tobytes())
    arrays.pop("checksum")
    for bad in (100, 0, 256, 12.0):
        with pytest.raises(ValueError, match="nearest_dim must be a multiple of 8 in"):
            HDCController({**header, "nearest_dim": bad}, arrays)
    with pytest.raises(ValueError, match=r"'projection_matrix' has shape \(3, 128\).*need \(3, 136\)"):
        HDCController({**header, "nearest_dim": 136}, arrays)
    with pytest.raises(ValueError, match="lacks.*scan_bandwidth"):
        HDCController({k: v for k, v in header.items() if k != "scan_bandwidth"}, arrays)
    with pytest.raises(ValueError, match="lacks the array 'pivot_block'"):  # the default permuted pivots' block
        HDCController(header, {k: v for k, v in arrays.items() if k != "pivot_block"})


def test_an_imitation_policy_saves_loads_and_exports_exactly(tmp_path):
    data = demonstrations.record("LidarAvoid-v0", 2, seed=0)
    kwargs = dict(encoder="nearest+circular", dim=1000, history=3, encoder_kwargs=dict(nearest_share=0.25))
    model = HDCImitation("LidarAvoid-v0", seed=0, stop_margin=0.25, policy_kwargs=kwargs).learn(data, epochs=2)
    model.save(tmp_path / "il.zip")
    loaded = HDCImitation.load(tmp_path / "il.zip")
    assert isinstance(loaded.policy.encoder, NearestAndCircularEncoder) and loaded.policy.encoder.nearest_dim == 248
    obs = np.asarray(data["observations"][:200])
    assert th.equal(loaded.policy.encode(th.as_tensor(obs)), model.policy.encode(th.as_tensor(obs)))
    assert np.array_equal(loaded.predict(obs)[0], model.predict(obs)[0])
    controller = HDCController.load(export(loaded, tmp_path / "il.hdc"))
    assert controller.header["stop_margin"] == 0.25
    starts = np.asarray(data["episode_starts"][:200])
    acted = []
    for t, o in enumerate(obs):
        if starts[t]:
            controller.reset()
        acted.append(controller.act(o[0]))
    # the controller's window starts from repeated first scans, as the env's first observation does
    assert np.mean(np.array(acted) == model.predict(obs)[0]) > 0.99
