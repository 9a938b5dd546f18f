"""
HDC imitation learning against behaviour cloning (3x512 MLP) and the single-pass HDC of the older
robot work, with the paper's ablations (no circular encoding: kappa=1, independent random base
hypervectors; no hard-negative mining), on all five tasks and several seeds, with the same
demonstrations, split and seeds for every method. TRA runs with one person walking instead of the registered three
(:data:`TASK_KWARGS`: the change the issue's "change the experts or the task" asked for, and why).

Data that chose nothing: each learner trains on the training episodes and selects its model (best
epoch, early stopping) on a validation split of them; every reported accuracy is on separate test
episodes recorded from other seeds, and the closed-loop episodes use seeds of their own. Reference
rows, scored on the same test episodes and closed-loop seeds: 'majority class' (the training
labels' most frequent action everywhere), 'always stop' (LiDAR tasks) and 'random'. Values are the
mean over seeds with a 95% Student-t interval; "ahead"/"behind" only where intervals separate.
"HDC-IL stop margin" is HDC-IL acting by ``stop_when_unsure`` (stop unless the best action wins by a
margin), one margin for every task. "HDC-IL nearest return" is HDC-IL on the LiDAR tasks with the
nearest-return encoder instead of the paper's circular one (:data:`NEAREST_RETURN_POLICY`, one setting for
every task); "HDC-IL nearest return stop margin" is the same acting by ``stop_when_unsure`` with
:data:`NEAREST_STOP_MARGIN` (one margin for every task, chosen on tuning seeds 0-2 by
``python -m benchmarks.nearest_return_tuning --stop-margins ...``).

Targets: on each LiDAR task HDC-IL's negative-aware and plain accuracy >= BC's - 2 points and its
closed-loop score >= BC's (each HDC-IL configuration is checked), and on average
>= single-pass HDC's + 20 points (the paper: +24.3); training time (encoding included) to each
method's final validation accuracy, HDC-IL against BC (the paper: 14.2x).

    python -m benchmarks.imitation_quality [--seeds 5] [--tasks LidarAvoid-v0,...] [--epochs 20] [--workers 2]

Writes benchmarks/results/imitation_quality.json, imitation_quality.md (the table) and imitation_quality.png.
"""

import argparse
import time
from typing import Any

import matplotlib
import numpy as np
import torch as th

