"""
HDC imitation learning against behaviour cloning (3x512 MLP) and the single-pass HDC of the older
robot work, with the paper's ablations (no circular encoding: kappa=1, independent random base
hypervectors; no hard-negative mining), on all five tasks and several seeds, with the same
demonstrations, split and seeds for every method.

Every method is scored on the held-out episodes (negative-aware and plain accuracy) and in closed
loop. "HDC-IL stop margin" is HDC-IL acting by ``stop_when_unsure`` (stop unless the best action wins
by a margin), one margin for every task.

Targets: on each LiDAR task HDC-IL's negative-aware accuracy >= BC's - 2 points, and on average
>= single-pass HDC's + 20 points (the paper: +24.3); training time (encoding included) to each
method's final validation accuracy, HDC-IL against BC (the paper: 14.2x).

    python benchmarks/imitation.py [--seeds 3] [--tasks LidarAvoid-v0,...] [--epochs 20]

Writes benchmarks/results/imitation.json, imitation.md (the table) and imitation.png.
"""

import argparse
import time

import matplotlib
import numpy as np
import torch as th
from common import RESULTS, save_result

from envs import demonstrations
from sb3_hdc import BehaviorCloning, HDCImitation, SinglePassHDC
from sb3_hdc.imitation import held_out_scores

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TASKS = {"LidarAvoid-v0": 20, "LidarTrack-v0": 20, "LidarNav1-v0": 8, "LidarNav2-v0": 8, "GridNav-v0": 60}
LIDAR = [t for t in TASKS if t != "GridNav-v0"]
STOP_MARGIN = 0.3  # one value for every task, not tuned per task
METHODS = [
    "HDC-IL",
    f"HDC-IL stop margin {STOP_MARGIN}",
    "HDC-IL no circular",
    "HDC-IL no mining",
    "BC (3x512)",
    "single-pass HDC",
]


def run_method(method: str, env_id: str, data: dict, seed: int, epochs: int, closed_loop_episodes: int = 3) -> dict:
    negative = None if env_id == "GridNav-v0" else 0
    start = time.perf_counter()
    if method.startswith("HDC-IL"):
        policy_kwargs = dict(kappa=1) if method == "HDC-IL no circular" and env_id != "GridNav-v0" else {}
        model = HDCImitation(
            env_id,
            seed=seed,
            negative_action=negative,
            hard_negative_mining=method != "HDC-IL no mining",
            stop_margin=STOP_MARGIN if "stop margin" in method else 0.0,
            policy_kwargs=policy_kwargs,
        ).learn(data, epochs=epochs)
        best = max(model.history, key=lambda r: r["val_accuracy"])
        time_to_final = best["seconds"]
    elif method.startswith("BC"):
        model = BehaviorCloning(env_id, seed=seed, negative_action=negative).learn(data)
        time_to_final = model.history[model.best_epoch - 1]["seconds"]
    else:
        model = SinglePassHDC(env_id, seed=seed).learn(data, seed=seed)
        time_to_final = time.perf_counter() - start
    train_seconds = time.perf_counter() - start
    return {
        **held_out_scores(model, data, env_id, seed, negative, closed_loop_episodes),
        "train_seconds": train_seconds,
        "seconds_to_final_validation_accuracy": time_to_final,
    }


def run(
    tasks: list[str], seeds: int, epochs: int, episodes: dict[str, int] | None = None, closed_loop_episodes: int = 3
) -> dict:
    """
    Every method on every task and seed (same demonstrations, split and seeds for all methods).

    :param episodes: demonstration episodes per task (default :data:`TASKS`)
    :return: ``runs`` (per seed), ``mean`` (over seeds), ``checks`` (the targets, as text), ``table`` (markdown)
    """
    th.set_num_threads(1)  # same thread count for every method
    episodes = {**TASKS, **(episodes or {})}
    results: dict = {task: {method: [] for method in METHODS} for task in tasks}
    for task in tasks:
        for seed in range(seeds):
            data = demonstrations.record(task, episodes[task], seed=100 * seed)
            for method in METHODS:
                results[task][method].append(run_method(method, task, data, seed, epochs, closed_loop_episodes))
                r = results[task][method][-1]
                print(
                    f"{task:14} seed {seed} {method:20} NA-acc {r['negative_aware_accuracy']:.3f} acc {r['accuracy']:.3f} "
                    f"closed-loop {r['closed_loop_score']:7.2f} train {r['train_seconds']:6.1f}s",
                    flush=True,
                )
    mean = {
        t: {m: {k: float(np.mean([r[k] for r in rs])) for k in rs[0]} for m, rs in ms.items()} for t, ms in results.items()
    }
    lines = [
        "| task | method | negative-aware acc | accuracy | closed-loop score | train s | s to final val acc |",
        "|---|---|---|---|---|---|---|",
    ]
    for task, methods in mean.items():
        for method, r in methods.items():
            lines.append(
                f"| {task} | {method} | {100 * r['negative_aware_accuracy']:.1f} | {100 * r['accuracy']:.1f} | "
                f"{r['closed_loop_score']:.2f} | {r['train_seconds']:.1f} | {r['seconds_to_final_validation_accuracy']:.1f} |"
            )
    return {"runs": results, "mean": mean, "checks": checks(mean, tasks), "table": "\n".join(lines) + "\n"}


