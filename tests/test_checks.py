"""
Input validation: bad constructor arguments are refused naming the argument, the value and what is
accepted; empty batches give empty results; ``Discrete(n, start)`` action spaces act in
``start..start+n-1``; out-of-range observations are clipped (LiDAR) or refused (Discrete); a
refused call leaves the model as it was.
"""

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_hdc import HDCQ, BehaviorCloning, HDCImitation, HDCReplayBuffer, PrioritizedHDCReplayBuffer, SinglePassHDC
from sb3_hdc.encoders import CircularEncoder, DiscreteEncoder, LevelEncoder, RFFEncoder, make_encoder
from sb3_hdc.imitation import as_demonstrations
from tests.lidar_stub import StubLidarEnv

NAN, INF = float("nan"), float("inf")
FLAT = spaces.Box(-1.0, 1.0, (2,), np.float32)


def small_hdcq(env=None, **kwargs):
    kwargs.setdefault("policy_kwargs", dict(dim=64))
    return HDCQ("HDCPolicy", StubLidarEnv() if env is None else env, **kwargs)


def refused(error, *fragments):
    """``pytest.raises`` for ``error`` whose message holds every fragment, in order."""
    return pytest.raises(error, match=".*".join(re.escape(fragment) for fragment in fragments))


# --- constructor arguments -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "fragments"),
    [
        (dict(learning_rate=NAN), ValueError, ("learning_rate must be a finite number > 0", "nan")),
        (dict(learning_rate=-0.1), ValueError, ("learning_rate must be a finite number > 0", "-0.1")),
        (dict(learning_rate=0), ValueError, ("learning_rate", "> 0", "got 0")),
        (dict(learning_rate="0.2"), TypeError, ("learning_rate must be a finite number", "'0.2'", "str")),
        (dict(learning_rate=lambda progress: NAN), ValueError, ("learning_rate(1.0)", "nan", "schedule")),
        (dict(learning_rate=lambda progress: "fast"), TypeError, ("learning_rate(1.0)", "'fast'", "must return numbers")),
        (dict(batch_size=0), ValueError, ("batch_size must be an integer >= 1", "got 0")),
        (dict(batch_size=32.0), TypeError, ("batch_size must be an integer >= 1", "32.0", "float")),
        (dict(batch_size=True), TypeError, ("batch_size", "True", "bool")),
        (dict(buffer_size=0), ValueError, ("buffer_size must be an integer >= 1", "got 0")),
        (dict(buffer_size=1e5), TypeError, ("buffer_size must be an integer", "100000.0")),
        (dict(learning_starts=-1), ValueError, ("learning_starts must be an integer >= 0", "-1")),
        (dict(gamma=1.5), ValueError, ("gamma must be a finite number in [0, 1]", "1.5")),
        (dict(gamma=NAN), ValueError, ("gamma", "[0, 1]", "nan")),
        (dict(train_freq=0), ValueError, ("train_freq must be an integer >= 1", "got 0")),
        (dict(train_freq=(0, "step")), ValueError, ("train_freq must be", "got 0")),
        (dict(train_freq=(2, "epoch")), ValueError, ("train_freq must be", '"step" or "episode"', "'epoch'")),
        (dict(train_freq=1.5), TypeError, ("train_freq must be an integer >= 1", "1.5")),
        (dict(gradient_steps=-2), ValueError, ("gradient_steps must be an integer >= 0, or -1", "-2")),
        (dict(gradient_steps=1.0), TypeError, ("gradient_steps", "1.0", "float")),
        (dict(target_update_interval=0), ValueError, ("target_update_interval must be an integer >= 1", "0")),
        (dict(exploration_fraction=1.5), ValueError, ("exploration_fraction must be a finite number in [0, 1]", "1.5")),
        (dict(exploration_initial_eps=-0.1), ValueError, ("exploration_initial_eps", "[0, 1]", "-0.1")),
        (dict(exploration_final_eps=NAN), ValueError, ("exploration_final_eps", "[0, 1]", "nan")),
        (dict(average_per_action="yes"), TypeError, ("average_per_action must be a bool", "'yes'")),
        (dict(stats_window_size=0), ValueError, ("stats_window_size must be an integer >= 1", "0")),
        (dict(verbose=-1), ValueError, ("verbose must be an integer >= 0", "-1")),
        (dict(policy_kwargs=[("dim", 64)]), TypeError, ("policy_kwargs must be a dict or None",)),
        (dict(replay_buffer_kwargs=dict(alpha=-1.0)), ValueError, ("alpha must be a finite number >= 0", "-1.0")),
        (dict(replay_buffer_kwargs=dict(alpha=NAN)), ValueError, ("alpha", ">= 0", "nan")),
        (dict(replay_buffer_kwargs=dict(importance_exponent=1.5)), ValueError, ("importance_exponent must", "[0, 1]", "1.5")),
        (dict(replay_buffer_kwargs=dict(importance_exponent_final=-1)), ValueError, ("importance_exponent_final", "[0, 1]")),
        (dict(replay_buffer_kwargs=dict(epsilon=0.0)), ValueError, ("epsilon must be a finite number > 0", "0.0")),
        (dict(policy_kwargs=dict(dim=100)), ValueError, ("dim must be a positive multiple of 8", "100")),
        (dict(policy_kwargs=dict(dim=64.0)), TypeError, ("dim must be a positive multiple of 8", "64.0", "float")),
        (dict(policy_kwargs=dict(dim=64, history=0)), ValueError, ("history must be in [1, 3]", "0")),
        (dict(policy_kwargs=dict(dim=64, history=1.5)), TypeError, ("history (L) must be an integer >= 1", "1.5")),
        (dict(policy_kwargs=dict(dim=64, kappa=0)), ValueError, ("kappa must be an integer in [1, n_features=72]", "0")),
        (dict(policy_kwargs=dict(dim=64, kappa=73)), ValueError, ("kappa", "[1, n_features=72]", "73")),
        (dict(policy_kwargs=dict(dim=64, encoder_kwargs=dict(bandwidth=NAN))), ValueError, ("bandwidth must", "> 0", "nan")),
        (dict(policy_kwargs=dict(dim=64, encoder_kwargs=dict(max_range=INF))), ValueError, ("max_range must", "> 0", "inf")),
        (dict(policy_kwargs=dict(dim=64, encoder_kwargs=[])), TypeError, ("encoder_kwargs must be a dict or None",)),
    ],
)
def test_hdcq_refuses_bad_arguments(kwargs, error, fragments):
    with refused(error, *fragments):
        small_hdcq(**kwargs)


