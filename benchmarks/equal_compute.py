"""
HDCQ against SB3 DQN at equal compute: the policy each learner has after the same process CPU-seconds of
``learn()``, both on one thread (torch's intra-op threads set to 1; HDCQ's default ``n_threads=1``), env steps
included. That is the comparison a user with one small computer makes, beside the report's equal-steps one.

Each learner trains with its zoo entry (DQN's: the paper's 3x512 MLP on the LiDAR tasks, rl-zoo's on classic
control) until its CPU budget is spent (:class:`CPUBudget` stops ``learn`` at the first step past it), its
``learn()`` total the steps it reached in the same budget on tuning seed 0 (:func:`steps_within`, so that its
epsilon and learning-rate schedules run their course within the budget), then plays
``--eval-episodes`` deterministic episodes, the same ones for both and for the do-nothing and random policies
(:func:`sb3_hdc.experiment.episode_scores`, episode ``i`` from ``seed + EVAL_SEED_OFFSET + i``). Per task: the final
score of each over seeds with its 95% Student-t interval, ``verdict`` HDCQ vs DQN, and ``learned_verdict`` of each
against the reference policies. Runs go one after another in this process, or ``--workers`` at a time in processes
of their own: CPU time is each process's own, so it is the learner's alone either way.
Tuning seeds only (0, 1, ...): the sealed ones are the final report's.

    python -m benchmarks.equal_compute [--cpu-seconds 120] [--seeds 3] [--workers 1] [--tasks LidarAvoid-v0 CartPole-v1 ...]
"""

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from benchmarks.common import save_result
from benchmarks.seeds import check_tuning_seeds, run_seeds
from sb3_hdc import evaluation
from sb3_hdc.configs import make_model
from sb3_hdc.experiment import EVAL_SEED_OFFSET, episode_scores

TASKS = ("LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0", "CartPole-v1", "Acrobot-v1")
LEARNERS = ("HDCQ", "DQN")
MAX_STEPS = 10_000_000  # the calibration runs' learn() total: the CPU budget ends every run long before
CALIBRATION_SEED = 0  # a tuning seed: each learner's steps within the budget are measured on it (steps_within)


class CPUBudget(BaseCallback):
    """
    Stops ``learn`` at the first env step after ``seconds`` of this process's CPU time since training began. The
    check runs at env steps, so a round of gradient steps under way when the budget passes finishes first: the
    overshoot is at most one ``train()`` round (recorded as each run's ``cpu_s``).
    """

    def __init__(self, seconds: float):
        super().__init__()
        self.seconds = seconds
        self.start = 0.0

    def _on_training_start(self) -> None:
        self.start = time.process_time()

    def _on_step(self) -> bool:
        return time.process_time() - self.start < self.seconds


def train_for(
    variant: str, env_id: str, seed: int, cpu_seconds: float, total_timesteps: int = MAX_STEPS
) -> tuple[Any, dict[str, float]]:
    """
    A learner of ``variant`` trained for ``cpu_seconds`` of CPU time (the model is built before the clock starts), its
    ``learn()`` given ``total_timesteps``: SB3 runs epsilon's decay and any ``lin_`` learning rate over that total, so
    it should be what the run reaches within its budget (:func:`steps_within`), not the default :data:`MAX_STEPS`.
    """
    model = make_model(variant, env_id, seed=seed)
    budget = CPUBudget(cpu_seconds)
    wall = time.perf_counter()
    model.learn(total_timesteps, callback=budget)
    spent = {"cpu_s": time.process_time() - budget.start, "wall_s": time.perf_counter() - wall}
    return model, {**spent, "steps": int(model.num_timesteps), "updates": int(getattr(model, "_n_updates", 0))}


def steps_within(variant: str, env_id: str, cpu_seconds: float) -> int:
    """
    The env steps a learner reaches in ``cpu_seconds`` on tuning seed :data:`CALIBRATION_SEED`, its ``learn()``
    given :data:`MAX_STEPS`: the total each scored run of it is given, so that its schedules run their course within
    the budget. The speed is measured, nothing is chosen by a score: acting greedily costs a learner more per step
    than the random actions of this run, so a scored run ends its budget a little short of this total, near the end
    of its schedules, rather than past it.
    """
    return train_for(variant, env_id, check_tuning_seeds([CALIBRATION_SEED])[0], cpu_seconds)[1]["steps"]


def equal_compute_job(job: dict[str, Any]) -> dict[str, Any]:
    """
    One job of :func:`measure`, for ``sb3_hdc.experiment.run_jobs``' worker processes: a learner (``job["variant"]``
    in :data:`LEARNERS`) trained for ``job["cpu_seconds"]`` on one thread, then scored; or, for ``variant
    "references"``, the task's reference policies on the same evaluation episodes.
    """
    env_id, seed, episodes = job["env_id"], job["seed"], job["eval_episodes"]
    eval_seed = seed + EVAL_SEED_OFFSET
    if job["variant"] == "references":
        policies = evaluation.reference_policies(env_id, seed=seed)
        scores = {
            name: float(np.mean(episode_scores(policy, env_id, episodes, eval_seed))) for name, policy in policies.items()
        }
        return {**job, "scores": scores}
    th.set_num_threads(1)
    if job.get("calibrate"):
        return {**job, "steps_within": steps_within(job["variant"], env_id, job["cpu_seconds"])}
    model, spent = train_for(job["variant"], env_id, seed, job["cpu_seconds"], job["total_timesteps"])
    return {**job, "score": float(np.mean(episode_scores(model, env_id, episodes, eval_seed))), **spent}


