import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from sb3_hdc import HDCQ, CircularEncoder, HDCPolicy, HDCReplayBuffer, PrioritizedHDCReplayBuffer, RFFEncoder
from sb3_hdc.deploy.runtime import PolicyStreamingActor
from sb3_hdc.encoders import DiscreteEncoder
from sb3_hdc.hdcq.hdcq import td_loss
from sb3_hdc.hdcq.policies import StreamingActor
from tests.lidar_stub import StubLidarEnv

SMALL = dict(dim=256)


def small_model(env=None, **kwargs):
    env = StubLidarEnv() if env is None else env
    kwargs.setdefault("policy_kwargs", SMALL)
    kwargs.setdefault("learning_starts", 20)
    kwargs.setdefault("buffer_size", 500)
    kwargs.setdefault("batch_size", 16)
    return HDCQ("HDCPolicy", env, **kwargs)


def test_one_line_usage_with_env_id():
    model = HDCQ("LidarEnv", policy_kwargs=SMALL, learning_starts=10)
    assert isinstance(model.policy, HDCPolicy) and isinstance(model.policy.encoder, CircularEncoder)
    assert isinstance(model.replay_buffer, PrioritizedHDCReplayBuffer)
    assert model.learn(30) is model


def test_positional_and_keyword_forms():
    assert isinstance(HDCQ("HDCPolicy", "CartPole-v1", policy_kwargs=SMALL).policy.encoder, RFFEncoder)
    model = HDCQ(policy="HDCPolicy", env="CartPole-v1", policy_kwargs=SMALL, learning_rate=0.1, seed=0)
    assert model.learning_rate == 0.1
    assert HDCQ(HDCPolicy, gym.make("CartPole-v1"), policy_kwargs=SMALL).policy_class is HDCPolicy


def test_policy_kwargs_reach_the_encoder():
    model = small_model(policy_kwargs=dict(dim=128, kappa=6, history=2, encoder_kwargs=dict(bandwidth=3.0)))
    encoder = model.policy.encoder
    assert (encoder.dim, encoder.kappa, encoder.history, encoder.bandwidth) == (128, 6, 2, 3.0)
    assert model.policy.action_hypervectors.shape == (9, 128)


def test_learn_with_callback_progress_bar_and_continuation():
    calls = []

    class Count(BaseCallback):
        def _on_step(self) -> bool:
            calls.append(self.num_timesteps)
            return True

    model = small_model()
    model.learn(40, callback=Count(), progress_bar=True)
    assert model.num_timesteps == 40 and len(calls) == 40
    model.learn(20, reset_num_timesteps=False)
    assert model.num_timesteps == 60
    assert model._n_updates == 60 - 20  # train_freq=1, gradient_steps=1, from learning_starts


def test_nothing_is_learned_before_learning_starts():
    model = small_model(learning_starts=50)
    model.learn(40)
    assert model._n_updates == 0 and th.count_nonzero(model.policy.action_hypervectors) == 0


@pytest.mark.parametrize(
    ("train_freq", "gradient_steps", "expected"),
    [(4, 1, 10), ((2, "step"), 3, 60), (4, -1, 40), ((1, "episode"), 1, None)],
)
def test_train_freq_forms(train_freq, gradient_steps, expected):
    # the stub ends an episode only at a crash, which a learned 'stop' can put off for ever: cap its length
    env = TimeLimit(StubLidarEnv(), max_episode_steps=10)
    model = small_model(env, learning_starts=0, train_freq=train_freq, gradient_steps=gradient_steps)
    model.learn(40)
    if expected is None:  # one update per finished episode
        assert model._n_updates == model._episode_num or model._n_updates == model._episode_num + 1
        assert model._n_updates >= 1
    else:
        assert model._n_updates == expected


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_multi_env_update_counts_and_target_copies(vec_env_cls):
    env = make_vec_env(StubLidarEnv, n_envs=2, vec_env_cls=vec_env_cls)
    model = small_model(env, learning_starts=0, train_freq=2, gradient_steps=1, target_update_interval=8)
    target_copies = []
    update_target = model.policy.update_target
    model.policy.update_target = lambda: (target_copies.append(model.num_timesteps), update_target())
    model.learn(40)
    env.close()
    # 20 env.step calls of 2 envs; train every 2 calls -> 10 updates
    assert model.num_timesteps == 40 and model._n_updates == 10
    assert model.replay_buffer.size() == 20 and model.replay_buffer.n_envs == 2
    # target refreshed every 8 // 2 = 4 calls, i.e. every 8 transitions
    assert target_copies == [8, 16, 24, 32, 40]


