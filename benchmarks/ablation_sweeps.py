"""
Where do the paper's ablations show? HDC-IL's test accuracy against the circular encoding's ``kappa``
(``kappa=1``: an independent random base hypervector per beam, the "no circular encoding" ablation),
the encoder's ``bandwidth``, the number of training demonstration episodes, and hard-negative
mining on TRA; and a held-out-bearing test, the paper's generalisation argument for circular
encoding: the training samples show the obstacle only at some bearings, the test samples only at
the others.

Why: the imitation benchmark finds the ablations near zero (no circular encoding -0.8 to -2.2
points, paper -12.5; mining on TRA +0.0 to +1.8, paper +5.8). These sweeps look for the conditions
under which they appear (few demonstrations, other kappa or bandwidth, unseen bearings) and, with
the encoding-similarity panel, show what the encoding does to an obstacle moved across beams.

Protocol (as :mod:`benchmarks.imitation_quality`, but with TRA as registered, three people walking, where that
benchmark runs one: the paper's task, for the paper's ablations): seeds from :func:`benchmarks.seeds.run_seeds`
(sealed in the final report), each giving disjoint training and test seeds
(:func:`~benchmarks.imitation_quality.seeds_for`); model selection sees only the validation episodes split from the
training demonstrations; every accuracy is on test episodes recorded from other seeds. Values: mean over seeds with
a 95% Student-t
interval; "ahead"/"behind" only where intervals separate (:func:`sb3_hdc.evaluation.verdict`), and
the paired difference of two settings on the same data and seeds with the Student-t interval of its
per-seed values. Metrics: plain accuracy, the paper's negative-aware accuracy (negative action = the
env's stop action), and "move accuracy" (plain accuracy on the samples the expert labelled with a
move, where the stop majority cannot hide a difference); 'majority class' (the training labels'
most frequent action everywhere) is the reference row. Diagnostics: the accuracy on the training
split, the share of test predictions that are 'stop', and the epoch ``learn`` kept (best validation
accuracy). Lines marked "no early stopping" train with ``validation_fraction=0`` (every episode
trains, the epoch kept is the best on the training data, about the last: Algorithm 1 run for a fixed
number of epochs). LidarNav1-v0, where the learners do beat the majority class, is swept over kappa
and bandwidth as the control.

Held-out bearings (LidarAvoid-v0): each step is labelled with the bearing of the obstacle (robot
frame, degrees counter-clockwise from ahead) read from the env's state while recording. The circle
is cut into sectors of ``width`` degrees, alternately trained and held out (width 180: the left half
trained, the right half held out). Learners train on the training episodes' samples in trained
sectors and are scored on the test episodes' samples in held-out sectors, above all the "near" ones
(obstacle within the expert's 1.5 m trigger, where the expert decides: about half are still
labelled 'stop'); the same learners trained on
all bearings (half as many training episodes, about as many samples) show what held-out training
costs. The env is not changed: the split is made on the recorded bearings.

    python -m benchmarks.ablation_sweeps [--seeds 3] [--epochs 20] [--dim 10000] [--parts sweeps,held_out,similarity]
    python -m benchmarks.ablation_sweeps --parts sweeps --resume    # rerun the sweeps, keep the saved other parts
    python -m benchmarks.ablation_sweeps --parts "" --resume        # tables and figure again from the saved file

Writes benchmarks/results/ablation_sweeps.json (every run), ablation_sweeps.md (the tables) and
benchmarks/figures/ablation_sweeps.png.
"""

import argparse
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import matplotlib
import numpy as np
import torch as th

from benchmarks.common import RESULTS, ROOT, save_result
from benchmarks.imitation_quality import TASKS, TEST_EPISODES, seeds_for
from benchmarks.seeds import run_seeds
from sb3_hdc import BehaviorCloning, HDCImitation
from sb3_hdc import evaluation as protocol
from sb3_hdc.encoders import CircularEncoder
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.avoid import OBSTACLE_RADIUS
from sb3_hdc.envs.experts import AvoidExpert
from sb3_hdc.imitation import majority_action
from sb3_hdc.imitation.metrics import accuracy, negative_aware_accuracy
from sb3_hdc.threads import torch_threads

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

AVO, TRA, NAV1 = "LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0"
FIGURE = ROOT / "benchmarks" / "figures" / "ablation_sweeps.png"
#: the HDC-IL settings every sweep starts from (the package's defaults)
BASE = {"kappa": 10, "bandwidth": 0.2, "mining": True, "selection": "validation"}
KAPPAS = (1, 2, 5, 10, 20, 40, 90)  # 90 beams = 45 degrees per pivot, wider than an obstacle
BANDWIDTHS = (0.05, 0.1, 0.2, 0.4, 0.8)
EPISODES = (2, 5, 10, 20)
SECTOR_WIDTHS = (45, 90, 180)
HELD_OUT_EPISODES = {"train": 40, "test": 20}  # about half of each lies in the trained sectors
HELD_OUT_METHODS = {"HDC-IL kappa=10": 10, "HDC-IL kappa=1 (no circular)": 1, "HDC-IL kappa=40": 40, "BC (3x512)": None}
SHIFTS = (0, 1, 2, 5, 10, 15, 20, 30, 45, 90, 180)  # degrees, for the encoding-similarity panel
SIMILARITY_KAPPAS = (1, 10, 40, 90)
METRICS = ("accuracy", "negative_aware_accuracy", "move_accuracy")
PARTS = ("sweeps", "held_out", "similarity")
DIAGNOSTICS = ("train_accuracy", "stop_rate")  # accuracy on the training split; share of test predictions that are stop


