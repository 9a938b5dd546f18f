"""
Stable-Baselines3's own DQN tests, adapted to HDCQ (DQN's shape: an off-policy algorithm on Discrete actions).

Each test names its origin in SB3's ``tests/`` (file and test name, at DLR-RM/stable-baselines3 e05d2db). The
settings are small (D = 256, CartPole-v1 or SB3's IdentityEnv, a few hundred steps). Where HDCQ differs from DQN
on purpose, the test asserts HDCQ's documented behaviour and says why. SB3 tests with nothing to adapt: the
q-network and CNN ones (HDCQ has no network: ``test_save_load_q_net``, ``test_cnn.py``,
``test_train_eval_mode.py``'s batch norm), ``test_her.py`` and ``test_dict_env.py`` (no Dict observations: see
``test_replay_buffer_and_spaces_dqn_takes_are_refused_by_name``), and the ones on pickled lambdas' bytes
(``test_load_invalid_object``: HDCQ refuses pickles unless trusted, see test_serialization.py).
"""

import os
import tempfile
import warnings
from copy import deepcopy
from dataclasses import dataclass
from unittest import mock

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from gymnasium.spaces.space import Space
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
    EveryNTimesteps,
    LogEveryNTimesteps,
    StopTrainingOnMaxEpisodes,
    StopTrainingOnNoModelImprovement,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import IdentityEnv
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import HParam, Logger
from stable_baselines3.common.utils import get_device
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_hdc import HDCQ, HDCPolicy, HDCReplayBuffer, PrioritizedHDCReplayBuffer
from sb3_hdc.checks import InvalidTypeError
from sb3_hdc.serialization import UnsafeFileError

SMALL = dict(dim=256)
DEVICES = ["auto", "cpu"] + (["cuda"] if th.cuda.is_available() else [])


def hdcq(env, **kwargs) -> HDCQ:
    """DQN's ``DQN("MlpPolicy", env, policy_kwargs=dict(net_arch=[...]), ...)``: HDCQ with small hypervectors."""
    kwargs.setdefault("policy_kwargs", SMALL)
    return HDCQ("HDCPolicy", env, **kwargs)


def identity_vec_env(dim: int = 10, n_envs: int = 1) -> DummyVecEnv:
    """test_save_load.py's select_env(DQN): IdentityEnv(10), in a DummyVecEnv."""
    return DummyVecEnv([lambda: IdentityEnv(dim)] * n_envs)


def float_entries(state_dict):
    return [name for name, tensor in state_dict.items() if tensor.is_floating_point()]


# --- test_run.py -----------------------------------------------------------------------------------------------


def test_dqn_run():
    # test_run.py::test_dqn
    model = hdcq("CartPole-v1", learning_starts=100, buffer_size=500, learning_rate=0.05, verbose=1)
    model.learn(total_timesteps=200)
    assert model.num_timesteps == 200 and model._n_updates == 100


@pytest.mark.parametrize("train_freq", [4, (4, "step"), (1, "episode")])
def test_train_freq(tmp_path, train_freq):
    # test_run.py::test_train_freq (run there with SAC; DQN shares OffPolicyAlgorithm's train_freq)
    model = hdcq("CartPole-v1", learning_starts=100, buffer_size=10000, verbose=1, train_freq=train_freq)
    model.learn(total_timesteps=150)
    model.save(tmp_path / "test_save.zip")
    env = model.get_env()
    model = HDCQ.load(tmp_path / "test_save.zip", env=env)
    model.learn(total_timesteps=150)
    model = HDCQ.load(tmp_path / "test_save.zip", train_freq=train_freq, env=env)
    model.learn(total_timesteps=150)
    expected = (train_freq, "step") if isinstance(train_freq, int) else train_freq
    assert (model.train_freq.frequency, model.train_freq.unit.value) == expected


@pytest.mark.parametrize("train_freq", ["4", ("1", "episode"), "non_sense", (1, "close")])
def test_train_freq_fail(train_freq):
    # test_run.py::test_train_freq_fail: SB3 raises ValueError. HDCQ refuses when it is built (before the env is
    # made), with InvalidTypeError for a wrong type: a ValueError as SB3's, and a TypeError as Python's
    with pytest.raises(ValueError, match="train_freq"):
        model = hdcq("CartPole-v1", learning_starts=100, buffer_size=10000, verbose=1, train_freq=train_freq)
        model.learn(total_timesteps=250)
    if train_freq != (1, "close"):
        with pytest.raises(InvalidTypeError):
            hdcq("CartPole-v1", train_freq=train_freq)
        with pytest.raises(TypeError):
            hdcq("CartPole-v1", train_freq=train_freq)


def test_train_freq_as_a_list_is_taken_as_sb3_takes_it():
    # test_run.py::test_train_freq's forms: SB3 indexes train_freq, so it also takes a two-item list (the form a
    # YAML hyperparameter file gives); HDCQ reads it as the tuple
    model = hdcq("CartPole-v1", train_freq=[2, "episode"])
    assert (model.train_freq.frequency, model.train_freq.unit.value) == (2, "episode")


