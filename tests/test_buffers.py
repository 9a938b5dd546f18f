import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import NStepReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback

from sb3_hdc import HDCQ, HDCReplayBuffer, PrioritizedHDCReplayBuffer
from sb3_hdc.encoders import CircularEncoder
from sb3_hdc.sum_tree import SumTree
from tests.lidar_stub import StubLidarEnv
from tests.packed_reference import bundle_packed

N_BEAMS, HISTORY, DIM = 24, 3, 256
OBS_SPACE = spaces.Box(0.0, 3.0, (HISTORY, N_BEAMS), np.float32)


def stacked_stream(rng, n_steps, n_envs, episode_length):
    """(obs, next_obs, done) per step for n_envs envs with stacked scans and repeat-padding at reset."""
    stacks = [None] * n_envs
    steps_in_episode = [0] * n_envs
    for _ in range(n_steps):
        obs, next_obs, dones = [], [], []
        for env in range(n_envs):
            if stacks[env] is None:
                stacks[env] = np.repeat(rng.uniform(0, 3, (1, N_BEAMS)).astype(np.float32), HISTORY, axis=0)
            scan = rng.uniform(0, 3, (1, N_BEAMS)).astype(np.float32)
            nxt = np.concatenate([scan, stacks[env][:-1]])
            steps_in_episode[env] += 1
            done = steps_in_episode[env] >= episode_length[env]
            obs.append(stacks[env])
            next_obs.append(nxt)
            dones.append(done)
            stacks[env] = None if done else nxt
            if done:
                steps_in_episode[env] = 0
        yield np.stack(obs), np.stack(next_obs), np.array(dones, dtype=np.float32)


def filled_buffer(
    buffer_class=HDCReplayBuffer, n_envs=2, size=40, n_steps=100, episode_length=(7, 1), n_steps_kwargs=None, **kwargs
):
    th.manual_seed(0)
    encoder = CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0)
    buffer = buffer_class(size, OBS_SPACE, spaces.Discrete(9), device="cpu", n_envs=n_envs, **(n_steps_kwargs or {}), **kwargs)
    buffer.attach(encoder)
    rng = np.random.default_rng(0)
    raw = []
    for obs, next_obs, dones in stacked_stream(rng, n_steps, n_envs, episode_length):
        actions = rng.integers(0, 9, (n_envs, 1))
        buffer.add(obs, next_obs, actions, np.ones(n_envs), dones, [{} for _ in range(n_envs)])
        raw.append((obs, next_obs))
    return buffer, encoder, raw


def test_stored_encodings_equal_encoding_the_raw_observations():
    buffer, encoder, raw = filled_buffer(size=80, n_steps=100)  # 40 positions x 2 envs
    # the buffer wrapped around: position p holds the last step s with s % 40 == p
    batch_inds = np.repeat(np.arange(40), 2)
    env_indices = np.tile(np.arange(2), 40)
    encodings, next_encodings = buffer.encodings(batch_inds, env_indices)
    steps = 60 + (batch_inds - 100) % 40
    obs = np.stack([raw[s][0][e] for s, e in zip(steps, env_indices)])
    next_obs = np.stack([raw[s][1][e] for s, e in zip(steps, env_indices)])
    assert th.allclose(encodings, encoder(th.as_tensor(obs)), atol=1e-5)
    assert th.allclose(next_encodings, encoder(th.as_tensor(next_obs)), atol=1e-5)


def test_next_encodings_slide_exactly_and_rebuild_where_frames_do_not_shift():
    # next observations are the shifted stack except at every third step, where they are unrelated
    th.manual_seed(0)
    encoder = CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0)
    buffer = HDCReplayBuffer(60, OBS_SPACE, spaces.Discrete(9), device="cpu")
    buffer.attach(encoder)
    rng = np.random.default_rng(1)
    for step, (obs, next_obs, dones) in enumerate(stacked_stream(rng, 50, 1, (9,))):
        if step % 3 == 0:
            next_obs = rng.uniform(0, 3, next_obs.shape).astype(np.float32)
        buffer.add(obs, next_obs, np.zeros((1, 1)), np.ones(1), dones, [{}])
    inds, envs = np.arange(50), np.zeros(50, dtype=np.int64)
    slides = np.all(buffer.next_serials[inds, 0, 1:] == buffer.obs_serials[inds, 0, :-1], axis=1)
    assert 0 < slides.sum() < len(slides)
    encodings, next_encodings = buffer.encodings(inds, envs)
    frames = buffer.frames[buffer.next_serials[inds, 0] % len(buffer.frames)]
    assert th.equal(next_encodings, bundle_packed(frames, scale=encoder.scale))
    assert th.equal(
        encodings, bundle_packed(buffer.frames[buffer.obs_serials[inds, 0] % len(buffer.frames)], scale=encoder.scale)
    )