class Sweep(NamedTuple):
    """One panel: HDC-IL's settings varied along ``x`` for each line (a task and the settings it fixes)."""

    x: str
    values: tuple
    lines: dict[str, tuple[str, dict[str, Any]]]


NO_EARLY_STOP = {"selection": "none"}  # validation_fraction=0: the epoch kept is the best on training data, about the last
SWEEPS: dict[str, Sweep] = {
    "kappa": Sweep(
        "kappa",
        KAPPAS,
        {
            "AVO": (AVO, {}),
            "TRA": (TRA, {}),
            "NAV1": (NAV1, {}),
            "AVO, no early stopping": (AVO, NO_EARLY_STOP),
            "TRA, no early stopping": (TRA, NO_EARLY_STOP),
        },
    ),
    "bandwidth": Sweep(
        "bandwidth",
        BANDWIDTHS,
        {
            "AVO kappa=10": (AVO, {"kappa": 10}),
            "AVO kappa=1 (no circular)": (AVO, {"kappa": 1}),
            "NAV1 kappa=10": (NAV1, {"kappa": 10}),
            "NAV1 kappa=1 (no circular)": (NAV1, {"kappa": 1}),
        },
    ),
    "episodes": Sweep(
        "episodes",
        EPISODES,
        {
            "AVO kappa=10": (AVO, {"kappa": 10}),
            "AVO kappa=1 (no circular)": (AVO, {"kappa": 1}),
            "TRA kappa=10": (TRA, {"kappa": 10}),
            "TRA kappa=1 (no circular)": (TRA, {"kappa": 1}),
        },
    ),
    "mining": Sweep(
        "episodes",
        EPISODES,
        {
            "TRA mining": (TRA, {"mining": True}),
            "TRA no mining": (TRA, {"mining": False}),
            "TRA mining, no early stopping": (TRA, {"mining": True, **NO_EARLY_STOP}),
            "TRA no mining, no early stopping": (TRA, {"mining": False, **NO_EARLY_STOP}),
        },
    ),
}


def reduced_sweeps(n_values: int = 2, tasks: Sequence[str] = (AVO, TRA)) -> dict[str, Sweep]:
    """
    :data:`SWEEPS` cut down for smoke runs: the first ``n_values`` points of each sweep (kappa: 1 and 10; episodes: 1,
    2, ...) and only the lines on ``tasks`` (the default leaves out NAV1's long episodes).
    """
    cut = {
        name: sweep._replace(values=sweep.values[:n_values], lines={k: v for k, v in sweep.lines.items() if v[0] in tasks})
        for name, sweep in SWEEPS.items()
    }
    cut["kappa"] = cut["kappa"]._replace(values=(1, 10, *[k for k in KAPPAS if k not in (1, 10)])[:n_values])
    for name in ("episodes", "mining"):
        cut[name] = cut[name]._replace(values=tuple(range(1, n_values + 1)))
    return cut


#: the paired differences the tables state: sweep -> pairs of (line, line it is compared against); on the kappa sweep,
#: every line's kappa=10 against its kappa=1
CONTRASTS: dict[str, list[tuple[str, str]]] = {
    "bandwidth": [("AVO kappa=10", "AVO kappa=1 (no circular)"), ("NAV1 kappa=10", "NAV1 kappa=1 (no circular)")],
    "episodes": [("AVO kappa=10", "AVO kappa=1 (no circular)"), ("TRA kappa=10", "TRA kappa=1 (no circular)")],
    "mining": [("TRA mining", "TRA no mining"), ("TRA mining, no early stopping", "TRA no mining, no early stopping")],
}


def protocol_seeds(n: int) -> list[int]:
    """``n`` seeds: the sealed ones under ``benchmarks.report --final``, tuning seeds 0, 1, ... otherwise."""
    return run_seeds(n)


# --- data ------------------------------------------------------------------------------------------


def first_episodes(data: dict[str, Any], n: int) -> dict[str, Any]:
    """The first ``n`` episodes of a recording (episode ``i`` of ``record(seed=s)`` is seeded ``s + i``, so this is
    exactly what ``record(n, seed=s)`` gives)."""
    starts = np.flatnonzero(data["episode_starts"])
    total = len(data["actions"])
    end = int(starts[n]) if n < len(starts) else total
    return {k: (v[:end] if isinstance(v, np.ndarray) and len(v) == total else v) for k, v in data.items()}