def checks(mean: dict, tasks: list[str]) -> list[str]:
    """The issue's targets, met or missed, as lines of text."""
    lidar = [t for t in tasks if t in LIDAR]
    lines = []
    for task in lidar:
        for hdc in METHODS[:2]:
            gap = 100 * (mean[task][hdc]["negative_aware_accuracy"] - mean[task]["BC (3x512)"]["negative_aware_accuracy"])
            lines.append(f"{task}: {hdc} - BC = {gap:+.1f} points (target >= -2: {'met' if gap >= -2 else 'MISSED'})")
    if lidar:

        def mean_gap(method: str) -> float:
            return 100 * float(
                np.mean(
                    [mean[t]["HDC-IL"]["negative_aware_accuracy"] - mean[t][method]["negative_aware_accuracy"] for t in lidar]
                )
            )

        lines.append(
            f"HDC-IL - single-pass HDC, LiDAR mean = {mean_gap('single-pass HDC'):+.1f} points (target >= +20; paper +24.3)"
        )
        lines.append(f"HDC-IL - no circular encoding, LiDAR mean = {mean_gap('HDC-IL no circular'):+.1f} points (paper +12.5)")
    if "LidarTrack-v0" in mean:
        mining = 100 * (
            mean["LidarTrack-v0"]["HDC-IL"]["negative_aware_accuracy"]
            - mean["LidarTrack-v0"]["HDC-IL no mining"]["negative_aware_accuracy"]
        )
        lines.append(f"hard-negative mining on TRA = {mining:+.1f} points (paper +5.8)")
    speed = [
        mean[t]["BC (3x512)"]["seconds_to_final_validation_accuracy"]
        / mean[t]["HDC-IL"]["seconds_to_final_validation_accuracy"]
        for t in tasks
    ]
    lines.append(f"time to final validation accuracy, BC / HDC-IL, mean over tasks = {np.mean(speed):.1f}x (paper 14.2x)")
    return lines


def plot(mean: dict, tasks: list[str], seeds: int, path, methods: list[str] | None = None) -> None:
    """Bars of negative-aware and plain accuracy per task and method."""
    methods = methods or METHODS
    figure, axes = plt.subplots(1, 2, figsize=(15, 4.5))
    width = 0.8 / len(methods)
    for axis, metric, label in zip(
        axes, ["negative_aware_accuracy", "accuracy"], ["negative-aware accuracy (%)", "plain accuracy (%)"], strict=True
    ):
        for i, method in enumerate(methods):
            values = [100 * mean[t][method][metric] for t in tasks]
            axis.bar(np.arange(len(tasks)) + (i - (len(methods) - 1) / 2) * width, values, width, label=method)
        axis.set_xticks(np.arange(len(tasks)), [t.removesuffix("-v0") for t in tasks])
        axis.set_ylabel(label)
        axis.set_title(f"Imitation on held-out episodes ({seeds} seeds)")
    axes[0].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--epochs", type=int, default=20)
    args = parser.parse_args()
    tasks = args.tasks.split(",")
    result = run(tasks, args.seeds, args.epochs)
    table = result["table"] + "\n" + "\n".join(f"- {c}" for c in result["checks"]) + "\n"
    print("\n" + table)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "imitation.md").write_text(table)
    plot(result["mean"], tasks, args.seeds, RESULTS / "imitation.png")
    print(f"written to {save_result('imitation', {k: result[k] for k in ('runs', 'mean', 'checks')})}")


if __name__ == "__main__":
    main()