def one_gradient_step(model, batch_size, before_step=None):
    """
    Random A and A', then one train() step; returns A before it and the mini-batch it drew
    (``before_step(batch)``, if given, is called between the draw and the step).
    """
    if isinstance(model.replay_buffer, PrioritizedHDCReplayBuffer):
        model.replay_buffer.flush_surprise()  # pending priorities: under the hypervectors they were stored with
        model.replay_buffer.anneal(model._current_progress_remaining)  # the importance exponent train() uses
    model.policy.action_hypervectors.normal_()
    model.policy.target_action_hypervectors.normal_()
    before = model.policy.action_hypervectors.clone()
    np.random.seed(0)
    batch = model.replay_buffer.sample(batch_size)
    if before_step is not None:
        before_step(batch)
    np.random.seed(0)  # train() draws the same mini-batch
    model.train(gradient_steps=1, batch_size=batch_size)
    return before, batch


def test_update_rule_matches_the_paper_equation():
    model = small_model(learning_starts=0, batch_size=1, replay_buffer_class=HDCReplayBuffer, learning_rate=0.3)
    model.learn(5)
    policy = model.policy
    before, batch = one_gradient_step(model, batch_size=1)
    e_t, e_next = batch.encodings[0], batch.next_encodings[0]
    a, r, done = int(batch.actions), float(batch.rewards), float(batch.dones)
    q_pred = before[a] @ e_t
    q_true = r + model.gamma * (1 - done) * (policy.target_action_hypervectors @ e_next).max()
    expected = before.clone()
    expected[a] += 0.3 * (q_true - q_pred) * e_t
    assert th.allclose(policy.action_hypervectors, expected, atol=1e-5)


@pytest.mark.parametrize("buffer_class", [HDCReplayBuffer, PrioritizedHDCReplayBuffer])
def test_n_step_update_bootstraps_from_the_last_step_of_the_return(buffer_class):
    model = small_model(learning_starts=0, batch_size=1, replay_buffer_class=buffer_class, n_steps=3, learning_rate=0.3)
    assert model.replay_buffer.n_steps == 3 and model.replay_buffer.gamma == model.gamma
    model.learn(30)
    policy = model.policy
    before, batch = one_gradient_step(model, batch_size=1)
    e_t, e_last = batch.encodings[0], batch.next_encodings[0]
    a, r, done, discount = int(batch.actions), float(batch.rewards), float(batch.dones), float(batch.discounts)
    assert min(abs(discount - model.gamma**k) for k in (1, 2, 3)) < 1e-6
    q_true = r + discount * (1 - done) * (policy.target_action_hypervectors @ e_last).max()
    weight = 1.0 if batch.weights is None else float(batch.weights)
    expected = before.clone()
    expected[a] += 0.3 * weight * (q_true - before[a] @ e_t) * e_t
    assert th.allclose(policy.action_hypervectors, expected, atol=1e-5)


def test_n_steps_reach_the_buffer_and_survive_save_load(tmp_path):
    model = small_model(n_steps=4, gamma=0.95, seed=2)
    model.learn(60)
    model.save(tmp_path / "hdcq")
    loaded = HDCQ.load(tmp_path / "hdcq", env=StubLidarEnv())
    assert loaded.n_steps == 4 and loaded.replay_buffer.n_steps == 4 and loaded.replay_buffer.gamma == 0.95
    loaded = HDCQ.load(tmp_path / "hdcq", env=StubLidarEnv(), custom_objects={"gamma": 0.9})
    assert loaded.replay_buffer.gamma == 0.9  # the returns are discounted as the model bootstraps
    # SB3's way for a custom buffer class: n_steps in replay_buffer_kwargs
    assert small_model(replay_buffer_kwargs={"n_steps": 2}).n_steps == 2
    with pytest.raises(ValueError, match="disagree"):
        small_model(n_steps=3, replay_buffer_kwargs={"n_steps": 2})
    with pytest.raises(ValueError, match="gamma"):
        small_model(gamma=0.9, replay_buffer_kwargs={"gamma": 0.99})
    with pytest.raises(ValueError, match="n_steps"):
        small_model(n_steps=0)