def test_offpolicy_multi_env():
    # test_run.py::test_offpolicy_multi_env (DQN)
    def make_env():
        # to check that the code handling timeouts runs
        return gym.wrappers.TimeLimit(gym.make("CartPole-v1"), 50)

    env = make_vec_env(make_env, n_envs=2)
    model = hdcq(env, learning_starts=100, buffer_size=10000, verbose=0, train_freq=5)
    model.learn(total_timesteps=150)
    # gradient_steps=-1: as many gradient steps as transitions collected
    train_freq = 3
    model = hdcq(env, learning_starts=0, buffer_size=10000, verbose=0, train_freq=train_freq, gradient_steps=-1)
    model.learn(total_timesteps=train_freq)
    assert model.logger.name_to_value["train/n_updates"] == train_freq * env.num_envs


def test_warn_dqn_multi_env():
    # test_run.py::test_warn_dqn_multi_env
    with pytest.warns(UserWarning, match=r"The number of environments used is greater"):
        hdcq(make_vec_env("CartPole-v1", n_envs=2), buffer_size=100, target_update_interval=1)


# --- test_save_load.py -----------------------------------------------------------------------------------------


def test_save_load(tmp_path):
    # test_save_load.py::test_save_load (DQN on IdentityEnv(10)). HDCQ's parameters are one state dict, the
    # policy's (no optimizer: the update is in closed form); its last entry is the encoder's codebook
    env = identity_vec_env()
    model = hdcq(env, learning_rate=0.1, verbose=1)
    model.learn(total_timesteps=128)
    env.reset()
    observations = np.concatenate([env.step([env.action_space.sample()])[0] for _ in range(10)], axis=0)
    original_params = deepcopy(model.get_parameters())
    assert set(original_params) == {"policy"}

    # set_parameters' error cases: an invalid object name, a missing object, a missing state-dict entry
    invalid_object_params = deepcopy(original_params)
    invalid_object_params["I_should_not_be_a_valid_object"] = "and_I_am_an_invalid_tensor"
    with pytest.raises(ValueError):
        model.set_parameters(invalid_object_params, exact_match=True)
    with pytest.raises(ValueError):
        model.set_parameters(invalid_object_params, exact_match=False)
    missing_object_params = {k: v for k, v in list(original_params.items())[:-1]}
    with pytest.raises(ValueError):
        model.set_parameters(missing_object_params, exact_match=True)
    missing_state_dict_tensor_params = {name: dict(list(params.items())[:-1]) for name, params in original_params.items()}
    with pytest.raises(RuntimeError):  # torch's load_state_dict, strict
        model.set_parameters(missing_state_dict_tensor_params, exact_match=True)

    # the parameters do change: all but the last entry of each state dict
    random_params = {
        name: {key: th.rand_like(value) for key, value in list(params.items())[:-1]}
        for name, params in original_params.items()
    }
    model.set_parameters(random_params, exact_match=False)
    new_params = model.get_parameters()
    for name, params in original_params.items():
        last_key = list(params)[-1]
        for key in params:
            if key == last_key:
                assert th.allclose(params[key], new_params[name][key]), "Parameter changed despite not included"
            else:
                assert not th.allclose(params[key], new_params[name][key]), "Parameters did not change as expected"
    params = new_params
    selected_actions, _ = model.predict(observations, deterministic=True)
    model.save(tmp_path / "test_save.zip")
    del model

    for device in DEVICES:
        model = HDCQ.load(str(tmp_path / "test_save.zip"), env=env, device=device)
        assert model.device.type == get_device(device).type
        assert model.policy.device.type == get_device(device).type
        new_params = model.get_parameters()
        for name in new_params:
            for key in params[name]:
                assert new_params[name][key].device.type == get_device(device).type
                # HDCQ restores exactly (SB3 checks allclose)
                assert th.equal(params[name][key].to("cpu"), new_params[name][key].to("cpu")), key
        new_selected_actions, _ = model.predict(observations, deterministic=True)
        assert np.array_equal(selected_actions, new_selected_actions)
        model.learn(total_timesteps=128)
        del model

    # loading after compiling works (SB3's GH#2137)
    model = HDCQ.load(tmp_path / "test_save.zip")
    model.policy = th.compile(model.policy)
    model.save(tmp_path / "test_save.zip")
    HDCQ.load(tmp_path / "test_save.zip")
    os.remove(tmp_path / "test_save.zip")


def test_set_env(tmp_path):
    # test_save_load.py::test_set_env (DQN)
    env, env2 = identity_vec_env(), identity_vec_env()
    env3 = IdentityEnv(10)
    env4 = identity_vec_env(n_envs=2)
    model = hdcq(env, learning_starts=50, train_freq=4)
    model.learn(total_timesteps=64)

    model.set_env(env2, force_reset=True)
    assert model._last_obs is None  # the last obs was discarded
    model.learn(total_timesteps=64, reset_num_timesteps=True)
    assert model.num_timesteps == 64
    model.set_env(env3)  # wrapped
    model.learn(total_timesteps=64)
    with pytest.raises(AssertionError):  # num_envs must be the same
        model.set_env(env4)

    # keep the same env, no reset
    model.set_env(model.get_env(), force_reset=False)
    assert model._last_obs is not None
    model.learn(total_timesteps=64, reset_num_timesteps=False)
    assert model.num_timesteps == 2 * 64

    current_env = model.get_env()
    model.save(tmp_path / "test_save.zip")
    del model
    # the number of timesteps is kept after loading; the env kept its state, so no reset
    model = HDCQ.load(tmp_path / "test_save.zip", env=current_env, force_reset=False)
    assert model._last_obs is not None
    model.learn(total_timesteps=64, reset_num_timesteps=False)
    assert model.num_timesteps == 3 * 64
    del model
    # another env: it must reset, but the timesteps are kept
    model = HDCQ.load(tmp_path / "test_save.zip", env=env3, force_reset=True)
    assert model._last_obs is None
    model.learn(total_timesteps=64, reset_num_timesteps=False)
    assert model.num_timesteps == 3 * 64
    del model
    # another number of envs
    model = HDCQ.load(tmp_path / "test_save.zip", env=env4)
    model.learn(total_timesteps=64)
    assert model.n_envs == 2 and model.replay_buffer.n_envs == 2