def test_frames_are_shared_between_transitions():
    # one env, long episodes: about one new frame per step, not 2 * L
    buffer, _, _ = filled_buffer(n_envs=1, size=200, n_steps=200, episode_length=(1000,))
    assert buffer.frames_written == 200 + 1  # the padded first stack is one frame
    assert buffer.observations is None  # no raw observations kept


def test_frame_ring_grows_instead_of_overwriting_live_frames():
    # episodes of length 1 need more frames than transitions; encodings must stay right
    buffer, encoder, raw = filled_buffer(n_envs=1, size=10, n_steps=60, episode_length=(1,))
    encodings, next_encodings = buffer.encodings(np.arange(10), np.zeros(10, dtype=np.int64))
    assert th.allclose(encodings, encoder(th.as_tensor(np.stack([raw[50 + i][0][0] for i in range(10)]))), atol=1e-5)
    assert th.allclose(next_encodings, encoder(th.as_tensor(np.stack([raw[50 + i][1][0] for i in range(10)]))), atol=1e-5)


def test_sample_uses_sb3_field_names_and_timeouts():
    buffer, _, _ = filled_buffer(size=40, n_steps=10)
    batch = buffer.sample(8)
    assert batch.encodings.shape == (8, DIM) and batch.next_encodings.shape == (8, DIM)
    assert batch.actions.shape == (8, 1) and batch.rewards.shape == (8, 1) and batch.dones.shape == (8, 1)
    assert batch.weights is None


def test_buffer_errors():
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        HDCReplayBuffer(10, OBS_SPACE, spaces.Discrete(3), optimize_memory_usage=True)
    with pytest.raises(ValueError, match="Discrete action"):
        HDCReplayBuffer(10, OBS_SPACE, spaces.Box(-1, 1, (2,)))
    buffer = HDCReplayBuffer(10, OBS_SPACE, spaces.Discrete(3))
    with pytest.raises(RuntimeError, match="attach"):
        buffer.add(
            np.zeros((1, HISTORY, N_BEAMS)), np.zeros((1, HISTORY, N_BEAMS)), np.zeros(1), np.zeros(1), np.zeros(1), [{}]
        )
    buffer.attach(CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY))
    with pytest.raises(ValueError, match="expected"):
        buffer.add(np.zeros((1, 2, N_BEAMS)), np.zeros((1, 2, N_BEAMS)), np.zeros(1), np.zeros(1), np.zeros(1), [{}])
    bad = np.zeros((1, HISTORY, N_BEAMS), dtype=np.float32)
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        buffer.add(bad, bad, np.zeros(1), np.zeros(1), np.zeros(1), [{}])


def test_sum_tree_sampling_frequencies_match_priorities():
    tree = SumTree(7)
    priorities = np.array([1.0, 0.0, 3.0, 0.5, 2.0, 0.0, 5.5])
    tree.update(np.arange(7), priorities)
    assert tree.total == pytest.approx(priorities.sum())
    np.random.seed(0)
    draws = np.concatenate([tree.sample(64) for _ in range(2000)])
    freq = np.bincount(draws, minlength=7) / draws.size
    assert np.allclose(freq, priorities / priorities.sum(), atol=0.01)
    assert freq[1] == 0 and freq[5] == 0
    tree.update(np.array([6, 6]), np.array([1.0, 0.0]))  # last write wins
    assert tree.total == pytest.approx(6.5)