@pytest.mark.parametrize("average_per_action", [False, True])
def test_batch_update_averages_over_the_batch_or_each_action(average_per_action):
    model = small_model(
        learning_starts=0,
        batch_size=16,
        replay_buffer_class=HDCReplayBuffer,
        average_per_action=average_per_action,
        exploration_final_eps=1.0,  # random actions: several in every mini-batch
    )
    model.learn(40)
    policy = model.policy
    before, batch = one_gradient_step(model, batch_size=16)
    actions = batch.actions.long().reshape(-1)
    q_pred = (before[actions] * batch.encodings).sum(dim=1)
    next_q = (batch.next_encodings @ policy.target_action_hypervectors.T).max(dim=1).values
    q_true = batch.rewards.reshape(-1) + model.gamma * (1 - batch.dones.reshape(-1)) * next_q
    expected = before.clone()
    for a in actions.unique():
        mine = actions == a
        divisor = int(mine.sum()) if average_per_action else len(actions)
        expected[a] += model.learning_rate * ((q_true - q_pred)[mine, None] * batch.encodings[mine]).sum(0) / divisor
    assert len(actions.unique()) > 1  # the two rules differ only if some action is drawn less than 16 times
    assert th.allclose(policy.action_hypervectors, expected, atol=1e-5)


@pytest.mark.parametrize("average_per_action", [False, True])
def test_prioritized_update_weights_each_sample_by_its_importance(average_per_action):
    model = small_model(
        learning_starts=0,
        batch_size=16,
        average_per_action=average_per_action,
        exploration_final_eps=1.0,  # random actions: several in every mini-batch
        replay_buffer_kwargs=dict(alpha=1.0),
        seed=0,  # unseeded, a run can draw a mini-batch of one action (alpha 1: a few samples dominate); CI did once
    )
    assert type(model.replay_buffer) is PrioritizedHDCReplayBuffer
    model.learn(40)
    buffer, policy = model.replay_buffer, model.policy
    buffer.flush_surprise()
    n = buffer.size()
    priorities = buffer.tree[np.arange(n)].copy()
    before, batch = one_gradient_step(model, batch_size=16)
    # the importance weights, from the stored priorities: (N * P(i)) ** -beta over their batch maximum
    beta = buffer.importance_exponent
    assert beta == pytest.approx(1.0)  # annealed to the end of training
    weights = (n * priorities[batch.indices] / priorities.sum()) ** -beta
    weights /= weights.max()
    assert np.allclose(batch.weights.numpy().ravel(), weights, rtol=1e-5)
    assert weights.min() < 0.9  # they differ, so a step that ignored them would be caught
    # A_(a_t) += lr * w * (q_true - q_pred) * E_t, mean over the mini-batch (or over each action's samples)
    actions = batch.actions.long().reshape(-1)
    q_pred = (before[actions] * batch.encodings).sum(dim=1)
    next_q = (batch.next_encodings @ policy.target_action_hypervectors.T).max(dim=1).values
    q_true = batch.rewards.reshape(-1) + model.gamma * (1 - batch.dones.reshape(-1)) * next_q
    step = th.as_tensor(weights, dtype=th.float32) * (q_true - q_pred)
    expected = before.clone()
    for a in actions.unique():
        mine = actions == a
        divisor = int(mine.sum()) if average_per_action else len(actions)
        expected[a] += model.learning_rate * (step[mine, None] * batch.encodings[mine]).sum(0) / divisor
    assert len(actions.unique()) > 1
    assert th.allclose(policy.action_hypervectors, expected, atol=1e-5)
    # and the sampled transitions' priorities become (|q_true - q_pred| + epsilon) ** alpha
    surprise = (q_true - q_pred).abs().double().numpy()
    # float32 rounding of the Q-values (dot products of random normal hypervectors, summed in another order by
    # train()) reaches 1e-5 of their size; a wrong rule (no epsilon, the updated A) differs by 0.01 or more
    scale = float(q_true.abs().max() + q_pred.abs().max())
    expected_priorities = (surprise + buffer.epsilon) ** buffer.alpha
    assert np.allclose(buffer.tree[batch.indices], expected_priorities, rtol=1e-5, atol=1e-5 * scale)