def test_exclude_include_saved_params(tmp_path):
    # test_save_load.py::test_exclude_include_saved_params (DQN)
    model = hdcq(identity_vec_env(), verbose=2)
    model.save(tmp_path / "test_save", exclude=["verbose"])
    del model
    model = HDCQ.load(str(tmp_path / "test_save.zip"))
    assert model.verbose != 2  # verbose was not saved

    model.verbose = 2
    model.save(tmp_path / "test_save", exclude=["verbose"], include=["verbose"])
    del model
    custom_objects = dict(learning_rate=2e-5, dummy=1.0)
    model = HDCQ.load(str(tmp_path / "test_save.zip"), custom_objects=custom_objects, print_system_info=True)
    assert model.verbose == 2
    assert model.learning_rate == custom_objects["learning_rate"]
    assert model.lr_schedule(1.0) == custom_objects["learning_rate"]
    assert not hasattr(model, "dummy")  # only attributes the file holds are replaced


def test_save_load_replay_buffer(tmp_path):
    # test_save_load.py::test_save_load_replay_buffer (DQN). An HDC buffer stores no raw observations (HDCQ's
    # design: packed frames and their serial numbers stand for them), so those are compared instead of
    # `observations`, and SB3's `extend` with the old raw observations has nothing to adapt
    path = tmp_path / "logs/replay_buffer.pkl"
    path.parent.mkdir(exist_ok=True, parents=True)
    model = hdcq(IdentityEnv(10), buffer_size=1000, learning_starts=100)
    model.learn(150)
    old_replay_buffer = deepcopy(model.replay_buffer)
    model.save_replay_buffer(path)
    model.replay_buffer = None
    for device in ["cpu"] + (["cuda"] if th.cuda.is_available() else []):
        # the replay buffer's device follows the model's
        model.device = th.device(device)
        model.load_replay_buffer(path)
        assert model.replay_buffer.device.type == model.device.type
    assert old_replay_buffer.observations is None and model.replay_buffer.observations is None
    for name in ("frames", "obs_serials", "next_serials", "actions", "rewards", "dones", "timeouts"):
        assert np.array_equal(getattr(old_replay_buffer, name), getattr(model.replay_buffer, name)), name
    assert np.array_equal(old_replay_buffer.tree.nodes, model.replay_buffer.tree.nodes)  # the priorities


def test_warn_buffer(recwarn):
    # test_save_load.py::test_warn_buffer (DQN, optimize_memory_usage=False): learning several times warns nothing
    warnings.filterwarnings(action="ignore", category=DeprecationWarning)
    warnings.filterwarnings(action="ignore", category=UserWarning, module="gym")
    model = hdcq(
        IdentityEnv(10), buffer_size=100, replay_buffer_kwargs={"handle_timeout_termination": True}, learning_starts=10
    )
    model.learn(50)
    model.learn(50, reset_num_timesteps=False)
    assert len(recwarn) == 0
    model.learn(50)
    assert len(recwarn) == 0


def test_optimize_memory_usage_is_not_an_argument():
    # test_save_load.py::test_warn_buffer (DQN, optimize_memory_usage=True): HDCQ has no optimize_memory_usage
    # (deliberately: its buffers already share frames between transitions, see HDCReplayBuffer), and its buffers
    # refuse the setting by name
    with pytest.raises(TypeError, match="optimize_memory_usage"):
        hdcq(IdentityEnv(10), optimize_memory_usage=True)
    env = IdentityEnv(10)
    with pytest.raises(ValueError, match="optimize_memory_usage=False"):
        HDCReplayBuffer(100, env.observation_space, env.action_space, optimize_memory_usage=True)