from benchmarks.common import RESULTS, map_jobs, save_result
from benchmarks.seeds import run_seeds
from sb3_hdc import BehaviorCloning, HDCImitation, SinglePassHDC
from sb3_hdc import evaluation as protocol
from sb3_hdc.envs import demonstrations
from sb3_hdc.imitation import majority_action, scores_on_test_episodes

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TASKS = {"LidarAvoid-v0": 20, "LidarTrack-v0": 20, "LidarNav1-v0": 8, "LidarNav2-v0": 8, "GridNav-v0": 60}
#: env arguments of the tasks as this benchmark runs them (every other task as registered). TRA tracks one person
#: (``n_people=1``), not the registered three. With three, BC learns to stop almost everywhere (negative-aware
#: accuracy 99.7%, plain accuracy the majority class's, closed loop always-stop's), and the expert's own noise-free
#: decision on the current state scores 91.7% there, so "HDC-IL >= BC - 2 points" asks HDC-IL to do nothing too; on
#: the tuning seeds no stop margin met it and the majority class + 5 points together. With one person the labels
#: are what the scans show (RESULTS, "Can the experts be imitated from the LiDAR?", 'TRA one person')
TASK_KWARGS: dict[str, dict[str, Any]] = {"LidarTrack-v0": {"n_people": 1}}
#: test episodes per task (recorded from other seeds than the training ones): 3,000-6,400 samples on the LiDAR tasks
TEST_EPISODES = {"LidarAvoid-v0": 10, "LidarTrack-v0": 10, "LidarNav1-v0": 8, "LidarNav2-v0": 8, "GridNav-v0": 40}
LIDAR = [t for t in TASKS if t != "GridNav-v0"]
STOP_MARGIN = 0.3  # one value for every task, not tuned per task
STOP_MARGIN_ROW = f"HDC-IL stop margin {STOP_MARGIN}"
NEAREST_RETURN = "HDC-IL nearest return"
#: HDC-IL with the nearest-return encoder (:class:`~sb3_hdc.encoders.NearestReturnEncoder`, ours, not the paper's):
#: one setting for every LiDAR task, chosen on tuning seeds 0-2 (docs/reproducing-the-paper.md, "How results are judged")
NEAREST_RETURN_POLICY = dict(encoder="nearest", history=3, encoder_kwargs=dict(bandwidth=3.0))
#: the nearest-return encoder with a narrower kernel (bandwidth 8): on TRA with one person the grid of
#: ``benchmarks.nearest_return_tuning`` has it level with bandwidth 3 on plain accuracy at margin 0 and 2.7 points
#: higher on negative-aware accuracy (tuning seeds 0-2), so it was a candidate of the per-task choice there. It lost:
#: its smallest margin meeting BC's targets on every tuning seed is 0.5, at +0.3 points over the majority class,
#: against bandwidth 3's 0.2 at +4.6 (``--tasks LidarTrack-v0 --policies "nearest,nearest bandwidth 8"``; the front:
#: ``benchmarks/figures/il_tra_bandwidth_front.png``, its table ``benchmarks/sweeps/il-tra-bandwidth-margins.csv``)
NEAREST_NARROW_POLICY = dict(encoder="nearest", history=3, encoder_kwargs=dict(bandwidth=8.0))
#: HDC-IL with the nearest-return and the circular encodings side by side
#: (:class:`~sb3_hdc.encoders.NearestAndCircularEncoder`; each part's defaults, the nearest part's bandwidth as above)
NEAREST_AND_CIRCULAR_POLICY = dict(encoder="nearest+circular", history=3, encoder_kwargs=dict(bandwidth=3.0))
#: the stop margin of HDC-IL nearest return: one value for every LiDAR task, chosen on tuning seeds 0-2
NEAREST_STOP_MARGIN = 0.5
NEAREST_RETURN_MARGIN = f"{NEAREST_RETURN} stop margin {NEAREST_STOP_MARGIN}"
#: the methods that act by ``stop_when_unsure``, and their margins (every other method: 0, the argmax)
STOP_MARGINS = {STOP_MARGIN_ROW: STOP_MARGIN, NEAREST_RETURN_MARGIN: NEAREST_STOP_MARGIN}
#: the rows of HDC-IL with the nearest-return encoder (run on the LiDAR tasks only)
NEAREST_RETURN_ROWS = (NEAREST_RETURN, NEAREST_RETURN_MARGIN)
PER_TASK = "HDC-IL one setting per task"
#: the issue's "one configuration per task" on AVO and TRA: HDC-IL's encoder setting and stop margin for each,
#: chosen on tuning seeds 0-2 by ``python -m benchmarks.nearest_return_tuning --stop-margins
#: 0,0.1,0.15,0.2,0.25,0.3,0.35,0.5 --policies nearest,nearest+circular`` (per task, the smallest margin meeting
#: BC's targets, and of the two settings the one further ahead of the majority class); TRA's margin then on a finer
#: grid between 0.15 and 0.2, where that front crosses BC's target (``--tasks LidarTrack-v0 --stop-margins
#: 0,0.1,0.15,0.16,0.17,0.18,0.19,0.2,0.25 --policies nearest``: 0.17, +6.0 points over the majority class and 1.51x
#: always-stop; ``benchmarks/figures/il_tra_fine_margins_front.png``, ``benchmarks/sweeps/il-tra-fine-margins.csv``),
#: and AVO's so between 0.2 and 0.25 (``--tasks LidarAvoid-v0 --stop-margins 0.2,0.21,0.22,0.23,0.24,0.25 --policies
#: nearest+circular``: 0.24, +7.3 points and 1.56x; ``benchmarks/sweeps/il-avo-fine-margins.csv``)
PER_TASK_SETTINGS = {
    "LidarAvoid-v0": (NEAREST_AND_CIRCULAR_POLICY, 0.24),
    "LidarTrack-v0": (NEAREST_RETURN_POLICY, 0.17),
}
METHODS = [
    "HDC-IL",
    STOP_MARGIN_ROW,
    NEAREST_RETURN,
    NEAREST_RETURN_MARGIN,
    PER_TASK,
    "HDC-IL no circular",
    "HDC-IL no mining",
    "BC (3x512)",
    "single-pass HDC",
]
#: the HDC-IL configurations held against BC's targets
HDC_CONFIGURATIONS = ["HDC-IL", STOP_MARGIN_ROW, NEAREST_RETURN, NEAREST_RETURN_MARGIN, PER_TASK]
REFERENCES = ["majority class", "always stop", "random"]