def test_hdcq_takes_the_edge_values_and_numpy_integers():
    model = small_hdcq(
        learning_rate=lambda progress: 0.2 * progress,  # a schedule that ends at 0
        buffer_size=np.int64(100),
        learning_starts=0,
        batch_size=np.int32(8),
        gamma=1.0,
        train_freq=(1, "episode"),
        gradient_steps=-1,
        exploration_fraction=0.0,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.0,
        replay_buffer_kwargs=dict(alpha=0.0, importance_exponent=0.0, importance_exponent_final=1.0),
        verbose=True,
    )
    assert model.batch_size == 8 and type(model.batch_size) is int
    assert small_hdcq(gamma=0.0, train_freq=(3, "step")).gamma == 0.0


def test_a_learning_rate_schedule_that_turns_nan_is_refused_before_the_update():
    model = small_hdcq(learning_rate=lambda progress: 0.2 if progress > 0.5 else NAN, learning_starts=10, batch_size=4)
    with refused(ValueError, "learning_rate schedule gave nan", "finite numbers >= 0"):
        model.learn(40)
    assert th.isfinite(model.policy.action_hypervectors).all()


@pytest.mark.parametrize(
    ("kwargs", "error", "fragments"),
    [
        (dict(learning_rate=NAN), ValueError, ("learning_rate must be a finite number > 0", "nan")),
        (dict(learning_rate=-1.0), ValueError, ("learning_rate", "> 0", "-1.0")),
        (dict(batch_size=0), ValueError, ("batch_size must be an integer >= 1", "0")),
        (dict(batch_size=8.0), TypeError, ("batch_size must be an integer", "8.0")),
        (dict(validation_fraction=1.0), ValueError, ("validation_fraction must be a finite number in [0, 1)", "1.0")),
        (dict(validation_fraction=NAN), ValueError, ("validation_fraction", "[0, 1)", "nan")),
        (dict(hard_negative_ratio=-0.5), ValueError, ("hard_negative_ratio must be a finite number >= 0", "-0.5")),
        (dict(hard_negative_ratio=INF), ValueError, ("hard_negative_ratio", "inf")),
        (dict(stop_margin=NAN), ValueError, ("stop_margin must be a finite number >= 0", "nan")),
        (dict(stop_margin="0.1"), TypeError, ("stop_margin must be a finite number", "'0.1'")),
        (dict(hard_negative_mining="no"), TypeError, ("hard_negative_mining must be a bool", "'no'")),
        (dict(similarity_weighted=1), TypeError, ("similarity_weighted must be a bool", "1")),
        (dict(negative_action=3), ValueError, ("negative_action must be an action in 0..2 or None", "3")),
        (dict(negative_action=True), TypeError, ("negative_action", "True", "bool")),
        (dict(verbose=-1), ValueError, ("verbose must be an integer >= 0",)),
        (dict(n_threads=0), ValueError, ("n_threads",)),
        (dict(policy_kwargs=dict(dim=12)), ValueError, ("dim must be a positive multiple of 8", "12")),
        (dict(policy_kwargs=dict(dim=64, encoder_kwargs=dict(bandwidth=0.0))), ValueError, ("bandwidth must", "> 0")),
    ],
)
def test_hdc_imitation_refuses_bad_arguments(kwargs, error, fragments):
    kwargs.setdefault("policy_kwargs", dict(dim=64))
    with refused(error, *fragments):
        HDCImitation(observation_space=FLAT, action_space=spaces.Discrete(3), **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "error", "fragments"),
    [
        (dict(learning_rate=NAN), ValueError, ("learning_rate must be a finite number > 0", "nan")),
        (dict(batch_size=0), ValueError, ("batch_size must be an integer >= 1", "0")),
        (dict(max_epochs=0), ValueError, ("max_epochs must be an integer >= 1", "0")),
        (dict(patience=0), ValueError, ("patience must be an integer >= 1", "0")),
        (dict(validation_fraction=-0.1), ValueError, ("validation_fraction must be a finite number in [0, 1)", "-0.1")),
        (dict(negative_action=-1), ValueError, ("negative_action must be an action in 0..2 or None", "-1")),
        (dict(net_arch=(64, 0)), ValueError, ("net_arch must be a sequence of layer sizes (integers >= 1)", "(64, 0)")),
        (dict(net_arch=(64, 8.0)), TypeError, ("net_arch must be a sequence of layer sizes (integers >= 1)", "8.0")),
        (dict(net_arch="512"), TypeError, ("net_arch must be a sequence of layer sizes", "'512'")),
    ],
)
def test_behavior_cloning_refuses_bad_arguments(kwargs, error, fragments):
    kwargs.setdefault("net_arch", (8,))
    with refused(error, *fragments):
        BehaviorCloning(observation_space=FLAT, action_space=spaces.Discrete(3), **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "error", "fragments"),
    [
        (dict(dim=100), ValueError, ("dim must be a positive multiple of 8", "100")),
        (dict(dim=0), ValueError, ("dim must be a positive multiple of 8", "0")),
        (dict(levels=1), ValueError, ("levels must be an integer >= 2", "1")),
        (dict(levels=2.5), TypeError, ("levels must be an integer >= 2", "2.5")),
    ],
)
def test_single_pass_hdc_refuses_bad_arguments(kwargs, error, fragments):
    kwargs.setdefault("dim", 64)
    with refused(error, *fragments):
        SinglePassHDC(observation_space=FLAT, action_space=spaces.Discrete(3), **kwargs)