def test_prioritized_sampling_weights_and_updates():
    buffer, _, _ = filled_buffer(PrioritizedHDCReplayBuffer, n_envs=2, size=80, n_steps=40, alpha=1.0, epsilon=1e-3)
    n = 80
    # without a surprise function every transition got the same (max) priority: uniform
    priorities = np.full(n, 1e-3)
    priorities[5] = 10.0
    buffer.update_priorities(np.arange(n), priorities - 1e-3)
    np.random.seed(0)
    batch = buffer.sample(64)
    assert batch.indices.shape == (64,) and batch.weights.shape == (64, 1)
    hits = np.sum(batch.indices == 5)
    assert hits >= 60  # P(5) = 10 / 10.079
    probabilities = (priorities / priorities.sum())[batch.indices]
    expected = (n * probabilities) ** -buffer.importance_exponent
    assert np.allclose(batch.weights.numpy().ravel(), expected / expected.max(), rtol=1e-5)
    buffer.anneal(0.0)
    assert buffer.importance_exponent == pytest.approx(1.0)
    # sampled encodings match the index they claim
    inds, envs = np.divmod(batch.indices, 2)
    assert th.allclose(batch.encodings, buffer.encodings(inds, envs)[0])


def test_replay_buffer_save_load_keeps_samples(tmp_path, lidar_env):
    model = HDCQ("HDCPolicy", lidar_env, learning_starts=20, buffer_size=200, seed=3, policy_kwargs=dict(dim=256))
    model.learn(60)
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    other = HDCQ.load(_save(model, tmp_path), env=lidar_env)
    other.load_replay_buffer(tmp_path / "buffer.pkl")
    assert other.replay_buffer.encoder is other.policy.encoder
    assert other.replay_buffer.surprise_fn is not None
    np.random.seed(1)
    a = model.replay_buffer.sample(16)
    np.random.seed(1)
    b = other.replay_buffer.sample(16)
    assert th.equal(a.encodings, b.encodings) and np.array_equal(a.indices, b.indices)
    other.learn(30, reset_num_timesteps=False)  # keeps training on the loaded buffer

    stranger = HDCQ("HDCPolicy", lidar_env, seed=99, policy_kwargs=dict(dim=256))
    with pytest.raises(ValueError, match="different encoder"):
        stranger.load_replay_buffer(tmp_path / "buffer.pkl")


def _save(model, tmp_path):
    path = tmp_path / "model.zip"
    model.save(path)
    return path


def test_surprise_at_insertion_uses_the_exact_encodings():
    # the add path slides E_(t+1) from E_t; the surprise it sees must be that of the full encodings
    seen = []

    def surprise(encodings, actions, rewards, dones, next_encodings):
        seen.append((encodings.clone(), next_encodings.clone()))
        return th.zeros(len(encodings))

    buffer, encoder, raw = filled_buffer(PrioritizedHDCReplayBuffer, n_envs=2, size=80, n_steps=1)
    buffer.attach(encoder, surprise)
    rng = np.random.default_rng(5)
    stream = list(stacked_stream(rng, 30, 2, (5, 2)))
    for obs, next_obs, dones in stream:
        buffer.add(obs, next_obs, np.zeros((2, 1)), np.zeros(2), dones, [{}, {}])
    assert not seen  # computed in one batch, when needed
    buffer.flush_surprise()
    ((encodings, next_encodings),) = seen
    assert th.allclose(encodings, encoder(th.as_tensor(np.concatenate([s[0] for s in stream]))), atol=1e-6)
    assert th.allclose(next_encodings, encoder(th.as_tensor(np.concatenate([s[1] for s in stream]))), atol=1e-6)


class _RecordTransitions(gym.Wrapper):
    """Keeps every (obs, action, reward, next_obs, terminated, truncated) the env steps through."""

    def __init__(self, env):
        super().__init__(env)
        self.transitions = []

    def reset(self, **kwargs):
        self._obs, info = self.env.reset(**kwargs)
        return self._obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.transitions.append((self._obs, int(action), reward, obs, terminated, truncated))
        self._obs = obs
        return obs, reward, terminated, truncated, info