def env_kwargs_for(task: str) -> dict[str, Any]:
    """The env arguments of ``task`` in this benchmark (:data:`TASK_KWARGS`; ``{}``: as registered)."""
    return dict(TASK_KWARGS.get(task, {}))


def record_train_and_test(task: str, seed: int, episodes: int, test_episodes: int) -> tuple[dict, dict]:
    """One run's training and test demonstrations of ``task`` as this benchmark runs it (:func:`seeds_for`,
    :func:`env_kwargs_for`)."""
    seeds, env_kwargs = seeds_for(seed), env_kwargs_for(task)
    data = demonstrations.record(task, episodes, seed=seeds["train"], env_kwargs=env_kwargs)
    test = demonstrations.record(task, test_episodes, seed=seeds["test"], env_kwargs=env_kwargs)
    return data, test


def seeds_for(seed: int) -> dict[str, int]:
    """Disjoint seeds of one run: training demonstrations, test demonstrations, closed-loop episodes."""
    return {"train": 1000 * seed, "test": 1000 * seed + 500, "closed_loop": 1_000_000 + 1000 * seed}


def methods_for(task: str) -> list[str]:
    """The methods run on a task: all of :data:`METHODS`, less the LiDAR-only nearest-return rows elsewhere and the
    per-task setting where it has none."""
    return [
        m for m in METHODS if (m not in NEAREST_RETURN_ROWS or task in LIDAR) and (m != PER_TASK or task in PER_TASK_SETTINGS)
    ]


def train_method(method: str, env_id: str, data: dict, seed: int, epochs: int) -> tuple[object, float, float]:
    """Train one method on the training demonstrations; returns the model, train seconds and seconds to final val acc."""
    negative = protocol.task_facts(env_id).stop_action
    start = time.perf_counter()
    if method.startswith("HDC-IL"):
        stop_margin = STOP_MARGINS.get(method, 0.0)
        if method == PER_TASK:
            policy_kwargs, stop_margin = PER_TASK_SETTINGS[env_id]
        elif method in NEAREST_RETURN_ROWS:
            policy_kwargs = NEAREST_RETURN_POLICY
        elif method == "HDC-IL no circular" and env_id != "GridNav-v0":
            policy_kwargs = dict(kappa=1)
        else:
            policy_kwargs = {}
        model = HDCImitation(
            env_id,
            seed=seed,
            negative_action=negative,
            hard_negative_mining=method != "HDC-IL no mining",
            stop_margin=stop_margin,
            policy_kwargs=policy_kwargs,
        ).learn(data, epochs=epochs)
        best = max(model.epoch_log, key=lambda r: r["val_accuracy"])
        time_to_final = best["seconds"]
    elif method.startswith("BC"):
        model = BehaviorCloning(env_id, seed=seed, negative_action=negative).learn(data)
        time_to_final = model.epoch_log[model.best_epoch - 1]["seconds"]
    else:
        model = SinglePassHDC(env_id, seed=seed).learn(data, seed=seed)
        time_to_final = time.perf_counter() - start
    return model, time.perf_counter() - start, time_to_final


