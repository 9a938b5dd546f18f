"""
Early stopping for HDC-IL (issue "fast by default"): ``HDCImitation(patience=P)`` for each ``P`` against running every
epoch (``none``), at the library's default encoder, on the LiDAR tasks with the imitation benchmark's demonstrations:
test accuracy, negative-aware accuracy, closed-loop score (5 episodes) and fit CPU seconds, each with its verdict
against ``none`` by the interval rule (:func:`sb3_hdc.evaluation.verdict` over seeds; for fit seconds, "ahead" means
faster). Tuning seeds only: seeds from ``benchmarks.seeds.FIRST_SEED`` on are sealed for the final report.

    python -m benchmarks.il_early_stopping [--patience none,5,10] [--seeds 0,1,2,3,4] [--epochs 30]
        [--tasks LidarAvoid-v0,...] [--workers 2]

Writes benchmarks/results/il_early_stopping.json.
"""

import argparse
import time
from typing import Any

import numpy as np

from benchmarks.common import map_jobs, save_result
from benchmarks.dim_sweep import summarize
from benchmarks.imitation_quality import LIDAR
from benchmarks.seeds import check_tuning_seeds
from sb3_hdc.evaluation import format_interval, verdict

METRICS = ("accuracy", "negative_aware_accuracy", "closed_loop_score", "fit_cpu_s")


def parse_patience(text: str) -> int | None:
    if text == "none":
        return None
    if not text.isdigit() or int(text) < 1:
        raise ValueError(f"a patience is 'none' or an integer >= 1, got {text!r}")
    return int(text)


def job(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """Every patience on one task and seed (one recording of the demonstrations for all)."""
    import gymnasium as gym
    import torch as th

    from benchmarks.imitation_quality import TASKS, TEST_EPISODES, env_kwargs_for, record_train_and_test, seeds_for
    from sb3_hdc.imitation import HDCImitation, scores_on_test_episodes

    th.set_num_threads(1)
    task, seed = spec["task"], spec["seed"]
    data, test = record_train_and_test(task, seed, TASKS[task], TEST_EPISODES[task])
    env_kwargs = env_kwargs_for(task)
    rows = []
    for setting in spec["settings"]:
        start = time.process_time()
        model = HDCImitation(gym.make(task, **env_kwargs), seed=seed, patience=parse_patience(setting))
        model.learn(data, epochs=spec["epochs"])
        fit = time.process_time() - start
        scores = scores_on_test_episodes(
            model, test, task, 0, 5, seeds_for(seed)["closed_loop"], env_kwargs=env_kwargs or None
        )
        rows.append({"task": task, "seed": seed, "setting": setting, "epochs_run": model.n_epochs, **scores, "fit_cpu_s": fit})
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--patience", default="none,5,10", help="comma-separated patiences; 'none' runs every epoch")
    parser.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated tuning seeds")
    parser.add_argument("--epochs", type=int, default=30, help="epochs at most (default 30, learn()'s)")
    parser.add_argument("--tasks", default=",".join(LIDAR))
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    settings = [s for s in args.patience.split(",") if s]
    try:
        seeds = check_tuning_seeds([int(s) for s in args.seeds.split(",") if s])
        for setting in settings:
            parse_patience(setting)
    except ValueError as error:
        parser.error(str(error))
    if "none" not in settings:
        settings.insert(0, "none")
    tasks = [t for t in args.tasks.split(",") if t]
    specs = [dict(task=t, seed=s, settings=settings, epochs=args.epochs) for t in tasks for s in seeds]
    rows = [row for rows in map_jobs(job, specs, args.workers) for row in rows]
    result: dict[str, Any] = {"settings": settings, "seeds": seeds, "epochs": args.epochs}
    result["il"] = summarize(rows, (*METRICS, "epochs_run"))
    print(f"HDC-IL, patience against none, seeds {seeds}, at most {args.epochs} epochs: mean [95% interval], verdict")
    print("| task | patience | " + " | ".join(METRICS) + " | epochs run |\n|---|---|" + "---|" * (len(METRICS) + 1))
    for task, by_setting in result["il"].items():
        reference = by_setting["none"]
        for setting, cell in by_setting.items():
            shown = []
            for metric in METRICS:
                text = format_interval(cell[metric]["per_seed"], 3)
                if setting != "none" and metric == "fit_cpu_s":  # lower is better: the saving, as a share
                    saving = 1 - cell[metric]["mean"] / reference[metric]["mean"]
                    text += f" ({verdict(reference[metric]['per_seed'], cell[metric]['per_seed'])}: {saving:.0%} less)"
                elif setting != "none":
                    text += f" ({verdict(cell[metric]['per_seed'], reference[metric]['per_seed'])})"
                shown.append(text)
            shown.append(f"{np.mean(cell['epochs_run']['per_seed']):.1f}")
            print(f"| {task} | {setting} | " + " | ".join(shown) + " |")
    print(f"written to {save_result('il_early_stopping', result)}")


if __name__ == "__main__":
    main()