@pytest.mark.parametrize(
    ("build", "error", "fragments"),
    [
        (lambda: CircularEncoder(72, 64, kappa=6, bandwidth=NAN), ValueError, ("bandwidth must be a finite number > 0",)),
        (lambda: CircularEncoder(72, 64, kappa=6, bandwidth=0.0), ValueError, ("bandwidth", "> 0", "0.0")),
        (lambda: CircularEncoder(72, 64, kappa=6, bandwidth=-1.0), ValueError, ("bandwidth", "> 0", "-1.0")),
        (lambda: CircularEncoder(72, 64, kappa=6, max_range=NAN), ValueError, ("max_range must be a finite number > 0",)),
        (lambda: CircularEncoder(72, 64, kappa=6, max_range=0), ValueError, ("max_range", "> 0", "0")),
        (lambda: CircularEncoder(72, 64, kappa=2.5), TypeError, ("kappa must be an integer in [1, n_features=72]", "2.5")),
        (lambda: CircularEncoder(72, 64, kappa=80), ValueError, ("kappa", "[1, n_features=72]", "80")),
        (lambda: CircularEncoder(0, 64, kappa=1), ValueError, ("n_features must be an integer >= 1", "0")),
        (lambda: CircularEncoder(72, 1001, kappa=6), ValueError, ("dim must be a positive multiple of 8", "1001")),
        (lambda: CircularEncoder(72, 64, kappa=6, history=0), ValueError, ("history (L) must be an integer >= 1", "0")),
        (lambda: CircularEncoder(72, 64, kappa=6, history=True), TypeError, ("history (L)", "True", "bool")),
        (lambda: RFFEncoder(4, 64, bandwidth=NAN), ValueError, ("bandwidth must be a finite number > 0", "nan")),
        (lambda: RFFEncoder(4, 64, input_scale=np.ones(3)), ValueError, ("input_scale must hold n_features=4 finite values",)),
        (lambda: RFFEncoder(2, 64, input_scale=np.array([1.0, NAN])), ValueError, ("input_scale", "NaN or inf")),
        (lambda: DiscreteEncoder(0, 64), ValueError, ("n_values must be an integer >= 1", "0")),
        (lambda: DiscreteEncoder(3, 64, start=0.5), TypeError, ("start must be an integer", "0.5")),
        (lambda: LevelEncoder(4, 0.0, 1.0, 64, levels=1), ValueError, ("levels must be an integer >= 2", "1")),
        (lambda: LevelEncoder(4, NAN, 1.0, 64), ValueError, ("finite bounds with high > low", "feature 0")),
        (lambda: make_encoder(FLAT, dim=64, bandwidth=INF), ValueError, ("bandwidth must be", "inf")),
    ],
)
def test_encoders_refuse_bad_arguments(build, error, fragments):
    with refused(error, *fragments):
        build()


