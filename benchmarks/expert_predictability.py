"""
How predictable are the scripted experts' labels on AVO (LidarAvoid-v0) and TRA (LidarTrack-v0), and
what bounds imitation there? The issue "beat doing nothing first" asks of HDC-IL and BC a closed-loop
score of at least 1.3x always-stop's and a plain accuracy of at least the majority class + 5 points on
test episodes; this script says whether the demonstrations allow that, and what limits it.

What it measures, per task and seed, on the imitation benchmark's protocol (:mod:`benchmarks.imitation_quality`:
the same training / test / closed-loop seeds from :func:`~benchmarks.imitation_quality.seeds_for`, the
same episode counts, seeds from :func:`benchmarks.seeds.run_seeds`, sealed in the final report):

- **The labels.** The share of 'stop' (the majority class), and how far each label is from the
  noise-free expert: the episodes are recorded exactly as :func:`sb3_hdc.envs.demonstrations.record` does (same
  observations and actions), while the expert's noise-free decision (``Expert.decide``, which draws no
  random number) is read on every state as well. "label noise" is the share of labels that differ from
  the noise-free decision the expert executed (``reaction_delay`` steps earlier): hesitation and
  neighbouring-direction noise, next to its value from the parameters; "delay" the share where that
  decision differs from the one on the current state.
- **Predictors of the labels on the test episodes** (plain and negative-aware accuracy): the majority
  class; the noise-free expert on the current state (a perfect reader of the state without memory); the
  noise-free expert's delayed decision (the Bayes-ish ceiling: only the injected noise is left); an MLP
  on the true state the expert sees (robot, obstacles or people: positions and velocities, now and one
  step back; a stronger learner with perfect perception, trained like BC); the same MLP on a snapshot of
  the true state (positions and distances, no velocity: at best what one LiDAR scan shows); a kNN on the
  observation; the same MLP on the observation's closest return (its range and bearing in the newest two
  scans: a learner on the same scans that is told what to look at); BC (3x512); HDC-IL (as the imitation
  benchmark trains it); HDC-IL with the nearest-return encoder (the imitation benchmark's
  ``NEAREST_RETURN_POLICY``: the same cue given to HDC-IL through its encoding); HDC-IL with that encoding and
  the circular one side by side (``NEAREST_AND_CIRCULAR_POLICY``: the closest return plus the walls).
- **Closed loop** (steps survived, the protocol's 10 closed-loop episodes): always stop, random, the
  expert as it demonstrates, the noise-free expert (the ceiling of closed-loop imitation), and the
  learners above.

Variants (``--variants``) rerun all of it with other expert or env arguments, to measure a proposed
change of the experts or the task without editing them: ``noise-free expert`` (demonstrations without
delay, hesitation or noise), ``reactive experts`` (AVO's own expert, :class:`ReactiveTrackExpert`:
'stop' only where one scan shows it is right), ``AVO stop-scoring expert``
(:class:`StopScoringAvoidExpert`: AVO's expert before it always moved inside its trigger, the
change this script's evidence led to), ``60 episodes`` (three times the demonstrations),
``history 2`` (two scans in the observation instead of 7), ``120 beams`` (a coarser LiDAR), ``120 beams and
60 episodes``, ``TRA one person`` (LidarTrack-v0 with one person walking, not three), ``TRA one person
(reactive expert)``, ``TRA 12 m hall`` (a 12 m arena instead of 7 m), ``TRA 12 m hall (one person)``,
``TRA 2.5 m range (one person)`` (the LiDAR limited to 2.5 m) and ``TRA 12 m hall and 2.5 m range (one
person)`` (in most scans the person is the only return). Names hold no comma: ``--variants`` splits on
commas. Values: mean over
seeds [95% Student-t interval]; "met" / "MISSED" only where the whole interval is on one side of the target.

    python -m benchmarks.expert_predictability [--seeds 3] [--tasks LidarAvoid-v0,LidarTrack-v0]
        [--variants "as demonstrated,reactive experts"] [--epochs 20] [--closed-loop 10] [--workers 1]

Writes benchmarks/results/expert_predictability.json (or ``--out PATH``).
"""

import argparse
import inspect
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces

from benchmarks.common import map_jobs, save_result
from benchmarks.imitation_quality import (
    NEAREST_AND_CIRCULAR_POLICY,
    NEAREST_RETURN,
    NEAREST_RETURN_POLICY,
    TASKS,
    TEST_EPISODES,
    seeds_for,
)
from benchmarks.seeds import run_seeds
from sb3_hdc import BehaviorCloning, HDCImitation
from sb3_hdc import evaluation as protocol
from sb3_hdc.envs.avoid import LidarAvoidEnv
from sb3_hdc.envs.experts import AvoidExpert, Expert, TrackExpert, make_expert
from sb3_hdc.envs.robot import N_ACTIONS, STOP
from sb3_hdc.envs.track import LidarTrackEnv
from sb3_hdc.imitation import accuracy, majority_action, negative_aware_accuracy, scores_on_test_episodes
from sb3_hdc.imitation.data import Demonstrations, split_episodes

DEFAULT_TASKS = ["LidarAvoid-v0", "LidarTrack-v0"]
NOISE_FREE = {"reaction_delay": 0, "hesitation": 0.0, "noise": 0.0}
#: name -> (env keyword arguments, expert keyword arguments, training-episode factor)
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any], int]] = {
    "as demonstrated": ({}, {}, 1),
    "noise-free expert": ({}, NOISE_FREE, 1),
    "60 episodes": ({}, {}, 3),
    "history 2": ({"history": 2}, {}, 1),
    "120 beams": ({"n_beams": 120}, {}, 1),
    "120 beams and 60 episodes": ({"n_beams": 120}, {}, 3),
    "reactive experts": ({}, {"reactive": True}, 1),
    "AVO stop-scoring expert": ({}, {"stop_scoring": True}, 1),  # LidarAvoid-v0 only: its expert before the change
    "TRA one person": ({"n_people": 1}, {}, 1),  # LidarTrack-v0 only
    "TRA one person (reactive expert)": ({"n_people": 1}, {"reactive": True}, 1),  # LidarTrack-v0 only
    "TRA 12 m hall": ({"arena": 12.0}, {}, 1),  # LidarTrack-v0 only: walls mostly out of the band the expert keeps
    "TRA 12 m hall (one person)": ({"arena": 12.0, "n_people": 1}, {}, 1),  # LidarTrack-v0 only
    # the LiDAR's range cut to 2.5 m (the task loses a person beyond 2 m): walls farther away read as no return
    "TRA 2.5 m range (one person)": ({"max_range": 2.5, "n_people": 1}, {}, 1),  # LidarTrack-v0 only
    # both: in most scans the person is the only return
    "TRA 12 m hall and 2.5 m range (one person)": ({"arena": 12.0, "max_range": 2.5, "n_people": 1}, {}, 1),
}
STATE_MLP = (256, 256)
KNN_CHOICES = (1, 5, 15, 45, 135)  # k chosen on the validation episodes split from the training ones
CLOSEST_RETURN = "MLP on the scan's closest return"
#: HDC-IL with the nearest return and the whole scan side by side (``NEAREST_AND_CIRCULAR_POLICY``, no stop margin)
NEAREST_AND_CIRCULAR = "HDC-IL nearest+circular"
LABEL_PREDICTORS = [
    "majority class",
    "noise-free expert, current state",
    "noise-free expert, delayed (ceiling)",
    "MLP on the true state",
    "MLP on a true-state snapshot",
    "kNN on the observation",
    CLOSEST_RETURN,
    "BC (3x512)",
    "HDC-IL",
    NEAREST_RETURN,
    NEAREST_AND_CIRCULAR,
]
CLOSED_LOOP = [
    "always stop",
    "random",
    "expert (as demonstrating)",
    "noise-free expert",
    "MLP on the true state",
    "MLP on a true-state snapshot",
    "kNN on the observation",
    CLOSEST_RETURN,
    "BC (3x512)",
    "HDC-IL",
    NEAREST_RETURN,
    NEAREST_AND_CIRCULAR,
]
TARGET_RATIO, TARGET_POINTS = 1.3, 5.0
#: the rows whose targets are listed under the tables
CHECKED_LEARNERS = ("BC (3x512)", "HDC-IL", NEAREST_RETURN, NEAREST_AND_CIRCULAR, "MLP on the true state", CLOSEST_RETURN)
CHECKED_PREDICTORS = (*CHECKED_LEARNERS, "noise-free expert, delayed (ceiling)")
CHECKED_POLICIES = (*CHECKED_LEARNERS, "noise-free expert")


# --- the true state the expert acts from ---------------------------------------------------------------


