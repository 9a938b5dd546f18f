"""Metrics of imitation: the paper's negative-aware accuracy, plain accuracy, confusion matrix, closed-loop score."""

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor


def negative_aware_accuracy(labels: np.ndarray, predictions: np.ndarray, negative: int | None = 0) -> float:
    """
    The paper's negative-aware accuracy (V-A): a sample labelled with a non-negative action is
    correct if predicted as its label or as the negative action ('stop', the safe choice when
    unsure); a sample labelled negative only if predicted negative. With ``negative=None`` (a task
    without a stop action) it is the plain accuracy.

    :param labels: expert actions
    :param predictions: predicted actions
    :param negative: the negative action (default 0, 'stop')
    """
    labels, predictions = np.asarray(labels), np.asarray(predictions)
    if labels.shape != predictions.shape:
        raise ValueError(f"labels {labels.shape} and predictions {predictions.shape} differ in shape")
    if labels.size == 0:
        raise ValueError("No samples to score")
    if negative is None:
        return accuracy(labels, predictions)
    correct = np.where(labels == negative, predictions == negative, (predictions == labels) | (predictions == negative))
    return float(correct.mean())


def accuracy(labels: np.ndarray, predictions: np.ndarray) -> float:
    """Fraction of predictions equal to the labels."""
    labels, predictions = np.asarray(labels), np.asarray(predictions)
    if labels.size == 0:
        raise ValueError("No samples to score")
    return float((labels == predictions).mean())


def confusion_matrix(labels: np.ndarray, predictions: np.ndarray, n_actions: int) -> np.ndarray:
    """``C[i, j]``: samples labelled ``i`` predicted ``j``."""
    matrix = np.zeros((n_actions, n_actions), dtype=np.int64)
    np.add.at(matrix, (np.asarray(labels), np.asarray(predictions)), 1)
    return matrix


SURVIVAL_TASKS = ("LidarAvoid-v0", "LidarTrack-v0")


def held_out_scores(
    model: Any,
    demonstrations: Any,
    env_id: str,
    seed: int,
    negative: int | None = 0,
    closed_loop_episodes: int = 3,
    validation_fraction: float = 0.1,
) -> dict[str, float]:
    """
    What the imitation comparisons report for a trained learner: negative-aware and plain accuracy on
    the episodes its seed held out (the learners' own split), and the closed-loop score.

    :param model: a trained learner (``observation_space``, ``action_space``, ``predict``)
    :param demonstrations: what the learner was trained on (as :func:`~sb3_hdc.imitation.data.as_demonstrations` takes)
    :param env_id: the env for the closed-loop episodes (seeds from ``10_000 + seed``)
    :param seed: the learner's seed (gives its split)
    """
    from sb3_hdc.imitation.data import as_demonstrations, split_episodes

    data = as_demonstrations(demonstrations, model.observation_space, model.action_space)
    _, val = split_episodes(data, validation_fraction, np.random.default_rng(seed))
    predicted = model.predict(data.observations[val])[0]
    closed = closed_loop_score(model, env_id, n_episodes=closed_loop_episodes, seed=10_000 + seed)
    return {
        "negative_aware_accuracy": negative_aware_accuracy(data.actions[val], predicted, negative),
        "accuracy": accuracy(data.actions[val], predicted),
        "closed_loop_score": closed["score"],
        "closed_loop_success": closed["success_rate"],
    }


def closed_loop_score(
    model: Any, env_id: str, n_episodes: int = 5, seed: int = 10_000, env_kwargs: dict | None = None
) -> dict[str, float]:
    """
    Run a learned policy in its env (deterministic actions) and report the task score: steps
    survived for AVO and TRA, return for the others, with the success rate where the env reports it.

    :param model: anything with SB3's ``predict(obs, deterministic=True)``
    :param env_id: the env id the demonstrations came from
    :param n_episodes: evaluation episodes (seeds ``seed``, ``seed + 1``, ...)
    """
    env = Monitor(gym.make(env_id, **(env_kwargs or {})))
    successes: list[bool] = []

    def record_success(locals_: dict, globals_: dict) -> None:
        if locals_["done"]:
            info = locals_["info"]
            successes.append(bool(info.get("success", info.get("TimeLimit.truncated", False))))

    env.reset(seed=seed)
    returns, lengths = evaluate_policy(
        model, env, n_eval_episodes=n_episodes, deterministic=True, return_episode_rewards=True, callback=record_success
    )
    score = float(np.mean(lengths)) if env_id in SURVIVAL_TASKS else float(np.mean(returns))
    return {
        "score": score,
        "mean_return": float(np.mean(returns)),
        "mean_length": float(np.mean(lengths)),
        "success_rate": float(np.mean(successes)) if successes else float("nan"),
    }
