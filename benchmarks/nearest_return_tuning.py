"""
How the IL benchmark's nearest-return setting (``imitation_quality.NEAREST_RETURN_POLICY``) was chosen:
HDC-IL with :class:`~sb3_hdc.encoders.NearestReturnEncoder` over a grid of histories ``L`` and
bandwidths, on AVO and TRA, on tuning seeds 0, 1, 2 (never the report's seeds from 100 on), with the
IL benchmark's demonstrations, test episodes and closed-loop episodes (``imitation_quality.seeds_for``), on the
tasks as that benchmark runs them (``imitation_quality.TASK_KWARGS``: TRA with one person). The grid, and with it
``NEAREST_RETURN_POLICY`` and ``NEAREST_STOP_MARGIN``, was run while the benchmark's TRA had three people; the
per-task stage (``--policies``, ``PER_TASK_SETTINGS``) was rerun with one.

Each setting is scored by its plain accuracy on the test episodes minus the majority class's, in
points, and by its closed-loop score over always-stop's; the chosen setting has the best mean
accuracy gain over tasks and seeds (the closed-loop ratio breaks ties). The circular encoding (HDC-IL
as the paper has it) is scored beside the grid.

With ``--stop-margins``, the script chooses the stop margin of the benchmark's setting
(``imitation_quality.NEAREST_STOP_MARGIN``) instead: HDC-IL with ``NEAREST_RETURN_POLICY`` acting by
``stop_when_unsure`` at each margin, BC (3x512), and the majority class and always-stop, on the same
seeds and episodes. The chosen margin
is the smallest that meets the issue's targets against BC on every task, judged as the IL benchmark
judges them: negative-aware and plain accuracy >= BC's - 2 points on every tuning seed (the benchmark
asks it of the whole interval over seeds), closed-loop score >= BC's in the mean over seeds (as the
benchmark asks; BC's own closed-loop score varies from seed to seed by more than the policies differ).
Stopping more raises negative-aware accuracy (every 'stop' counts as right there) and lowers the
closed-loop score, so the smallest margin that is enough keeps the most of the policy's driving. Beside
the choice it prints each margin against doing nothing (the issue's other target: plain accuracy >= the
majority class's + 5 points, closed loop >= 1.3x always-stop's), which stopping more can lose.

``--policies nearest,nearest+circular`` scores each named setting (:data:`POLICIES`) so, and picks the IL
benchmark's one setting per task (``imitation_quality.PER_TASK_SETTINGS``, :func:`choose_per_task`): per task,
each setting's smallest margin meeting BC's targets there, and of those the setting furthest ahead of the
majority class (the last command below, about 13 minutes on 2 cores).

    python -m benchmarks.nearest_return_tuning [--seeds 0 1 2] [--histories 1,2,3,7] [--bandwidths 1,3,8] [--workers 2]
    python -m benchmarks.nearest_return_tuning --stop-margins 0,0.1,0.2,0.3,0.4,0.5,0.7 [--workers 2]
    python -m benchmarks.nearest_return_tuning --stop-margins 0,.1,.15,.2,.25,.3,.35,.5 --policies nearest,nearest+circular

Writes benchmarks/results/nearest_return_tuning.json (with ``--stop-margins``: nearest_return_stop_margins.json
a plot of the three targets against the margin per setting, nearest_return_stop_margins[_SETTING].png, and of what
the margins trade, nearest_return_front.png, with its table nearest_return_stop_margins.csv);
prints the per-setting means and the choice.
"""

import argparse
import csv
import itertools
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import torch as th

from benchmarks.common import RESULTS, map_jobs, save_result
from benchmarks.imitation_quality import (
    NEAREST_AND_CIRCULAR_POLICY,
    NEAREST_NARROW_POLICY,
    NEAREST_RETURN_POLICY,
    TASKS,
    TEST_EPISODES,
    env_kwargs_for,
    record_train_and_test,
    seeds_for,
)
from benchmarks.seeds import check_tuning_seeds
from sb3_hdc import BehaviorCloning, HDCImitation
from sb3_hdc import evaluation as protocol
from sb3_hdc.imitation import majority_action, scores_on_test_episodes

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEFAULT_TASKS = ["LidarAvoid-v0", "LidarTrack-v0"]
CIRCULAR = "circular (the paper's)"
BC = "BC (3x512)"
#: the reference rows of the stop-margin stage: the issue's "beat doing nothing" is against these
DO_NOTHING = ("majority class", "always stop")
#: the HDC-IL settings the stop-margin stage can score (``--policies``), by name
POLICIES = {
    "nearest": NEAREST_RETURN_POLICY,
    "nearest+circular": NEAREST_AND_CIRCULAR_POLICY,
    "nearest bandwidth 8": NEAREST_NARROW_POLICY,
}