def test_huber_delta_clips_the_td_error_in_the_step_but_not_in_the_surprise():
    model = small_model(
        learning_starts=0,
        batch_size=16,
        exploration_final_eps=1.0,
        replay_buffer_kwargs=dict(alpha=1.0),
        huber_delta=1.5,
    )
    model.learn(40)
    buffer, policy = model.replay_buffer, model.policy

    def errors(batch, action_hypervectors):
        q_pred = (action_hypervectors[batch.actions.long().reshape(-1)] * batch.encodings).sum(dim=1)
        next_q = (batch.next_encodings @ policy.target_action_hypervectors.T).max(dim=1).values
        return batch.rewards.reshape(-1) + model.gamma * (1 - batch.dones.reshape(-1)) * next_q - q_pred, q_pred

    def threshold_inside_the_batch(batch):  # the random hypervectors' errors differ between CPUs: a threshold among them
        model.huber_delta = float(errors(batch, policy.action_hypervectors)[0].abs().median())

    before, batch = one_gradient_step(model, batch_size=16, before_step=threshold_inside_the_batch)
    actions = batch.actions.long().reshape(-1)
    td_errors, q_pred = errors(batch, before)
    delta = model.huber_delta
    assert (td_errors.abs() > delta).any() and (td_errors.abs() < delta).any()  # the clip bites on some samples only
    step = batch.weights.reshape(-1) * td_errors.clamp(-delta, delta)
    expected = before.clone()
    for a in actions.unique():
        mine = actions == a
        expected[a] += model.learning_rate * (step[mine, None] * batch.encodings[mine]).sum(0) / len(actions)
    assert th.allclose(policy.action_hypervectors, expected, atol=1e-5)
    # the surprise that sets the priorities is the unclipped |q_true - q_pred|
    scale = float(td_errors.abs().max() + q_pred.abs().max())
    expected_priorities = (td_errors.abs().double().numpy() + buffer.epsilon) ** buffer.alpha
    assert np.allclose(buffer.tree[batch.indices], expected_priorities, rtol=1e-5, atol=1e-5 * scale)
    # train/loss is the Huber loss: quadratic within the threshold, linear beyond
    small, large = th.tensor([0.3, -0.3]), th.tensor([2.0, -2.0])
    assert th.allclose(td_loss(small, 0.5), 0.5 * small**2) and th.allclose(
        td_loss(large, 0.5), th.full((2,), 0.5 * (2.0 - 0.25))
    )
    assert th.allclose(td_loss(large, None), 0.5 * large**2)


def test_huber_delta_is_checked_and_survives_save_load(tmp_path):
    for bad in (0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="huber_delta"):
            small_model(huber_delta=bad)
    with pytest.raises(TypeError, match="huber_delta"):
        small_model(huber_delta="1")
    model = small_model(huber_delta=2, learning_starts=0, seed=3)
    assert model.huber_delta == 2.0 and small_model().huber_delta is None  # the paper's rule by default
    model.learn(50)
    model.save(tmp_path / "hdcq")
    assert HDCQ.load(tmp_path / "hdcq").huber_delta == 2.0
    assert 0 <= model.logger.name_to_value["train/clip_fraction"] <= 1
    assert "train/clip_fraction" not in small_model(learning_starts=0).learn(50).logger.name_to_value
    # a huge threshold never clips: the same run as the paper's rule
    runs = [small_model(learning_starts=0, seed=4, huber_delta=delta).learn(60) for delta in (None, 1e30)]
    assert th.equal(runs[0].policy.action_hypervectors, runs[1].policy.action_hypervectors)


def test_predict_shapes_and_epsilon_greedy():
    model = small_model()
    model.learn(30)
    env = StubLidarEnv()
    obs, _ = env.reset(seed=0)
    action, state = model.predict(obs, deterministic=True)
    assert action.shape == () and state is None and env.action_space.contains(int(action))
    actions, _ = model.predict(np.stack([obs] * 5), deterministic=True)
    assert actions.shape == (5,) and len(set(actions.tolist())) == 1
    model.exploration_rate = 1.0
    np.random.seed(0)
    random_actions = {int(model.predict(obs)[0]) for _ in range(60)}
    assert len(random_actions) > 5
    with pytest.raises(ValueError):
        model.predict(np.zeros((3, 10), dtype=np.float32))


