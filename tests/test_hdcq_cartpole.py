"""HDCQ learns CartPole-v1: mean return >= 475 over 10 deterministic episodes within 50k steps."""

import time

import gymnasium as gym
from stable_baselines3.common.callbacks import EvalCallback, StopTrainingOnRewardThreshold
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from sb3_hdc import HDCQ

# The hyperparameters of zoo_configs/hdcq.yml for CartPole-v1; the rest are HDCQ's defaults.
CARTPOLE = dict(policy_kwargs=dict(dim=2048, encoder_kwargs=dict(bandwidth=2.0)))


def seeded_env(seed: int) -> Monitor:
    """A CartPole env whose episodes are all drawn from one seeded stream (each reset continues it)."""
    env = Monitor(gym.make("CartPole-v1"))
    env.reset(seed=seed)
    return env


def test_hdcq_solves_cartpole_within_50k_steps():
    start = time.perf_counter()
    model = HDCQ("CartPole-v1", seed=0, **CARTPOLE)
    stop = StopTrainingOnRewardThreshold(reward_threshold=475, verbose=0)
    # a seeded evaluation env: when training stops, and so the model tested, is the same every run
    eval_callback = EvalCallback(seeded_env(1), callback_on_new_best=stop, eval_freq=2500, n_eval_episodes=10, verbose=0)
    model.learn(50_000, callback=eval_callback)
    assert model.num_timesteps <= 50_000
    mean_return, _ = evaluate_policy(model, seeded_env(123), n_eval_episodes=10, deterministic=True)
    elapsed = time.perf_counter() - start
    print(f"HDCQ CartPole-v1: {mean_return:.1f} after {model.num_timesteps} steps in {elapsed:.1f}s")
    assert mean_return >= 475