def run_task_seed(job: dict) -> dict[str, dict]:
    """Every method of the job (all of :func:`methods_for` where it names none) and every reference row on one
    task and seed (a process-pool job: one thread)."""
    th.set_num_threads(1)  # same thread count for every method
    task, seed, epochs, closed_loop_episodes = job["task"], job["seed"], job["epochs"], job["closed_loop_episodes"]
    seeds, env_kwargs = seeds_for(seed), env_kwargs_for(task)
    data, test = record_train_and_test(task, seed, job["episodes"], job["test_episodes"])
    negative = protocol.task_facts(task).stop_action
    results: dict[str, dict] = {}
    chosen = job.get("methods")
    for method in [m for m in methods_for(task) if chosen is None or m in chosen]:
        model, train_seconds, time_to_final = train_method(method, task, data, seed, epochs)
        results[method] = {
            **scores_on_test_episodes(model, test, task, negative, closed_loop_episodes, seeds["closed_loop"], env_kwargs),
            "train_seconds": train_seconds,
            "seconds_to_final_validation_accuracy": time_to_final,
        }
    for name, policy in protocol.reference_policies(task, seed, majority_action(data["actions"])).items():
        scored = scores_on_test_episodes(policy, test, task, negative, closed_loop_episodes, seeds["closed_loop"], env_kwargs)
        results[name] = {**scored, "train_seconds": 0.0, "seconds_to_final_validation_accuracy": 0.0}
    for method, r in results.items():
        print(
            f"{task:14} seed {seed} {method:22} NA-acc {r['negative_aware_accuracy']:.3f} acc {r['accuracy']:.3f} "
            f"closed-loop {r['closed_loop_score']:7.2f} train {r['train_seconds']:6.1f}s",
            flush=True,
        )
    return results


def run(
    tasks: list[str],
    seeds: list[int],
    epochs: int,
    episodes: dict[str, int] | None = None,
    closed_loop_episodes: int = 10,
    test_episodes: dict[str, int] | None = None,
    workers: int = 1,
    methods: list[str] | None = None,
) -> dict:
    """
    Every method and reference row on every task and seed (same demonstrations, split and seeds for all methods).

    :param seeds: the runs' seeds (each gives disjoint training, test and closed-loop seeds: :func:`seeds_for`)
    :param episodes: training demonstration episodes per task (default :data:`TASKS`)
    :param test_episodes: test episodes per task (default :data:`TEST_EPISODES`)
    :param workers: processes at a time, one thread each (one job per task and seed)
    :param methods: run only these of :data:`METHODS` (where a task has them: :func:`methods_for`); the reference
        rows are always run. ``None`` (the default): every method
    :return: ``runs`` (per seed), ``mean`` (over seeds), ``checks`` (the targets, as text), ``table`` (markdown),
        ``protocol`` (episodes, test episodes, closed-loop episodes, seeds)
    """
    if methods is not None:
        unknown = [m for m in methods if m not in METHODS]
        if unknown or not methods:
            raise ValueError(f"methods must be a non-empty list of {METHODS}, got {methods!r}")
    episodes = {**TASKS, **(episodes or {})}
    test_episodes = {**TEST_EPISODES, **(test_episodes or {})}
    jobs = [
        dict(
            task=task,
            seed=seed,
            epochs=epochs,
            episodes=episodes[task],
            test_episodes=test_episodes[task],
            closed_loop_episodes=closed_loop_episodes,
            methods=methods,
        )
        for task in tasks
        for seed in seeds
    ]
    outcomes = map_jobs(run_task_seed, jobs, workers)
    results: dict = {task: {} for task in tasks}
    for job, outcome in zip(jobs, outcomes):
        for method, r in outcome.items():
            results[job["task"]].setdefault(method, []).append(r)
    return {
        "runs": results,
        **summarize(results),
        "protocol": {
            "episodes": {t: episodes[t] for t in tasks},
            "env_kwargs": {t: env_kwargs_for(t) for t in tasks},
            "test_episodes": {t: test_episodes[t] for t in tasks},
            "closed_loop_episodes": closed_loop_episodes,
            "epochs": epochs,
            "seeds": list(seeds),
            "nearest_return_policy": NEAREST_RETURN_POLICY,
            "nearest_return_stop_margin": NEAREST_STOP_MARGIN,
            "per_task_settings": {
                t: {"policy_kwargs": policy, "stop_margin": margin} for t, (policy, margin) in PER_TASK_SETTINGS.items()
            },
        },
    }


