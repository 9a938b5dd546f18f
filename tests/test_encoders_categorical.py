import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_hdc import HDCQ, BehaviorCloning, HDCImitation, MultiDiscreteEncoder, SinglePassHDC, make_encoder
from sb3_hdc.envs import demonstrations
from sb3_hdc.evaluation import reference_policies, run_episodes

SPACE = spaces.MultiDiscrete([2, 2, 2, 2, 19, 19, 5])


def test_auto_picks_the_categorical_encoding_and_it_keeps_similarity_by_shared_features():
    th.manual_seed(0)
    encoder = make_encoder(SPACE, dim=4096)
    assert isinstance(encoder, MultiDiscreteEncoder) and encoder.frame_shape == (7,)
    base = th.tensor([[0, 1, 0, 1, 9, 9, 4]])
    one_off = th.tensor([[0, 1, 0, 1, 9, 10, 4]])
    unrelated = th.tensor([[1, 0, 1, 0, 0, 18, 0]])
    hvs = encoder.encode_frames(th.cat([base, base, one_off, unrelated]))
    assert set(hvs.unique().tolist()) == {-1.0, 1.0}
    similarity = (hvs @ hvs.T / 4096).numpy()
    assert similarity[0, 1] == 1.0 and similarity[0, 2] > 0.4 and abs(similarity[0, 3]) < 0.1
    # binding value to position: the same values in other features give another hypervector
    swapped = encoder.encode_frames(th.tensor([[1, 0, 0, 1, 9, 9, 4]]))
    assert (swapped @ hvs[0]).item() / 4096 < 0.9


def test_starts_and_bad_values_are_handled_by_feature():
    encoder = MultiDiscreteEncoder([3, 4], dim=64, start=[1, -2])
    assert encoder.encode_frames(th.tensor([[1, -2], [3, 1]])).shape == (2, 64)
    with pytest.raises(ValueError, match="feature 1 is 2, outside its values -2..1"):
        encoder.encode_frames(th.tensor([[1, 2]]))
    with pytest.raises(ValueError, match="feature 0 is 2.7, not an integer"):
        encoder.encode_frames(th.tensor([[2.7, 0.0]]))
    with pytest.raises(ValueError, match="nvec must be"):
        MultiDiscreteEncoder([], dim=64)
    with pytest.raises(ValueError, match="MultiDiscrete"):
        make_encoder(spaces.MultiDiscrete([[2, 3], [4, 5]]), dim=64)
    with pytest.raises(ValueError, match="kappa=3 is not used"):
        make_encoder(SPACE, dim=64, kappa=3)


def test_hdcq_learns_to_stop_crashing_on_the_multidiscrete_gridnav_and_saves_safely(tmp_path):
    def crash_share(policy) -> float:  # a return below 0 is a move into an obstacle or off the grid
        episodes = run_episodes(policy, gym.make("GridNav-v0", observation="multidiscrete"), 40, seed=1000)
        return float(np.mean(episodes["returns"] < 0))

    env = gym.make("GridNav-v0", observation="multidiscrete")
    assert env.observation_space == SPACE
    model = HDCQ("HDCPolicy", env, policy_kwargs=dict(dim=512), learning_starts=50, seed=0)
    untrained = crash_share(model)  # every action's score 0: the tie rule drives one way until it hits something
    model.learn(500)
    assert isinstance(model.policy.encoder, MultiDiscreteEncoder)
    random = crash_share(reference_policies("GridNav-v0")["random"])
    assert min(untrained, random) > 0.8 and crash_share(model) < 0.1  # 0.95, 0.925 and 0.0 when written
    obs = np.stack([gym.make("GridNav-v0", observation="multidiscrete").reset(seed=s)[0] for s in range(4)])
    actions = model.predict(obs, deterministic=True)[0]
    assert all(model.action_space.contains(int(a)) for a in actions)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing pickled: it loads without trusted
        model.save(tmp_path / "md.zip")
    loaded = HDCQ.load(tmp_path / "md.zip")
    assert loaded.observation_space == SPACE and np.array_equal(loaded.predict(obs, deterministic=True)[0], actions)


def test_imitation_on_categorical_features_beats_the_majority_class():
    kwargs = dict(observation="multidiscrete")
    data = demonstrations.record("GridNav-v0", 20, seed=0, env_kwargs=kwargs)
    test = demonstrations.record("GridNav-v0", 10, seed=500, env_kwargs=kwargs)
    model = HDCImitation(gym.make("GridNav-v0", **kwargs), seed=0, negative_action=None, policy_kwargs=dict(dim=2048))
    model.learn(data, epochs=10)
    accuracy = float(np.mean(model.predict(test["observations"], deterministic=True)[0] == test["actions"]))
    majority = float(np.mean(test["actions"] == np.bincount(data["actions"]).argmax()))
    assert accuracy > majority + 0.1


def test_bc_and_single_pass_take_categories_one_hot_and_by_value_hypervectors():
    kwargs = dict(observation="multidiscrete")
    data = demonstrations.record("GridNav-v0", 20, seed=0, env_kwargs=kwargs)
    test = demonstrations.record("GridNav-v0", 10, seed=500, env_kwargs=kwargs)
    env = gym.make("GridNav-v0", **kwargs)
    majority = float(np.mean(test["actions"] == np.bincount(data["actions"]).argmax()))
    bc = BehaviorCloning(env, seed=0, negative_action=None, net_arch=(64, 64)).learn(data)
    # one input per category: 2 + 2 + 2 + 2 + 19 + 19 + 5
    assert bc.policy.n_inputs == int(env.observation_space.nvec.sum())
    one_hot = bc.policy.net[0].weight.shape[1]
    assert one_hot == bc.policy.n_inputs
    single = SinglePassHDC(env, dim=2048, seed=0).learn(data)
    assert isinstance(single.policy.encoder, MultiDiscreteEncoder)
    for model in (bc, single):
        accuracy = float(np.mean(model.predict(test["observations"], deterministic=True)[0] == test["actions"]))
        assert accuracy > majority + 0.1, type(model).__name__