class _WindyStub(StubLidarEnv):
    """The stub robot, blown 0.1 towards +x at every step: episodes end in crashes as well as timeouts."""

    def step(self, action):
        self.pos = self.pos + np.array([0.1, 0.0])
        return super().step(action)


def test_priorities_of_real_transitions_are_their_surprise_at_insertion():
    # one env, random actions (learning_starts not reached: A never changes), episodes ended by a
    # crash (no bootstrap) or the 8-step limit (a timeout: bootstrap); the target A' <- A every 25 steps
    env = _RecordTransitions(gym.wrappers.TimeLimit(_WindyStub(), max_episode_steps=8))
    model = HDCQ(
        "HDCPolicy",
        env,
        learning_starts=1000,
        buffer_size=500,
        target_update_interval=25,
        gamma=0.9,
        seed=3,
        policy_kwargs=dict(dim=512),
        replay_buffer_kwargs=dict(alpha=0.7, epsilon=0.05),
    )
    th.manual_seed(0)
    model.policy.action_hypervectors.normal_()
    model.policy.target_action_hypervectors.normal_()
    A, first_target = model.policy.action_hypervectors.clone(), model.policy.target_action_hypervectors.clone()
    model.learn(60)
    buffer = model.replay_buffer
    assert buffer.size() == 60 and len(env.transitions) == 60
    assert th.equal(model.policy.action_hypervectors, A) and th.equal(model.policy.target_action_hypervectors, A)
    obs, actions, rewards, next_obs, terminated, truncated = (np.array(column) for column in zip(*env.transitions))
    assert terminated.any() and truncated.any()
    # stored since the last target update (after step 50): not computed yet; then in one batch
    assert np.all(buffer.tree[np.arange(50, 60)] == 0) and np.all(buffer.tree[np.arange(50)] > 0)
    buffer.flush_surprise()

    # independently: (|r + gamma * max_a <A'_a, E'> * (1 - terminated) - <A_a, E>| + epsilon) ** alpha,
    # with E, E' encoded from the raw observations and A' the target of the moment each was stored
    encoder = model.policy.encoder
    E, E_next = (encoder(th.as_tensor(o)).double().numpy() for o in (obs, next_obs))
    A_np, first_np = A.double().numpy(), first_target.double().numpy()

    def priorities(targets):
        q_pred = (E * A_np[actions]).sum(axis=1)
        next_q = np.einsum("nad,nd->na", targets, E_next).max(axis=1)
        return (np.abs(rewards + 0.9 * next_q * (1 - terminated) - q_pred) + 0.05) ** 0.7

    stored_under = np.where((np.arange(60) < 25)[:, None, None], first_np[None], A_np[None])
    assert np.allclose(buffer.tree[np.arange(60)], priorities(stored_under), rtol=1e-4)
    # the timing matters: under the target of the flush (A' = A by then), the first 25 would differ
    flushed_late = priorities(np.broadcast_to(A_np, stored_under.shape))
    assert not np.allclose(buffer.tree[np.arange(25)], flushed_late[:25], rtol=1e-2)


def test_priorities_set_while_training_are_those_of_insertion():
    # training every 4 steps changes A (and A' every 12): a transition never drawn since keeps the
    # priority of the hypervectors of the step it was stored at, though computed only at the next draw
    snapshots, drawn = [], set()

    class Snapshot(BaseCallback):
        def _on_step(self):  # after the env step, before the transition is stored
            policy = self.model.policy
            snapshots.append((policy.action_hypervectors.clone(), policy.target_action_hypervectors.clone()))
            return True

    env = _RecordTransitions(gym.wrappers.TimeLimit(_WindyStub(), max_episode_steps=8))
    model = HDCQ(
        "HDCPolicy",
        env,
        learning_starts=8,
        train_freq=4,
        batch_size=4,
        buffer_size=500,
        target_update_interval=12,
        seed=3,
        policy_kwargs=dict(dim=512),
    )
    update_priorities = model.replay_buffer.update_priorities

    def record_draws(indices, surprise):
        drawn.update(np.asarray(indices).tolist())
        update_priorities(indices, surprise)

    model.replay_buffer.update_priorities = record_draws
    model.learn(60, callback=Snapshot())
    buffer = model.replay_buffer
    buffer.flush_surprise()
    assert len(snapshots) == 60 and not th.equal(snapshots[20][0], snapshots[40][0])  # A did change
    never_drawn = np.array(sorted(set(range(60)) - drawn))
    assert 5 <= len(never_drawn) < 55
    encoder = model.policy.encoder
    for i in never_drawn:
        obs, action, reward, next_obs, terminated, _ = env.transitions[i]
        A, target = (hv.double() for hv in snapshots[i])
        E, E_next = (encoder(th.as_tensor(o[None]))[0].double() for o in (obs, next_obs))
        surprise = abs(reward + model.gamma * float((target @ E_next).max()) * (1 - terminated) - float(A[action] @ E))
        assert buffer.tree[np.array([i])][0] == pytest.approx((surprise + buffer.epsilon) ** buffer.alpha, rel=1e-4), i