@pytest.mark.parametrize(
    ("kwargs", "error", "fragments"),
    [
        (dict(buffer_size=0), ValueError, ("buffer_size must be an integer >= 1", "0")),
        (dict(buffer_size=10.0), TypeError, ("buffer_size must be an integer", "10.0")),
        (dict(n_envs=0), ValueError, ("n_envs must be an integer >= 1", "0")),
        (dict(optimize_memory_usage="no"), TypeError, ("optimize_memory_usage must be a bool", "'no'")),
        (dict(handle_timeout_termination=1), TypeError, ("handle_timeout_termination must be a bool", "1")),
        (dict(alpha=-0.1), ValueError, ("alpha must be a finite number >= 0", "-0.1")),
        (dict(importance_exponent=NAN), ValueError, ("importance_exponent must be a finite number in [0, 1]", "nan")),
        (dict(importance_exponent_final=2.0), ValueError, ("importance_exponent_final", "[0, 1]", "2.0")),
        (dict(epsilon=-1e-3), ValueError, ("epsilon must be a finite number > 0", "-0.001")),
    ],
)
def test_buffers_refuse_bad_arguments(kwargs, error, fragments):
    kwargs.setdefault("buffer_size", 10)
    env = StubLidarEnv()
    with refused(error, *fragments):
        PrioritizedHDCReplayBuffer(observation_space=env.observation_space, action_space=env.action_space, **kwargs)


