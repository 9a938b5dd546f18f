"""
The main job: train HDCQ and SB3's DQN on the same env and budget, evaluate both as they learn,
and compare their scores against environment steps and against training wall-clock.

    python benchmarks/compare_dqn.py [--env LidarEnv] [--timesteps 20000] [--seed 0]
    python benchmarks/compare_dqn.py --env CartPole-v1 --timesteps 50000 --eval-freq 2500 --eval-episodes 10

Hyperparameters come from zoo_configs/hdcq.yml and zoo_configs/dqn.yml (for CartPole, rl-zoo's
tuned DQN; for LidarEnv, DQN with the paper's 3x512 MLP); an env missing there uses each
algorithm's defaults. The score is the mean return, or for the survival tasks (LidarEnv's default
obstacle avoidance, LidarAvoid-v0, LidarTrack-v0) the mean number of steps survived, as in the
paper. Writes tensorboard logs (runs/compare/, ``tensorboard --logdir runs/compare``),
benchmarks/results/compare_ENV.png and .json.
"""

import argparse
import time
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import yaml
from common import RESULTS, ROOT, save_result
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from sb3_hdc import HDCQ

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load_hyperparameters(algo: str, env_id: str) -> dict:
    """The rl-zoo style entry of zoo_configs/ALGO.yml for env_id (without n_timesteps)."""
    config = yaml.safe_load((ROOT / "zoo_configs" / f"{algo}.yml").read_text())
    entry = dict(config.get(env_id, {}))
    entry.pop("n_timesteps", None)
    if isinstance(entry.get("policy_kwargs"), str):
        entry["policy_kwargs"] = eval(entry["policy_kwargs"])  # rl-zoo's convention: a Python expression
    return entry


SURVIVAL_TASKS = {"LidarEnv", "LidarAvoid-v0", "LidarTrack-v0"}


class LearningCurve(BaseCallback):
    """Every ``eval_freq`` steps: mean deterministic score, with training time (evaluation excluded)."""

    def __init__(self, env_id: str, eval_freq: int, n_eval_episodes: int, seed: int) -> None:
        super().__init__()
        self.eval_env = Monitor(gym.make(env_id))
        self.eval_env.reset(seed=seed + 1000)
        self.eval_freq, self.n_eval_episodes = eval_freq, n_eval_episodes
        self.survival = env_id in SURVIVAL_TASKS
        self.points: list[tuple[int, float, float]] = []  # (steps, train seconds, mean score)
        self.eval_seconds = 0.0

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.eval_freq == 0:
            self.evaluate()
        return True

    def evaluate(self) -> None:
        started = time.perf_counter()
        returns, lengths = evaluate_policy(
            self.model, self.eval_env, n_eval_episodes=self.n_eval_episodes, deterministic=True, return_episode_rewards=True
        )
        score = float(np.mean(lengths if self.survival else returns))
        train_seconds = started - self.start - self.eval_seconds  # earlier evaluations excluded
        self.eval_seconds += time.perf_counter() - started
        self.points.append((self.num_timesteps, train_seconds, score))
        self.logger.record("eval/mean_reward", float(np.mean(returns)))
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))


def run(name: str, algo_class, env_id: str, timesteps: int, seed: int, eval_freq: int, episodes: int, log_dir: Path) -> dict:
    hyperparameters = load_hyperparameters(name.lower(), env_id)
    policy = hyperparameters.pop("policy", "HDCPolicy" if algo_class is HDCQ else "MlpPolicy")
    model = algo_class(policy, env_id, seed=seed, tensorboard_log=str(log_dir), **hyperparameters)
    curve = LearningCurve(env_id, eval_freq, n_eval_episodes=episodes, seed=seed)
    model.learn(timesteps, callback=curve, tb_log_name=name, progress_bar=True)
    steps, seconds, returns = map(np.array, zip(*curve.points))
    threshold = None if env_id in SURVIVAL_TASKS else gym.spec(env_id).reward_threshold
    solved = np.flatnonzero(returns >= threshold) if threshold is not None else np.array([], dtype=int)
    return {
        "hyperparameters": {k: str(v) for k, v in hyperparameters.items()},
        "steps": steps.tolist(),
        "train_seconds": seconds.tolist(),
        "returns": returns.tolist(),
        "final_return": float(returns[-1]),
        "best_return": float(returns.max()),
        "reward_threshold": threshold,
        "steps_to_threshold": int(steps[solved[0]]) if solved.size else None,
        "seconds_to_threshold": float(seconds[solved[0]]) if solved.size else None,
        "train_seconds_total": float(seconds[-1]),
    }


def plot(results: dict, env_id: str, path: Path, episodes: int) -> None:
    figure, (by_steps, by_time) = plt.subplots(1, 2, figsize=(11, 4))
    for name, result in results.items():
        by_steps.plot(result["steps"], result["returns"], marker="o", label=name)
        by_time.plot(result["train_seconds"], result["returns"], marker="o", label=name)
    for axis, label in ((by_steps, "environment steps"), (by_time, "training wall-clock (s)")):
        axis.set_xlabel(label)
        what = "steps survived" if env_id in SURVIVAL_TASKS else "return"
        axis.set_ylabel(f"mean {what} ({episodes} deterministic episodes)")
        axis.grid(alpha=0.3)
        axis.legend()
    figure.suptitle(f"HDCQ vs DQN on {env_id}")
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="LidarEnv")
    parser.add_argument("--timesteps", type=int, default=20_000)
    parser.add_argument("--eval-freq", type=int, default=4000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    log_dir = ROOT / "runs" / "compare"
    results = {
        name: run(name, algo, args.env, args.timesteps, args.seed, args.eval_freq, args.eval_episodes, log_dir)
        for name, algo in (("HDCQ", HDCQ), ("DQN", DQN))
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    png = RESULTS / f"compare_{args.env}.png"
    plot(results, args.env, png, args.eval_episodes)
    what = "steps survived" if args.env in SURVIVAL_TASKS else "returns"
    print(f"\n{args.env}, {args.timesteps} steps, seed {args.seed} ({what}: {args.eval_episodes} deterministic episodes)")
    print(f"{'':6} {'final':>8} {'best':>8} {'steps to solve':>15} {'train s to solve':>17} {'train s total':>14}")
    for name, r in results.items():
        to_steps = "-" if r["steps_to_threshold"] is None else f"{r['steps_to_threshold']:,}"
        to_secs = "-" if r["seconds_to_threshold"] is None else f"{r['seconds_to_threshold']:.1f}"
        returns = f"{r['final_return']:8.1f} {r['best_return']:8.1f}"
        print(f"{name:6} {returns} {to_steps:>15} {to_secs:>17} {r['train_seconds_total']:14.1f}")
    print(f"plot: {png}\ntensorboard: tensorboard --logdir {log_dir}")
    print(f"written to {save_result(f'compare_{args.env}', results)}")


if __name__ == "__main__":
    main()
