"""
The evaluation protocol every comparison of sb3-hdc is judged by (RL curves, imitation tables, the
report): do-nothing reference policies, a Student-t interval over seeds, one verdict rule, and the
first step at which a learning curve reaches a fixed threshold.

- A claim that a method learned is made against **doing nothing**: :func:`reference_policies`
  gives an env's do-nothing policy (its 'stop' / no-op action held for ever, where it has one) and
  a uniformly random policy, each with SB3's ``predict``.
- "Ahead" or "behind" is said only when the 95% Student-t intervals of the two sides' means over
  seeds do not overlap (:func:`verdict`); otherwise the two are "level". A target is "met" only where the
  whole interval clears it (:func:`target_verdict`). Both draw on :func:`mean_interval`.
"""

import functools
import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_hdc.checks import check_int, check_real

SCORES = ("steps survived", "return")


@dataclass(frozen=True)
class TaskFacts:
    """
    What scoring needs to know of a task: what an episode's score counts (``"steps survived"`` on the
    survival tasks, AVO and TRA, as the paper scores them; ``"return"`` elsewhere) and the action that
    does nothing (the reference policy 'always stop'; None where the env has none).
    """

    score: str
    stop_action: int | None

    def episode_scores(self, played: dict[str, np.ndarray]) -> np.ndarray:
        """The scores of episodes played by :func:`run_episodes`."""
        return np.asarray(played["lengths"] if self.score == "steps survived" else played["returns"], dtype=np.float64)


#: Facts of envs we do not own (ours declare theirs in ``metadata``): zero torque on Acrobot and no push
#: on MountainCar do nothing; CartPole has no such action.
FOREIGN_TASK_FACTS: dict[str, TaskFacts] = {
    "Acrobot-v1": TaskFacts("return", 1),
    "MountainCar-v0": TaskFacts("return", 1),
}


def task_facts(env: gym.Env | str) -> TaskFacts:
    """
    The task facts of an env or env id, read from the env's ``metadata`` (``"score"``, ``"stop_action"``)
    where it declares them, else from :data:`FOREIGN_TASK_FACTS`, else ``return`` with no stop action.
    An id is made once with its registered defaults (``LidarEnv`` is obstacle avoidance); pass the env
    itself for other arguments (``gym.make("LidarEnv", task="nav2")``).
    """
    if isinstance(env, str):
        return _facts_of_id(env)
    metadata = env.unwrapped.metadata
    if "score" in metadata:
        if metadata["score"] not in SCORES:
            raise ValueError(f"{env.unwrapped} declares score {metadata['score']!r}; accepted: {SCORES}")
        return TaskFacts(metadata["score"], metadata.get("stop_action"))
    spec_id = env.spec.id if env.spec is not None else None
    return FOREIGN_TASK_FACTS.get(spec_id, TaskFacts("return", None))


@functools.cache
def _facts_of_id(env_id: str) -> TaskFacts:
    if env_id in FOREIGN_TASK_FACTS:
        return FOREIGN_TASK_FACTS[env_id]
    env = gym.make(env_id)
    try:
        return task_facts(env)
    finally:
        env.close()


CONFIDENCE = 0.95
MIN_SEEDS = 2  # a verdict needs at least this many seeds a side
BOOTSTRAP_RESAMPLES = 10_000


class ReferencePolicy:
    """
    What the reference policies share: SB3's ``predict`` on one observation or a batch of them, and
    the env's spaces (as a learner has them, so that its scoring code takes a reference policy too).
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"The reference policies take a Discrete action space, got {action_space}")
        self.observation_space, self.action_space = observation_space, action_space

    def _batch_size(self, observation: Any) -> int | None:
        shape = np.shape(observation)
        return shape[0] if len(shape) > len(self.observation_space.shape or ()) else None

    def _actions(self, batch: int | None) -> np.ndarray:
        raise NotImplementedError

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        return self._actions(self._batch_size(observation)), None


class ConstantPolicy(ReferencePolicy):
    """
    Always the same action: the do-nothing reference.

    :param observation_space: the env's observation space (tells one observation from a batch)
    :param action_space: the env's ``Discrete`` action space
    :param action: the action to take
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space, action: int) -> None:
        super().__init__(observation_space, action_space)
        start, n = int(getattr(action_space, "start", 0)), int(getattr(action_space, "n", 0))
        accepted = f"an action of {action_space}, an integer in [{start}, {start + n - 1}]"
        self.action = check_int("action", action, start, start + n - 1, accepted=accepted)  # 1.5 or True: refused

    def _actions(self, batch: int | None) -> np.ndarray:
        return np.full(() if batch is None else batch, self.action, dtype=np.int64)


