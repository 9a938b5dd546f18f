"""``CorridorEncoder``: LiDAR scans encoded by the free corridor length in each move direction."""

import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_hdc.envs.robot import LENGTH, WIDTH

from benchmarks.nav2_ceiling import ReactiveNav, rule_demonstrations
from sb3_hdc import (
    HDCQ,
    CorridorEncoder,
    envs,  # noqa: F401  (registers the tasks)
    make_encoder,
)
from sb3_hdc.deploy import HDCController, export
from sb3_hdc.hypervectors import cosine_similarity


def one_post(bearing: float, distance: float, n_beams: int = 720, max_range: float = 12.0) -> np.ndarray:
    """A scan of free space but one return at ``bearing`` (rad) and ``distance`` (m)."""
    scan = np.full(n_beams, max_range, np.float32)
    scan[round(bearing / (2 * math.pi) * n_beams) % n_beams] = distance
    return scan


def test_free_corridors_are_what_the_scan_only_rule_reads():
    env = gym.make("LidarNav2-v0")
    half_width = math.hypot(LENGTH, WIDTH) / 2 + 0.05  # the rule's corridor
    encoder = make_encoder(env.observation_space, "corridors", dim=256, history=1, half_width=half_width)
    assert isinstance(encoder, CorridorEncoder) and encoder.max_range == 12.0
    rule = ReactiveNav(env, goal_known=False)
    scans = np.asarray(rule_demonstrations("LidarNav2-v0", 1, seed=3)["observations"][:100])[:, 0]
    expected = [[min(rule.free_distance(s.astype(np.float64), k * math.pi / 4), 3.0) for k in range(8)] for s in scans]
    got = encoder.free_corridors(th.as_tensor(scans)).numpy()
    assert np.abs(got - np.array(expected)).mean() < 1e-3 and np.abs(got - np.array(expected)).max() < 0.05
    assert (got < 3.0).any() and (got == 3.0).any()  # blocked and free corridors both occur


def test_a_return_blocks_only_the_corridors_it_lies_in():
    encoder = CorridorEncoder(720, dim=256, max_range=12.0)
    free = encoder.free_corridors(th.as_tensor(one_post(math.pi / 2, 1.0))[None])[0]  # 1 m to the left
    assert free[2] == pytest.approx(1.0, abs=1e-4)  # direction 2: 90 degrees
    assert th.all(free[[0, 4, 6]] == 3.0)  # ahead, behind, right: free up to the cap
    # diagonals: the point is 0.71 m along and 0.71 m across them, outside the 0.224 m half-width
    assert th.all(free[[1, 3]] == 3.0)


def test_scans_with_the_same_free_moves_are_alike_whatever_else_they_show():
    encoder = CorridorEncoder(720, dim=4096, max_range=12.0)
    near_left = one_post(math.pi / 2, 1.0)
    other_wall = near_left.copy()
    other_wall[300:330] = 6.0  # a far return behind on the left: every corridor still reads the same up to 3 m
    moved = one_post(0.0, 1.0)  # the return ahead instead
    h, h_other, h_moved = (encoder.encode_frames(th.as_tensor(s)[None]) for s in (near_left, other_wall, moved))
    assert float(cosine_similarity(h, h_other)) > 0.99
    assert float(cosine_similarity(h, h_moved)) < 0.7


def test_bad_arguments_and_scans_are_refused_by_name():
    for kwargs, words in (
        (dict(n_directions=0), "n_directions"),
        (dict(half_width=0.0), "half_width"),
        (dict(cap=float("nan")), "cap"),
        (dict(bandwidth=-1.0), "bandwidth"),
    ):
        with pytest.raises(ValueError, match=words):
            CorridorEncoder(720, dim=256, **kwargs)
    encoder = CorridorEncoder(720, dim=256, max_range=12.0)
    with pytest.raises(ValueError, match="NaN"):
        encoder.encode_frames(th.full((1, 720), float("nan")))
    with pytest.raises(ValueError, match="kappa"):
        make_encoder(gym.make("LidarNav2-v0").observation_space, "corridors", dim=256, kappa=10)


def test_hdcq_trains_saves_reloads_and_exports_with_it(tmp_path):
    model = HDCQ(
        "HDCPolicy", "LidarNav2-v0", policy_kwargs=dict(encoder="corridors", dim=256, history=2), learning_starts=50, seed=0
    )
    model.learn(120)
    model.save(tmp_path / "hdcq.zip")
    loaded = HDCQ.load(tmp_path / "hdcq.zip")
    assert isinstance(loaded.policy.encoder, CorridorEncoder) and loaded.policy.encoder.history == 2
    obs = np.stack([gym.make("LidarNav2-v0").reset(seed=s)[0] for s in range(4)])
    assert th.equal(loaded.policy.encode(th.as_tensor(obs)), model.policy.encode(th.as_tensor(obs)))
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    controller = HDCController.load(export(model, tmp_path / "policy.hdc"))
    assert controller.header["encoder"] == "corridors" and controller.header["n_directions"] == 8
    stacked = obs[0]  # the controller's window starts from the newest scan repeated, as the envs' first observation
    start = np.repeat(stacked[:1], len(stacked), axis=0)
    action = controller.act(stacked[0])
    assert action == int(model.predict(start, deterministic=True)[0])