def test_streaming_actor_matches_predict():
    model = small_model(learning_starts=0)
    model.learn(60)
    env = StubLidarEnv()
    obs, _ = env.reset(seed=1)
    actor = model.policy.streaming_actor()
    assert actor.reset(obs) == int(model.predict(obs, deterministic=True)[0])
    for action in [1, 2, 3, 0, 5]:
        obs, *_ = env.step(action)
        assert actor.act(obs[0]) == int(model.predict(obs, deterministic=True)[0])


def test_streaming_actor_on_the_cpu_is_the_numpy_runtime_and_follows_every_update():
    model = small_model(learning_starts=0, train_freq=1, gradient_steps=1)
    actor = model.policy.streaming_actor()
    assert isinstance(actor, PolicyStreamingActor)
    env = StubLidarEnv()
    obs, _ = env.reset(seed=2)
    assert actor.reset(obs) == int(model.predict(obs, deterministic=True)[0])
    rng = np.random.default_rng(0)
    for step in range(30):
        if step % 5 == 0:
            before = model.policy.action_hypervectors.clone()
            model.learn(10, reset_num_timesteps=False)  # updates the hypervectors in place
            assert not th.equal(before, model.policy.action_hypervectors)
        if step == 15:
            model.policy.action_hypervectors.normal_()  # any in-place change, not only an update
        obs, *_ = env.step(int(rng.integers(0, 9)))
        assert actor.act(obs[0]) == int(model.predict(obs, deterministic=True)[0]), step


def test_streaming_actor_follows_an_imitation_models_stop_margin():
    from sb3_hdc import HDCImitation

    env = StubLidarEnv()
    model = HDCImitation(env, seed=0, policy_kwargs=SMALL)
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(1))
    actor = model.policy.streaming_actor()
    obs, _ = env.reset(seed=0)
    actor.reset(obs)
    stops = {}
    for margin in (0.0, 10.0):  # 10: 'stop' unless the best action wins by ten times its similarity: always stop
        model.stop_margin = margin
        decisions = []
        for step in range(12):
            obs, _, terminated, truncated, _ = env.step(step % 9)
            if terminated or truncated:
                obs, _ = env.reset(seed=step)
                decisions.append(actor.reset(obs))
            else:
                decisions.append(actor.act(obs[0]))
            assert decisions[-1] == int(model.predict(obs, deterministic=True)[0])
        stops[margin] = decisions.count(0)
    assert stops[10.0] == 12 and stops[0.0] < 12


def test_streaming_actor_of_an_encoder_subclass_is_the_torch_one():
    class Shifted(CircularEncoder):  # encodes otherwise than the circular twin would
        def encode_frames(self, frames):
            return super().encode_frames(frames.flip(-1))

    space = StubLidarEnv().observation_space
    model = small_model(policy_kwargs=dict(encoder=Shifted, dim=256, kappa=8))
    assert isinstance(model.policy.encoder, Shifted)
    assert type(model.policy.streaming_actor()) is StreamingActor and space.shape[0] == model.policy.encoder.history


def test_streaming_actor_takes_new_encoder_bases_at_reset():
    model, other = small_model(seed=0), small_model(seed=1)
    other.policy.action_hypervectors.normal_()
    actor = model.policy.streaming_actor()
    obs, _ = StubLidarEnv().reset(seed=3)
    actor.reset(obs)
    model.policy.load_state_dict(other.policy.state_dict())  # new bases and hypervectors, copied in place
    assert actor.reset(obs) == int(model.predict(obs, deterministic=True)[0])
    assert np.allclose(actor.scores(), model.policy.q_values(model.policy.encode(th.as_tensor(obs)[None]))[0], atol=1e-4)


def test_save_load_restores_model_exactly(tmp_path):
    # SB3's schedule classes are saved in a safe form (a lambda would be pickled: see test_serialization.py)
    model = small_model(seed=1, learning_rate=LinearSchedule(0.1, 0.0, 1.0), average_per_action=True)
    model.learn(80)
    obs = np.stack([StubLidarEnv().reset(seed=s)[0] for s in range(6)])
    model.save(tmp_path / "hdcq")
    loaded = HDCQ.load(tmp_path / "hdcq", env=StubLidarEnv())
    for name, tensor in model.policy.state_dict().items():
        assert th.equal(tensor, loaded.policy.state_dict()[name]), name
    assert np.array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    assert loaded.lr_schedule(0.5) == pytest.approx(0.05)
    assert loaded.exploration_schedule(0.5) == model.exploration_schedule(0.5)
    assert loaded.num_timesteps == 80 and loaded.policy.device.type == "cpu" and loaded.average_per_action
    loaded.learn(20, reset_num_timesteps=False)


