"""
What NAV2 allows, by hand-written policies on the report's evaluation episodes: is drawn-map NAV2 out of
reach for a learner because of what its LiDAR observation holds, or because of the learning?

    python -m benchmarks.nav2_ceiling                       # both NAV2s, seeds 100-104, 10 episodes each
    python -m benchmarks.nav2_ceiling --tasks LidarNav2-v0 --seeds 1 --episodes 2

Policies, each scored on the task's own reward on the learners' evaluation episodes, the report's
reference rows' too (episode ``i`` of seed ``s`` from ``reset(seed=s + EVAL_SEED_OFFSET + i)``,
:mod:`sb3_hdc.experiment`):

- ``path expert``: :class:`sb3_hdc.envs.experts.Nav2Expert` without its human noise (no delay, hesitation or
  slips): it follows the env's shortest path, which it reads from the env, not from the scan. The ceiling.
- ``reactive, goal bearing known``: :class:`ReactiveNav`, which sees obstacles only through the newest
  scan, with one fact no observation holds: the bearing of the goal from where the robot is.
- ``reactive, scan only``: the same rule aiming at 45 degrees (up-right) throughout: the goal's
  direction from the start, which holds in every NAV2 map since the robot's heading stays 0. It uses
  nothing a learner does not see, so what it scores a learner can score.
- ``HDC-IL on the scan-only rule``: :class:`sb3_hdc.imitation.HDCImitation` with the imitation part's
  settings, trained on the scan-only rule's demonstrations (episodes apart from the evaluation ones;
  drawn maps only): whether an HDC policy on the learners' encoder can represent what the rule does.
- ``BC on the scan-only rule``: :class:`sb3_hdc.imitation.baselines.BehaviorCloning` (the paper's 3 x 512
  MLP, DQN's input scaling) on the same demonstrations: whether a network does better on them.
  For both, the share of the rule's actions they match on held-out rule episodes (``accuracy``, next
  to the majority action's share) tells a policy that cannot fit the rule from one that fits it
  but drifts off the rule's states when it drives; the share on their own training episodes
  (``train_accuracy``: the episodes each fitted, its validation split left out) and the same learners
  on more demonstrations (rows ``..., N episodes``, where ``il_episodes`` names several sizes) tell a
  rule the encoding cannot hold from one the data does not pin down.
- ``always stop``, ``random``: the report's reference rows.

A learner near always-stop where the scan-only rule scores well is held back by its learning (budget,
exploration, credit over hundreds of steps), not by its observation.
"""

import argparse
import math
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th

from benchmarks.seeds import run_seeds
from sb3_hdc import (
    evaluation,
)
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.experts import Nav2Expert
from sb3_hdc.envs.robot import LENGTH, STOP, WIDTH
from sb3_hdc.experiment import EVAL_SEED_OFFSET
from sb3_hdc.imitation import HDCImitation
from sb3_hdc.imitation.baselines import BehaviorCloning

TASKS = ("LidarNav2-v0", "LidarNav2Fixed-v0")
DEMO_SEED_BASE = 100_000  # the rule's demonstrations: far from the evaluation episodes' seeds (seed + 1000 on)
IMITATION = "HDC-IL on the scan-only rule"
BC_IMITATION = "BC on the scan-only rule"
TEST_SEED_SHIFT = 500  # the held-out rule episodes of a seed: DEMO_SEED_BASE + 1000 * seed + 500 on


class ReactiveNav:
    """
    Head for a bearing, sidestepping what the newest scan shows: of the 8 moves whose corridor (the
    robot's half-diagonal plus ``margin`` to each side) is free for at least ``clearance`` m, the one
    closest in angle to the bearing; stop when none is free.

    :param env: the NAV2 env (read only for the goal's bearing, and only when ``goal_known``)
    :param goal_known: aim at the goal from the robot's true position; otherwise at ``bearing``
    :param bearing: the fixed aim (rad, world frame) when the goal is not known
    :param clearance: free corridor length a move needs (m)
    :param margin: extra half-width of the corridor (m)
    """

    def __init__(
        self, env: gym.Env, goal_known: bool, bearing: float = math.pi / 4, clearance: float = 0.35, margin: float = 0.05
    ) -> None:
        self.env = env.unwrapped
        self.goal_known, self.bearing, self.clearance = goal_known, bearing, clearance
        self.half_width = math.hypot(LENGTH, WIDTH) / 2 + margin
        n_beams = self.env.observation_space.shape[-1]
        self.beam_angles = 2 * math.pi * np.arange(n_beams) / n_beams  # beam 0 ahead, counter-clockwise

    def free_distance(self, ranges: np.ndarray, move_angle: float) -> float:
        """How far a corridor along ``move_angle`` (robot frame) runs before a scan point falls inside it."""
        seen = np.isfinite(ranges)  # a dropped beam (inf) blocks nothing
        offset, ranges = self.beam_angles[seen] - move_angle, ranges[seen]
        along, across = ranges * np.cos(offset), np.abs(ranges * np.sin(offset))
        blocking = (along > 0) & (across < self.half_width)
        return float(along[blocking].min()) if blocking.any() else math.inf

    def aim(self) -> float:
        """The bearing to head for (rad, robot frame)."""
        if not self.goal_known:
            return self.bearing - self.env.robot.heading
        to_goal = self.env.goal - self.env.robot.position
        return math.atan2(to_goal[1], to_goal[0]) - self.env.robot.heading

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        ranges = np.asarray(observation, dtype=np.float64).reshape(-1, len(self.beam_angles))[0]
        aim, best, best_gap = self.aim(), STOP, math.inf
        for move in range(1, 9):
            angle = (move - 1) * math.pi / 4
            gap = abs(math.remainder(angle - aim, 2 * math.pi))
            if gap < best_gap and self.free_distance(ranges, angle) >= self.clearance:
                best, best_gap = move, gap
        return np.int64(best), None