@pytest.mark.parametrize("env", ["IdentityEnv", "CartPole-v1"])
def test_save_load_policy(tmp_path, env):
    # test_save_load.py::test_save_load_policy (DQN, MlpPolicy). HDCPolicy.save writes no pickle (like HDCQ.save)
    model = hdcq(identity_vec_env() if env == "IdentityEnv" else env, learning_rate=0.1, learning_starts=50)
    model.learn(total_timesteps=128)
    vec_env = model.get_env()
    vec_env.reset()
    observations = np.concatenate([vec_env.step([vec_env.action_space.sample()])[0] for _ in range(10)], axis=0)
    policy = model.policy
    params = deepcopy(policy.state_dict())
    # random values for every parameter (all are float here: the action hypervectors and the encoder's bases)
    random_params = {name: th.rand_like(param) for name, param in params.items()}
    policy.load_state_dict(random_params)
    new_params = policy.state_dict()
    for name in float_entries(params):
        assert not th.allclose(params[name], new_params[name]), "Parameters did not change as expected."
    params = new_params
    selected_actions, _ = policy.predict(observations, deterministic=True)
    policy.save(tmp_path / "policy.pkl")
    del policy

    policy = HDCPolicy.load(tmp_path / "policy.pkl")
    new_params = policy.state_dict()
    for name in params:
        assert th.equal(params[name], new_params[name]), "Policy parameters not the same after save and load."
    new_selected_actions, _ = policy.predict(observations, deterministic=True)
    assert np.array_equal(selected_actions, new_selected_actions)
    os.remove(tmp_path / "policy.pkl")


def test_dqn_target_update_interval(tmp_path):
    # test_save_load.py::test_dqn_target_update_interval (SB3's GH#1373): it does not change when reloading
    env = make_vec_env(env_id="CartPole-v1", n_envs=2)
    model = hdcq(env, verbose=1, target_update_interval=100)
    model.save(tmp_path / "dqn_cartpole")
    del model
    model = HDCQ.load(tmp_path / "dqn_cartpole")
    os.remove(tmp_path / "dqn_cartpole.zip")
    assert model.target_update_interval == 100


@pytest.mark.filterwarnings("error")
def test_no_resource_warning(tmp_path):
    # test_save_load.py::test_no_resource_warning: files are closed (paths and strings; file objects below)
    hdcq("CartPole-v1", device="cpu").save(tmp_path / "dqn_cartpole")
    HDCQ.load(tmp_path / "dqn_cartpole", device="cpu")
    hdcq("CartPole-v1", device="cpu").save(str(tmp_path / "dqn_cartpole"))
    HDCQ.load(str(tmp_path / "dqn_cartpole"), device="cpu")
    model = hdcq("CartPole-v1", buffer_size=200)
    model.save_replay_buffer(tmp_path / "replay")
    model.load_replay_buffer(tmp_path / "replay")
    model.save_replay_buffer(str(tmp_path / "replay"))
    model.load_replay_buffer(str(tmp_path / "replay"))


@pytest.mark.filterwarnings("error")
def test_no_resource_warning_with_file_objects():
    # test_save_load.py::test_no_resource_warning, its in-memory part: a file object is not closed
    with tempfile.TemporaryFile() as fp:
        hdcq("CartPole-v1", device="cpu").save(fp)
        fp.seek(0)
        HDCQ.load(fp, device="cpu")
        assert not fp.closed
    model = hdcq("CartPole-v1", buffer_size=200)
    with tempfile.TemporaryFile() as fp:
        model.save_replay_buffer(fp)
        fp.seek(0)
        model.load_replay_buffer(fp)
        assert not fp.closed


def test_cast_lr_schedule(tmp_path):
    # test_save_load.py::test_cast_lr_schedule (SB3's GH#1900; run there with PPO): the schedule gives Python floats.
    # A lambda has no safe form: HDCQ pickles it with a warning and loads it only with trusted=True
    model = hdcq("CartPole-v1", learning_rate=lambda t: t * np.sin(1.0))
    assert type(model.lr_schedule(1.0)) is float
    assert np.allclose(model.lr_schedule(0.5), 0.5 * np.sin(1.0))
    with pytest.warns(UserWarning, match="pickled"):
        model.save(tmp_path / "hdcq.zip")
    with pytest.raises(UnsafeFileError, match="learning_rate"):  # a ValueError
        HDCQ.load(tmp_path / "hdcq.zip")
    model = HDCQ.load(tmp_path / "hdcq.zip", trusted=True)
    assert type(model.lr_schedule(1.0)) is float
    assert np.allclose(model.lr_schedule(0.5), 0.5 * np.sin(1.0))


# --- test_predict.py -------------------------------------------------------------------------------------------


def test_auto_wrap():
    # test_predict.py::test_auto_wrap (DQN)
    model = hdcq(gym.make("CartPole-v1"))
    model.learn(100)
    assert model.get_env().num_envs == 1


@pytest.mark.parametrize("device", DEVICES)
def test_predict(device):
    # test_predict.py::test_predict (DQN, CartPole-v1)
    model = hdcq("CartPole-v1", device=device)
    assert get_device(device).type == model.policy.device.type
    env = gym.make("CartPole-v1")
    vec_env = DummyVecEnv([lambda: gym.make("CartPole-v1"), lambda: gym.make("CartPole-v1")])

    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs)
    assert isinstance(action, np.ndarray)
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action)
    vec_env_obs = vec_env.reset()
    action, _ = model.predict(vec_env_obs)
    assert isinstance(action, np.ndarray)
    assert action.shape[0] == vec_env_obs.shape[0]

    # DQN's special case: epsilon-greedy exploration
    model.exploration_rate = 1.0
    action, _ = model.predict(obs, deterministic=False)
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action)
    action, _ = model.predict(vec_env_obs, deterministic=False)
    assert action.shape[0] == vec_env_obs.shape[0]