def setting_name(history: int, bandwidth: float) -> str:
    return f"L={history}, bandwidth={bandwidth:g}"


def run_task_seed(job: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Every setting of the grid, and the circular encoding, on one task and tuning seed (one thread)."""
    th.set_num_threads(1)
    task, seed, epochs, closed_loop = job["task"], job["seed"], job["epochs"], job["closed_loop"]
    seeds, env_kwargs = seeds_for(seed), env_kwargs_for(task)
    data, test = record_train_and_test(task, seed, job["episodes"], job["test_episodes"])
    negative = protocol.task_facts(task).stop_action
    majority = majority_action(data["actions"])
    labels = np.asarray(test["actions"])
    majority_accuracy = float(np.mean(labels == majority))
    stop = protocol.reference_policies(task, seed, majority)["always stop"]
    stop_score = scores_on_test_episodes(stop, test, task, negative, closed_loop, seeds["closed_loop"], env_kwargs)[
        "closed_loop_score"
    ]
    settings: dict[str, dict] = {CIRCULAR: {}}
    for history, bandwidth in itertools.product(job["histories"], job["bandwidths"]):
        policy = dict(encoder="nearest", history=history, encoder_kwargs=dict(bandwidth=bandwidth))
        settings[setting_name(history, bandwidth)] = policy
    rows = {}
    for name, policy_kwargs in settings.items():
        start = time.perf_counter()
        model = HDCImitation(task, seed=seed, negative_action=negative, policy_kwargs=policy_kwargs)
        scores = scores_on_test_episodes(
            model.learn(data, epochs=epochs), test, task, negative, closed_loop, seeds["closed_loop"], env_kwargs
        )
        rows[name] = {
            "accuracy_gain": 100 * (scores["accuracy"] - majority_accuracy),
            "closed_loop_ratio": scores["closed_loop_score"] / stop_score,
            "negative_aware_accuracy": scores["negative_aware_accuracy"],
        }
        print(
            f"{task} seed {seed} {name}: accuracy {rows[name]['accuracy_gain']:+.1f} points over the majority class, "
            f"closed loop {rows[name]['closed_loop_ratio']:.2f}x always stop ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    return rows


def margin_name(margin: float) -> str:
    return f"stop margin {margin:g}"


def margin_task_seed(job: dict[str, Any]) -> dict[str, dict[str, float]]:
    """BC, the do-nothing rows and HDC-IL with ``job["policy"]`` at every stop margin, on one task and tuning seed."""
    th.set_num_threads(1)
    task, seed, epochs = job["task"], job["seed"], job["epochs"]
    seeds, env_kwargs = seeds_for(seed), env_kwargs_for(task)
    data, test = record_train_and_test(task, seed, job["episodes"], job["test_episodes"])
    negative = protocol.task_facts(task).stop_action

    def scored(model: Any) -> dict[str, float]:
        scores = scores_on_test_episodes(model, test, task, negative, job["closed_loop"], seeds["closed_loop"], env_kwargs)
        return {key: scores[key] for key in ("negative_aware_accuracy", "accuracy", "closed_loop_score")}

    rows = {BC: scored(BehaviorCloning(task, seed=seed, negative_action=negative).learn(data))}
    references = protocol.reference_policies(task, seed, majority_action(data["actions"]))
    rows.update({name: scored(references[name]) for name in DO_NOTHING})
    for margin in job["margins"]:
        model = HDCImitation(task, seed=seed, negative_action=negative, stop_margin=margin, policy_kwargs=job["policy"])
        rows[margin_name(margin)] = scored(model.learn(data, epochs=epochs))
        print(f"{task} seed {seed} {margin_name(margin)}: {rows[margin_name(margin)]} (BC: {rows[BC]})", flush=True)
    return rows


SLACKS = ("negative_aware_slack", "accuracy_slack", "closed_loop_slack")


def against_bc(by_seed: dict[str, dict[str, dict[str, float]]], name: str) -> dict[str, float]:
    """
    The issue's targets against BC for row ``name`` on one task, as slacks (each met when >= 0), judged
    as the IL benchmark judges them: the smallest accuracy gap over seeds + 2 points, and the mean
    closed-loop score over seeds minus BC's.

    :param by_seed: seed -> row (``name``, :data:`BC`) -> scores
    """

    def gap(key: str) -> float:
        return min(100 * (rows[name][key] - rows[BC][key]) for rows in by_seed.values()) + 2

    def mean(row: str) -> float:
        return float(np.mean([rows[row]["closed_loop_score"] for rows in by_seed.values()]))

    return {
        "negative_aware_slack": gap("negative_aware_accuracy"),
        "accuracy_slack": gap("accuracy"),
        "closed_loop_slack": mean(name) - mean(BC),
    }


def against_doing_nothing(by_seed: dict[str, dict[str, dict[str, float]]], name: str) -> dict[str, float]:
    """
    The issue's "beat doing nothing" for row ``name`` on one task, means over seeds: plain accuracy over the
    majority class's (points; target >= 5) and the closed-loop score over always-stop's (target >= 1.3).
    """

    def mean(row: str, key: str) -> float:
        return float(np.mean([rows[row][key] for rows in by_seed.values()]))

    return {
        "accuracy_over_majority": 100 * (mean(name, "accuracy") - mean("majority class", "accuracy")),
        "closed_loop_over_always_stop": mean(name, "closed_loop_score") / mean("always stop", "closed_loop_score"),
    }


def choose_margin(runs: dict[str, dict[str, dict]], margins: list[float]) -> dict[str, Any]:
    """
    The slacks of every margin (:func:`against_bc`) and the choice: the smallest margin whose slacks are all
    >= 0 on every task (None if there is none), and per task the smallest margin whose slacks are all >= 0 there.

    :param runs: task -> seed -> row -> scores, as :func:`margin_task_seed` returns them
    :return: ``slacks`` (margin -> task -> slacks), ``worst`` (margin -> each slack's smallest over tasks), ``best``,
        ``best_per_task`` (task -> margin or None) and ``doing_nothing`` (margin -> task -> :func:`against_doing_nothing`,
        reported beside the choice)
    """
    slacks = {
        margin_name(m): {task: against_bc(by_seed, margin_name(m)) for task, by_seed in runs.items()} for m in sorted(margins)
    }
    worst = {name: {key: min(s[key] for s in by_task.values()) for key in SLACKS} for name, by_task in slacks.items()}
    best = next((name for name, w in worst.items() if min(w.values()) >= 0), None)
    best_per_task = {
        task: next((name for name, by_task in slacks.items() if min(by_task[task].values()) >= 0), None) for task in runs
    }
    doing_nothing = {name: {task: against_doing_nothing(runs[task], name) for task in runs} for name in slacks}
    return {"slacks": slacks, "worst": worst, "best": best, "best_per_task": best_per_task, "doing_nothing": doing_nothing}


def choose_per_task(results: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any] | None]:
    """
    One configuration per task (the issue's "one configuration per task"): among the settings whose own smallest
    margin meets BC's targets on the task (``best_per_task``), the one ahead of doing nothing by most (plain accuracy
    over the majority class's; the closed loop over always-stop's breaks ties). None where no setting meets them.

    :param results: setting name -> :func:`run_margins`'s result
    :return: task -> ``{"policy", "margin", "doing_nothing"}`` or None
    """
    tasks = next(iter(results.values()))["best_per_task"]
    choice: dict[str, dict[str, Any] | None] = {}
    for task in tasks:
        candidates = [
            {
                "policy": name,
                "margin": r["best_per_task"][task],
                "doing_nothing": r["doing_nothing"][r["best_per_task"][task]][task],
            }
            for name, r in results.items()
            if r["best_per_task"][task] is not None
        ]
        choice[task] = max(
            candidates,
            key=lambda c: (c["doing_nothing"]["accuracy_over_majority"], c["doing_nothing"]["closed_loop_over_always_stop"]),
            default=None,
        )
    return choice


def run_on_tasks(
    function: Callable[..., dict],
    tasks: list[str],
    seeds: list[int],
    epochs: int,
    closed_loop: int,
    episodes: int | None,
    test_episodes: int | None,
    workers: int,
    **settings: Any,
) -> tuple[dict[str, dict[str, dict]], list[dict]]:
    """``function`` on every task and tuning seed (``settings`` passed to each job): task -> seed -> its outcome,
    and the outcomes in job order."""
    check_tuning_seeds(seeds)
    jobs = [
        dict(
            task=task,
            seed=seed,
            epochs=epochs,
            closed_loop=closed_loop,
            episodes=episodes or TASKS[task],
            test_episodes=test_episodes or TEST_EPISODES[task],
            **settings,
        )
        for task in tasks
        for seed in seeds
    ]
    outcomes = map_jobs(function, jobs, workers)
    runs: dict[str, dict[str, dict]] = {task: {} for task in tasks}
    for job, outcome in zip(jobs, outcomes, strict=True):
        runs[job["task"]][str(job["seed"])] = outcome
    return runs, outcomes


def run_margins(
    tasks: list[str],
    seeds: list[int],
    margins: list[float],
    policy: dict[str, Any] | None = None,
    epochs: int = 20,
    closed_loop: int = 10,
    episodes: int | None = None,
    test_episodes: int | None = None,
    workers: int = 1,
) -> dict[str, Any]:
    """
    Every stop margin against BC on every task and tuning seed, and the choice (:func:`choose_margin`).

    :param policy: HDC-IL's ``policy_kwargs`` (default ``imitation_quality.NEAREST_RETURN_POLICY``)
    :return: ``runs`` (task -> seed -> row -> scores) and :func:`choose_margin`'s ``slacks``, ``worst`` and ``best``
    """
    if not margins or any(not np.isfinite(m) or m < 0 for m in margins):
        raise ValueError(f"Stop margins must be finite numbers >= 0, got {margins}")
    runs, _ = run_on_tasks(
        margin_task_seed,
        tasks,
        seeds,
        epochs,
        closed_loop,
        episodes,
        test_episodes,
        workers,
        margins=sorted(margins),
        policy=policy or NEAREST_RETURN_POLICY,
    )
    return {"runs": runs, **choose_margin(runs, margins)}


def plot_margins(
    runs: dict[str, dict[str, dict]], margins: list[float], best: str | None, path: Path, label: str = "HDC-IL nearest return"
) -> None:
    """Negative-aware accuracy, plain accuracy and closed-loop score against the stop margin (mean over seeds, one
    line per seed), per task, with BC's mean and the targets (BC - 2 points; BC's closed loop)."""
    margins = sorted(margins)
    metrics = [("negative_aware_accuracy", "negative-aware acc (%)", 100, 2), ("accuracy", "plain acc (%)", 100, 2)]
    metrics.append(("closed_loop_score", "closed-loop score", 1, 0))
    figure, axes = plt.subplots(len(metrics), len(runs), figsize=(4.8 * len(runs), 8), squeeze=False, sharex=True)
    for column, (task, by_seed) in enumerate(runs.items()):
        for row, (key, label, scale, allowance) in enumerate(metrics):
            axis = axes[row, column]
            curves = np.array([[scale * rows[margin_name(m)][key] for m in margins] for rows in by_seed.values()])
            bc = float(np.mean([scale * rows[BC][key] for rows in by_seed.values()]))
            for curve in curves:
                axis.plot(margins, curve, color="tab:blue", alpha=0.25, linewidth=1)
            axis.plot(margins, curves.mean(axis=0), color="tab:blue", marker="o", label=label)
            axis.axhline(bc, color="tab:orange", linestyle="--", label="BC (3x512)")
            reference = "always stop" if key == "closed_loop_score" else "majority class"
            if key != "negative_aware_accuracy":  # always stop scores 100% there
                done_nothing = float(np.mean([scale * rows[reference][key] for rows in by_seed.values()]))
                axis.axhline(done_nothing, color="black", linestyle="-.", linewidth=1, label=reference)
            if allowance:
                axis.axhline(bc - allowance, color="tab:orange", linestyle=":", label=f"BC - {allowance} points")
            if best is not None:
                axis.axvline(float(best.removeprefix("stop margin ")), color="grey", linewidth=0.8)
            axis.set_ylabel(label)
            if row == 0:
                axis.set_title(f"{task}: {len(by_seed)} tuning seeds (thin: each seed)", fontsize=9)
        axes[-1, column].set_xlabel("stop margin")
    for axis in axes[:, 0]:  # each row has its own reference lines
        axis.legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def plot_front(results: dict[str, dict[str, Any]], path: Path) -> None:
    """
    What each setting's stop margins trade, per task: the worst seed's negative-aware slack against BC (x; BC's
    target is met right of 0) and plain accuracy over the majority class (y; the do-nothing target is met above
    +5 points), one point per margin, with the two targets' lines: a setting meets both only in the upper right.

    :param results: setting name -> :func:`run_margins`'s result
    """
    tasks = list(next(iter(results.values()))["best_per_task"])
    figure, axes = plt.subplots(1, len(tasks), figsize=(5.2 * len(tasks), 4.2), squeeze=False)
    for axis, task in zip(axes[0], tasks, strict=True):
        for (name, result), color in zip(results.items(), ("tab:blue", "tab:green", "tab:purple"), strict=False):
            margins = list(result["slacks"])
            x = [result["slacks"][m][task]["negative_aware_slack"] for m in margins]
            y = [result["doing_nothing"][m][task]["accuracy_over_majority"] for m in margins]
            axis.plot(x, y, marker="o", color=color, label=f"HDC-IL {name}")
            for margin, xi, yi in zip(margins, x, y, strict=True):
                axis.annotate(
                    margin.removeprefix("stop margin "), (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points"
                )
        axis.axvline(0, color="tab:orange", linestyle=":", label="BC's negative-aware target (worst seed)")
        axis.axhline(5, color="black", linestyle="-.", linewidth=1, label="majority class + 5 points")
        axis.set_xlabel("negative-aware accuracy - (BC's - 2), worst tuning seed (points)")
        axis.set_ylabel("plain accuracy - majority class (points)")
        axis.set_title(f"{task}: each point a stop margin", fontsize=9)
        axis.legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def write_margins_csv(results: dict[str, dict[str, Any]], per_task: dict[str, dict[str, Any] | None], path: Path) -> None:
    """
    The table behind :func:`plot_front`: one line per setting, stop margin and task with the slacks against BC
    (:func:`against_bc`), the figures against doing nothing (:func:`against_doing_nothing`) and ``chosen`` (1 for
    the configuration :func:`choose_per_task` picked for the task).

    :param results: setting name -> :func:`run_margins`'s result
    :param per_task: :func:`choose_per_task`'s choice
    """
    columns = ["setting", "stop_margin", "task", *SLACKS, "accuracy_over_majority", "closed_loop_over_always_stop", "chosen"]
    with open(path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(columns)
        for name, result in results.items():
            for margin, by_task in result["slacks"].items():
                for task, slacks in by_task.items():
                    against = result["doing_nothing"][margin][task]
                    chosen = per_task.get(task) or {}
                    writer.writerow(
                        [name, margin.removeprefix("stop margin "), task]
                        + [f"{slacks[key]:.2f}" for key in SLACKS]
                        + [f"{against['accuracy_over_majority']:.2f}", f"{against['closed_loop_over_always_stop']:.3f}"]
                        + [int(chosen.get("policy") == name and chosen.get("margin") == margin)]
                    )


def run(
    tasks: list[str],
    seeds: list[int],
    histories: list[int],
    bandwidths: list[float],
    epochs: int = 20,
    closed_loop: int = 10,
    episodes: int | None = None,
    test_episodes: int | None = None,
    workers: int = 1,
) -> dict[str, Any]:
    """
    The grid on every task and seed, and the choice.

    :param episodes: training episodes per task (default: the IL benchmark's, ``TASKS``)
    :param test_episodes: test episodes per task (default: the IL benchmark's, ``TEST_EPISODES``)
    :return: ``runs`` (task -> seed -> setting -> scores), ``mean`` (setting -> means over tasks and seeds) and ``best``
    """
    runs, outcomes = run_on_tasks(
        run_task_seed,
        tasks,
        seeds,
        epochs,
        closed_loop,
        episodes,
        test_episodes,
        workers,
        histories=histories,
        bandwidths=bandwidths,
    )
    names = list(outcomes[0])
    mean = {name: {key: float(np.mean([o[name][key] for o in outcomes])) for key in outcomes[0][name]} for name in names}
    grid = [name for name in names if name != CIRCULAR]
    best = max(grid, key=lambda n: (round(mean[n]["accuracy_gain"], 6), mean[n]["closed_loop_ratio"]))
    return {"runs": runs, "mean": mean, "best": best}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", default=",".join(DEFAULT_TASKS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="tuning seeds (below 100)")
    parser.add_argument("--histories", default="1,2,3,7")
    parser.add_argument("--bandwidths", default="1,3,8")
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--closed-loop", type=int, default=10, help="closed-loop episodes per task and seed")
    parser.add_argument("--episodes", type=int, default=None, help="training episodes (default: the IL benchmark's)")
    parser.add_argument("--test-episodes", type=int, default=None, help="test episodes (default: the IL benchmark's)")
    parser.add_argument("--workers", type=int, default=2, help="processes at a time (one thread each)")
    parser.add_argument(
        "--stop-margins",
        default=None,
        help="comma-separated stop margins: choose the benchmark setting's margin against BC instead of running the grid",
    )
    parser.add_argument(
        "--policies",
        default="nearest",
        help=f"with --stop-margins: comma-separated HDC-IL settings to score, of {', '.join(POLICIES)}; with more than "
        "one, each task gets one of them (the per-task choice)",
    )
    args = parser.parse_args(argv)
    if args.stop_margins is not None:
        main_margins(args)
        return
    result = run(
        args.tasks.split(","),
        args.seeds,
        [int(h) for h in args.histories.split(",")],
        [float(b) for b in args.bandwidths.split(",")],
        args.epochs,
        args.closed_loop,
        args.episodes,
        args.test_episodes,
        args.workers,
    )
    print(f"\nmean over {args.tasks} and seeds {args.seeds}:")
    for name, row in result["mean"].items():
        print(
            f"  {name:24} accuracy {row['accuracy_gain']:+5.1f} points over the majority class, closed loop "
            f"{row['closed_loop_ratio']:.2f}x always stop, negative-aware accuracy {100 * row['negative_aware_accuracy']:.1f}"
        )
    print(f"best: {result['best']}")
    print(f"written to {save_result('nearest_return_tuning', {**result, 'arguments': vars(args)})}")


def main_margins(args: argparse.Namespace) -> None:
    margins = [float(m) for m in args.stop_margins.split(",")]
    names = args.policies.split(",")
    unknown = [name for name in names if name not in POLICIES]
    if unknown:
        raise SystemExit(f"--policies: unknown setting(s) {unknown}; accepted: {', '.join(POLICIES)}")
    results = {}
    for name in names:
        result = results[name] = run_margins(
            args.tasks.split(","),
            args.seeds,
            margins,
            POLICIES[name],
            args.epochs,
            args.closed_loop,
            args.episodes,
            args.test_episodes,
            args.workers,
        )
        print(f"\nHDC-IL {name} {POLICIES[name]} against BC on {args.tasks}, tuning seeds {args.seeds}")
        print("smallest slack over tasks (met when >= 0): negative-aware and plain accuracy - (BC's - 2) on the worst seed,")
        print("in points; closed-loop score - BC's, mean over seeds")
        for margin, worst in result["worst"].items():
            print(
                f"  {margin:16} negative-aware {worst['negative_aware_slack']:+6.1f}  plain {worst['accuracy_slack']:+6.1f}  "
                f"closed loop {worst['closed_loop_slack']:+7.1f}"
            )
        print(f"best on every task: {result['best'] or 'no margin meets the targets on every task'}")
        print(f"best per task: {result['best_per_task']}")
        print("beside it, against doing nothing (means over seeds; targets: >= +5 points over the majority class and")
        print(">= 1.3x always-stop's closed loop):")
        for margin, by_task in result["doing_nothing"].items():
            cells = "  ".join(
                f"{task.removesuffix('-v0')} {d['accuracy_over_majority']:+5.1f} points, "
                f"{d['closed_loop_over_always_stop']:.2f}x"
                for task, d in by_task.items()
            )
            print(f"  {margin:16} {cells}")
        slug = "" if name == "nearest" else "_" + name.replace("+", "_and_").replace(" ", "_")
        path = RESULTS / f"nearest_return_stop_margins{slug}.png"
        plot_margins(result["runs"], margins, result["best"], path, label=f"HDC-IL {name}")
    per_task = choose_per_task(results)
    print("\none configuration per task (the setting ahead of doing nothing by most among those meeting BC's targets):")
    for task, chosen in per_task.items():
        print(f"  {task}: {chosen or 'no setting meets BC targets'}")
    plot_front(results, RESULTS / "nearest_return_front.png")
    write_margins_csv(results, per_task, RESULTS / "nearest_return_stop_margins.csv")
    saved = save_result("nearest_return_stop_margins", {"settings": results, "per_task": per_task, "arguments": vars(args)})
    print(f"written to {saved} and .png plots")


if __name__ == "__main__":
    main()