class PathExpertPolicy:
    """:class:`sb3_hdc.envs.experts.Nav2Expert` without its human noise, as an SB3-style policy (true state, not the scan)."""

    def __init__(self, env: gym.Env) -> None:
        self.expert = Nav2Expert(env, reaction_delay=0, hesitation=0.0, noise=0.0)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        return np.int64(self.expert.decide()), None


def imitation_rows(sizes: tuple[int, ...]) -> dict[int, tuple[str, str]]:
    """The HDC-IL and BC row names for each demonstration size: the first size's rows are :data:`IMITATION` and
    :data:`BC_IMITATION`, each further size's carry it (``HDC-IL on the scan-only rule, 48 episodes``)."""
    return {
        n: (IMITATION, BC_IMITATION) if i == 0 else (f"{IMITATION}, {n} episodes", f"{BC_IMITATION}, {n} episodes")
        for i, n in enumerate(sizes)
    }


def rule_demonstrations(env_id: str, n_episodes: int, seed: int) -> dict[str, Any]:
    """The scan-only rule's demonstrations: ``n_episodes`` episodes, episode ``i`` from ``reset(seed=seed + i)``."""
    return demonstrations.record(env_id, n_episodes, seed, make_policy=lambda env: ReactiveNav(env, goal_known=False))


def policies_for(env: gym.Env, env_id: str, seed: int, learned: dict[str, Any] | None = None) -> dict[str, Any]:
    """The policies of the module docstring, on ``env``: the hand-written ones, ``learned``, the reference rows."""
    return {
        "path expert": PathExpertPolicy(env),
        "reactive, goal bearing known": ReactiveNav(env, goal_known=True),
        "reactive, scan only": ReactiveNav(env, goal_known=False),
        **(learned or {}),
        **evaluation.reference_policies(env_id, seed=seed),
    }