def test_predict_vectorized_equals_single_and_deterministic_ignores_epsilon():
    # test_predict.py::test_predict's shapes, taken further: a batch acts as each of its observations alone, and
    # deterministic=True is greedy whatever the exploration rate (DQN's predict)
    model = hdcq("CartPole-v1", learning_starts=50, seed=1)
    model.learn(300)
    observations = np.stack([model.observation_space.sample() for _ in range(16)])
    batch, _ = model.predict(observations, deterministic=True)
    assert np.array_equal(batch, [int(model.predict(obs, deterministic=True)[0]) for obs in observations])
    model.exploration_rate = 1.0
    assert np.array_equal(batch, model.predict(observations, deterministic=True)[0])


def test_dqn_epsilon_greedy():
    # test_predict.py::test_dqn_epsilon_greedy: is_vectorized should not crash with discrete obs
    env = IdentityEnv(2)
    model = hdcq(env)
    model.exploration_rate = 1.0
    obs, _ = env.reset()
    action, _ = model.predict(obs, deterministic=False)
    assert env.action_space.contains(action)


def test_mixing_gym_vecenv_api():
    # test_predict.py::test_mixing_gym_vecenv_api (run there with PPO; BasePolicy.predict's check)
    env = gym.make("CartPole-v1")
    model = hdcq(env)
    wrong_obs = env.reset()  # a tuple (obs, info)
    with pytest.raises(ValueError, match=r"mixing Gym API"):
        model.predict(wrong_obs)


# --- test_deterministic.py -------------------------------------------------------------------------------------


def test_deterministic_training_common():
    # test_deterministic.py::test_deterministic_training_common (DQN, seed 0, 500 steps), and the same parameters
    results, rewards, hypervectors = [[], []], [[], []], []
    for i in range(2):
        model = hdcq("CartPole-v1", seed=0, learning_starts=100, target_update_interval=100)
        model.learn(500)
        env = model.get_env()
        obs = env.reset()
        for _ in range(100):
            action, _ = model.predict(obs, deterministic=False)
            obs, reward, _, _ = env.step(action)
            results[i].append(action)
            rewards[i].append(reward)
        hypervectors.append(model.policy.state_dict())
    assert sum(results[0]) == sum(results[1]), results
    assert sum(rewards[0]) == sum(rewards[1]), rewards
    for name, tensor in hypervectors[0].items():
        assert th.equal(tensor, hypervectors[1][name]), name
    other = hdcq("CartPole-v1", seed=1, learning_starts=100, target_update_interval=100).learn(500)
    assert not th.equal(other.policy.action_hypervectors, hypervectors[0]["action_hypervectors"])


# --- test_callbacks.py -----------------------------------------------------------------------------------------


def test_callbacks(tmp_path):
    # test_callbacks.py::test_callbacks (DQN, CartPole-v1)
    log_folder = tmp_path / "logs/callbacks/"
    model = hdcq("CartPole-v1", train_freq=8, learning_starts=80)
    checkpoint_callback = CheckpointCallback(save_freq=512, save_path=log_folder)
    eval_env = gym.make("CartPole-v1")
    # stop training if the performance is good enough, or without improvement after 2 evaluations
    callback_on_best = StopTrainingOnRewardThreshold(reward_threshold=-1200, verbose=1)
    callback_no_model_improvement = StopTrainingOnNoModelImprovement(max_no_improvement_evals=2, min_evals=1, verbose=1)
    eval_callback = EvalCallback(
        eval_env,
        callback_on_new_best=callback_on_best,
        callback_after_eval=callback_no_model_improvement,
        best_model_save_path=log_folder,
        log_path=log_folder,
        eval_freq=32,
        warn=False,
    )
    # the `checkpoint_callback`, event-driven
    checkpoint_on_event = CheckpointCallback(save_freq=1, save_path=log_folder, name_prefix="event")
    event_callback = EveryNTimesteps(n_steps=128, callback=checkpoint_on_event)
    log_callback = LogEveryNTimesteps(n_steps=64)
    callback_max_episodes = StopTrainingOnMaxEpisodes(max_episodes=100, verbose=1)
    callback = CallbackList([checkpoint_callback, eval_callback, event_callback, log_callback, callback_max_episodes])
    model.learn(128, callback=callback)

    # access to local variables
    assert model.env.observation_space.contains(callback.locals["new_obs"][0])
    # the child callbacks were called
    assert checkpoint_callback.locals["new_obs"] is callback.locals["new_obs"]
    assert event_callback.locals["new_obs"] is callback.locals["new_obs"]
    assert checkpoint_on_event.locals["new_obs"] is callback.locals["new_obs"]
    # the internal callback counters match the model's counters
    assert event_callback.num_timesteps == model.num_timesteps
    assert event_callback.n_calls == model.num_timesteps
    # the best model EvalCallback saved loads
    assert isinstance(HDCQ.load(log_folder / "best_model.zip"), HDCQ)

    model.learn(128, callback=None)
    # a list becomes a CallbackList; with the progress bar
    model.learn(128, callback=[checkpoint_callback, eval_callback], progress_bar=True)
    # automatic wrapping, the old way of doing callbacks
    model.learn(128, callback=lambda _locals, _globals: True)