def select(data: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """The samples where ``mask`` holds, with the per-step arrays cut alike and an episode start at each episode's
    first kept sample (so that the learners' validation split still holds out whole episodes)."""
    keep = np.flatnonzero(mask)
    if keep.size == 0:
        raise ValueError("select: the mask keeps no sample")
    episode = np.cumsum(data["episode_starts"]) - 1
    kept_episode = episode[keep]
    starts = np.concatenate([[True], kept_episode[1:] != kept_episode[:-1]])
    n = len(data["actions"])
    out = {k: (v[keep] if isinstance(v, np.ndarray) and len(v) == n else v) for k, v in data.items()}
    out["episode_starts"] = starts
    return out


def record_annotated(n_episodes: int, seed: int) -> dict[str, Any]:
    """
    :func:`sb3_hdc.envs.demonstrations.record` of LidarAvoid-v0 (the same episodes, observations and actions), with per step
    the ``bearing`` (degrees in ``[0, 360)``, robot frame, counter-clockwise from ahead) and ``distance`` (m, robot
    centre to surface) of the nearest obstacle when the robot saw the observation.
    """

    def nearest(env: Any) -> dict[str, float]:
        bearing, distance = nearest_obstacle(env.unwrapped)
        return {"bearing": bearing, "distance": distance}

    data = demonstrations.record(AVO, n_episodes, seed=seed, annotate=nearest)
    return {
        "observations": data["observations"],
        "actions": data["actions"],
        "episode_starts": data["episode_starts"],
        **data["annotations"],
    }


def nearest_obstacle(env: Any) -> tuple[float, float]:
    """Bearing (degrees, robot frame) and surface distance (m) of the obstacle nearest to the robot."""
    robot = np.array(env.robot.position)
    offsets = [np.array(body.position) - robot for body in env.obstacles]
    offset = min(offsets, key=lambda o: float(np.hypot(*o)))
    bearing = (math.degrees(math.atan2(offset[1], offset[0]) - env.robot.heading)) % 360.0
    return bearing, float(np.hypot(*offset)) - OBSTACLE_RADIUS


def trained_sector(bearing: np.ndarray, width: float) -> np.ndarray:
    """True where a bearing lies in a trained sector: sectors of ``width`` degrees from 0, alternately trained and held
    out (the first one trained)."""
    return (np.floor(np.asarray(bearing) / width).astype(np.int64) % 2) == 0


# --- learning and scoring -------------------------------------------------------------------------


def fit_hdc(
    task: str,
    data: dict[str, Any],
    seed: int,
    kappa: int,
    bandwidth: float,
    mining: bool = True,
    epochs: int = 20,
    dim: int = 10_000,
    selection: str = "validation",
) -> HDCImitation:
    """
    HDC-IL with the given circular-encoder settings (the package's defaults otherwise).

    :param selection: ``"validation"`` (the package's: keep the epoch with the best accuracy on the validation split)
        or ``"none"`` (``validation_fraction=0``: train on every episode and keep the epoch with the best training
        accuracy, which is about the last: Algorithm 1 run for a fixed number of epochs)
    """
    return HDCImitation(
        task,
        seed=seed,
        negative_action=protocol.task_facts(task).stop_action,
        hard_negative_mining=mining,
        validation_fraction={"validation": 0.1, "none": 0.0}[selection],
        policy_kwargs=dict(dim=dim, kappa=kappa, encoder_kwargs=dict(bandwidth=bandwidth)),
    ).learn(data, epochs=epochs)


def predict(model: Any, observations: np.ndarray) -> np.ndarray:
    """Actions for a batch of observations (HDC-IL encodes each distinct scan once)."""
    if isinstance(model, HDCImitation):
        with th.no_grad(), torch_threads(model.n_threads):
            indices = model.policy.decide(model.policy.encoder.encode_sequence(observations))
            return model.policy.to_env_actions(indices).cpu().numpy()
    return np.asarray(model.predict(observations)[0]).reshape(-1)


def scores(labels: np.ndarray, predicted: np.ndarray, negative: int | None) -> dict[str, float]:
    """Plain, negative-aware and move accuracy (plain accuracy on the samples not labelled ``negative``; NaN if none)."""
    labels, predicted = np.asarray(labels), np.asarray(predicted).reshape(-1)
    moves = labels != negative
    return {
        "accuracy": accuracy(labels, predicted),
        "negative_aware_accuracy": negative_aware_accuracy(labels, predicted, negative),
        "move_accuracy": accuracy(labels[moves], predicted[moves]) if moves.any() else float("nan"),
    }


def interval(values: Sequence[float], digits: int = 1) -> str:
    """``mean [low, high]`` in percent, '-' where there are no finite values."""
    finite = [100 * v for v in values if np.isfinite(v)]
    return protocol.format_interval(finite, digits) if finite else "-"


def paired(ours: Sequence[float], theirs: Sequence[float]) -> str:
    """The mean per-seed difference in points with the Student-t interval of the per-seed differences."""
    mean, low, high = protocol.mean_interval(100 * (np.asarray(ours) - np.asarray(theirs)))
    return f"{mean:+.1f} [{low:+.1f}, {high:+.1f}]"


# --- the sweeps ------------------------------------------------------------------------------------


def run_sweeps(
    seeds: Sequence[int],
    sweeps: Sequence[str] = tuple(SWEEPS),
    epochs: int = 20,
    dim: int = 10_000,
    sweep_defs: dict[str, Sweep] | None = None,
    train_episodes: dict[str, int] | None = None,
    test_episodes: dict[str, int] | None = None,
) -> dict[str, Any]:
    """
    HDC-IL on every point of the sweeps, for every seed, on the same demonstrations (a setting shared by two sweeps is
    trained once).

    :param seeds: run seeds (each gives training and test seeds: :func:`~benchmarks.imitation_quality.seeds_for`)
    :param sweeps: names of :data:`SWEEPS` to run
    :param sweep_defs: the sweeps (default :data:`SWEEPS`; the smoke test passes tiny ones)
    :param train_episodes: training episodes per task where a sweep does not vary them (default
        :data:`~benchmarks.imitation_quality.TASKS`)
    :param test_episodes: test episodes per task (default :data:`~benchmarks.imitation_quality.TEST_EPISODES`)
    :return: ``runs`` (one record per sweep point, line and seed), ``majority`` (task, episodes, seed -> reference
        scores), ``seconds`` (per sweep; settings met before are not trained again)
    """
    sweep_defs = sweep_defs or SWEEPS
    train_episodes = {**TASKS, **(train_episodes or {})}
    test_episodes = {**TEST_EPISODES, **(test_episodes or {})}
    tasks = sorted({task for name in sweeps for task, _ in sweep_defs[name].lines.values()})
    swept = [v for n in sweeps if sweep_defs[n].x == "episodes" for v in sweep_defs[n].values]
    most = {t: max([train_episodes[t], *swept]) for t in tasks}
    data, test = {}, {}
    start = time.perf_counter()
    for task in tasks:
        for seed in seeds:
            data[task, seed] = demonstrations.record(task, most[task], seed=seeds_for(seed)["train"])
            test[task, seed] = demonstrations.record(task, test_episodes[task], seed=seeds_for(seed)["test"])
    seconds: dict[str, float] = {"recording": time.perf_counter() - start}
    cache: dict[tuple, dict[str, float]] = {}
    majority: dict[str, dict[str, float]] = {}
    runs = []
    for name in sweeps:
        sweep, start = sweep_defs[name], time.perf_counter()
        for line, (task, fixed) in sweep.lines.items():
            negative = protocol.task_facts(task).stop_action
            for value in sweep.values:
                settings = {**BASE, "episodes": train_episodes[task], **fixed, sweep.x: value}
                for seed in seeds:
                    key = (task, seed, *sorted(settings.items()))
                    train = first_episodes(data[task, seed], settings["episodes"])
                    if key not in cache:
                        model = fit_hdc(
                            task,
                            train,
                            seed,
                            settings["kappa"],
                            settings["bandwidth"],
                            settings["mining"],
                            epochs,
                            dim,
                            settings["selection"],
                        )
                        best = max(model.epoch_log, key=lambda r: r["val_accuracy"])  # the epoch learn() kept
                        labels = test[task, seed]["actions"]
                        predicted = predict(model, test[task, seed]["observations"])
                        cache[key] = {
                            **scores(labels, predicted, negative),
                            "train_accuracy": best["train_accuracy"],
                            "best_epoch": best["epoch"],
                            "stop_rate": float(np.mean(predicted == negative)),
                            "train_seconds": model.train_seconds,
                            "train_samples": len(train["actions"]),
                            "test_samples": len(labels),
                        }
                        print(
                            f"{name:9} {line:26} {sweep.x}={value:<5} seed {seed}: acc {cache[key]['accuracy']:.3f} "
                            f"NA {cache[key]['negative_aware_accuracy']:.3f} move {cache[key]['move_accuracy']:.3f} "
                            f"({model.train_seconds:.1f}s)",
                            flush=True,
                        )
                    reference = f"{task}|{settings['episodes']}|{seed}"
                    if reference not in majority:
                        constant = np.full(len(test[task, seed]["actions"]), majority_action(train["actions"]))
                        majority[reference] = scores(test[task, seed]["actions"], constant, negative)
                    runs.append({"sweep": name, "line": line, "task": task, "seed": seed, **settings, **cache[key]})
        seconds[name] = time.perf_counter() - start
    return {"runs": runs, "majority": majority, "seconds": seconds, "train_episodes": train_episodes}


def point(runs: list[dict], name: str, line: str, x: str, value: Any, metric: str) -> list[float]:
    """One metric of one sweep point and line, per seed (in seed order)."""
    chosen = [r for r in runs if r["sweep"] == name and r["line"] == line and r[x] == value]
    return [r[metric] for r in sorted(chosen, key=lambda r: r["seed"])]


def sweep_table(result: dict[str, Any], sweep_defs: dict[str, Sweep] | None = None) -> str:
    """Markdown tables of the sweeps: each point and line, the majority-class row, and the stated paired differences."""
    sweep_defs, runs, lines = sweep_defs or SWEEPS, result["runs"], []
    for name in dict.fromkeys(r["sweep"] for r in runs):
        sweep = sweep_defs[name]
        lines += [
            f"\n**Sweep: {name}** (HDC-IL; fixed: {BASE} unless the line says otherwise; training episodes "
            f"{ {t: result['train_episodes'][t] for t, _ in sweep.lines.values()} } unless swept)\n",
            f"| line | {sweep.x} | accuracy | negative-aware acc | move accuracy | train acc | predicts stop | "
            "epoch kept | majority-class acc |",
            "|---" * 9 + "|",
        ]
        for line, (task, _) in sweep.lines.items():
            for value in sweep.values:
                chosen = sorted(
                    [r for r in runs if r["sweep"] == name and r["line"] == line and r[sweep.x] == value],
                    key=lambda r: r["seed"],
                )
                reference = [result["majority"][f"{task}|{r['episodes']}|{r['seed']}"]["accuracy"] for r in chosen]
                cells = " | ".join(interval([r[m] for r in chosen]) for m in (*METRICS, *DIAGNOSTICS))
                kept = "/".join(str(r["best_epoch"]) for r in chosen)
                lines.append(f"| {line} | {value} | {cells} | {kept} | {interval(reference)} |")
        if name == "kappa" and {1, 10} <= set(sweep.values):
            pairs = [(line, 10, line, 1) for line in sweep.lines]
        else:
            pairs = [
                (ours, None, theirs, None) for ours, theirs in CONTRASTS.get(name, []) if {ours, theirs} <= set(sweep.lines)
            ]
        if pairs:
            lines += [
                "\nPaired differences over seeds (points, mean [95% Student-t interval]; verdict from the two means):\n",
                f"| difference | {sweep.x} | accuracy | negative-aware acc | move accuracy | verdict (accuracy) |",
                "|---" * 6 + "|",
            ]
            for ours, ours_x, theirs, theirs_x in pairs:
                for value in sweep.values if ours_x is None else [ours_x]:
                    mine = {m: point(runs, name, ours, sweep.x, value, m) for m in METRICS}
                    other = {
                        m: point(runs, name, theirs, sweep.x, value if theirs_x is None else theirs_x, m) for m in METRICS
                    }
                    cells = " | ".join(paired(mine[m], other[m]) for m in METRICS)
                    said = protocol.verdict(mine["accuracy"], other["accuracy"])
                    what = f"{ours} minus {theirs}" if ours_x is None else f"{ours}: kappa={ours_x} minus kappa={theirs_x}"
                    lines.append(f"| {what} | {value if ours_x is None else '-'} | {cells} | {said} |")
    return "\n".join(lines) + "\n"


# --- held-out bearings ---------------------------------------------------------------------------


def run_held_out(
    seeds: Sequence[int],
    widths: Sequence[float] = SECTOR_WIDTHS,
    epochs: int = 20,
    dim: int = 10_000,
    episodes: dict[str, int] | None = None,
    methods: dict[str, int | None] | None = None,
    bc_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """
    The held-out-bearing test on LidarAvoid-v0 (see the module docstring).

    :param widths: sector widths (degrees), alternately trained and held out
    :param episodes: ``train`` and ``test`` episodes (default :data:`HELD_OUT_EPISODES`)
    :param methods: name -> HDC-IL kappa, or None for BC (default :data:`HELD_OUT_METHODS`)
    :param bc_kwargs: further :class:`~sb3_hdc.BehaviorCloning` arguments (the smoke test caps its epochs)
    :return: ``runs`` (one record per width, training set, method and seed: scores on the held-out and the trained
        sectors of the test episodes, all and near samples), ``seconds``, ``episodes``
    """
    episodes = {**HELD_OUT_EPISODES, **(episodes or {})}
    methods = HELD_OUT_METHODS if methods is None else methods
    negative = protocol.task_facts(AVO).stop_action
    start, runs = time.perf_counter(), []
    for seed in seeds:
        train_all = record_annotated(episodes["train"], seeds_for(seed)["train"])
        test = record_annotated(episodes["test"], seeds_for(seed)["test"])
        near = test["distance"] < AvoidExpert.trigger
        # the same learners on all bearings of half the training episodes: about as many samples as a trained half
        training_sets = {"all bearings": first_episodes(train_all, max(1, episodes["train"] // 2))}
        for width in widths:
            training_sets[f"sectors {width:g}"] = select(train_all, trained_sector(train_all["bearing"], width))
        models: dict[tuple[str, str], Any] = {}
        for set_name, train in training_sets.items():
            for method, kappa in methods.items():
                if kappa is None:
                    model = BehaviorCloning(AVO, seed=seed, negative_action=negative, **(bc_kwargs or {})).learn(train)
                else:
                    model = fit_hdc(AVO, train, seed, kappa, BASE["bandwidth"], True, epochs, dim)
                models[set_name, method] = (model, len(train["actions"]))
            models[set_name, "majority class"] = (majority_action(train["actions"]), len(train["actions"]))
        predictions = {
            key: (np.full(len(test["actions"]), model) if isinstance(model, int) else predict(model, test["observations"]), n)
            for key, (model, n) in models.items()
        }
        for width in widths:
            held = ~trained_sector(test["bearing"], width)
            for set_name in ("all bearings", f"sectors {width:g}"):
                for method in (*methods, "majority class"):
                    predicted, n_train = predictions[set_name, method]
                    record: dict[str, Any] = {"width": width, "training": set_name, "method": method, "seed": seed}
                    for part, mask in (("held_out", held), ("trained", ~held)):
                        for subset, sub_mask in (("all", mask), ("near", mask & near)):
                            if sub_mask.any():
                                got = scores(test["actions"][sub_mask], predicted[sub_mask], negative)
                            else:
                                got = dict.fromkeys(METRICS, float("nan"))
                            record.update({f"{part}_{subset}_{k}": v for k, v in got.items()})
                            record[f"{part}_{subset}_samples"] = int(sub_mask.sum())
                    record["train_samples"] = n_train
                    runs.append(record)
                    print(
                        f"held-out width {width:g} {set_name:13} {method:29} seed {seed}: held-out near acc "
                        f"{record['held_out_near_accuracy']:.3f} (trained-sector near {record['trained_near_accuracy']:.3f}) "
                        f"held-out acc {record['held_out_all_accuracy']:.3f} "
                        f"NA {record['held_out_all_negative_aware_accuracy']:.3f}",
                        flush=True,
                    )
    return {"runs": runs, "seconds": time.perf_counter() - start, "episodes": episodes}


def held_out_table(result: dict[str, Any]) -> str:
    """Markdown table of the held-out-bearing test, with the paired differences of circular against independent bases."""
    runs = result["runs"]
    lines = [
        "\n**Held-out bearings** (LidarAvoid-v0; trained on the training episodes' samples in trained sectors, or on all "
        "bearings of half the episodes; scored on test episodes; 'near': obstacle within 1.5 m, where the expert decides)\n",
        "| sector width | trained on | method | held-out near acc | held-out acc | held-out negative-aware | "
        "held-out near move acc | trained-sector near acc | train samples | held-out near samples |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    methods = list(dict.fromkeys(r["method"] for r in runs))
    for width in dict.fromkeys(r["width"] for r in runs):
        for training in ("all bearings", f"sectors {width:g}"):
            for method in methods:
                chosen = sorted(
                    [r for r in runs if r["width"] == width and r["training"] == training and r["method"] == method],
                    key=lambda r: r["seed"],
                )
                keys = (
                    "held_out_near_accuracy",
                    "held_out_all_accuracy",
                    "held_out_all_negative_aware_accuracy",
                    "held_out_near_move_accuracy",
                    "trained_near_accuracy",
                )
                cells = " | ".join(interval([r[k] for r in chosen]) for k in keys)
                counts = (
                    f"{np.mean([r['train_samples'] for r in chosen]):.0f} | "
                    f"{np.mean([r['held_out_near_samples'] for r in chosen]):.0f}"
                )
                lines.append(f"| {width:g} | {training} | {method} | {cells} | {counts} |")

    def values(width: float, training: str, method: str, key: str) -> list[float]:
        chosen = [r for r in runs if r["width"] == width and r["training"] == training and r["method"] == method]
        return [r[key] for r in sorted(chosen, key=lambda r: r["seed"])]

    circular, independent = "HDC-IL kappa=10", "HDC-IL kappa=1 (no circular)"
    if circular in methods and independent in methods:
        lines += [
            "\nPaired over seeds (points, mean [95% Student-t interval]), on the held-out near samples:\n",
            "| sector width | kappa=10 minus kappa=1, sectors | kappa=10 minus kappa=1, all bearings | "
            "cost of holding out, kappa=10 | cost of holding out, kappa=1 | verdict kappa=10 vs kappa=1 (sectors) |",
            "|---|---|---|---|---|---|",
        ]
        key = "held_out_near_accuracy"
        for width in dict.fromkeys(r["width"] for r in runs):
            sectors = f"sectors {width:g}"
            cells = [
                paired(values(width, sectors, circular, key), values(width, sectors, independent, key)),
                paired(values(width, "all bearings", circular, key), values(width, "all bearings", independent, key)),
                paired(values(width, sectors, circular, key), values(width, "all bearings", circular, key)),
                paired(values(width, sectors, independent, key), values(width, "all bearings", independent, key)),
                protocol.verdict(values(width, sectors, circular, key), values(width, sectors, independent, key)),
            ]
            lines.append(f"| {width:g} | {' | '.join(cells)} |")
    return "\n".join(lines) + "\n"


# --- what the encoding does to an obstacle moved across beams --------------------------------------


def bearing_similarity(
    kappas: Sequence[int] = SIMILARITY_KAPPAS,
    shifts: Sequence[float] = SHIFTS,
    distance: float = AvoidExpert.trigger,
    bandwidth: float = BASE["bandwidth"],
    dim: int = 10_000,
    n_encoders: int = 3,
    n_bearings: int = 8,
) -> dict[str, Any]:
    """
    The similarity ``<H, H'> / D`` of the frame hypervectors of two noise-free scans of LidarAvoid-v0 that differ only
    in the obstacle's bearing (robot at the arena centre, obstacle surface ``distance`` m away), against the bearing
    shift, for each kappa: how far the encoding carries what it learned at one bearing to the next ones.

    :return: ``similarity`` (kappa -> mean over bearings and encoder seeds, per shift), ``shifts``, ``raw_distance``
        (the scans' Euclidean distance / max range, per shift), ``obstacle_width_deg`` (the obstacle's angular width)
    """
    env = gym.make(AVO, noise=False, dropout=0.0)
    env.reset(seed=0, options={"robot_pose": (env.unwrapped.width / 2, env.unwrapped.height / 2)})
    world = env.unwrapped
    robot = np.array(world.robot.position)

    def scan(bearing: float) -> np.ndarray:
        angle = math.radians(bearing)
        offset = (distance + OBSTACLE_RADIUS) * np.array([math.cos(angle), math.sin(angle)])
        world.obstacles[0].position = tuple(robot + offset)
        return world._scan().astype(np.float32)  # the LiDAR's reading of the scene as placed (no step, no physics)

    starts = [10.0 + 360.0 * i / n_bearings for i in range(n_bearings)]
    scans = {(b, s): scan(b + s) for b in starts for s in shifts}
    env.close()
    max_range = float(env.observation_space.high.max())
    raw = [float(np.mean([np.linalg.norm(scans[b, s] - scans[b, 0]) / max_range for b in starts])) for s in shifts]
    similarity: dict[str, list[float]] = {}
    with th.random.fork_rng():
        for kappa in kappas:
            values = np.zeros((n_encoders, len(starts), len(shifts)))
            for e in range(n_encoders):
                th.manual_seed(e)
                encoder = CircularEncoder(world.lidar.n_beams, dim=dim, kappa=kappa, bandwidth=bandwidth, max_range=max_range)
                for i, b in enumerate(starts):
                    frames = encoder.encode_frames(th.as_tensor(np.stack([scans[b, s] for s in shifts])))
                    values[e, i] = (frames @ frames[0] / dim).numpy()
            similarity[str(kappa)] = values.mean(axis=(0, 1)).tolist()
    width = 2 * math.degrees(math.asin(OBSTACLE_RADIUS / (distance + OBSTACLE_RADIUS)))
    return {"similarity": similarity, "shifts": list(shifts), "raw_distance": raw, "obstacle_width_deg": width}


def similarity_table(result: dict[str, Any]) -> str:
    shifts = result["shifts"]
    lines = [
        f"\n**Encoding similarity** of an obstacle at 1.5 m moved by a bearing shift (frame hypervectors, bandwidth "
        f"{BASE['bandwidth']}; the obstacle spans {result['obstacle_width_deg']:.1f} degrees)\n",
        "| kappa | " + " | ".join(f"{s:g} deg" for s in shifts) + " |",
        "|---" * (len(shifts) + 1) + "|",
    ]
    for kappa, values in result["similarity"].items():
        lines.append(f"| {kappa} | " + " | ".join(f"{v:.2f}" for v in values) + " |")
    lines.append("| (scan distance / 12 m) | " + " | ".join(f"{v:.2f}" for v in result["raw_distance"]) + " |")
    return "\n".join(lines) + "\n"


# --- the figure ------------------------------------------------------------------------------------


def _band(axis: Any, xs: Sequence[float], per_x: list[list[float]], label: str, style: str = "-", color: Any = None) -> Any:
    """Mean over seeds with its 95% Student-t band, in percent."""
    stats = np.array([protocol.mean_interval([100 * v for v in vs if np.isfinite(v)]) for vs in per_x])
    (line,) = axis.plot(xs, stats[:, 0], style, marker="o", ms=3, label=label, color=color)
    axis.fill_between(xs, stats[:, 1], stats[:, 2], alpha=0.15, color=line.get_color())
    return line.get_color()


def plot(
    sweeps: dict[str, Any] | None,
    held_out: dict[str, Any] | None,
    similarity: dict[str, Any] | None,
    path: Path,
    sweep_defs: dict[str, Sweep] | None = None,
) -> None:
    """One panel per sweep and metric (rows: plain, negative-aware accuracy), then the held-out-bearing test and the
    encoding similarity; mean over seeds with 95% Student-t bands; dotted: the majority class."""
    sweep_defs = sweep_defs or SWEEPS
    figure, axes = plt.subplots(3, 4, figsize=(21, 13.5))
    if sweeps is not None:
        runs = sweeps["runs"]
        names = list(dict.fromkeys(r["sweep"] for r in runs))[:4]
        for column, name in enumerate(names):
            sweep = sweep_defs[name]
            for row, (metric, label) in enumerate(
                (("accuracy", "plain accuracy (%)"), ("negative_aware_accuracy", "negative-aware accuracy (%)"))
            ):
                axis = axes[row, column]
                for line in sweep.lines:
                    chosen = [
                        [r for r in runs if r["sweep"] == name and r["line"] == line and r[sweep.x] == v] for v in sweep.values
                    ]
                    color = _band(axis, range(len(sweep.values)), [[r[metric] for r in rs] for rs in chosen], line)
                    if metric == "accuracy":
                        majority = sweeps["majority"]
                        means = [
                            100 * np.mean([majority[f"{r['task']}|{r['episodes']}|{r['seed']}"]["accuracy"] for r in rs])
                            for rs in chosen
                        ]
                        axis.plot(range(len(sweep.values)), means, ":", color=color, alpha=0.7)
                axis.set_xticks(range(len(sweep.values)), [str(v) for v in sweep.values])
                axis.set_xlabel(sweep.x + (" (1 = no circular encoding)" if sweep.x == "kappa" else ""))
                axis.set_ylabel(label)
                axis.set_title(f"{name} sweep, test episodes (dotted: majority class)", fontsize=9)
                axis.legend(fontsize=7)
    if held_out is not None:
        runs = held_out["runs"]
        widths = list(dict.fromkeys(r["width"] for r in runs))
        methods = list(dict.fromkeys(r["method"] for r in runs))
        panels = (
            ("held_out_near_accuracy", "held-out bearings, obstacle near: accuracy (%)"),
            ("held_out_all_accuracy", "held-out bearings, all samples: accuracy (%)"),
            ("held_out_all_negative_aware_accuracy", "held-out bearings: negative-aware accuracy (%)"),
        )
        for column, (key, label) in enumerate(panels):
            axis = axes[2, column]
            for method in methods:
                per_x = [
                    [r[key] for r in runs if r["width"] == w and r["method"] == method and r["training"] != "all bearings"]
                    for w in widths
                ]
                color = _band(axis, range(len(widths)), per_x, method)
                full = [
                    [r[key] for r in runs if r["width"] == w and r["method"] == method and r["training"] == "all bearings"]
                    for w in widths
                ]
                axis.plot(range(len(widths)), [100 * np.mean(v) for v in full], "--", color=color, alpha=0.6)
            axis.set_xticks(range(len(widths)), [f"{w:g}" for w in widths])
            axis.set_xlabel("sector width (degrees), alternately trained and held out")
            axis.set_ylabel(label)
            axis.set_title("held-out bearings, LidarAvoid-v0 (dashed: trained on all bearings)", fontsize=9)
            axis.legend(fontsize=7)
    if similarity is not None:
        axis = axes[2, 3]
        for kappa, values in similarity["similarity"].items():
            axis.plot(similarity["shifts"], values, marker="o", ms=3, label=f"kappa={kappa}")
        axis.axvline(similarity["obstacle_width_deg"], color="grey", ls=":", label="obstacle's angular width")
        axis.set_xscale("symlog", linthresh=1)
        axis.set_xlim(0, 1.1 * max(similarity["shifts"]))
        axis.set_xticks([s for s in similarity["shifts"] if s in (0, 1, 2, 5, 10, 20, 45, 90, 180)])
        axis.set_xticklabels([f"{s:g}" for s in similarity["shifts"] if s in (0, 1, 2, 5, 10, 20, 45, 90, 180)])
        axis.set_xlabel("bearing shift of the obstacle (degrees)")
        axis.set_ylabel("frame hypervector similarity <H, H'> / D")
        axis.set_title("what the encoding carries to neighbouring bearings (obstacle at 1.5 m)", fontsize=9)
        axis.legend(fontsize=7)
    for axis in axes.flat:
        if not axis.has_data():
            axis.set_visible(False)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=80)
    plt.close(figure)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=3, help="runs, with tuning seeds 0, 1, ...")
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--dim", type=int, default=10_000, help="hypervector dimension D")
    parser.add_argument("--parts", default=",".join(PARTS), help=f"parts to run, of {','.join(PARTS)}")
    parser.add_argument("--sweeps", default=",".join(SWEEPS), help="which of the sweeps")
    parser.add_argument("--resume", action="store_true", help="take the parts not run from the saved result file")
    parser.add_argument("--figure", type=Path, default=FIGURE)
    args = parser.parse_args(argv)
    th.set_num_threads(1)  # one core: the machine is shared
    parts, seeds = [p for p in args.parts.split(",") if p], protocol_seeds(args.seeds)
    if any(part not in PARTS for part in parts):
        parser.error(f"--parts takes names of {', '.join(PARTS)} (none, with --resume: redraw from the saved file)")
    protocol_used = {"seeds": seeds, "epochs": args.epochs, "dim": args.dim, "base": BASE, "test_episodes": TEST_EPISODES}
    result: dict[str, Any] = dict.fromkeys(PARTS)
    saved = RESULTS / "ablation_sweeps.json"
    if args.resume and saved.is_file():
        previous = json.loads(saved.read_text())
        if previous.get("protocol") != json.loads(json.dumps(protocol_used)):
            raise SystemExit(f"{saved} was made under another protocol ({previous.get('protocol')}); run without --resume")
        result.update({part: previous.get(part) for part in PARTS if part not in parts})
    if "sweeps" in parts:
        result["sweeps"] = run_sweeps(seeds, args.sweeps.split(","), args.epochs, args.dim)
    if "held_out" in parts:
        result["held_out"] = run_held_out(seeds, epochs=args.epochs, dim=args.dim)
    if "similarity" in parts:
        start = time.perf_counter()
        result["similarity"] = {**bearing_similarity(dim=args.dim), "seconds": time.perf_counter() - start}
    sweeps, held_out, similarity = (result[part] for part in PARTS)
    tables = [
        table(part_result)
        for table, part_result in ((sweep_table, sweeps), (held_out_table, held_out), (similarity_table, similarity))
        if part_result is not None
    ]
    timing = {**(sweeps or {}).get("seconds", {}), **({"held_out": held_out["seconds"]} if held_out else {})}
    if similarity:
        timing["similarity"] = similarity["seconds"]
    text = (
        "".join(tables)
        + "\nSeconds per part (settings met in an earlier sweep are not retrained): "
        + ", ".join(f"{k} {v:.0f}" for k, v in timing.items())
    )
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "ablation_sweeps.md").write_text(text + "\n")
    plot(sweeps, held_out, similarity, args.figure)
    print(f"written to {save_result('ablation_sweeps', {**result, 'protocol': protocol_used})} and {args.figure}")


if __name__ == "__main__":
    main()