def test_get_and_set_parameters_roundtrip():
    model = small_model(seed=0)
    model.learn(60)
    params = model.get_parameters()
    assert set(params) == {"policy"}
    other = small_model(seed=5)
    other.set_parameters(params)
    for name, tensor in model.policy.state_dict().items():
        assert th.equal(tensor, other.policy.state_dict()[name])


def test_set_env_and_seeded_determinism():
    def run(seed):
        model = small_model(StubLidarEnv(), seed=seed, learning_starts=10)
        model.learn(60)
        return model

    a, b, c = run(3), run(3), run(4)
    assert th.equal(a.policy.action_hypervectors, b.policy.action_hypervectors)
    assert th.equal(a.policy.encoder.pivots, b.policy.encoder.pivots)
    assert not th.equal(a.policy.encoder.pivots, c.policy.encoder.pivots)
    a.set_env(StubLidarEnv())
    a.learn(10, reset_num_timesteps=False)
    with pytest.raises(ValueError):
        a.set_env(gym.make("CartPole-v1"))


def test_uniform_buffer_for_the_ablation_has_the_same_protocol():
    model = small_model(replay_buffer_class=HDCReplayBuffer, learning_starts=10)
    model.learn(40)
    assert type(model.replay_buffer) is HDCReplayBuffer and model._n_updates == 30
    assert th.count_nonzero(model.policy.action_hypervectors) > 0
    batch = model.replay_buffer.sample(4)
    assert batch.weights is None and batch.indices.shape == (4,)  # uniform: no importance weights
    assert model.replay_buffer.importance_exponent is None
    with pytest.raises(ValueError, match="HDCReplayBuffer subclass"):
        small_model(replay_buffer_class=ReplayBuffer)  # raw observations: refused, with what is accepted


def test_discrete_observations_and_replay_buffer_kwargs():
    model = HDCQ(
        "HDCPolicy", "FrozenLake-v1", policy_kwargs=SMALL, learning_starts=10, replay_buffer_kwargs=dict(alpha=0.3), seed=0
    )
    assert model.replay_buffer.alpha == 0.3
    encoder = model.policy.encoder
    assert isinstance(encoder, DiscreteEncoder) and encoder.n_values == 16
    model.learn(40)
    assert model._n_updates == 30
    # each state is one codebook row: distinct states get nearly orthogonal unit encodings, and the
    # buffer's encodings are exactly those of states the agent saw
    states = encoder(th.arange(16))
    assert th.allclose(states.norm(dim=1), th.ones(16)) and (states @ states.T - th.eye(16)).abs().max() < 0.3
    buffer = model.replay_buffer
    encodings, next_encodings = buffer.encodings(np.arange(buffer.size()), np.zeros(buffer.size(), dtype=np.int64))
    for stored in (encodings, next_encodings):
        assert th.allclose((stored @ states.T).max(dim=1).values, th.ones(len(stored)), atol=1e-5)
    # alpha reaches the priorities: after a train step, those of the sampled transitions are
    # (|q_true - q_pred| + epsilon) ** 0.3
    before, batch = one_gradient_step(model, batch_size=model.batch_size)
    q_pred = (before[batch.actions.long().reshape(-1)] * batch.encodings).sum(dim=1)
    next_q = (batch.next_encodings @ model.policy.target_action_hypervectors.T).max(dim=1).values
    q_true = batch.rewards.reshape(-1) + model.gamma * (1 - batch.dones.reshape(-1)) * next_q
    expected = ((q_true - q_pred).abs().double().numpy() + buffer.epsilon) ** 0.3
    assert np.allclose(buffer.tree[batch.indices], expected, rtol=1e-5)
    assert not np.allclose(buffer.tree[batch.indices], expected**2, rtol=1e-2)  # not the default alpha=0.6
    # a state's greedy action is the one of highest <A_a, E(state)>
    q_values = states @ model.policy.action_hypervectors.T
    assert len(set(q_values.argmax(dim=1).tolist())) > 1
    assert np.array_equal(model.predict(np.arange(16), deterministic=True)[0], q_values.argmax(dim=1).numpy())