@pytest.mark.parametrize("buffer_class", [HDCReplayBuffer, PrioritizedHDCReplayBuffer])
def test_buffers_refuse_empty_samples_and_bad_actions_and_stay_unchanged(buffer_class):
    model = small_hdcq(replay_buffer_class=buffer_class, learning_starts=30, buffer_size=100)
    model.learn(30)
    buffer = model.replay_buffer
    with refused(ValueError, "batch_size must be an integer >= 1", "0"):
        buffer.sample(0)
    obs = np.full((1, 3, 72), 1.0, np.float32)
    before = (buffer.pos, buffer.frames_written, buffer.actions.copy(), buffer.frames.copy(), buffer.encoder_fingerprint)
    with refused(ValueError, "action must hold 1 action indices in 0..8", "[[9]]"):
        buffer.add(obs, obs, np.array([[9]]), np.zeros(1), np.zeros(1), [{}])
    bad = obs.copy()
    bad[0, 0, 5] = NAN
    with refused(ValueError, "NaN or inf"):
        buffer.add(obs, bad, np.array([[1]]), np.zeros(1), np.zeros(1), [{}])
    after = (buffer.pos, buffer.frames_written, buffer.actions, buffer.frames, buffer.encoder_fingerprint)
    assert before[:2] == after[:2] and before[4] == after[4]
    assert np.array_equal(before[2], after[2]) and np.array_equal(before[3], after[3])


def test_a_fresh_buffer_stays_unattached_to_frames_it_refused():
    model = small_hdcq(learning_starts=5)
    buffer = model.replay_buffer
    bad = np.full((1, 3, 72), NAN, np.float32)
    with refused(ValueError, "NaN or inf"):
        buffer.add(bad, bad, np.array([[0]]), np.zeros(1), np.zeros(1), [{}])
    assert buffer.encoder_fingerprint is None and buffer.frames_written == 0 and buffer.size() == 0


# --- empty batches -------------------------------------------------------------------------------------


def test_hdcq_predicts_an_empty_batch_of_lidar_stacks():
    model = HDCQ("HDCPolicy", "LidarEnv", policy_kwargs=dict(dim=1000))
    assert model.observation_space.shape == (7, 720)
    for deterministic, exploration_rate in ((True, 0.0), (False, 0.0), (False, 1.0)):  # greedy and random branches
        model.exploration_rate = exploration_rate
        actions, state = model.predict(np.zeros((0, 7, 720), np.float32), deterministic=deterministic)
        assert actions.shape == (0,) and np.issubdtype(actions.dtype, np.integer) and state is None
    with refused(ValueError, "Unexpected observation shape (0, 7, 700)"):  # an empty batch of the wrong shape is still refused
        model.predict(np.zeros((0, 7, 700), np.float32), deterministic=True)


@pytest.mark.parametrize(
    ("build", "empty"),
    [
        (lambda: CircularEncoder(72, 64, kappa=6, history=3), np.zeros((0, 3, 72), np.float32)),
        (lambda: RFFEncoder(4, 64), np.zeros((0, 4), np.float32)),
        (lambda: DiscreteEncoder(5, 64), np.zeros((0,), np.int64)),
        (lambda: LevelEncoder(4, 0.0, 1.0, 64), np.zeros((0, 4), np.float32)),
    ],
)
def test_encoders_encode_empty_sequences_and_batches(build, empty):
    encoder = build()
    for result in (encoder.encode_sequence([]), encoder.encode_sequence(empty), encoder(th.as_tensor(empty))):
        assert result.shape == (0, 64) and result.dtype == th.float32