def measure(
    tasks: tuple[str, ...] = TASKS,
    n_seeds: int = 3,
    cpu_seconds: float = 120.0,
    eval_episodes: int = 10,
    seed_offset: int = 0,
    workers: int = 1,
    cache: Path | None = None,
) -> dict[str, Any]:
    """
    Every learner of :data:`LEARNERS` on every task for ``n_seeds`` seeds (:func:`benchmarks.seeds.run_seeds`: tuning
    seeds here, the sealed ones inside the final report), ``workers`` runs at a time, each in a process of one thread
    (CPU time is a process's own, so runs side by side still get equal compute), and a run ``cache`` as the report's
    parts keep (:func:`benchmarks.report.common.run_pool`).
    """
    from benchmarks.report.common import run_pool

    if not (np.isfinite(cpu_seconds) and cpu_seconds > 0):
        raise ValueError(f"cpu_seconds must be a finite number > 0, got {cpu_seconds!r}")
    seeds = run_seeds(n_seeds, seed_offset)
    shared = dict(cpu_seconds=cpu_seconds, eval_episodes=eval_episodes)
    calibration = [
        dict(variant=variant, env_id=env_id, seed=CALIBRATION_SEED, calibrate=True, **shared)
        for env_id in tasks
        for variant in LEARNERS
    ]
    totals = {
        (run["env_id"], run["variant"]): run["steps_within"]
        for run in run_pool(calibration, workers, cache, work=equal_compute_job)
    }
    jobs = [
        dict(variant=variant, env_id=env_id, seed=seed, **shared)
        | ({"total_timesteps": totals[env_id, variant]} if variant in LEARNERS else {})
        for env_id in tasks
        for variant in (*LEARNERS, "references")
        for seed in seeds
    ]
    done = run_pool(jobs, workers, cache, work=equal_compute_job)
    result: dict[str, Any] = {"cpu_seconds": cpu_seconds, "seeds": seeds, "eval_episodes": eval_episodes, "tasks": {}}
    for env_id in tasks:
        mine = [run for run in done if run["env_id"] == env_id]
        runs = {
            name: [
                {k: run[k] for k in ("seed", "score", "cpu_s", "wall_s", "steps", "updates", "total_timesteps")}
                for run in mine
                if run["variant"] == name
            ]
            for name in LEARNERS
        }
        references: dict[str, list[float]] = {}
        for run in [run for run in mine if run["variant"] == "references"]:
            for name, score in run["scores"].items():
                references.setdefault(name, []).append(score)
        result["tasks"][env_id] = {"runs": runs, "references": references}
    return result


def schedules_stretched(result: dict[str, Any]) -> bool:
    """
    Whether the runs gave ``learn()`` the :data:`MAX_STEPS` total, as this script's runs did before :func:`steps_within`
    (their results record no ``total_timesteps``): SB3 runs epsilon's decay (and any ``lin_`` learning rate) over
    ``learn()``'s total, so a run stopped by its CPU budget after some ten thousand of ten million steps still acted at
    epsilon near its start. The report's section says so of such results.
    """
    runs = [run for task in result["tasks"].values() for variant in task["runs"].values() for run in variant]
    return not any("total_timesteps" in run for run in runs)


def checks(result: dict[str, Any]) -> list[str]:
    """Per task: HDCQ vs DQN on the final score at equal CPU time, and whether each learned (against doing nothing)."""
    lines = []
    stretched = "; both still exploring: schedules over 10M steps" if schedules_stretched(result) else ""
    for env_id, task in result["tasks"].items():
        scores = {name: [run["score"] for run in runs] for name, runs in task["runs"].items()}
        steps = {name: np.mean([run["steps"] for run in runs]) for name, runs in task["runs"].items()}
        lines.append(
            f"{env_id}: HDCQ vs DQN after {result['cpu_seconds']:g} CPU-s each: "
            f"**{evaluation.verdict(scores['HDCQ'], scores['DQN'])}** ({evaluation.format_interval(scores['HDCQ'])} vs "
            f"{evaluation.format_interval(scores['DQN'])}; {steps['HDCQ']:,.0f} vs {steps['DQN']:,.0f} env steps{stretched})"
        )
        for name in LEARNERS:
            claim, said = evaluation.learned_verdict(scores[name], task["references"])
            against = "; ".join(f"{v} of {ref}" for ref, v in said.items())
            lines.append(f"{env_id}: {name} {claim} ({against})")
    return lines


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cpu-seconds", type=float, default=120.0, help="each learner's CPU budget per run")
    parser.add_argument("--seeds", type=int, default=3, help="runs per learner and task, tuning seeds 0, 1, ...")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--workers", type=int, default=1, help="runs at a time, each in a process of one thread")
    args = parser.parse_args(argv)
    try:
        result = measure(tuple(args.tasks), args.seeds, args.cpu_seconds, args.eval_episodes, workers=args.workers)
    except ValueError as error:
        parser.error(str(error))
    print(f"HDCQ vs DQN at {args.cpu_seconds:g} CPU-seconds of learn() each, one thread, seeds {result['seeds']}")
    print("\n".join(f"- {line}" for line in checks(result)))
    print(f"written to {save_result('equal_compute', result)}")
    return result


if __name__ == "__main__":
    main()