class AlwaysFailCallback(BaseCallback):
    def __init__(self, *args, callback_false_value, **kwargs):
        super().__init__(*args, **kwargs)
        self.callback_false_value = callback_false_value

    def _on_step(self) -> bool:
        return self.callback_false_value


@pytest.mark.parametrize("callback_false_value", [False, np.bool_(0), th.tensor(0, dtype=th.bool)])
def test_callbacks_can_cancel_runs(callback_false_value):
    # test_callbacks.py::test_callbacks_can_cancel_runs, with the off-policy settings it gives SAC
    assert not callback_false_value
    model = hdcq("CartPole-v1", learning_starts=1, buffer_size=1, batch_size=1)
    always_fail_callback = AlwaysFailCallback(callback_false_value=callback_false_value)
    model.learn(10, callback=always_fail_callback)
    assert always_fail_callback.n_calls == 1


def test_eval_callback_logs_are_written_with_the_correct_timestep(tmp_path):
    # test_callbacks.py::test_eval_callback_logs_are_written_with_the_correct_timestep (DQN); the run folder is
    # named after learn's default tb_log_name, "HDCQ" (DQN's is "DQN")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = hdcq("CartPole-v1", tensorboard_log=tmp_path, verbose=1, seed=1)
    eval_freq = 101
    eval_callback = EvalCallback(gym.make("CartPole-v1"), eval_freq=eval_freq, warn=False)
    model.learn(500, callback=eval_callback)
    acc = EventAccumulator(str(tmp_path / "HDCQ_1"))
    acc.Reload()
    steps = [event.step for event in acc.scalars.Items("eval/mean_reward")]
    assert steps and all(step % eval_freq == 0 for step in steps)


# --- test_tensorboard.py ---------------------------------------------------------------------------------------


class HParamCallback(BaseCallback):
    """Saves the hyperparameters and metrics at the start of the training, and logs them to TensorBoard."""

    def _on_training_start(self) -> None:
        hparam_dict = {"algorithm": self.model.__class__.__name__, "gamma": self.model.gamma}
        if isinstance(self.model.learning_rate, float):
            hparam_dict["learning rate"] = self.model.learning_rate
        metric_dict = {"rollout/ep_len_mean": 0}
        self.logger.record("hparams", HParam(hparam_dict, metric_dict), exclude=("stdout", "log", "json", "csv"))

    def _on_step(self) -> bool:
        return True


def test_tensorboard(tmp_path):
    # test_tensorboard.py::test_tensorboard (run there with A2C, PPO, SAC and TD3): learn's default tb_log_name is
    # "HDCQ"; reset_num_timesteps=False goes on in the same run folder
    model = hdcq("CartPole-v1", verbose=1, tensorboard_log=tmp_path, learning_starts=50)
    model.learn(100, callback=HParamCallback())
    model.learn(100, reset_num_timesteps=False)
    assert model.num_timesteps == 200
    assert os.path.isdir(tmp_path / "HDCQ_1")
    assert not os.path.isdir(tmp_path / "HDCQ_2")
    logname = "tb_multiple_runs_hdcq"
    model.learn(100, tb_log_name=logname)
    model.learn(100, tb_log_name=logname)
    assert os.path.isdir(tmp_path / f"{logname}_1")
    assert os.path.isdir(tmp_path / f"{logname}_2")  # the log dir name increments


# --- test_logger.py --------------------------------------------------------------------------------------------