def test_last_encoding_is_that_of_the_last_next_observation():
    buffer, encoder, raw = filled_buffer(n_envs=2, size=80, n_steps=20)
    last_next = raw[-1][1]
    for env in range(2):
        cached = buffer.last_encoding(env, last_next[env])
        assert cached is not None
        assert th.allclose(cached, encoder(th.as_tensor(last_next[env][None]))[0], atol=1e-6)
        assert buffer.last_encoding(env, last_next[env] + 0.5) is None  # another observation: not cached
    buffer.reset()
    assert buffer.last_encoding(0, last_next[0]) is None


def test_sum_tree_single_updates_match_batched_updates():
    rng = np.random.default_rng(0)
    one_by_one, batched = SumTree(37), SumTree(37)
    indices, priorities = rng.integers(0, 37, 200), rng.uniform(0, 3, 200)
    for i, p in zip(indices, priorities):
        one_by_one.update(np.array([i]), np.array([p]))
    batched.update(indices, priorities)
    assert np.allclose(one_by_one.nodes, batched.nodes)
    with pytest.raises(IndexError):
        one_by_one.update(np.array([37]), np.array([1.0]))


def test_oldest_first_stacks_warn_and_still_store_the_right_encodings():
    th.manual_seed(0)
    encoder = CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0)
    buffer = HDCReplayBuffer(40, OBS_SPACE, spaces.Discrete(9), device="cpu")
    buffer.attach(encoder)
    rng = np.random.default_rng(0)
    raw = []
    with pytest.warns(UserWarning, match="oldest first") as record:
        for obs, next_obs, dones in stacked_stream(rng, 12, 1, (30,)):
            obs, next_obs = obs[:, ::-1].copy(), next_obs[:, ::-1].copy()  # a wrapper that reverses the stack
            buffer.add(obs, next_obs, np.zeros((1, 1)), np.ones(1), dones, [{}])
            raw.append((obs, next_obs))
    assert [w.filename for w in record if "oldest first" in str(w.message)] == [__file__]  # points at add's caller
    encodings, next_encodings = buffer.encodings(np.arange(12), np.zeros(12, dtype=np.int64))
    assert th.allclose(encodings, encoder(th.as_tensor(np.concatenate([o for o, _ in raw]))), atol=1e-5)
    assert th.allclose(next_encodings, encoder(th.as_tensor(np.concatenate([n for _, n in raw]))), atol=1e-5)


def test_steps_that_share_no_frame_warn_once_after_a_while():
    th.manual_seed(0)
    encoder = CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0)
    buffer = HDCReplayBuffer(200, OBS_SPACE, spaces.Discrete(9), device="cpu")
    buffer.attach(encoder)
    rng = np.random.default_rng(0)
    unrelated = lambda: rng.uniform(0, 3, (1, HISTORY, N_BEAMS)).astype(np.float32)  # noqa: E731
    with pytest.warns(UserWarning, match="100 consecutive in-episode steps shared no frame") as record:
        for _ in range(150):
            buffer.add(unrelated(), unrelated(), np.zeros((1, 1)), np.ones(1), np.zeros(1), [{}])
    assert len([w for w in record if "shared no frame" in str(w.message)]) == 1