class _BoxActionEnv(StubLidarEnv):
    def __init__(self):
        super().__init__()
        self.action_space = spaces.Box(-1, 1, (2,))


class _DictObsEnv(gym.Env):
    observation_space = spaces.Dict({"scan": spaces.Box(0, 1, (8,))})
    action_space = spaces.Discrete(2)


class _ImageObsEnv(gym.Env):
    observation_space = spaces.Box(0, 255, (3, 16, 16), np.uint8)
    action_space = spaces.Discrete(2)


def test_unsupported_spaces_raise_clear_errors():
    with pytest.raises(AssertionError, match="Discrete"):
        HDCQ("HDCPolicy", _BoxActionEnv())
    with pytest.raises(ValueError, match="Unsupported observation space Dict"):
        HDCQ("HDCPolicy", _DictObsEnv())
    with pytest.raises(ValueError, match="Unsupported observation space Box"):
        HDCQ("HDCPolicy", _ImageObsEnv())
    with pytest.raises(ValueError, match="replay_buffer_class"):
        HDCQ("HDCPolicy", StubLidarEnv(), replay_buffer_class=dict)


def test_tensorboard_logging(tmp_path):
    model = small_model(tensorboard_log=str(tmp_path), learning_starts=5)
    model.learn(60, log_interval=1)
    run_dirs = [p.name for p in tmp_path.iterdir()]
    assert run_dirs == ["HDCQ_1"]
    assert any(f.name.startswith("events.out.tfevents") for f in (tmp_path / "HDCQ_1").iterdir())
    logged = model.logger.name_to_value
    for key in ("train/loss", "train/learning_rate", "train/surprise", "train/action_hv_norm"):
        assert key in logged or key in _last_dumped(tmp_path / "HDCQ_1"), key


def _last_dumped(run_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(run_dir))
    accumulator.Reload()
    return set(accumulator.Tags()["scalars"])


def test_device_is_reported_from_hypervectors():
    model = small_model(device="cpu")
    assert model.policy.device.type == "cpu" and model.device.type == "cpu"


@pytest.mark.skipif(not th.cuda.is_available(), reason="needs CUDA")
def test_cuda_device():
    model = small_model(device="cuda")
    assert model.policy.device.type == "cuda"
    model.learn(40)
    assert model.policy.action_hypervectors.is_cuda


def test_rollout_actions_from_the_buffer_cache_equal_predict():
    model = small_model(learning_starts=10, seed=2)
    model.learn(80)
    assert model.replay_buffer.last_encoding(0, model._last_obs[0]) is not None  # the cache is used
    greedy = model._greedy_rollout_actions(model._last_obs)
    assert np.array_equal(greedy, model.predict(model._last_obs, deterministic=True)[0])
    # an observation the buffer has not seen is encoded in full
    other = np.stack([StubLidarEnv().reset(seed=9)[0]])
    assert np.array_equal(model._greedy_rollout_actions(other), model.predict(other, deterministic=True)[0])


@pytest.mark.parametrize("n_threads", [1, 2, None])
def test_learn_and_predict_run_on_the_models_threads_and_restore_the_callers(n_threads):
    seen = []

    class Threads(BaseCallback):
        def _on_step(self) -> bool:
            seen.append(th.get_num_threads())
            return True

    callers = th.get_num_threads()
    th.set_num_threads(3)
    try:
        model = small_model(n_threads=n_threads)
        model.learn(30, callback=Threads())
        assert set(seen) == {3 if n_threads is None else n_threads}
        assert th.get_num_threads() == 3
        model.predict(model.observation_space.sample(), deterministic=True)
        assert th.get_num_threads() == 3
    finally:
        th.set_num_threads(callers)


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2", True])
def test_bad_thread_counts_are_refused(bad):
    with pytest.raises(ValueError, match="n_threads"):
        small_model(n_threads=bad)


_TRAIN_AND_DIGEST = """
import hashlib
from sb3_hdc import HDCQ
model = HDCQ("HDCPolicy", "CartPole-v1", seed=0, learning_starts=50, buffer_size=1000, batch_size=32,
             policy_kwargs=dict(dim=512))
model.learn(400)
print(hashlib.sha256(model.policy.action_hypervectors.numpy().tobytes()).hexdigest())
"""