def summarize(results: dict) -> dict:
    """``mean`` (over seeds), ``checks`` and ``table`` (markdown) of the per-seed results of :func:`run`."""
    tasks = list(results)
    mean = {
        t: {m: {k: float(np.mean([r[k] for r in rs])) for k in rs[0]} for m, rs in ms.items()} for t, ms in results.items()
    }
    lines = [
        "| task | method | negative-aware acc | accuracy | closed-loop score | train s | s to final val acc |",
        "|---|---|---|---|---|---|---|",
    ]
    for task, methods in results.items():
        for method, rs in methods.items():

            def cell(key: str, scale: float = 1.0, digits: int = 1, rs: list = rs) -> str:
                return protocol.format_interval([scale * r[key] for r in rs], digits)

            timing = (
                f"{mean[task][method]['train_seconds']:.1f} | {mean[task][method]['seconds_to_final_validation_accuracy']:.1f}"
                if method in METHODS
                else "- | -"
            )
            lines.append(
                f"| {task} | {method} | {cell('negative_aware_accuracy', 100)} | {cell('accuracy', 100)} | "
                f"{cell('closed_loop_score', digits=2)} | {timing} |"
            )
    return {"mean": mean, "checks": checks(results, tasks), "table": "\n".join(lines) + "\n"}


def values(results: dict, task: str, method: str, key: str, scale: float = 100.0) -> list[float]:
    return [scale * r[key] for r in results[task][method]]


def target_text(values: Any, target: float, shown: str) -> str:
    """:func:`sb3_hdc.evaluation.target_verdict` of per-seed ``values``, saying where an undecided interval lies
    (``shown`` names the target in that text)."""
    said = protocol.target_verdict(values, target)
    return f"undecided: the interval spans {shown}" if said == "undecided" else said


def do_nothing_targets(results: dict, task: str, methods: list[str]) -> list[str]:
    """
    The issue's "beat doing nothing first" targets, per seed with an interval over seeds: plain accuracy >= the
    majority class's + 5 points, closed-loop score >= 1.3x always-stop's ('met' only where the whole interval clears).
    For AVO and TRA, whose closed-loop score (steps survived) is positive; a ratio means nothing where it is not.
    """
    stop_scores = values(results, task, "always stop", "closed_loop_score", 1.0)
    if min(stop_scores) <= 0:
        raise ValueError(f"{task}: always-stop's closed-loop scores {stop_scores} must be > 0 for a ratio to them")
    majority = values(results, task, "majority class", "accuracy")
    lines = []
    for method in methods:
        gain = np.subtract(values(results, task, method, "accuracy"), majority)
        ratio = np.divide(values(results, task, method, "closed_loop_score", 1.0), stop_scores)
        for figure, target, text, unit in (
            (gain, 5.0, "plain accuracy - majority class", "{:+.1f}"),
            (ratio, 1.3, "closed loop / always stop", "{:.2f}x"),
        ):
            mean, low, high = protocol.mean_interval(figure)
            lines.append(
                f"{task}: {method} {text} = {unit.format(mean)} [{unit.format(low)}, {unit.format(high)}] over seeds "
                f"(target >= {unit.format(target)} for the whole interval: {target_text(figure, target, 'it')})"
            )
    return lines