def test_frames_stay_live_while_a_transition_holds_them_across_wraps():
    """A small ring with long episodes on one env and one-step episodes on the other: every stored
    transition still rebuilds its own encodings after many wrap-arounds (no live frame overwritten)."""
    buffer, encoder, raw = filled_buffer(size=10, n_steps=200, episode_length=(50, 1))
    positions = np.repeat(np.arange(5), 2)
    env_indices = np.tile(np.arange(2), 5)
    encodings, next_encodings = buffer.encodings(positions, env_indices)
    steps = 195 + positions
    obs = np.stack([raw[s][0][e] for s, e in zip(steps, env_indices)])
    next_obs = np.stack([raw[s][1][e] for s, e in zip(steps, env_indices)])
    assert th.allclose(encodings, encoder(th.as_tensor(obs)), atol=1e-5)
    assert th.allclose(next_encodings, encoder(th.as_tensor(next_obs)), atol=1e-5)
    assert np.all(np.diff(buffer.oldest_serials[np.r_[buffer.pos : 5, : buffer.pos]]) >= 0)  # insertion order


@pytest.mark.parametrize("buffer_class", [HDCReplayBuffer, PrioritizedHDCReplayBuffer])
def test_n_step_samples_are_those_of_sb3s_n_step_buffer(buffer_class):
    # two envs, stacked scans, episodes ending by termination (env 0) and truncation (env 1), a wrapped ring
    n_envs, size, n_steps, gamma = 2, 30, 4, 0.9
    th.manual_seed(0)
    encoder = CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0)
    ours = buffer_class(size * n_envs, OBS_SPACE, spaces.Discrete(9), "cpu", n_envs, n_steps=n_steps, gamma=gamma)
    ours.attach(encoder)
    theirs = NStepReplayBuffer(size * n_envs, OBS_SPACE, spaces.Discrete(9), "cpu", n_envs, n_steps=n_steps, gamma=gamma)
    rng = np.random.default_rng(3)
    for obs, next_obs, dones in stacked_stream(rng, 47, n_envs, (6, 5)):
        actions, rewards = rng.integers(0, 9, (n_envs, 1)), rng.normal(size=n_envs).astype(np.float32)
        infos = [{}, {"TimeLimit.truncated": bool(dones[1])}]
        for buffer in (ours, theirs):
            buffer.add(obs, next_obs, actions, rewards, dones, infos)
    batch_inds = np.arange(size)
    np.random.seed(7)
    expected = theirs._get_samples(batch_inds)
    np.random.seed(7)
    got = ours._samples(batch_inds, np.random.randint(0, n_envs, size=size))
    assert th.allclose(got.rewards, expected.rewards, atol=1e-6)
    assert th.allclose(got.discounts, expected.discounts)
    assert th.equal(got.dones, expected.dones)
    assert th.equal(got.actions, expected.actions)
    assert th.allclose(got.encodings, encoder(expected.observations), atol=1e-5)
    assert th.allclose(got.next_encodings, encoder(expected.next_observations), atol=1e-5)
    # returns of every length occur: cut by an end of episode, by the newest step, and full
    assert set(np.round(np.log(got.discounts.numpy().ravel()) / np.log(gamma)).astype(int)) == {1, 2, 3, 4}


def test_one_step_samples_have_no_discounts_and_n_step_arguments_are_checked():
    buffer, _, _ = filled_buffer(size=40, n_steps=10)
    assert buffer.sample(8).discounts is None  # HDCQ bootstraps with its own gamma, as before n-step returns
    with pytest.raises(ValueError, match="n_steps"):
        HDCReplayBuffer(10, OBS_SPACE, spaces.Discrete(3), n_steps=0)
    with pytest.raises(ValueError, match="gamma"):
        PrioritizedHDCReplayBuffer(10, OBS_SPACE, spaces.Discrete(3), n_steps=3, gamma=1.5)


