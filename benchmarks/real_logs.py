"""
Imitation on real robots' logs: HDC-IL, BC (3x512), single-pass HDC and the majority class, on the TUNING part of
each log (its first half, in time order): trained on the part's first 80%, scored on its last 20%, as a robot meets
its future. Beside it, why HDC-IL memorises real scans: the median cosine of the encodings of consecutive scans
(a few centimetres apart) and of scans 300 apart, and the mean range change between consecutive scans.

    python -m benchmarks.real_logs --carmen freiburg-079-corrected.log aces-corrected.log \\
        --breezyslam exp1.dat exp2.dat --rorb game_dat.out [--fill neighbours] [--seeds 0,1,2]

The logs are not in the repository (their licences do not allow it; docs/reproducing-the-paper.md says where they
are): CARMEN logs of the Radish datasets (SICK LMS, 180 degrees) through ``sb3_hdc.imitation.from_carmen``, and the
BreezySLAM / CoreSLAM logs (Hokuyo URG-04LX, 240 degrees, 682 beams, wheel ticks per scan) through the reader below.
Labels: the differential table of ``actions_from_velocities`` on the motion to the next scan. The scoring parts
(each log's second half) and seeds from 100 on are the report's: this script refuses those seeds, since its
settings are chosen on what it prints.

``--rorb``: the human demonstrations of the RORB grid task from the older HDC robot work the paper compares
against (its [13]; Menon et al.'s ``hd_recall_2d_nav``, ``data/game_dat.out``: 1,001 moves of a person playing,
per row four obstacle flags, the goal offset in x and y (-9..9), the last move and the move made, 0-3), as
``MultiDiscrete([2, 2, 2, 2, 19, 19, 4])`` categories. Its scoring part is the issue's split, rows 800 on (learned
from the first 800); its tuning part is the first 800 rows, learned from their first 640.
"""

import argparse
import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from benchmarks.imitation_quality import target_text
from benchmarks.seeds import FIRST_SEED, check_tuning_seeds
from sb3_hdc.deploy.lidar_adapters import FILLS, from_laserscan
from sb3_hdc.encoders import make_encoder
from sb3_hdc.envs.kinematics import N_ACTIONS
from sb3_hdc.evaluation import format_interval, mean_interval
from sb3_hdc.imitation import BehaviorCloning, HDCImitation, SinglePassHDC, accuracy, actions_from_velocities, from_carmen

#: BreezySLAM's robot (its examples' mines.py): wheel radius (m), half axle (m), ticks per wheel turn
WHEEL_RADIUS, HALF_AXLE, TICKS_PER_TURN = 0.077, 0.165, 4000
URG_BEAMS, URG_FOV, URG_RANGE = 682, math.radians(240), (0.02, 5.6)


def from_breezyslam(path: str | Path, history: int = 7, fill: str = "neighbours") -> dict[str, Any]:
    """A BreezySLAM ``.dat`` log: per line a timestamp (us), two wheel tick counts (tokens 2, 3) and, from token 24,
    682 URG ranges (mm, 0 = no reading). Labels from the wheel odometry to the next scan (differential table)."""
    rows = [line.split() for line in Path(path).read_text().splitlines() if line.strip()]
    if not rows or len(rows[0]) < 24 + URG_BEAMS:
        raise ValueError(f"{path} is not a BreezySLAM log: expected lines of at least {24 + URG_BEAMS} numbers")
    times = np.array([float(row[0]) for row in rows]) * 1e-6
    ticks = np.array([[float(row[2]), float(row[3])] for row in rows])
    millimetres = np.array([[float(x) for x in row[24 : 24 + URG_BEAMS]] for row in rows])
    scans = np.stack(
        [
            from_laserscan(
                np.where(r > 0, r / 1000.0, np.nan), -URG_FOV / 2, URG_FOV / (URG_BEAMS - 1), *URG_RANGE, 720, 12.0, fill
            )
            for r in millimetres
        ]
    )
    wheels = np.diff(ticks, axis=0) * 2 * math.pi * WHEEL_RADIUS / TICKS_PER_TURN  # (T - 1, 2) metres, left and right
    dt = np.diff(times)
    velocities = np.stack(
        [wheels.mean(axis=1) / dt, np.zeros(len(dt)), (wheels[:, 1] - wheels[:, 0]) / (2 * HALF_AXLE) / dt], 1
    )
    actions = actions_from_velocities(velocities, "differential")
    frames = np.maximum(np.arange(len(actions))[:, None] - np.arange(history)[None, :], 0)  # newest first
    starts = np.zeros(len(actions), dtype=bool)
    starts[0] = True
    return {"observations": scans[frames].astype(np.float32), "actions": actions, "episode_starts": starts}


#: RORB's human demonstrations: the categories of each column, and the rows its scoring part starts at
RORB_SPACE, RORB_SCORING_START = spaces.MultiDiscrete([2, 2, 2, 2, 19, 19, 4]), 800


