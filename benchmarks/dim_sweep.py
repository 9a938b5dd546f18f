"""
How the hypervector dimension D and the pivot structure were chosen (issue "fast by default"): for each setting
``STRUCTURE-D`` (e.g. ``permuted-4096``), the one-thread decision time of the default actor
(``policy.streaming_actor()``), HDC-IL's test accuracy, negative-aware accuracy, closed-loop score and fit CPU time
on the LiDAR tasks (the imitation benchmark's demonstrations, 20 epochs), and with ``--rl`` HDCQ's final score and
training time at the report's short-budget steps (``report_budgets.BUDGETS["short"]``); on tuning seeds only (below 100:
seeds from 100 on are the report's, sealed). Values are means over seeds with the per-seed values beside them.

    python -m benchmarks.dim_sweep [--settings dense-10000,permuted-10000,permuted-4096,permuted-2048]
        [--seeds 0,1,2] [--tasks LidarAvoid-v0,...] [--rl] [--workers 2]

Writes benchmarks/results/dim_sweep.json.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads its BLAS: one-thread decisions

import argparse  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from benchmarks.common import map_jobs, save_result, time_per_call  # noqa: E402
from benchmarks.imitation_quality import LIDAR  # noqa: E402
from benchmarks.report import budgets as report_budgets  # noqa: E402
from benchmarks.seeds import FIRST_SEED, check_tuning_seeds  # noqa: E402

SETTINGS = ("dense-10000", "permuted-10000", "permuted-8192", "permuted-4096", "permuted-2048")


def policy_kwargs(setting: str, base: dict[str, Any] | None = None) -> dict[str, Any]:
    """``STRUCTURE-D`` as policy_kwargs merged into ``base`` (a config entry's)."""
    structure, dim = parse_setting(setting)
    kwargs = dict(base or {})
    kwargs["dim"] = dim
    kwargs["encoder_kwargs"] = {**kwargs.get("encoder_kwargs", {}), "pivot_structure": structure}
    return kwargs


def parse_setting(setting: str) -> tuple[str, int]:
    structure, _, dim = setting.partition("-")
    if structure not in ("dense", "permuted") or not dim.isdigit():
        raise ValueError(f"a setting is STRUCTURE-D with STRUCTURE dense or permuted, got {setting!r}")
    return structure, int(dim)


def decision_us(setting: str, repeats: int = 300) -> float:
    """One-thread wall-clock time of the default actor's decision for one new scan (best of 5 rounds)."""
    import torch as th

    from benchmarks.common import lidar_env
    from benchmarks.latency import recorded_scans
    from sb3_hdc import HDCQ

    th.set_num_threads(1)
    env = lidar_env()
    obs, scans = recorded_scans(env)
    model = HDCQ("HDCPolicy", env, policy_kwargs=policy_kwargs(setting), seed=0)
    model.policy.action_hypervectors.normal_()
    actor = model.policy.streaming_actor()
    actor.reset(obs)
    stream = iter(scans * 10_000)
    return time_per_call(lambda: actor.act(next(stream)), repeats) * 1e6


def il_job(job: dict[str, Any]) -> list[dict[str, Any]]:
    """HDC-IL with each setting on one task and seed (one recording of the demonstrations for all): test scores,
    closed loop (5 episodes) and fit CPU seconds."""
    import gymnasium as gym
    import torch as th

    from benchmarks.imitation_quality import TASKS, TEST_EPISODES, env_kwargs_for, record_train_and_test, seeds_for
    from sb3_hdc.imitation import HDCImitation, scores_on_test_episodes

    th.set_num_threads(1)
    task, seed = job["task"], job["seed"]
    data, test = record_train_and_test(task, seed, TASKS[task], TEST_EPISODES[task])
    env_kwargs = env_kwargs_for(task)
    rows = []
    for setting in job["settings"]:
        start = time.process_time()
        model = HDCImitation(gym.make(task, **env_kwargs), seed=seed, policy_kwargs=policy_kwargs(setting))
        model.learn(data, epochs=20)
        fit = time.process_time() - start
        scores = scores_on_test_episodes(
            model, test, task, 0, 5, seeds_for(seed)["closed_loop"], env_kwargs=env_kwargs or None
        )
        rows.append({"task": task, "seed": seed, "setting": setting, **scores, "fit_cpu_s": fit})
    return rows


def rl_job(job: dict[str, Any]) -> dict[str, Any]:
    """HDCQ with one setting (merged into the task's zoo entry) at the report's short-budget steps."""
    import torch as th

    from sb3_hdc.configs import load_hyperparameters
    from sb3_hdc.experiment import train_and_evaluate

    th.set_num_threads(1)
    task, budget = job["task"], report_budgets.BUDGETS["short"]
    _, _, hyperparameters = load_hyperparameters("hdcq", task)
    kwargs = policy_kwargs(job["setting"], hyperparameters.get("policy_kwargs"))
    steps, evaluations = budget["rl_steps"][task], budget["rl_evaluations"][task]
    run = train_and_evaluate(
        "HDCQ", task, steps, seed=job["seed"], eval_freq=steps // evaluations, eval_episodes=budget["rl_eval_episodes"],
        policy_kwargs=kwargs,
    )  # fmt: skip
    return {**job, "final_score": run["final_score"], "train_seconds": run["train_seconds_total"]}


def summarize(rows: list[dict[str, Any]], keys: tuple[str, ...]) -> dict[str, dict[str, dict[str, Any]]]:
    """task -> setting -> key -> {mean, per_seed}."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for row in rows:
        cell = out.setdefault(row["task"], {}).setdefault(row["setting"], {})
        for key in keys:
            cell.setdefault(key, {"per_seed": []})["per_seed"].append(float(row[key]))
    for settings in out.values():
        for cell in settings.values():
            for value in cell.values():
                value["mean"] = float(np.mean(value["per_seed"]))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--settings", default=",".join(SETTINGS))
    parser.add_argument("--seeds", default="0,1,2", help=f"comma-separated tuning seeds, below {FIRST_SEED}")
    parser.add_argument("--tasks", default=",".join(LIDAR), help="the imitation tasks")
    parser.add_argument("--rl", action="store_true", help="also HDCQ on the fixed-map LiDAR tasks (about 40 min)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    try:
        seeds = check_tuning_seeds([int(s) for s in args.seeds.split(",") if s])
    except ValueError as error:
        parser.error(str(error))
    settings = [s for s in args.settings.split(",") if s]
    try:
        for setting in settings:
            parse_setting(setting)
    except ValueError as error:
        parser.error(str(error))
    tasks = [t for t in args.tasks.split(",") if t]
    result: dict[str, Any] = {"settings": settings, "seeds": seeds, "decision_us": {s: decision_us(s) for s in settings}}
    il_jobs = [dict(task=t, seed=s, settings=settings) for t in tasks for s in seeds]
    il_rows = [row for rows in map_jobs(il_job, il_jobs, args.workers) for row in rows]
    result["il"] = summarize(il_rows, ("accuracy", "negative_aware_accuracy", "closed_loop_score", "fit_cpu_s"))
    if args.rl:
        rl_tasks = report_budgets.BUDGETS["short"]["rl_steps"]
        rl_jobs = [dict(task=t, seed=s, setting=v) for t in rl_tasks for s in seeds for v in settings]
        rl_rows = map_jobs(rl_job, rl_jobs, args.workers)
        result["rl"] = summarize(rl_rows, ("final_score", "train_seconds"))
    print(f"seeds {seeds}; means, per-seed values in brackets")
    print("| setting | decision us |\n|---|---|")
    for setting in settings:
        print(f"| {setting} | {result['decision_us'][setting]:.0f} |")
    for part, keys in (
        ("il", ("accuracy", "negative_aware_accuracy", "closed_loop_score", "fit_cpu_s")),
        ("rl", ("final_score", "train_seconds")),
    ):
        if part not in result:
            continue
        print(f"\n{part}: | task | setting | " + " | ".join(keys) + " |")
        for task, by_setting in result[part].items():
            for setting, cell in by_setting.items():
                values = " | ".join(f"{cell[k]['mean']:.3f} {np.round(cell[k]['per_seed'], 3).tolist()}" for k in keys)
                print(f"| {task} | {setting} | {values} |")
    print(f"written to {save_result('dim_sweep', result)}")


if __name__ == "__main__":
    main()