@pytest.mark.parametrize("n_steps", [1, 3])
def test_vec_normalize_reward_scaling_applies_to_sampled_rewards(n_steps):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")]), norm_obs=False, norm_reward=True)
    venv.reset()
    for _ in range(50):  # the return statistics move away from 1
        venv.step(np.array([venv.action_space.sample()]))
    assert abs(float(venv.normalize_reward(np.ones(1))[0]) - 1.0) > 0.05
    for buffer_class in (HDCReplayBuffer, PrioritizedHDCReplayBuffer):
        buffer, _, _ = filled_buffer(buffer_class, size=40, n_steps=30, n_steps_kwargs={"n_steps": n_steps, "gamma": 0.5})
        inds, envs = np.arange(10), np.zeros(10, dtype=np.int64)
        factor = float(venv.normalize_reward(np.ones(1))[0])  # the stored rewards are all 1
        raw = buffer._samples(inds, envs).rewards
        assert th.allclose(buffer._samples(inds, envs, env=venv).rewards, raw * factor, atol=1e-5)
        np.random.seed(0)
        drawn = buffer.sample(8).rewards
        np.random.seed(0)  # the same draw, through sample() as HDCQ calls it
        assert th.allclose(buffer.sample(8, env=venv).rewards, drawn * factor, atol=1e-5)


class DeviceTensor:
    """
    A tensor on a GPU, as a CPU-only machine can have one: numpy cannot read it where it lies (``np.asarray``
    and ``.numpy()`` raise, as for a CUDA tensor), ``.detach().cpu()`` gives it as a CPU tensor.
    """

    def __init__(self, tensor: th.Tensor) -> None:
        self._tensor = tensor

    def detach(self) -> "DeviceTensor":
        return self

    def cpu(self) -> th.Tensor:
        return self._tensor.detach().clone()

    def numpy(self):
        raise TypeError("can't convert cuda:0 device type tensor to numpy. Use Tensor.cpu() to copy the tensor first.")

    __array__ = numpy

    def reshape(self, *shape) -> "DeviceTensor":
        return DeviceTensor(self._tensor.reshape(*shape))

    def __len__(self) -> int:
        return len(self._tensor)


def test_priority_updates_read_a_surprise_on_any_device():
    # HDCQ passes update_priorities the surprise as a tensor on the policy's device; np.asarray of it raises on a
    # GPU (and for a tensor that requires grad, as here on the CPU)
    surprise = th.linspace(0.0, 2.0, 8)
    with pytest.raises(TypeError, match="cuda"):
        np.asarray(DeviceTensor(surprise))
    with pytest.raises(RuntimeError, match="requires grad"):
        np.asarray(surprise.clone().requires_grad_())
    buffer, _, _ = filled_buffer(PrioritizedHDCReplayBuffer, n_envs=2, size=80, n_steps=40, alpha=0.5, epsilon=1e-2)
    expected = (surprise.double().numpy() + 1e-2) ** 0.5
    for given in (surprise.clone().requires_grad_(), DeviceTensor(surprise), surprise.numpy()):
        buffer.update_priorities(np.arange(8), np.zeros(8))
        buffer.update_priorities(np.arange(8), given)
        assert np.allclose(buffer.tree[np.arange(8)], expected)
        assert np.allclose(buffer.priority(given), expected)
    # the indices too, and the sum-tree's own arguments
    buffer.update_priorities(DeviceTensor(th.arange(8, 16)), DeviceTensor(surprise))
    assert np.allclose(buffer.tree[np.arange(8, 16)], expected)
    tree = SumTree(8)
    tree.update(DeviceTensor(th.arange(8)), DeviceTensor(surprise))
    assert np.allclose(tree[DeviceTensor(th.arange(8))], surprise.numpy()) and tree.total == pytest.approx(8.0)


def test_surprise_at_insertion_may_lie_on_any_device():
    # the surprise function HDCQ attaches returns a tensor on the policy's device: flush_surprise reads it so
    buffer, encoder, _ = filled_buffer(PrioritizedHDCReplayBuffer, n_envs=2, size=80, n_steps=0, alpha=1.0, epsilon=1e-2)
    buffer.attach(encoder, lambda encodings, *_: DeviceTensor(th.full((len(encodings),), 0.5, requires_grad=True)))
    rng = np.random.default_rng(1)
    for obs, next_obs, dones in stacked_stream(rng, 10, 2, (4, 3)):
        buffer.add(obs, next_obs, rng.integers(0, 9, (2, 1)), np.ones(2), dones, [{}, {}])
    buffer.flush_surprise()
    assert np.allclose(buffer.tree[np.arange(20)], 0.5 + 1e-2)