@pytest.mark.skipif(not th.backends.mkl.is_available(), reason="MKL's instruction sets are what differ between CPUs here")
def test_pinned_float_paths_repeat_a_seeded_run_across_instruction_sets():
    # A seeded run repeats exactly on one CPU; another CPU's vector width rounds sums differently
    # (MKL_ENABLE_INSTRUCTIONS stands in for it). The pins (docs/reproducing-the-paper.md) make the run the same on both.
    import os
    import subprocess
    import sys

    def digest(instructions: str, pinned: bool) -> str:
        env = {**os.environ, "MKL_ENABLE_INSTRUCTIONS": instructions, "OMP_NUM_THREADS": "1"}
        env.pop("MKL_CBWR", None), env.pop("ATEN_CPU_CAPABILITY", None)
        if pinned:
            env.update(MKL_CBWR="COMPATIBLE", ATEN_CPU_CAPABILITY="default")
        run = subprocess.run([sys.executable, "-c", _TRAIN_AND_DIGEST], env=env, capture_output=True, text=True, check=True)
        return run.stdout.split()[-1]

    if digest("SSE4_2", pinned=False) == digest("AVX2", pinned=False):
        pytest.skip("this CPU rounds the same on both instruction sets: nothing to pin")
    assert digest("SSE4_2", pinned=True) == digest("AVX2", pinned=True)


def test_surprise_at_insertion_sees_the_rewards_as_vec_normalize_scales_them():
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")]), norm_obs=False, norm_reward=True)
    model = HDCQ("HDCPolicy", venv, policy_kwargs=SMALL, learning_starts=10, buffer_size=300, seed=0)
    model.learn(200)  # reward statistics, and hypervectors, from training
    batch = model.replay_buffer.sample(8, env=venv)
    raw = th.ones(8, 1)  # CartPole pays 1 per step; the buffer stores it as given
    factor = float(venv.normalize_reward(np.ones(1))[0])
    assert abs(factor - 1.0) > 0.05
    got = model._surprise(batch.encodings, batch.actions, raw, batch.dones, batch.next_encodings)
    expected = model.policy.td_errors(
        batch.encodings, batch.actions, raw * factor, batch.dones, batch.next_encodings, model.gamma
    )
    assert th.allclose(got, expected.abs(), atol=1e-5)
    assert th.allclose(batch.rewards, raw * factor, atol=1e-5)  # what train() learns from


@pytest.mark.skipif(not th.cuda.is_available(), reason="needs CUDA")
def test_gpu_check_passes_on_cuda(capsys):
    # benchmarks/gpu_check.py: the CUDA path end to end (HDCQ with PER, save/load, predict against the CPU,
    # imitation, export to the numpy controller)
    from benchmarks import gpu_check

    status = gpu_check.main([])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "FAIL" not in out and out.count("PASS") == 5, out


def test_gpu_check_runs_its_checks_on_the_cpu_and_skips_without_cuda(capsys, monkeypatch):
    # the script's checks, on the CPU with small settings (so that they run where there is no GPU), and its skip
    from benchmarks import gpu_check

    assert gpu_check.main(["--device", "cpu", "--dim", "256", "--steps", "150"]) == 0
    out = capsys.readouterr().out
    assert "FAIL" not in out and out.count("PASS") == 5, out
    monkeypatch.setattr(th.cuda, "is_available", lambda: False)
    assert gpu_check.main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("SKIP") and "PASS" not in out


def test_gpu_check_reports_each_failure_and_exits_nonzero(capsys, monkeypatch):
    from benchmarks import gpu_check

    checks = gpu_check.Checks()
    checks.run("holds", lambda: "fine")
    checks.run("does not hold", lambda: gpu_check.require(False, "the reason"))
    checks.run("crashes", lambda: 1 / 0)
    checks.run("needs another", lambda: "", needs=("model",))
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == ["PASS", "FAIL", "FAIL", "FAIL"]
    assert "the reason" in lines[1] and "ZeroDivisionError" in lines[2] and "needs model" in lines[3]
    assert checks.failed == ["does not hold", "crashes", "needs another"]
    monkeypatch.setattr(gpu_check, "run_checks", lambda *args: ["one"])
    assert gpu_check.main(["--device", "cpu"]) == 1
    assert "1 FAILED: one" in capsys.readouterr().out