def checks(results: dict, tasks: list[str]) -> list[str]:
    """The issue's targets and each method against doing nothing, as lines of text (one metric per line)."""
    lidar = [t for t in tasks if t in LIDAR]
    lines = []
    for task in tasks:
        # closed loop: "learned" only when ahead of every reference that drives (always stop, or the majority
        # class where there is no stop action, and random); accuracy: against the majority class
        drivers = (
            [r for r in ("always stop", "random") if r in results[task]]
            if "always stop" in results[task]
            else [r for r in ("majority class", "random") if r in results[task]]
        )
        for method in [m for m in ("HDC-IL", *NEAREST_RETURN_ROWS, PER_TASK, "BC (3x512)") if m in results[task]]:
            accuracy = protocol.verdict(
                values(results, task, method, "accuracy"), values(results, task, "majority class", "accuracy")
            )
            ours_closed = values(results, task, method, "closed_loop_score", 1.0)
            claim, said = protocol.learned_verdict(
                ours_closed, {r: values(results, task, r, "closed_loop_score", 1.0) for r in drivers}
            )
            against = "; ".join(
                f"{said[r]} of {r} {protocol.format_interval(values(results, task, r, 'closed_loop_score', 1.0), 2)}"
                for r in drivers
            )
            lines.append(
                f"{task}: {method} plain accuracy vs majority class: **{accuracy}** "
                f"({protocol.format_interval(values(results, task, method, 'accuracy'))} vs "
                f"{protocol.format_interval(values(results, task, 'majority class', 'accuracy'))}); closed loop: "
                f"**{claim}** ({protocol.format_interval(ours_closed, 2)}: {against})"
            )
    for task in [t for t in lidar if t in PER_TASK_SETTINGS and "always stop" in results[t]]:  # the AVO and TRA
        lines.extend(do_nothing_targets(results, task, [m for m in (PER_TASK, "BC (3x512)") if m in results[task]]))
    for task in lidar:
        for hdc in [m for m in HDC_CONFIGURATIONS if m in results[task] and "BC (3x512)" in results[task]]:
            for key, name in (("negative_aware_accuracy", "negative-aware accuracy"), ("accuracy", "plain accuracy")):
                gaps = np.subtract(values(results, task, hdc, key), values(results, task, "BC (3x512)", key))
                gap, low, high = protocol.mean_interval(gaps)
                target = target_text(gaps, -2, "-2")
                lines.append(
                    f"{task}: {hdc} - BC {name} = {gap:+.1f} points [{low:+.1f}, {high:+.1f}] over seeds "
                    f"(target >= -2 for the whole interval: {target})"
                )
            closed_gaps = np.subtract(*(values(results, task, m, "closed_loop_score", 1.0) for m in (hdc, "BC (3x512)")))
            gap, low, high = protocol.mean_interval(closed_gaps)
            lines.append(
                f"{task}: {hdc} - BC closed-loop score = {gap:+.2f} [{low:+.2f}, {high:+.2f}] over seeds "
                f"(target >= BC's, 0 for the whole interval: {target_text(closed_gaps, 0.0, '0')})"
            )
    if lidar and all(m in results[t] for t in lidar for m in ("HDC-IL", "single-pass HDC", "HDC-IL no circular")):

        def seed_gaps(method: str) -> np.ndarray:
            """Per seed, the LiDAR tasks' mean gap of HDC-IL's negative-aware accuracy over ``method``'s."""
            return np.mean(
                [
                    np.subtract(
                        values(results, t, "HDC-IL", "negative_aware_accuracy"),
                        values(results, t, method, "negative_aware_accuracy"),
                    )
                    for t in lidar
                ],
                axis=0,
            )

        single = seed_gaps("single-pass HDC")
        lines.append(
            f"HDC-IL - single-pass HDC negative-aware accuracy, LiDAR mean = {protocol.format_interval(single)} points "
            f"over seeds (target >= +20 for the whole interval: {target_text(single, 20.0, '+20')}; paper +24.3)"
        )
        circular = protocol.format_interval(seed_gaps("HDC-IL no circular"))
        lines.append(f"HDC-IL - no circular encoding, LiDAR mean = {circular} points over seeds (paper +12.5)")
    if all(m in results.get("LidarTrack-v0", {}) for m in ("HDC-IL", "HDC-IL no mining")):
        mining = np.mean(values(results, "LidarTrack-v0", "HDC-IL", "negative_aware_accuracy")) - np.mean(
            values(results, "LidarTrack-v0", "HDC-IL no mining", "negative_aware_accuracy")
        )
        lines.append(f"hard-negative mining on TRA = {mining:+.1f} points (paper +5.8)")
    if all(m in results[t] for t in tasks for m in ("HDC-IL", "BC (3x512)")):
        speed = [
            np.mean(values(results, t, "BC (3x512)", "seconds_to_final_validation_accuracy", 1.0))
            / np.mean(values(results, t, "HDC-IL", "seconds_to_final_validation_accuracy", 1.0))
            for t in tasks
        ]
        lines.append(f"time to final validation accuracy, BC / HDC-IL, mean over tasks = {np.mean(speed):.1f}x (paper 14.2x)")
    return lines