def test_add_takes_tensors_on_any_device():
    # SB3 passes arrays to add; a caller's tensors (on a GPU, or requiring grad) are read through to_numpy as well
    arrays, _, _ = filled_buffer(n_envs=2, size=40, n_steps=12)
    tensors, _, _ = filled_buffer(n_envs=2, size=40, n_steps=0)
    rng = np.random.default_rng(0)
    for obs, next_obs, dones in stacked_stream(rng, 12, 2, (7, 1)):
        actions = rng.integers(0, 9, (2, 1))
        tensors.add(
            DeviceTensor(th.as_tensor(obs)),
            th.as_tensor(next_obs).requires_grad_(),
            DeviceTensor(th.as_tensor(actions)),
            DeviceTensor(th.ones(2)),
            DeviceTensor(th.as_tensor(dones)),
            [{}, {}],
        )
    for name in ("frames", "obs_serials", "next_serials", "actions", "rewards", "dones"):
        assert np.array_equal(getattr(arrays, name), getattr(tensors, name)), name


def test_training_on_a_device_passes_the_surprise_as_a_tensor(monkeypatch):
    # HDCQ.train hands update_priorities its tensors as they are: here each stands for one on a GPU
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=DIM), learning_starts=10, buffer_size=200, seed=0)
    seen = []
    update = model.replay_buffer.update_priorities

    def on_device(indices, surprise):
        assert isinstance(surprise, th.Tensor) and surprise.device == model.policy.device
        seen.append(len(surprise))
        update(indices, DeviceTensor(surprise))

    monkeypatch.setattr(model.replay_buffer, "update_priorities", on_device)
    model.learn(30)
    assert seen == [model.batch_size] * 20


def test_cpu_buffer_encodes_new_scans_through_the_numpy_twin_and_follows_new_bases():
    buffer, encoder, _ = filled_buffer(n_envs=1, size=40, n_steps=0)
    rng = np.random.default_rng(1)
    calls = []
    encode_frames = encoder.encode_frames
    encoder.encode_frames = lambda frames: (calls.append(len(frames)), encode_frames(frames))[1]

    def add(obs, next_obs):
        buffer.add(obs[None], next_obs[None], np.zeros((1, 1)), np.ones(1), np.zeros(1), [{}])

    def newest_frame_bits():  # the packed frame of the newest scan stored
        return np.unpackbits(buffer.frames[(buffer.frames_written - 1) % len(buffer.frames)]).astype(bool)

    obs = np.repeat(rng.uniform(0, 3, (1, N_BEAMS)).astype(np.float32), HISTORY, axis=0)
    mismatched = 0
    for _ in range(30):
        next_obs = np.concatenate([rng.uniform(0, 3, (1, N_BEAMS)).astype(np.float32), obs[:-1]])
        add(obs, next_obs)
        mismatched += int((newest_frame_bits() != (encode_frames(th.as_tensor(next_obs[:1]))[0] > 0).numpy()).sum())
        obs = next_obs
    assert calls == [] and mismatched <= 2  # the twin took every scan; its bits are the torch encoder's (rounding)
    # new bases (a loaded state dict): the twin is taken again, so the scans are encoded with the new ones
    encoder.load_state_dict(CircularEncoder(N_BEAMS, DIM, kappa=4, history=HISTORY, max_range=3.0).state_dict())
    next_obs = np.concatenate([rng.uniform(0, 3, (1, N_BEAMS)).astype(np.float32), obs[:-1]])
    add(obs, next_obs)
    assert (newest_frame_bits() != (encode_frames(th.as_tensor(next_obs[:1]))[0] > 0).numpy()).sum() <= 1
    # a scan out of range goes to the torch encoder, which warns and clips it
    far = np.concatenate([np.full((1, N_BEAMS), 5.0, np.float32), next_obs[:-1]])
    with pytest.warns(UserWarning, match="outside"):
        add(next_obs, far)
    assert calls == [1]