def measure(
    tasks: tuple[str, ...] = TASKS,
    seeds: int = 5,
    episodes: int = 10,
    imitate: tuple[str, ...] = ("LidarNav2-v0",),
    il_episodes: int | tuple[int, ...] = 12,
    il_epochs: int = 20,
    il_test_episodes: int = 4,
    bc_kwargs: dict[str, Any] | None = None,
) -> dict:
    """
    Per task and policy, per seed: mean return and goal-reached share over ``episodes`` evaluation
    episodes; for the imitators, also ``accuracy``: the share of the rule's actions they match on
    ``il_test_episodes`` held-out rule episodes (``result["imitation"]["majority"]``: the majority
    action's share there, per task and seed), and ``train_accuracy``, on their own training episodes.

    :param imitate: tasks where HDC-IL (``il_epochs`` epochs) and BC also learn from ``il_episodes``
        of the scan-only rule's episodes (seeds from ``DEMO_SEED_BASE + 1000 * seed``); several sizes
        give a pair of rows each (:func:`imitation_rows`; the smaller sets are the first episodes of the larger)
    :param bc_kwargs: further :class:`~sb3_hdc.BehaviorCloning` arguments (the smoke runs cap its epochs)
    """
    sizes = (il_episodes,) if isinstance(il_episodes, int) else tuple(il_episodes)
    if not sizes or len(set(sizes)) < len(sizes) or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in sizes):
        raise ValueError(f"il_episodes must be an integer >= 1 or a non-empty tuple of different ones, got {il_episodes!r}")
    result: dict = {"seeds": run_seeds(seeds), "episodes": episodes, "tasks": {}}
    result["imitation"] = {
        "tasks": list(imitate),
        "episodes": sizes[0],
        "sizes": list(sizes),
        "epochs": il_epochs,
        "test_episodes": il_test_episodes,
        "majority": {},
    }
    if imitate:
        th.set_num_threads(1)  # HDC-IL on one thread, as in the imitation part
    for env_id in tasks:
        per_policy: dict[str, dict[str, list[float]]] = {}
        for seed in result["seeds"]:
            env = gym.make(env_id)
            learned, accuracy, train_accuracy = {}, {}, {}
            if env_id in imitate:
                demo_seed = DEMO_SEED_BASE + 1000 * seed
                test = rule_demonstrations(env_id, il_test_episodes, demo_seed + TEST_SEED_SHIFT)
                negative = evaluation.task_facts(env_id).stop_action
                for n, (hdc_name, bc_name) in imitation_rows(sizes).items():
                    data = rule_demonstrations(env_id, n, demo_seed)
                    learned[hdc_name] = HDCImitation(env_id, seed=seed, negative_action=negative).learn(data, epochs=il_epochs)
                    bc = BehaviorCloning(env_id, seed=seed, negative_action=negative, **(bc_kwargs or {}))
                    learned[bc_name] = bc.learn(data)
                    for name in (hdc_name, bc_name):
                        model = learned[name]
                        held_out = model.predict(test["observations"], deterministic=True)[0] == test["actions"]
                        trained = np.setdiff1d(np.arange(len(data["actions"])), model.validation_indices)  # not validation
                        seen = data["actions"][trained]
                        fitted = model.predict(np.asarray(data["observations"])[trained], deterministic=True)[0] == seen
                        accuracy[name], train_accuracy[name] = float(held_out.mean()), float(fitted.mean())
                majority = np.bincount(test["actions"]).max() / len(test["actions"])
                result["imitation"]["majority"].setdefault(env_id, []).append(float(majority))
            for name, policy in policies_for(env, env_id, seed, learned).items():
                scores = evaluation.run_episodes(policy, env, episodes, seed + EVAL_SEED_OFFSET)
                row = per_policy.setdefault(name, {"returns": [], "successes": []})
                row["returns"].append(float(scores["returns"].mean()))
                row["successes"].append(float(scores["successes"].mean()))
                if name in accuracy:
                    row.setdefault("accuracy", []).append(accuracy[name])
                    row.setdefault("train_accuracy", []).append(train_accuracy[name])
            env.close()
        result["tasks"][env_id] = per_policy
    return result


def table(result: dict) -> list[str]:
    """Markdown: one table per task, mean over seeds [95% Student-t interval]."""
    lines = []
    for env_id, per_policy in result["tasks"].items():
        majority = result.get("imitation", {}).get("majority", {}).get(env_id)
        fitted = any("train_accuracy" in row for row in per_policy.values())  # parts made before it lack it
        header = (
            f" rule's held-out actions matched % (majority {100 * np.mean(majority):.0f}) |"
            + (" on its training episodes % |" if fitted else "")
            if majority
            else ""
        )
        blank = " |" * (header.count("|"))
        lines += [f"| {env_id} | return [95% CI] | goal reached % |{header}", "|---|---|---|" + "---|" * header.count("|")]
        for name, row in per_policy.items():
            success = 100 * float(np.mean(row["successes"]))
            trained = (f" {100 * np.mean(row['train_accuracy']):.0f} |" if "train_accuracy" in row else " |") if fitted else ""
            matched = f" {100 * np.mean(row['accuracy']):.0f} |{trained}" if "accuracy" in row else blank
            lines.append(f"| {name} | {evaluation.format_interval(row['returns'], 2)} | {success:.0f} |{matched}")
        lines.append("")
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--tasks", default=",".join(TASKS), help="comma-separated NAV2 env ids")
    parser.add_argument(
        "--seeds", type=int, default=5, help="runs, with tuning seeds 0, 1, ... (the sealed ones are the final report's)"
    )
    parser.add_argument("--episodes", type=int, default=10, help="episodes per seed")
    parser.add_argument(
        "--il-episodes", default="12", help="comma-separated: the rule's demonstration episodes the imitators learn from"
    )
    args = parser.parse_args(argv)
    tasks = tuple(task for task in args.tasks.split(",") if task)
    unknown = set(tasks) - set(TASKS)
    if unknown:
        parser.error(f"--tasks takes {', '.join(TASKS)}, got {sorted(unknown)}")
    start = time.perf_counter()
    try:
        sizes = tuple(int(n) for n in args.il_episodes.split(","))
    except ValueError:
        sizes = ()
    if not sizes or min(sizes) < 1 or len(set(sizes)) < len(sizes):
        parser.error(f"--il-episodes takes different comma-separated integers >= 1, got {args.il_episodes!r}")
    result = measure(tasks, args.seeds, args.episodes, il_episodes=sizes)
    print("\n".join(table(result)))
    print(f"({args.seeds} seeds x {args.episodes} episodes, {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