def plot(runs: dict, tasks: list[str], seeds: int, path, methods: list[str] | None = None) -> None:
    """Bars of negative-aware and plain accuracy on the test episodes per task and method, with the reference rows;
    error bars: 95% Student-t intervals over seeds."""
    methods = (methods or METHODS) + [r for r in REFERENCES if any(r in runs[t] for t in tasks)]
    figure, axes = plt.subplots(1, 2, figsize=(16, 4.8))
    width = 0.8 / len(methods)
    for axis, metric, label in zip(
        axes, ["negative_aware_accuracy", "accuracy"], ["negative-aware accuracy (%)", "plain accuracy (%)"], strict=True
    ):
        for i, method in enumerate(methods):
            x = np.arange(len(tasks)) + (i - (len(methods) - 1) / 2) * width
            intervals = np.array(
                [
                    protocol.mean_interval(values(runs, t, method, metric)) if method in runs[t] else (np.nan,) * 3
                    for t in tasks
                ]
            )
            errors = np.abs(intervals[:, 1:].T - intervals[:, 0])
            hatch = "//" if method in REFERENCES else None
            axis.bar(x, intervals[:, 0], width, yerr=errors, capsize=2, label=method, hatch=hatch, alpha=0.9)
        axis.set_xticks(np.arange(len(tasks)), [t.removesuffix("-v0") for t in tasks])
        axis.set_ylabel(label)
        axis.set_title(f"Imitation on test episodes ({seeds} seeds; hatched: reference policies)", fontsize=9)
    axes[0].legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=5, help="runs, with tuning seeds 0, 1, ...")
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2, help="processes at a time (one thread each)")
    args = parser.parse_args()
    tasks = args.tasks.split(",")
    result = run(tasks, run_seeds(args.seeds), args.epochs, workers=args.workers)
    table = result["table"] + "\n" + "\n".join(f"- {c}" for c in result["checks"]) + "\n"
    print("\n" + table)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "imitation_quality.md").write_text(table)
    plot(result["runs"], tasks, args.seeds, RESULTS / "imitation_quality.png")
    print(f"written to {save_result('imitation_quality', {k: result[k] for k in ('runs', 'mean', 'checks', 'protocol')})}")


if __name__ == "__main__":
    main()