class TimeDelayEnv(gym.Env):
    """Gym env for testing FPS logging (test_logger.py's)."""

    def __init__(self, delay: float = 0.01):
        super().__init__()
        self.delay = delay
        self.observation_space = spaces.Box(low=-20.0, high=20.0, shape=(4,), dtype=np.float32)
        self.action_space = spaces.Discrete(2)

    def reset(self, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        import time

        time.sleep(self.delay)
        return self.observation_space.sample(), 0.0, True, False, {}


class InMemoryLogger(Logger):
    """Logger that keeps key/value pairs in memory without any writers (test_logger.py's), and every key recorded."""

    def __init__(self):
        super().__init__("", [])
        self.recorded: set[str] = set()

    def record(self, key, value, exclude=None) -> None:
        self.recorded.add(key)
        super().record(key, value, exclude)

    def dump(self, step: int = 0) -> None:
        pass


def test_fps_logger():
    # test_logger.py::test_fps_logger (DQN). SB3's lower bound (max_fps / 10) is a timing that fails on a busy
    # 2-core machine, so only the bound the env's sleep guarantees is kept: fps is positive and at most max_fps.
    logger = InMemoryLogger()
    max_fps = 1000
    model = hdcq(TimeDelayEnv(1 / max_fps), verbose=1)
    model.set_logger(logger)
    # fps should be at most max_fps
    model.learn(100, log_interval=1)
    assert 0 < logger.name_to_value["time/fps"] <= max_fps
    # second time, FPS should be the same
    model.learn(100, log_interval=1)
    assert 0 < logger.name_to_value["time/fps"] <= max_fps
    # the fps computation is reset at each call to learn()
    model.num_timesteps = 20_000
    model.learn(100, log_interval=1, reset_num_timesteps=False)
    assert 0 < logger.name_to_value["time/fps"] <= max_fps


def test_fps_no_div_zero():
    # test_logger.py::test_fps_no_div_zero (DQN): a constant clock divides nothing by zero
    with mock.patch("time.time", lambda: 42.0), mock.patch("time.time_ns", lambda: 42.0):
        model = hdcq("CartPole-v1")
        model.learn(total_timesteps=100)


@pytest.mark.parametrize("stats_window_size", [1, 42])
def test_ep_buffers_stats_window_size(stats_window_size):
    # test_logger.py::test_ep_buffers_stats_window_size (DQN)
    model = hdcq("CartPole-v1", stats_window_size=stats_window_size)
    model.learn(total_timesteps=10)
    assert model.ep_info_buffer.maxlen == stats_window_size
    assert model.ep_success_buffer.maxlen == stats_window_size


@pytest.mark.parametrize("buffer_class", [PrioritizedHDCReplayBuffer, HDCReplayBuffer])
def test_logger_keys_are_dqns(buffer_class):
    # DQN's logger keys (dqn.py: DQN._on_step, DQN.train, OffPolicyAlgorithm._dump_logs), with their values as DQN's
    # (the exploration rate of the schedule, the learning rate the step used, the updates so far); HDCQ adds its
    # own train/ keys
    logger = InMemoryLogger()
    model = hdcq("CartPole-v1", learning_starts=50, replay_buffer_class=buffer_class, learning_rate=0.05)
    model.set_logger(logger)
    model.learn(200, log_interval=1)
    dqn_keys = {
        "rollout/exploration_rate",
        "train/learning_rate",
        "train/loss",
        "train/n_updates",
        "time/episodes",
        "time/fps",
        "time/time_elapsed",
        "time/total_timesteps",
        "rollout/ep_rew_mean",
        "rollout/ep_len_mean",
    }
    assert dqn_keys <= logger.recorded, dqn_keys - logger.recorded
    assert {"train/surprise", "train/action_hv_norm"} <= logger.recorded
    assert ("train/importance_exponent" in logger.recorded) == (buffer_class is PrioritizedHDCReplayBuffer)
    values = logger.name_to_value
    assert values["train/n_updates"] == model._n_updates == 150
    assert values["train/learning_rate"] == 0.05
    assert values["rollout/exploration_rate"] == model.exploration_schedule(model._current_progress_remaining)
    assert np.isfinite(values["train/loss"]) and values["train/loss"] >= 0


# --- test_n_step_replay.py -------------------------------------------------------------------------------------


def test_n_step_run():
    # test_n_step_replay.py::test_run (DQN). SB3 makes an NStepReplayBuffer; the HDC buffers compute n-step returns
    # themselves (HDCQ passes them n_steps and gamma), so the buffer stays the prioritized HDC one
    env = make_vec_env("CartPole-v1", n_envs=2)
    gamma = 0.989
    model = hdcq(env, train_freq=4, n_steps=3, learning_starts=100, buffer_size=int(2e4), gamma=gamma)
    assert isinstance(model.replay_buffer, PrioritizedHDCReplayBuffer)
    assert model.replay_buffer.n_steps == 3
    assert model.replay_buffer.gamma == gamma
    model.learn(total_timesteps=150)


# --- test_spaces.py, test_identity.py, test_utils.py -----------------------------------------------------------


@dataclass
class DummyEnv(gym.Env):
    observation_space: Space
    action_space: Space

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            super().reset(seed=seed)
        return self.observation_space.sample(), {}


BOX_SPACE_FLOAT32 = spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float32)


@pytest.mark.parametrize("obs_space", [spaces.MultiDiscrete([4, 3]), spaces.MultiBinary(8), spaces.MultiBinary((3, 2))])
def test_identity_spaces(obs_space):
    # test_spaces.py::test_identity_spaces (DQN, with Discrete(4) actions). HDCQ encodes 1-D MultiDiscrete
    # observations (bound value-position codebooks); MultiBinary has no HDC encoder and is refused by name
    # (documented in sb3_hdc.encoders: wrap such spaces), where DQN flattens it into its MLP
    env = gym.wrappers.TimeLimit(DummyEnv(obs_space, spaces.Discrete(4)), max_episode_steps=100)
    if isinstance(obs_space, spaces.MultiBinary):
        with pytest.raises(ValueError, match="Unsupported observation space MultiBinary"):
            hdcq(env, gamma=0.5, seed=1)
        return
    model = hdcq(env, gamma=0.5, seed=1)
    model.learn(total_timesteps=500)
    evaluate_policy(model, env, n_eval_episodes=5, warn=False)


class DummyMultidimensionalAction(DummyEnv):
    def __init__(self):
        super().__init__(BOX_SPACE_FLOAT32, spaces.Box(low=-1, high=1, shape=(2, 2), dtype=np.float32))


@pytest.mark.parametrize("env", ["Pendulum-v1", "CartPole-v1", "multidimensional"])
def test_action_spaces(env):
    # test_spaces.py::test_action_spaces (DQN): Discrete actions only, refused as SB3 refuses (AssertionError)
    env = DummyMultidimensionalAction() if env == "multidimensional" else env
    if env == "CartPole-v1":
        hdcq(env)
    else:
        with pytest.raises(AssertionError):
            hdcq(env)