def test_imitation_learners_predict_an_empty_batch():
    observations = np.random.default_rng(0).uniform(-1, 1, (40, 2)).astype(np.float32)
    actions = (observations[:, 0] > 0).astype(np.int64)
    learners = [
        HDCImitation(observation_space=FLAT, action_space=spaces.Discrete(2), policy_kwargs=dict(dim=64), seed=0),
        BehaviorCloning(observation_space=FLAT, action_space=spaces.Discrete(2), net_arch=(8,), max_epochs=2, seed=0),
        SinglePassHDC(observation_space=FLAT, action_space=spaces.Discrete(2), dim=64, seed=0),
    ]
    for learner in learners:
        learner.learn((observations, actions), **({"epochs": 2} if isinstance(learner, HDCImitation) else {}))
        predicted, _ = learner.predict(np.zeros((0, 2), np.float32))
        assert predicted.shape == (0,)


# --- demonstrations files ------------------------------------------------------------------------------


def test_an_npy_file_is_refused_as_demonstrations_and_the_model_is_unchanged(tmp_path):
    model = HDCImitation(observation_space=FLAT, action_space=spaces.Discrete(2), policy_kwargs=dict(dim=64), seed=0)
    before = model.policy.action_hypervectors.clone()
    npy = tmp_path / "demos.npy"
    np.save(npy, np.zeros((10, 2), np.float32))
    text = tmp_path / "demos.npz"
    text.write_text("not a zip")
    for path in (npy, str(npy)):
        with refused(ValueError, "demos.npy is a single .npy array", "an .npz written by sb3_hdc.envs.demonstrations"):
            model.learn(path)
        with refused(ValueError, ".npy array", ".npz written by sb3_hdc.envs.demonstrations"):
            as_demonstrations(path, FLAT, spaces.Discrete(2))
    with refused(ValueError, "not an .npz archive (suffix '.npz')", "an .npz written by sb3_hdc.envs.demonstrations"):
        model.learn(text)
    assert th.equal(model.policy.action_hypervectors, before) and model.n_epochs == 0 and model.epoch_log == []


def test_refused_learn_and_setter_calls_leave_the_imitation_model_unchanged():
    observations = np.random.default_rng(0).uniform(-1, 1, (40, 2)).astype(np.float32)
    actions = (observations[:, 0] > 0).astype(np.int64)
    model = HDCImitation(observation_space=FLAT, action_space=spaces.Discrete(2), policy_kwargs=dict(dim=64), seed=0)
    model.learn((observations, actions), epochs=2)
    before = (model.policy.action_hypervectors.clone(), list(model.epoch_log), model.n_epochs, model.stop_margin)
    for kwargs, error, fragment in (
        (dict(epochs=0), ValueError, "epochs must be an integer >= 1"),
        (dict(epochs=2.5), TypeError, "epochs must be an integer >= 1"),
        (dict(reset="no"), TypeError, "reset must be a bool"),
        (dict(progress_bar=None), TypeError, "progress_bar must be a bool"),
    ):
        with refused(error, fragment):
            model.learn((observations, actions), **kwargs)
    with refused(ValueError, "actions span [0, 5]", "0..1"):
        model.learn((observations, np.arange(40) % 6))
    with refused(ValueError, "stop_margin must be a finite number >= 0", "nan"):
        model.stop_margin = NAN
    after = (model.policy.action_hypervectors, model.epoch_log, model.n_epochs, model.stop_margin)
    assert th.equal(before[0], after[0]) and before[1:] == after[1:]


# --- Discrete(n, start) action spaces ------------------------------------------------------------------


class StartOneEnv(gym.Env):
    """Actions ``Discrete(3, start=1)``; records every action it is sent."""

    observation_space = spaces.Box(0.0, 1.0, (4,), np.float32)
    action_space = spaces.Discrete(3, start=1)

    def __init__(self):
        self.received: list[int] = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self.np_random.random(4, dtype=np.float32), {}

    def step(self, action):
        assert self.action_space.contains(action), f"the env was sent {action!r}"
        self.received.append(int(action))
        self.t += 1
        return self.np_random.random(4, dtype=np.float32), float(action == 3), False, self.t >= 10, {}