def from_rorb(path: str | Path) -> dict[str, Any]:
    """Menon et al.'s RORB ``game_dat.out``: rows of eight integers, the last the human's move (0-3)."""
    try:
        rows = np.loadtxt(path, delimiter=",", dtype=np.int64, ndmin=2)
    except ValueError as error:
        raise ValueError(f"{path} is not a RORB demonstration file (rows of 8 comma-separated integers): {error}") from None
    if rows.shape[1] != 8:
        raise ValueError(f"{path} is not a RORB demonstration file: rows of {rows.shape[1]} numbers, expected 8")
    observations = rows[:, :7].copy()
    observations[:, 4:6] += 9  # goal offsets -9..9 as categories 0..18
    if np.any(observations < 0) or np.any(observations >= RORB_SPACE.nvec) or not np.isin(rows[:, 7], range(4)).all():
        raise ValueError(f"{path}: values outside the RORB categories {RORB_SPACE}")
    starts = np.zeros(len(rows), dtype=bool)
    starts[0] = True
    return {"observations": observations, "actions": rows[:, 7], "episode_starts": starts, "rorb": True}


def tuning_part(data: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The log's first half (RORB: its first 800 rows), split in time: its first 80% to learn from, its last 20%
    to score on."""
    half = RORB_SCORING_START if data.get("rorb") else len(data["actions"]) // 2
    cut = int(0.8 * half)
    keys = ("observations", "actions", "episode_starts")
    train = {key: np.asarray(data[key][:cut]) for key in keys}
    test = {key: np.asarray(data[key][cut:half]).copy() for key in keys}
    test["episode_starts"][0] = True
    return train, test


def scoring_part(data: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """What the report scores: learned from the log's first 80% (RORB: its first 800 rows), scored on the rest, a
    stretch of the second half that tuning never scored on or learned from."""
    cut = RORB_SCORING_START if data.get("rorb") else int(0.8 * len(data["actions"]))
    keys = ("observations", "actions", "episode_starts")
    train = {key: np.asarray(data[key][:cut]) for key in keys}
    test = {key: np.asarray(data[key][cut:]).copy() for key in keys}
    test["episode_starts"][0] = True
    return train, test


PARTS = {"tuning": tuning_part, "scoring": scoring_part}


def similarity(observations: np.ndarray, bandwidth: float = 0.2, n: int = 600) -> dict[str, float]:
    """How alike the circular encoding finds consecutive scans, and scans 300 apart (newest scan, D = 4096)."""
    scans = observations[:n, :1]
    th.manual_seed(0)
    encoder = make_encoder(spaces.Box(0.0, 12.0, (1, scans.shape[2]), np.float32), "circular", dim=4096, bandwidth=bandwidth)
    encodings = encoder(th.as_tensor(scans)).numpy()
    encodings /= np.linalg.norm(encodings, axis=1, keepdims=True)
    return {
        "consecutive_cosine": float(np.median(np.sum(encodings[:-1] * encodings[1:], axis=1))),
        "cosine_300_apart": (
            float(np.median(np.sum(encodings[:-300] * encodings[300:], axis=1))) if len(encodings) > 300 else float("nan")
        ),
        "consecutive_range_change_m": float(np.median(np.abs(np.diff(scans[:, 0], axis=0)).mean(axis=1))),
    }


def learners(space: spaces.Space, n_actions: int, negative: int | None, seed: int) -> dict[str, Any]:
    actions = spaces.Discrete(n_actions)
    return {
        "HDC-IL": HDCImitation(observation_space=space, action_space=actions, negative_action=negative, seed=seed),
        "BC (3x512)": BehaviorCloning(observation_space=space, action_space=actions, negative_action=negative, seed=seed),
        "single-pass HDC": SinglePassHDC(observation_space=space, action_space=actions, seed=seed),
    }


def measure(logs: dict[str, dict[str, Any]], seeds: tuple[int, ...], part: str = "tuning") -> dict[str, Any]:
    """
    Every learner on every log, once per seed.

    :param logs: name -> demonstrations (:func:`from_breezyslam`, :func:`from_rorb`, ``from_carmen``)
    :param seeds: one run per seed (the scoring part: the report's sealed seeds)
    :param part: ``"tuning"`` (:func:`tuning_part`) or ``"scoring"`` (:func:`scoring_part`)
    :return: per log: sizes, class counts, the majority class's accuracy, per method the accuracy and fit CPU
        seconds of each seed, and (scans) how alike consecutive encodings are
    """
    results = {}
    for name, data in logs.items():
        train, test = PARTS[part](data)
        rorb = bool(data.get("rorb"))
        # RORB: four moves and no 'stop' to mine; the logs: the robot's nine actions, 'stop' the negative
        space = RORB_SPACE if rorb else spaces.Box(0.0, 12.0, train["observations"].shape[1:], np.float32)
        n_actions, negative = (4, None) if rorb else (N_ACTIONS, 0)
        majority = int(np.bincount(train["actions"], minlength=n_actions).argmax())
        rows: dict[str, list[float]] = {}
        fit: dict[str, list[float]] = {}
        for seed in seeds:
            for method, learner in learners(space, n_actions, negative, seed).items():
                start = time.process_time()
                learner.learn(train)
                fit.setdefault(method, []).append(time.process_time() - start)
                predicted = learner.predict(test["observations"], deterministic=True)[0]
                rows.setdefault(method, []).append(accuracy(test["actions"], predicted))
        results[name] = {
            "rorb": rorb,
            "n_train": len(train["actions"]),
            "n_test": len(test["actions"]),
            "class_counts": np.bincount(data["actions"], minlength=n_actions).tolist(),
            "majority": float(np.mean(test["actions"] == majority)),
            "accuracy": rows,
            "fit_cpu_seconds": fit,
            **({} if rorb else similarity(data["observations"])),
        }
    return results


def checks(results: dict[str, Any]) -> list[str]:
    """
    The issue's targets on each log, by the interval over seeds (never the means): HDC-IL at least BC - 2 points
    (the paired per-seed difference), at least the majority class + 5 points, + 10 where BC's whole interval clears
    the majority by 10; on RORB at least 0.85; the fit at least 5x faster than BC's (the per-seed ratio).
    """
    lines = []
    for name, r in results.items():
        hdc, bc = np.asarray(r["accuracy"]["HDC-IL"]), np.asarray(r["accuracy"]["BC (3x512)"])
        bars = [("HDC-IL - BC >= -2 points", 100 * (hdc - bc), -2.0)]
        if r["rorb"]:
            bars.append(("HDC-IL >= 0.85", 100 * hdc, 85.0))
        else:
            bars.append(("HDC-IL >= majority + 5", 100 * (hdc - r["majority"]), 5.0))
            if mean_interval(100 * (bc - r["majority"]))[1] >= 10:
                bars.append(("HDC-IL >= majority + 10 (BC clears it by 10)", 100 * (hdc - r["majority"]), 10.0))
        fits = r["fit_cpu_seconds"]
        bars.append(("fit >= 5x faster than BC's", np.asarray(fits["BC (3x512)"]) / np.asarray(fits["HDC-IL"]), 5.0))
        for text, values, target in bars:
            said = target_text(values, target, f"{target:g}")
            lines.append(f"- {name}: {text}: **{said}** ({format_interval(values, 2)})")
    return lines


def table(results: dict[str, Any]) -> list[str]:
    """The results as a markdown table: accuracy mean [95% interval] over seeds, fit CPU seconds (means)."""
    lines = [
        "| log | train / test | majority | HDC-IL | BC (3x512) | single-pass HDC | HDC-IL / BC fit CPU s | consecutive cos |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        cells = [format_interval(accuracy, 3) for accuracy in r["accuracy"].values()]
        hdc_fit, bc_fit = (float(np.mean(r["fit_cpu_seconds"][m])) for m in ("HDC-IL", "BC (3x512)"))
        alike = "(categories)"
        if "consecutive_cosine" in r:
            alike = (
                f"{r['consecutive_cosine']:.2f} (300 apart {r['cosine_300_apart']:.2f}; "
                f"|d range| {r['consecutive_range_change_m']:.2f} m)"
            )
        lines.append(
            f"| {name} | {r['n_train']} / {r['n_test']} | {r['majority']:.3f} | {' | '.join(cells)} | "
            f"{hdc_fit:.1f} / {bc_fit:.1f} ({bc_fit / hdc_fit:.1f}x) | {alike} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--carmen", nargs="*", default=[], help="CARMEN logs (FLASER + ODOM)")
    parser.add_argument("--breezyslam", nargs="*", default=[], help="BreezySLAM .dat logs")
    parser.add_argument("--rorb", default=None, help="RORB human demonstrations (game_dat.out)")
    parser.add_argument("--fill", choices=FILLS, default="neighbours", help="for dropped readings")
    parser.add_argument("--seeds", default="0,1,2", help=f"comma-separated, below {FIRST_SEED}")
    args = parser.parse_args()
    try:
        seeds = tuple(check_tuning_seeds([int(s) for s in args.seeds.split(",") if s]))
    except ValueError as error:
        parser.error(str(error))
    warnings.filterwarnings("ignore", category=UserWarning)
    th.set_num_threads(1)
    logs = {Path(p).name: from_carmen(p, fill=args.fill) for p in args.carmen}
    logs |= {Path(p).name: from_breezyslam(p, fill=args.fill) for p in args.breezyslam}
    if args.rorb:
        logs["RORB " + Path(args.rorb).name] = from_rorb(args.rorb)
    if not logs:
        parser.error("name at least one log (--carmen, --breezyslam or --rorb)")
    results = measure(logs, seeds)
    print(f"fill={args.fill}, seeds {seeds}: held-out accuracy on each log's tuning part, mean [95% interval] over seeds")
    print("\n".join(table(results)))
    print("\nThe issue's targets on the tuning parts (interval rule):")
    print("\n".join(checks(results)), flush=True)


if __name__ == "__main__":
    main()
