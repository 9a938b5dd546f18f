"""Metrics of imitation: the paper's negative-aware accuracy, plain accuracy, confusion matrix, closed-loop score."""

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor

from sb3_hdc.tensors import to_numpy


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
    labels, predictions = to_numpy(labels), to_numpy(predictions)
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
    labels, predictions = to_numpy(labels), to_numpy(predictions)
    if labels.size == 0:
        raise ValueError("No samples to score")
    return float((labels == predictions).mean())


def confusion_matrix(labels: np.ndarray, predictions: np.ndarray, n_actions: int) -> np.ndarray:
    """``C[i, j]``: samples labelled ``i`` predicted ``j``."""
    matrix = np.zeros((n_actions, n_actions), dtype=np.int64)
    np.add.at(matrix, (to_numpy(labels), to_numpy(predictions)), 1)
    return matrix


def scores_on_test_episodes(
    model: Any,
    test_demonstrations: Any,
    env_id: str,
    negative: int | None = 0,
    closed_loop_episodes: int = 10,
    closed_loop_seed: int = 10_000,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, float]:
    """
    What the imitation comparisons report for a trained learner, on data that chose nothing: the
    negative-aware and plain accuracy on test demonstrations (episodes recorded apart from the
    training ones, so that neither training nor model selection saw them), and the closed-loop score.

    :param model: a trained learner, or any policy with SB3's ``predict`` and ``observation_space``
        / ``action_space``
    :param test_demonstrations: the test episodes (as :func:`~sb3_hdc.imitation.data.as_demonstrations` takes)
    :param env_id: the env for the closed-loop episodes
    :param negative: the 'stop' action for the negative-aware accuracy (None: plain accuracy)
    :param closed_loop_episodes: closed-loop episodes (seeds ``closed_loop_seed``, ``closed_loop_seed + 1``, ...)
    :param env_kwargs: keyword arguments of the closed-loop env (e.g. ``observation="multidiscrete"`` on GridNav)
    """
    from sb3_hdc.imitation.data import as_demonstrations

    data = as_demonstrations(test_demonstrations, model.observation_space, model.action_space)
    predicted = np.asarray(model.predict(data.observations)[0]).reshape(-1)
    closed = closed_loop_score(model, env_id, n_episodes=closed_loop_episodes, seed=closed_loop_seed, env_kwargs=env_kwargs)
    return {
        "negative_aware_accuracy": negative_aware_accuracy(data.actions, predicted, negative),
        "accuracy": accuracy(data.actions, predicted),
        "closed_loop_score": closed["score"],
        "closed_loop_success": closed["success_rate"],
        "test_samples": int(len(data.actions)),
    }


def majority_action(actions: np.ndarray) -> int:
    """The most frequent action of a set of labels (the lowest one on a tie)."""
    actions = np.asarray(actions, dtype=np.int64).reshape(-1)
    if actions.size == 0:
        raise ValueError("No labels to take a majority of")
    return int(np.bincount(actions).argmax())


def closed_loop_score(
    model: Any, env_id: str, n_episodes: int = 5, seed: int = 10_000, env_kwargs: dict | None = None
) -> dict[str, float]:
    """
    Run a learned policy in its env (deterministic actions) and report the task score: steps
    survived for AVO and TRA, return for the others, with the success rate where the env reports it.

    :param model: anything with SB3's ``predict(obs, deterministic=True)``
    :param env_id: the env id the demonstrations came from
    :param n_episodes: evaluation episodes, episode ``i`` from seed ``seed + i``: every policy scored with a seed
        meets the same episodes
    """
    from sb3_hdc.evaluation import run_episodes, task_facts

    env = Monitor(gym.make(env_id, **(env_kwargs or {})))
    played = run_episodes(model, env, n_episodes, seed)
    returns, lengths = played["returns"], played["lengths"]
    score = float(np.mean(task_facts(env).episode_scores(played)))
    return {
        "score": score,
        "mean_return": float(np.mean(returns)),
        "mean_length": float(np.mean(lengths)),
        "success_rate": float(np.mean(played["successes"])),
    }