def test_hdcq_acts_in_start_to_start_plus_n_and_stores_indices():
    env = StartOneEnv()
    model = HDCQ(
        "HDCPolicy",
        env,
        policy_kwargs=dict(dim=64),
        learning_starts=20,
        batch_size=8,
        buffer_size=500,
        exploration_initial_eps=0.3,  # random and greedy actions after the warm-up
        exploration_final_eps=0.3,
        seed=0,
    )
    model.learn(150)
    received = np.array(env.received)
    assert set(received) <= {1, 2, 3} and len(set(received)) == 3
    # the buffer holds indices into the action hypervectors: env action - start
    assert np.array_equal(model.replay_buffer.actions[: len(received), 0, 0], received - 1)
    assert th.isfinite(model.policy.action_hypervectors).all()
    obs = env.observation_space.sample()
    action, _ = model.predict(obs, deterministic=True)
    assert int(action) in {1, 2, 3}
    encoding = model.policy.encode(th.as_tensor(obs[None]))[0]
    model.policy.action_hypervectors.zero_()
    model.policy.action_hypervectors[2] = encoding  # row 2 is the env action 3
    assert model.predict(obs, deterministic=True)[0] == 3
    assert model.policy.streaming_actor().reset(obs) == 3
    batch, _ = model.predict(np.stack([obs, obs]), deterministic=True)
    assert batch.tolist() == [3, 3]


def test_hdcq_updates_the_row_of_the_action_taken_minus_start():
    env = StartOneEnv()  # reward 1 for the env action 3 only: row 2 is the only one a first update moves
    model = HDCQ(
        "HDCPolicy",
        env,
        policy_kwargs=dict(dim=64),
        learning_starts=1000,  # random actions, no update: the buffer is filled, A and A' stay 0
        learning_rate=0.5,
        replay_buffer_class=HDCReplayBuffer,
        seed=0,
    )
    model.learn(60)
    assert set(env.received) == {1, 2, 3}
    samples = []
    sample = model.replay_buffer.sample
    model.replay_buffer.sample = lambda *args, **kwargs: samples.append(sample(*args, **kwargs)) or samples[-1]
    model.train(gradient_steps=1, batch_size=32)
    (batch,) = samples
    # with A = A' = 0: A_(a_t) += lr * r_t * E_t / B, with a_t the stored index (env action - start)
    expected = th.zeros(3, 64)
    expected.index_add_(0, batch.actions.long().reshape(-1), batch.rewards * batch.encodings, alpha=0.5 / 32)
    assert th.allclose(model.policy.action_hypervectors, expected, atol=1e-6)
    assert (model.policy.action_hypervectors != 0).any(dim=1).tolist() == [False, False, True]


def _start_one_demonstrations(n=90, seed=0):
    """Three well-separated clusters, one per env action 1, 2, 3."""
    rng = np.random.default_rng(seed)
    actions = np.arange(n) % 3 + 1
    centers = np.array([[-0.7, -0.7], [0.0, 0.7], [0.7, -0.7]], np.float32)
    observations = centers[actions - 1] + rng.normal(0, 0.05, (n, 2)).astype(np.float32)
    return observations, actions, centers


@pytest.mark.parametrize("learner", ["HDCImitation", "BehaviorCloning", "SinglePassHDC"])
def test_imitation_learners_take_and_give_env_actions_with_a_start(learner):
    space = spaces.Discrete(3, start=1)
    observations, actions, centers = _start_one_demonstrations()
    if learner == "HDCImitation":
        model = HDCImitation(None, FLAT, space, negative_action=1, policy_kwargs=dict(dim=256), seed=0)
        model.learn((observations, actions), epochs=3)
        scores = model.evaluate((observations, actions))
        assert scores["accuracy"] == 1.0 and scores["confusion_matrix"].trace() == len(actions)
    elif learner == "BehaviorCloning":
        model = BehaviorCloning(None, FLAT, space, net_arch=(32,), max_epochs=60, negative_action=1, seed=0)
        model.learn((observations, actions))
    else:
        model = SinglePassHDC(observation_space=FLAT, action_space=space, dim=256, seed=0)
        model.learn((observations, actions))
    assert model.predict(centers)[0].tolist() == [1, 2, 3]
    with refused(ValueError, "actions span [0, 2]", "accepts 1..3"):
        model.learn((observations, actions - 1))