def true_state(env: gym.Env, motion: bool = True) -> np.ndarray:
    """
    The state the task's expert reads, as features in the world frame (m, m/s): the robot's position
    (from the arena centre) and velocity, then per obstacle (AVO) or person (TRA, the closest one first,
    then all in the env's order) the position relative to the robot, the velocity and the centre distance.

    :param motion: with the velocities (False: a snapshot of positions and distances only)
    """
    world = env.unwrapped
    robot = world.robot
    features = [robot.position - (world.width / 2, world.height / 2), robot.velocity]
    if isinstance(world, LidarAvoidEnv):
        movers = list(world.obstacles)
    elif isinstance(world, LidarTrackEnv):
        movers = [world.people[world._closest(robot.position)[1]], *world.people]
    else:
        raise ValueError(f"No true-state features for {type(world).__name__}; this script covers AVO and TRA")
    for body in movers:
        offset = np.array(body.position) - robot.position
        features += [offset, np.array(body.velocity), [float(np.hypot(*offset))]]
    if not motion:
        features = [f for i, f in enumerate(features) if i != 1 and (i < 2 or (i - 2) % 3 != 1)]
    return np.concatenate(features).astype(np.float32)


def record_with_state(
    task: str,
    n_episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    expert_kwargs: dict[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """
    Roll the task's expert out exactly as :func:`sb3_hdc.envs.demonstrations.record` does (episode ``i`` from
    seed ``seed + i``, same observations and actions), reading also the true state and the noise-free
    decisions on every state.

    :return: ``observations``, ``actions``, ``episode_starts``, ``states`` (the true state now and one step
        back, concatenated), ``snapshots`` (positions and distances now, no velocity), ``clean_now`` (the
        noise-free decision on the current state), ``clean_delayed`` (the noise-free decision the expert
        executes now: ``reaction_delay`` steps back, 'stop' before the episode start), ``lengths`` (per episode)
    """
    env = gym.make(task, **(env_kwargs or {}))
    out: dict[str, list] = {
        k: [] for k in ("observations", "actions", "episode_starts", "states", "snapshots", "now", "delayed")
    }
    lengths = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        expert = build_expert(env, seed + episode, expert_kwargs or {})
        decisions: list[int] = []
        previous = state = true_state(env)
        while True:
            decisions.append(expert.decide())  # no random draw: the expert's own draws are unchanged
            delay = expert.reaction_delay
            out["delayed"].append(decisions[-1 - delay] if len(decisions) > delay else STOP)
            out["now"].append(decisions[-1])
            action = expert.act()
            out["observations"].append(obs)
            out["actions"].append(action)
            out["episode_starts"].append(len(decisions) == 1)
            out["states"].append(np.concatenate([state, previous]))
            out["snapshots"].append(true_state(env, motion=False))
            obs, _, terminated, truncated, _ = env.step(action)
            previous, state = state, true_state(env)
            if terminated or truncated:
                lengths.append(len(decisions))
                break
    env.close()
    return {
        "observations": np.asarray(out["observations"], dtype=np.float32),
        "actions": np.asarray(out["actions"], dtype=np.int64),
        "episode_starts": np.asarray(out["episode_starts"], dtype=bool),
        "states": np.asarray(out["states"], dtype=np.float32),
        "snapshots": np.asarray(out["snapshots"], dtype=np.float32),
        "clean_now": np.asarray(out["now"], dtype=np.int64),
        "clean_delayed": np.asarray(out["delayed"], dtype=np.int64),
        "lengths": np.asarray(lengths, dtype=np.int64),
    }


def label_statistics(data: dict[str, np.ndarray], expert_kwargs: dict[str, Any]) -> dict[str, float]:
    """
    What makes the labels hard to predict: the 'stop' share, the label noise (labels that differ from the
    noise-free decision executed), measured and from the expert's parameters, and the delay's share.
    """
    defaults = inspect.signature(Expert.__init__).parameters
    noise = expert_kwargs.get("noise", defaults["noise"].default)
    hesitation = expert_kwargs.get("hesitation", defaults["hesitation"].default)
    decided_move = float(np.mean(data["clean_delayed"] != STOP))
    return {
        "stop_share": float(np.mean(data["actions"] == STOP)),
        "label_noise": float(np.mean(data["actions"] != data["clean_delayed"])),
        # a decided move is turned by the noise, or else stopped by a hesitation; a decided stop stays a stop
        "label_noise_from_parameters": decided_move * (noise + (1 - noise) * hesitation),
        "delay_changes_decision": float(np.mean(data["clean_delayed"] != data["clean_now"])),
        "label_differs_from_current_state_decision": float(np.mean(data["actions"] != data["clean_now"])),
    }


# --- proposed experts: a decision the observation shows -------------------------------------------------


class StopScoringAvoidExpert(AvoidExpert):
    """
    AVO's expert as it was before it always moved inside ``trigger``: it also scores 'stop' there, and
    since its scores are capped, 'stop', the first action, wins every tie: it stops whenever the
    obstacle's predicted course passes by, which only the obstacle's velocity tells.
    """

    first_scored = STOP


class ReactiveTrackExpert(TrackExpert):
    """
    TRA's expert, but outside the comfort band it always moves (the best of the 8 moves), aiming at where
    the person is rather than where the person will be in ``horizon`` s: one scan shows both.
    """

    def decide(self) -> int:
        env = self.env
        distance, index = env._closest(env.robot.position)
        if abs(distance - self.desired) < self.comfort:
            return STOP
        person = np.array(env.people[index].position)

        def score(point: np.ndarray, action: int) -> float:
            gap = np.hypot(*(point - person)) - 0.2
            return -abs(gap - self.desired) + min(self._wall_margin(point) - 0.35, 0.0) * 4

        return self._best_move(score, range(1, N_ACTIONS))


#: the experts of the ``reactive experts`` variant, by task env class (AVO's own expert is reactive)
REACTIVE_EXPERTS: dict[type, type[Expert]] = {LidarAvoidEnv: AvoidExpert, LidarTrackEnv: ReactiveTrackExpert}


def build_expert(env: gym.Env, seed: int, expert_kwargs: dict[str, Any]) -> Expert:
    """
    The task's expert (:func:`sb3_hdc.envs.experts.make_expert`), a reactive one where ``expert_kwargs`` says
    ``reactive``, or AVO's former expert where it says ``stop_scoring``.
    """
    kwargs = dict(expert_kwargs)
    if kwargs.pop("stop_scoring", False):
        if not isinstance(env.unwrapped, LidarAvoidEnv):
            raise ValueError("The 'AVO stop-scoring expert' variant is for LidarAvoid-v0 only")
        return StopScoringAvoidExpert(env, seed=seed, **kwargs)
    if kwargs.pop("reactive", False):
        return REACTIVE_EXPERTS[type(env.unwrapped)](env, seed=seed, **kwargs)
    return make_expert(env, seed=seed, **kwargs)


# --- learners besides HDC-IL and BC --------------------------------------------------------------------


class KNNPolicy(protocol.ReferencePolicy):
    """
    k-nearest-neighbour vote on the flattened observation (ranges over the LiDAR's range; ties to the
    lowest action), ``k`` chosen among :data:`KNN_CHOICES` on validation episodes split from the training ones.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete, data: Demonstrations, seed: int) -> None:
        super().__init__(observation_space, action_space)
        self.scale = 1.0 / float(np.max(observation_space.high))
        train, val = split_episodes(data, 0.1, np.random.default_rng(seed))
        self.n = int(action_space.n)
        self._fit(data.observations[train], data.actions[train])
        scores = {k: accuracy(data.actions[val], self._vote(self._flat(data.observations[val]), k)) for k in KNN_CHOICES}
        self.k = max(KNN_CHOICES, key=lambda k: (scores[k], -k))
        self.validation_accuracy = scores
        self._fit(data.observations, data.actions)  # then all training episodes

    def _flat(self, observations: np.ndarray) -> th.Tensor:
        return th.as_tensor(observations.reshape(len(observations), -1) * self.scale)

    def _fit(self, observations: np.ndarray, labels: np.ndarray) -> None:
        self.points, self.labels = self._flat(observations), th.as_tensor(labels)
        self.squared_norms = (self.points**2).sum(dim=1)

    def _vote(self, queries: th.Tensor, k: int) -> np.ndarray:
        votes = []
        for chunk in th.split(queries, 512):
            # squared distances up to the query's own norm, which ranks nothing
            distances = self.squared_norms[None] - 2 * chunk @ self.points.T
            nearest = distances.topk(k, largest=False).indices
            counts = th.zeros(len(chunk), self.n).scatter_add_(1, self.labels[nearest], th.ones(nearest.shape))
            votes.append(counts.argmax(dim=1).numpy())
        return np.concatenate(votes)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> Any:
        batch = self._batch_size(observation)
        observations = np.asarray(observation, dtype=np.float32).reshape(-1, *self.observation_space.shape)
        actions = self._vote(self._flat(observations), self.k)
        return (actions if batch is not None else actions[0]), None


def closest_return(observations: np.ndarray, scans: int = 2) -> np.ndarray:
    """
    Hand features of LiDAR observations ``(..., L, F)``: for each of the newest ``scans`` scans, the range
    of its closest return (m) and that beam's bearing (cos, sin; beam 0 ahead,
    counter-clockwise). Where the nearest thing is, and how it moved since the scan before: what TRA's
    expert reads from the true state, as far as the scan shows it, without the rest of the scene.

    :return: ``(N, 3 * min(scans, L))`` float32 features: the ranges, then the cosines, then the sines
    """
    frames = np.asarray(observations, dtype=np.float32)
    frames = frames.reshape(-1, *frames.shape[-2:])[:, :scans]
    nearest = frames.argmin(axis=-1)
    bearings = 2 * np.pi * nearest / frames.shape[-1]
    ranges = np.take_along_axis(frames, nearest[..., None], axis=-1)[..., 0]
    return np.concatenate([ranges, np.cos(bearings), np.sin(bearings)], axis=1).astype(np.float32)


class FeatureMLP:
    """
    An MLP (:data:`STATE_MLP`, BC's trainer: Adam, early stopping on validation episodes) on standardized
    feature vectors, predicting the task's ``N_ACTIONS`` actions: the stronger learners' shared core.
    """

    def __init__(self, features: np.ndarray, actions: np.ndarray, episode_starts: np.ndarray, seed: int) -> None:
        self.mean, self.std = features.mean(axis=0), features.std(axis=0) + 1e-6
        space = spaces.Box(-np.inf, np.inf, features.shape[1:], np.float32)
        self.model = BehaviorCloning(
            observation_space=space,
            action_space=spaces.Discrete(N_ACTIONS),
            net_arch=STATE_MLP,
            negative_action=STOP,
            seed=seed,
        )
        self.model.learn({"observations": self._standard(features), "actions": actions, "episode_starts": episode_starts})

    def _standard(self, features: np.ndarray) -> np.ndarray:
        return ((features - self.mean) / self.std).astype(np.float32)

    def predict_features(self, features: np.ndarray) -> np.ndarray:
        """Actions ``(N,)`` for features ``(N, d)``."""
        return np.asarray(self.model.predict(self._standard(features))[0]).reshape(-1)


class ClosestReturnPolicy(protocol.ReferencePolicy):
    """
    A :class:`FeatureMLP` on the observation's :func:`closest_return` features: a learner on the same scans
    as BC and HDC-IL that is told what to look at. Where it predicts the labels and they do not, the scans
    hold what the labels need and the learners' whole-scan input hides it.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete, data: Demonstrations, seed: int) -> None:
        super().__init__(observation_space, action_space)
        self.mlp = FeatureMLP(closest_return(data.observations), data.actions, data.episode_starts, seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> Any:
        batch = self._batch_size(observation)
        actions = self.mlp.predict_features(closest_return(observation))
        return (actions if batch is not None else actions[0]), None


class StateLearner(FeatureMLP):
    """
    A :class:`FeatureMLP` on true states: ``key="states"`` (now and one step back, with velocities) or
    ``"snapshots"`` (positions now).
    """

    def __init__(self, data: dict[str, np.ndarray], seed: int, key: str = "states") -> None:
        self.key = key
        super().__init__(data[key], data["actions"], data["episode_starts"], seed)


def closed_loop_scores(
    task: str, n_episodes: int, seed: int, actor: Callable[[gym.Env, int], Callable[[Any], int]], env_kwargs=None
) -> float:
    """
    Mean score (steps survived) of a policy that may read the env's state, over the episodes that
    :func:`sb3_hdc.evaluation.run_episodes` plays with the same seed (episode ``i`` from ``seed + i``).

    :param actor: ``actor(env, episode_seed)`` at each episode start gives ``act(observation) -> action``
    """
    env = gym.make(task, **(env_kwargs or {}))
    lengths = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        act, length, done = actor(env, seed + episode), 0, False
        while not done:
            obs, _, terminated, truncated, _ = env.step(int(act(obs)))
            length, done = length + 1, terminated or truncated
        lengths.append(length)
    env.close()
    scores = protocol.task_facts(task).episode_scores({"lengths": np.asarray(lengths), "returns": np.zeros(len(lengths))})
    return float(np.mean(scores))


def expert_actor(expert_kwargs: dict[str, Any]) -> Callable[[gym.Env, int], Callable[[Any], int]]:
    def actor(env: gym.Env, episode_seed: int) -> Callable[[Any], int]:
        expert = build_expert(env, episode_seed, expert_kwargs)
        return lambda obs: expert.act()

    return actor


def state_actor(learner: StateLearner) -> Callable[[gym.Env, int], Callable[[Any], int]]:
    def actor(env: gym.Env, episode_seed: int) -> Callable[[Any], int]:
        memory = {"previous": true_state(env)}

        def act(obs: Any) -> int:
            if learner.key == "snapshots":
                return int(learner.predict_features(true_state(env, motion=False)[None])[0])
            state = true_state(env)
            action = int(learner.predict_features(np.concatenate([state, memory["previous"]])[None])[0])
            memory["previous"] = state
            return action

        return act

    return actor


# --- one task and seed -----------------------------------------------------------------------------------


def run_task_seed(
    task: str,
    seed: int,
    variant: str,
    episodes: int,
    test_episodes: int,
    epochs: int,
    closed_loop: int,
) -> dict[str, Any]:
    """Label statistics, label predictors and closed-loop scores of one task, seed and variant."""
    env_kwargs, expert_kwargs, factor = VARIANTS[variant]
    seeds = seeds_for(seed)
    start = time.perf_counter()
    train = record_with_state(task, episodes * factor, seeds["train"], env_kwargs, expert_kwargs)
    test = record_with_state(task, test_episodes, seeds["test"], env_kwargs, expert_kwargs)
    env = gym.make(task, **env_kwargs)
    negative = protocol.task_facts(task).stop_action
    labels = test["actions"]
    demos = {k: train[k] for k in ("observations", "actions", "episode_starts")}
    test_demos = {k: test[k] for k in ("observations", "actions", "episode_starts")}
    cl_kwargs = dict(closed_loop_episodes=closed_loop, closed_loop_seed=seeds["closed_loop"], env_kwargs=env_kwargs or None)

    def scored(predicted: np.ndarray) -> dict[str, float]:
        return {"accuracy": accuracy(labels, predicted), "negative_aware_accuracy": negative_aware_accuracy(labels, predicted)}

    rows: dict[str, dict[str, float]] = {}
    majority = majority_action(train["actions"])
    rows["majority class"] = scored(np.full_like(labels, majority))
    rows["noise-free expert, current state"] = scored(test["clean_now"])
    rows["noise-free expert, delayed (ceiling)"] = scored(test["clean_delayed"])

    for name, key in (("MLP on the true state", "states"), ("MLP on a true-state snapshot", "snapshots")):
        state_learner = StateLearner(train, seed, key)
        rows[name] = {
            **scored(state_learner.predict_features(test[key])),
            "closed_loop_score": closed_loop_scores(
                task, closed_loop, seeds["closed_loop"], state_actor(state_learner), env_kwargs
            ),
        }
    knn = KNNPolicy(env.observation_space, env.action_space, Demonstrations(*demos.values()), seed)
    rows["kNN on the observation"] = {**scores_on_test_episodes(knn, test_demos, task, negative, **cl_kwargs), "k": knn.k}
    closest = ClosestReturnPolicy(env.observation_space, env.action_space, Demonstrations(*demos.values()), seed)
    rows[CLOSEST_RETURN] = scores_on_test_episodes(closest, test_demos, task, negative, **cl_kwargs)
    bc = BehaviorCloning(env, seed=seed, negative_action=negative).learn(demos)
    rows["BC (3x512)"] = scores_on_test_episodes(bc, test_demos, task, negative, **cl_kwargs)
    hdc = HDCImitation(env, seed=seed, negative_action=negative).learn(demos, epochs=epochs)
    rows["HDC-IL"] = scores_on_test_episodes(hdc, test_demos, task, negative, **cl_kwargs)
    for name, policy_kwargs in ((NEAREST_RETURN, NEAREST_RETURN_POLICY), (NEAREST_AND_CIRCULAR, NEAREST_AND_CIRCULAR_POLICY)):
        hdc = HDCImitation(env, seed=seed, negative_action=negative, policy_kwargs=policy_kwargs)
        rows[name] = scores_on_test_episodes(hdc.learn(demos, epochs=epochs), test_demos, task, negative, **cl_kwargs)
    references = protocol.reference_policies(task, seed, majority)
    for name in ("always stop", "random"):
        rows[name] = scores_on_test_episodes(references[name], test_demos, task, negative, **cl_kwargs)
    for name, kwargs in (("expert (as demonstrating)", expert_kwargs), ("noise-free expert", expert_kwargs | NOISE_FREE)):
        rows[name] = {
            "closed_loop_score": closed_loop_scores(task, closed_loop, seeds["closed_loop"], expert_actor(kwargs), env_kwargs)
        }
    statistics = label_statistics(train, expert_kwargs)
    statistics["test_stop_share"] = float(np.mean(labels == STOP))
    result = {"labels": statistics, "rows": rows, "train_samples": len(train["actions"]), "test_samples": len(labels)}
    accuracies = ", ".join(f"{name} {rows[name]['accuracy']:.3f}" for name in LABEL_PREDICTORS)
    closed = ", ".join(f"{name} {rows[name]['closed_loop_score']:.0f}" for name in CLOSED_LOOP)
    print(
        f"{variant}, {task}, seed {seed} ({time.perf_counter() - start:.0f} s): stop share {statistics['stop_share']:.3f}, "
        f"label noise {statistics['label_noise']:.3f}; accuracy: {accuracies}; closed loop: {closed}",
        flush=True,
    )
    return result


# --- all tasks, seeds and variants; tables ------------------------------------------------------------------


def _job(job: tuple) -> dict[str, Any]:
    th.set_num_threads(1)  # every learner on one thread, in whichever process
    return run_task_seed(*job)


def run(
    tasks: list[str] | dict[str, list[str]],
    seeds: list[int],
    variants: list[str] | None = None,
    epochs: int = 20,
    closed_loop: int = 10,
    episodes: dict[str, int] | None = None,
    test_episodes: dict[str, int] | None = None,
    workers: int = 1,
) -> dict[str, Any]:
    """
    Every variant, task and seed: one job per variant, task and seed, ``workers`` processes of one torch
    thread at a time (a seed's results do not depend on the process it ran in).

    :param tasks: the tasks of every variant, or a dict variant -> its tasks (then ``variants`` is left None)
    :param seeds: the runs' seeds (each gives disjoint training, test and closed-loop seeds: :func:`seeds_for`)
    :param episodes: training episodes per task before a variant's factor (default the imitation benchmark's)
    :param test_episodes: test episodes per task (default the imitation benchmark's)
    :param workers: processes at a time (1: all in this process)
    :return: ``runs`` (variant -> task -> per-seed results), ``tables`` (text) and ``checks`` (lines), ``protocol``
    """
    if isinstance(tasks, dict):
        if variants is not None:
            raise ValueError("give the variants either as the keys of tasks or as variants, not both")
        variant_tasks = tasks
    else:
        variant_tasks = dict.fromkeys(variants or [], list(tasks))
    variants = list(variant_tasks)
    every_task = sorted({t for ts in variant_tasks.values() for t in ts})
    episodes = {t: TASKS[t] for t in every_task} | (episodes or {})
    test_episodes = {t: TEST_EPISODES[t] for t in every_task} | (test_episodes or {})
    jobs = [
        (task, seed, variant, episodes[task], test_episodes[task], epochs, closed_loop)
        for variant, ts in variant_tasks.items()
        for task in ts
        for seed in seeds
    ]
    results = map_jobs(_job, jobs, workers)
    runs: dict[str, dict[str, list]] = {}
    for (task, _, variant, *_), result in zip(jobs, results):
        runs.setdefault(variant, {}).setdefault(task, []).append(result)
    tables, checks = summarize(runs)
    protocol_facts = {
        "seeds": list(seeds),
        "episodes": episodes,
        "test_episodes": test_episodes,
        "closed_loop_episodes": closed_loop,
        "epochs": epochs,
        "variants": {
            v: {"env_kwargs": VARIANTS[v][0], "expert_kwargs": VARIANTS[v][1], "episode_factor": VARIANTS[v][2]}
            for v in variants
        },
    }
    return {"runs": runs, "tables": tables, "checks": checks, "protocol": protocol_facts}


def _interval(values: list[float], digits: int = 1) -> str:
    return protocol.format_interval(values, digits)


def _target(values: list[float], threshold: float) -> str:
    """:func:`sb3_hdc.evaluation.target_verdict` of the per-seed values."""
    return protocol.target_verdict(values, threshold)


def summarize(runs: dict[str, dict[str, list[dict]]]) -> tuple[str, list[str]]:
    """The three tables (labels, label predictors, closed loop) per variant, and the target lines."""
    lines, checks = [], []
    for variant, tasks in runs.items():
        lines.append(f"### {variant}\n")
        lines.append(
            "| task | stop share (train) | label noise measured | from the parameters | delay changes the decision "
            "| label differs from the current-state decision |"
        )
        lines.append("|---|---|---|---|---|---|")
        for task, results in tasks.items():
            stats = [r["labels"] for r in results]
            cells = [
                _interval([100 * s[key] for s in stats])
                for key in (
                    "stop_share",
                    "label_noise",
                    "label_noise_from_parameters",
                    "delay_changes_decision",
                    "label_differs_from_current_state_decision",
                )
            ]
            lines.append(f"| {task} | " + " | ".join(cells) + " |")
        lines.append("\nLabel predictors on the test episodes (% of labels; target: plain accuracy >= majority class + 5):\n")
        lines.append("| task | predictor | plain accuracy | negative-aware accuracy | plain - majority (points) | target |")
        lines.append("|---|---|---|---|---|---|")
        for task, results in tasks.items():
            majority = [100 * r["rows"]["majority class"]["accuracy"] for r in results]
            for name in [n for n in LABEL_PREDICTORS if n in results[0]["rows"]]:  # runs of older code lack some
                plain = [100 * r["rows"][name]["accuracy"] for r in results]
                aware = [100 * r["rows"][name]["negative_aware_accuracy"] for r in results]
                gap = list(np.subtract(plain, majority))
                target = "-" if name == "majority class" else _target(gap, TARGET_POINTS)
                lines.append(f"| {task} | {name} | {_interval(plain)} | {_interval(aware)} | {_interval(gap)} | {target} |")
                if name in CHECKED_PREDICTORS:
                    checks.append(
                        f"{variant}, {task}: {name} plain accuracy - majority = {_interval(gap)} points "
                        f"(target >= +5: {target})"
                    )
        lines.append("\nClosed loop (steps survived; target: >= 1.3x always stop, per seed):\n")
        lines.append("| task | policy | score | / always stop | target | vs always stop |")
        lines.append("|---|---|---|---|---|---|")
        for task, results in tasks.items():
            stop = [r["rows"]["always stop"]["closed_loop_score"] for r in results]
            for name in [n for n in CLOSED_LOOP if n in results[0]["rows"]]:
                scores = [r["rows"][name]["closed_loop_score"] for r in results]
                ratio = list(np.divide(scores, stop))
                target = "-" if name == "always stop" else _target(ratio, TARGET_RATIO)
                verdict = "-" if name == "always stop" else protocol.verdict(scores, stop)
                lines.append(f"| {task} | {name} | {_interval(scores)} | {_interval(ratio, 2)} | {target} | {verdict} |")
                if name in CHECKED_POLICIES:
                    checks.append(
                        f"{variant}, {task}: {name} closed loop / always stop = {_interval(ratio, 2)} "
                        f"(target >= 1.3: {target})"
                    )
        lines.append("")
    return "\n".join(lines), checks


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=3, help="runs, with tuning seeds 0, 1, ...")
    parser.add_argument("--tasks", default=",".join(DEFAULT_TASKS))
    parser.add_argument("--variants", default="as demonstrated", help=f"comma-separated, of: {', '.join(VARIANTS)}")
    parser.add_argument("--epochs", type=int, default=20, help="HDC-IL epochs (the imitation benchmark's)")
    parser.add_argument("--closed-loop", type=int, default=10, help="closed-loop episodes per seed")
    parser.add_argument("--workers", type=int, default=1, help="processes at a time, one torch thread each")
    parser.add_argument("--episodes", type=int, default=None, help="training episodes per task (default the benchmark's)")
    parser.add_argument("--test-episodes", type=int, default=None, help="test episodes per task (default the benchmark's)")
    parser.add_argument(
        "--out", type=Path, default=None, help="JSON path (default benchmarks/results/expert_predictability.json)"
    )
    args = parser.parse_args(argv)

    tasks, variants = args.tasks.split(","), args.variants.split(",")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; accepted: {', '.join(VARIANTS)}")
    result = run(
        tasks,
        run_seeds(args.seeds),
        variants,
        args.epochs,
        args.closed_loop,
        None if args.episodes is None else {t: args.episodes for t in tasks},
        None if args.test_episodes is None else {t: args.test_episodes for t in tasks},
        workers=args.workers,
    )
    print("\n" + result["tables"] + "\n" + "\n".join(f"- {c}" for c in result["checks"]))
    if args.out is None:
        path = save_result("expert_predictability", result)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2))
        path = args.out
    print(f"written to {path}")


if __name__ == "__main__":
    main()