class RandomPolicy(ReferencePolicy):
    """
    Uniformly random actions from a seeded generator (``deterministic`` is ignored).

    :param observation_space: the env's observation space
    :param action_space: a ``Discrete`` space
    :param seed: seed of the generator
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space, seed: int = 0) -> None:
        super().__init__(observation_space, action_space)
        self.n, self.start = int(action_space.n), int(action_space.start)
        self.rng = np.random.default_rng(seed)

    def _actions(self, batch: int | None) -> np.ndarray:
        return np.asarray(self.start + self.rng.integers(0, self.n, size=batch), dtype=np.int64)


def reference_policies(env_id: str, seed: int = 0, majority: int | None = None) -> dict[str, ReferencePolicy]:
    """
    The reference rows of every table: ``"majority class"`` where given (imitation), ``"always stop"``
    on the LiDAR tasks (``"do nothing"`` on classic control) where the env has such an action, and ``"random"``.

    :param env_id: a registered env id
    :param seed: seed of the random policy's generator
    :param majority: the training labels' most frequent action, for a ``"majority class"`` row
    """
    env = gym.make(env_id)
    policies: dict[str, ReferencePolicy] = {}
    if majority is not None:
        policies["majority class"] = ConstantPolicy(env.observation_space, env.action_space, majority)
    action = task_facts(env).stop_action
    if action is not None:
        name = "always stop" if env_id.startswith("Lidar") else "do nothing"
        policies[name] = ConstantPolicy(env.observation_space, env.action_space, action)
    policies["random"] = RandomPolicy(env.observation_space, env.action_space, seed)
    env.close()
    return policies


def run_episodes(policy: Any, env: gym.Env, n_episodes: int, seed: int, deterministic: bool = True) -> dict[str, np.ndarray]:
    """
    Play ``n_episodes`` episodes, episode ``i`` from ``env.reset(seed=seed + i)``: every policy scored
    with one ``seed`` meets the same episodes (the same start, layout and, while its actions agree,
    the same noise), which pairs the comparison. (SB3's ``evaluate_policy`` seeds only the first
    reset; later episodes then start wherever the env's generator has got to, which depends on what
    the policy did before.)

    :param policy: anything with SB3's ``predict``
    :param env: a gymnasium env (not vectorized); put :class:`~stable_baselines3.common.monitor.Monitor`
        or any reward wrapper around it as the score needs
    :param n_episodes: episodes to play (a positive integer)
    :param seed: seed of the first episode's reset
    :param deterministic: passed to ``predict``
    :return: ``returns``, ``lengths`` and ``successes`` (``info["success"]``, else "not terminated") per episode
    """
    check_int("n_episodes", n_episodes, 1, accepted="a positive integer")
    returns, lengths, successes = [], [], []
    for episode in range(n_episodes):
        observation, _ = env.reset(seed=seed + episode)
        total, length, done = 0.0, 0, False
        while not done:
            action, _ = policy.predict(observation, deterministic=deterministic)
            observation, reward, terminated, truncated, info = env.step(np.asarray(action).item())
            total, length, done = total + float(reward), length + 1, terminated or truncated
        returns.append(total)
        lengths.append(length)
        successes.append(bool(info.get("success", truncated and not terminated)))
    return {"returns": np.asarray(returns), "lengths": np.asarray(lengths), "successes": np.asarray(successes)}


def t_quantile(confidence: float, df: int) -> float:
    """
    The two-sided critical value of Student's t: ``t`` with ``P(|T| <= t) = confidence`` for ``df`` degrees of
    freedom (``t_quantile(0.95, 4) = 2.776``), by bisection on the closed-form distribution function of integer
    ``df`` (Abramowitz & Stegun 26.7.3-4), to about 1e-12.

    :param confidence: in (0, 1)
    :param df: degrees of freedom, an integer >= 1
    """
    check_real("confidence", confidence, 0, 1, low_open=True, high_open=True)
    df = check_int("df", df, 1)
    low, high = 0.0, 1.0
    while _t_two_sided(high, df) < confidence:
        high *= 2
    for _ in range(100):
        middle = (low + high) / 2
        low, high = (middle, high) if _t_two_sided(middle, df) < confidence else (low, middle)
    return (low + high) / 2


def _t_two_sided(t: float, df: int) -> float:
    """
    ``P(|T| <= t)`` for Student's t with integer ``df``: a finite series in ``cos(theta)``, ``theta = atan(t / sqrt(df))``.
    """
    theta = math.atan(t / math.sqrt(df))
    cos_sq, term = math.cos(theta) ** 2, 1.0
    if df % 2:  # odd: (2 / pi) (theta + sin(theta) (cos + 2/3 cos^3 + ... + (2.4...(df-3))/(1.3...(df-2)) cos^(df-2)))
        if df == 1:
            return 2 * theta / math.pi
        term = total = math.cos(theta)
        for k in range(3, df - 1, 2):
            term *= cos_sq * (k - 1) / k
            total += term
        return 2 / math.pi * (theta + math.sin(theta) * total)
    total = 1.0  # even: sin(theta) (1 + 1/2 cos^2 + 1.3/(2.4) cos^4 + ... + (1.3...(df-3))/(2.4...(df-2)) cos^(df-2))
    for k in range(2, df - 1, 2):
        term *= cos_sq * (k - 1) / k
        total += term
    return math.sin(theta) * total


def mean_interval(values: Any, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """
    The mean of per-seed values and its Student-t confidence interval, ``mean +- t * s / sqrt(n)``: the interval
    every verdict of sb3-hdc is drawn from. Its coverage is the nominal one for normal per-seed values at any
    number of seeds (``tests/test_evaluation.py`` checks 95% by simulation at 3, 5 and 10 seeds), where the
    percentile bootstrap of :func:`bootstrap_interval` covers about 84% at 5 seeds and so calls differences
    that are noise.

    :param values: one value per seed
    :param confidence: coverage of the interval (finite, in (0, 1); default 0.95)
    :return: ``(mean, low, high)``; a single value, or values all equal, give ``(v, v, v)``
    """
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if values.size == 0:
        raise ValueError("mean_interval needs at least one value")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"mean_interval needs finite values, got {values.tolist()}")
    check_real("confidence", confidence, 0, 1, low_open=True, high_open=True)
    mean = float(values.mean())
    if values.size == 1:
        return mean, mean, mean
    half_width = t_quantile(confidence, values.size - 1) * float(values.std(ddof=1)) / math.sqrt(values.size)
    return mean, mean - half_width, mean + half_width


def bootstrap_interval(
    values: Any, confidence: float = CONFIDENCE, n_resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0
) -> tuple[float, float, float]:
    """
    The mean of per-seed values and its percentile bootstrap interval (resampling seeds with replacement). Kept to
    compare against, not for verdicts: at a handful of seeds it is narrower than its label (about 84% coverage at
    5 seeds for a nominal 95%); verdicts use :func:`mean_interval`.

    :param values: one value per seed
    :param confidence: nominal coverage of the interval (finite, in (0, 1); default 0.95)
    :param n_resamples: bootstrap resamples (default 10000)
    :param seed: seed of the resampling (the same values always give the same interval)
    :return: ``(mean, low, high)``; a single value gives ``(v, v, v)``
    """
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if values.size == 0:
        raise ValueError("bootstrap_interval needs at least one value")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"bootstrap_interval needs finite values, got {values.tolist()}")
    check_real("confidence", confidence, 0, 1, low_open=True, high_open=True)
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, values.size, size=(n_resamples, values.size))].mean(axis=1)
    tail = 100 * (1 - confidence) / 2
    low, high = np.percentile(means, [tail, 100 - tail])
    return float(values.mean()), float(low), float(high)


def verdict(ours: Any, theirs: Any, confidence: float = CONFIDENCE) -> str:
    """
    The comparison rule: ``"ahead"`` when the interval of ``ours`` lies wholly above that of ``theirs``,
    ``"behind"`` when wholly below, ``"level"`` when they overlap (:func:`mean_interval` of each side's per-seed
    values), and ``"level"`` when either side has fewer than :data:`MIN_SEEDS` values: one seed resolves nothing.
    """
    if min(len(np.atleast_1d(ours)), len(np.atleast_1d(theirs))) < MIN_SEEDS:
        return "level"
    _, low_ours, high_ours = mean_interval(ours, confidence)
    _, low_theirs, high_theirs = mean_interval(theirs, confidence)
    if low_ours > high_theirs:
        return "ahead"
    if high_ours < low_theirs:
        return "behind"
    return "level"


def target_verdict(values: Any, target: float, confidence: float = CONFIDENCE, at_most: bool = False) -> str:
    """
    The target rule: ``"met"`` where the whole interval of the mean (:func:`mean_interval`) is at or above
    ``target`` (``at_most``: at or below it), ``"MISSED"`` where all of it is on the wrong side, ``"undecided"``
    where it spans the target. A single measurement (a timing, a ratio from one run) is its own interval: met or
    MISSED.
    """
    _, low, high = mean_interval(values, confidence)
    if at_most:
        return "met" if high <= target else "MISSED" if low > target else "undecided"
    return "met" if low >= target else "MISSED" if high < target else "undecided"


def learned_verdict(ours: Any, references: dict[str, Any], confidence: float = CONFIDENCE) -> tuple[str, dict[str, str]]:
    """
    The learning rule: ``"learned"`` only when ``ours`` is ahead (:func:`verdict`) of every reference policy's per-seed
    values (always stop, random, ...), else ``"not shown to have learned"``; with the verdict against each reference.
    """
    said = {name: verdict(ours, theirs, confidence) for name, theirs in references.items()}
    learned = bool(said) and all(v == "ahead" for v in said.values())
    return ("learned" if learned else "not shown to have learned"), said


def format_interval(values: Any, digits: int = 1) -> str:
    """``mean [low, high]`` of :func:`mean_interval`, for tables."""
    mean, low, high = mean_interval(values)
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def first_step_at(steps: Any, scores: Any, threshold: float) -> int | None:
    """The first step of a learning curve whose score is at least ``threshold`` (None if it never is)."""
    steps, scores = np.asarray(steps), np.asarray(scores, dtype=np.float64)
    if steps.shape != scores.shape:
        raise ValueError(f"steps {steps.shape} and scores {scores.shape} differ in shape")
    hits = np.flatnonzero(scores >= threshold)
    return int(steps[hits[0]]) if hits.size else None


class FrameRecorder(gym.Wrapper):
    """
    Keeps the ``rgb_array`` frames of one episode: the first one played after ``skip_resets`` resets
    (default 0: the first episode ``episode_scores`` plays).
    """

    def __init__(self, env: gym.Env, frames: list[np.ndarray], skip_resets: int = 0) -> None:
        super().__init__(env)
        self.frames, self.resets_to_skip = frames, skip_resets
        self.recording = self.recorded = False

    def reset(self, **kwargs: Any) -> Any:
        result = self.env.reset(**kwargs)
        if self.recording:
            self.recording, self.recorded = False, True
        elif self.resets_to_skip > 0:
            self.resets_to_skip -= 1
        elif not self.recorded:
            self.recording = True
            self.frames.append(self.env.render())
        return result

    def step(self, action: Any) -> Any:
        result = self.env.step(action)
        if self.recording:
            self.frames.append(self.env.render())
        return result