def test_negative_action_is_an_env_action_of_the_space():
    space = spaces.Discrete(3, start=1)
    with refused(ValueError, "negative_action must be an action in 1..3 or None", "0"):
        HDCImitation(observation_space=FLAT, action_space=space, policy_kwargs=dict(dim=64))  # the default 0
    with refused(ValueError, "negative_action must be an action in 1..3 or None", "0"):
        BehaviorCloning(observation_space=FLAT, action_space=space, net_arch=(8,))
    model = HDCImitation(observation_space=FLAT, action_space=space, negative_action=3, policy_kwargs=dict(dim=64))
    assert model.policy.negative_action == 2  # its row of the action hypervectors


# --- observation values --------------------------------------------------------------------------------


def test_image_like_spaces_are_refused_by_the_auto_encoder():
    image = spaces.Box(0, 255, (64, 64), np.uint8)
    with refused(ValueError, "Unsupported observation space Box(0, 255, (64, 64), uint8)", "image", "accept"):
        make_encoder(image, dim=64)

    class ImageEnv(gym.Env):
        observation_space = image
        action_space = spaces.Discrete(2)

    with refused(ValueError, "Unsupported observation space Box(0, 255, (64, 64), uint8)"):
        small_hdcq(ImageEnv())
    assert isinstance(make_encoder(spaces.Box(0, 255, (64, 64), np.float32), dim=64), CircularEncoder)


def test_discrete_observations_must_be_integers_of_the_space():
    encoder = DiscreteEncoder(5, 64, start=1)
    with refused(ValueError, "Discrete observation 2.7 is not an integer", "accepted 1..5"):
        encoder(th.tensor([2.7]))
    with refused(ValueError, "Discrete observation", "nan"):
        encoder(th.tensor([NAN]))
    with refused(ValueError, "out of range", "accepted 1..5", "[6, 6]"):
        encoder(th.tensor([6]))
    assert th.equal(encoder(th.tensor([2.0])), encoder(th.tensor([2])))


def test_lidar_ranges_outside_zero_to_max_range_are_clipped_with_one_warning():
    th.manual_seed(0)
    encoder = CircularEncoder(72, 256, kappa=6, history=1, max_range=3.0)
    scan = th.rand(1, 72) * 3
    far, negative = scan.clone(), scan.clone()
    far[0, :10] = 1e30
    negative[0, 10:20] = -1.0
    clipped_far, clipped_negative = scan.clone(), scan.clone()
    clipped_far[0, :10] = 3.0
    clipped_negative[0, 10:20] = 0.0
    with pytest.warns(UserWarning, match=r"outside \[0, max_range=3\].*clipped"):
        assert th.equal(encoder(far), encoder(clipped_far))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # warned once per encoder
        assert th.equal(encoder(negative), encoder(clipped_negative))
        assert th.equal(encoder(scan), encoder(scan))  # in range: no warning, unchanged
    with refused(ValueError, "NaN or inf"):
        encoder(th.full((1, 72), INF))


def test_bounds_are_written_as_a_person_writes_them():
    from sb3_hdc.checks import check_int, check_real

    with pytest.raises(ValueError, match=r"in \[0, 4294967295\], got 4294967296"):
        check_int("seed", 2**32, 0, 2**32 - 1)
    with pytest.raises(ValueError, match=r"in \(0, 0\.5\]"):
        check_real("share", 0.75, 0, 0.5, low_open=True)


@pytest.mark.parametrize("action", [1.5, True, 9, "1"])
def test_a_constant_reference_policy_refuses_what_is_no_action(action):
    from gymnasium import spaces

    from sb3_hdc.evaluation import ConstantPolicy

    with pytest.raises(ValueError, match="action must be an action of Discrete"):
        ConstantPolicy(spaces.Box(0, 1, (3,)), spaces.Discrete(9), action)
    assert ConstantPolicy(spaces.Box(0, 1, (3,)), spaces.Discrete(9), np.int64(4)).action == 4