def _taxi_id() -> str:
    """SB3 uses Taxi-v3; newer gymnasium registers Taxi-v4 and refuses v3 as out of date."""
    return "Taxi-v4" if "Taxi-v4" in gym.registry else "Taxi-v3"


def test_discrete_obs_space():
    # test_spaces.py::test_discrete_obs_space (DQN, two envs)
    env = make_vec_env(_taxi_id(), n_envs=2, seed=0)
    model = hdcq(env, buffer_size=1000, learning_starts=100)
    model.learn(256)
    assert model.num_timesteps == 256


def test_identity_discrete():
    # test_identity.py::test_discrete (DQN on IdentityEnv(4), seed 3, 1200 steps): it learns the identity. SB3's
    # learning_rate=0.002 is Adam's step; HDCQ's closed-form step keeps its default
    env = IdentityEnv(4)
    vec_env = DummyVecEnv([lambda: env])
    model = hdcq(vec_env, learning_starts=0, gamma=0.4, seed=3).learn(1200)
    evaluate_policy(model, vec_env, n_eval_episodes=20, reward_threshold=90, warn=False)
    obs, _ = env.reset()
    assert np.shape(model.predict(obs)[0]) == np.shape(obs)


def test_policy_is_vectorized_obs():
    # test_utils.py::test_policy_is_vectorized_obs, the Box and Discrete cases (HDCPolicy is SB3's BasePolicy)
    policy = hdcq("CartPole-v1").policy
    box_space = spaces.Box(-1, 1, shape=(2,))
    policy.observation_space = box_space
    assert policy.is_vectorized_observation(np.ones((1, *box_space.shape)))
    assert not policy.is_vectorized_observation(np.ones(box_space.shape))
    policy.observation_space = spaces.Discrete(2)
    assert not policy.is_vectorized_observation(np.ones((), dtype=np.int8))


def test_replay_buffer_and_spaces_dqn_takes_are_refused_by_name():
    # test_her.py / test_dict_env.py / test_cnn.py (DQN): DQN takes SB3's ReplayBuffer (and HER), Dict and image
    # observations. HDCQ's buffers store encodings, not observations, and its encoders take Box (F,) or (L, F),
    # Discrete and MultiDiscrete: the others are refused with what is accepted (a ValueError, as SB3's own refusals)
    with pytest.raises(ValueError, match="HDCReplayBuffer subclass"):
        hdcq("CartPole-v1", replay_buffer_class=ReplayBuffer)
    with pytest.raises(ValueError, match="Unsupported observation space Dict"):
        hdcq(DummyEnv(spaces.Dict({"a": BOX_SPACE_FLOAT32}), spaces.Discrete(2)))
    with pytest.raises(ValueError, match="Unsupported observation space Box"):
        hdcq(DummyEnv(spaces.Box(0, 255, (3, 16, 16), np.uint8), spaces.Discrete(2)))


# --- argument errors: ValueError wherever SB3 raises one --------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(learning_rate="0.1"),
        dict(learning_rate=lambda _: "0.1"),
        dict(buffer_size="1000"),
        dict(buffer_size=1e5),
        dict(learning_starts=1.5),
        dict(batch_size=None),
        dict(gamma="0.9"),
        dict(train_freq=4.0),
        dict(gradient_steps="1"),
        dict(n_steps="3"),
        dict(target_update_interval=2.0),
        dict(exploration_fraction="0.1"),
        dict(exploration_initial_eps=None),
        dict(average_per_action=1),
        dict(huber_delta="1"),
        dict(stats_window_size=1.0),
        dict(verbose="1"),
        dict(policy_kwargs=[("dim", 256)]),
        dict(replay_buffer_kwargs="alpha=0.5"),
        dict(policy_kwargs=dict(dim="256")),
        dict(policy_kwargs=dict(dim=256, encoder_kwargs=[1])),
        dict(replay_buffer_kwargs=dict(alpha="0.5")),
    ],
    ids=lambda kwargs: ",".join(kwargs),
)
def test_wrong_argument_types_raise_errors_that_are_value_errors(kwargs):
    # test_run.py::test_train_freq_fail's convention, for every argument: SB3 raises ValueError for a train_freq of
    # the wrong type, Python raises TypeError; HDCQ raises InvalidTypeError, both, naming the argument
    kwargs = {"policy_kwargs": SMALL, **kwargs}
    with pytest.raises(InvalidTypeError) as error:
        HDCQ("HDCPolicy", "CartPole-v1", **kwargs)
    assert isinstance(error.value, ValueError) and isinstance(error.value, TypeError)


def test_replay_buffer_round_trips_through_a_file_object():
    # test_save_load.py::test_save_load_replay_buffer, with an open file instead of a path
    model = hdcq("CartPole-v1", device="cpu")
    model.learn(150)
    with tempfile.TemporaryFile() as fp:
        model.save_replay_buffer(fp)
        fp.seek(0)
        size, model.replay_buffer = model.replay_buffer.size(), None
        model.load_replay_buffer(fp)
        assert not fp.closed
    assert model.replay_buffer.size() == size
    model.learn(50, reset_num_timesteps=False)  # and it trains on
