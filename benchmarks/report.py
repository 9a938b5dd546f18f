"""
The paper's evaluation (section V, Figures 5 and 6) on our simulator: writes RESULTS.md and its PNG
figures, every number from runs made by this script.

    python -m benchmarks.report --final               # the "short" budget (under 2 h) on sealed seeds, clean tree
    python -m benchmarks.report --budget tiny --out /tmp/report   # a smoke run on tuning seeds (the tests use it)
    python -m benchmarks.report --final --parts per,maps --resume   # redo some parts, reuse the others' results

Parts: ``il`` (Fig. 5a imitation, 6a ablations), ``il_fresh`` (the il part's per-task HDC-IL and BC on AVO and
TRA again, on ten seeds after the report's: the targets on those seeds and on all fifteen), ``experts`` (how
predictable the AVO and TRA experts' labels are, and what bounds imitation there: ``benchmarks/expert_predictability.py``),
``ablations`` (HDC-IL against kappa, bandwidth, episodes and mining, and on held-out bearings:
``benchmarks/ablation_sweeps.py``), ``rl`` (Fig. 5b: HDCQ and DQN with the paper's
3x512 MLP on AVO, TRA, NAV1 and NAV2 on a fixed map; ``--budget full`` adds HDCQ with uniform
replay and NAV2 on a new map each episode), ``nav2`` (HDCQ and DQN on both NAV2s at the rl part's
budget, drawn maps through the map curriculum of ``envs/curriculum.py``), ``nav2_ceiling``
(what hand-written policies score on NAV2: ``benchmarks/nav2_ceiling.py``), ``nav2_long`` (HDCQ on drawn
maps at five times that budget), ``efficiency`` (Fig. 5c: IL training time, RL
minibatch update time, decision latency), ``robot`` (the exported controller file: decision time,
size, load time, memory), ``categorical`` (GridNav-v0 as MultiDiscrete: HDC-IL with both encodings
against BC), ``per`` (Fig. 6: prioritized against uniform replay on
the fixed-map NAV2 at a longer budget), ``per_sparse`` (the same runs without reward shaping),
``maps`` (Fig. 6b-e: fixed-map NAV2 policy maps of HDCQ
with and without PER after several budgets; needs ``per``), ``classic`` (CartPole-v1, Acrobot-v1,
MountainCar-v0 at rl-zoo's step budgets, a section per task; not in the short budget; ``--classic-tasks`` picks
some, and the sections of the others stay as they stand),
``acrobot_readout`` (can HDCQ's hypervectors hold DQN's Acrobot policy: ``benchmarks/acrobot_readout.py``;
not in the short budget).
Every part follows the
protocol of :mod:`sb3_hdc.evaluation`: reference rows (always stop, random), sealed seeds from
``FIRST_SEED`` under ``--final`` alone (on a clean tree; ``benchmarks/sealed_seeds.json`` keeps which seeds each part
spent on which code), tuning seeds from 0 otherwise, 95% Student-t intervals over seeds. Each part's raw
results go to ``OUT/results/report/PART.json`` (``--resume`` reuses them; git keeps them, checkpoints
aside, so a clone can re-render and resume from the parts saved since they were kept); the section of
a part neither redone nor saved there (parts made before that) stays in RESULTS.md as it stands, with
its own provenance line.
"""

import os

# numpy's BLAS on one thread before numpy loads: the latency rows compare one-thread decisions, and the two
# training workers share the two cores (torch's threads are set per job, not by this)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import contextlib
import functools
import json
import platform
import re
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import torch as th
from tqdm import tqdm

from benchmarks import ablation_sweeps as ablation_bench
from benchmarks import acrobot_readout as acrobot_readout_bench
from benchmarks import busy_machine as busy_bench
from benchmarks import categorical as categorical_bench
from benchmarks import controller_speed as controller_bench
from benchmarks import env_speed as env_speed_bench
from benchmarks import expert_predictability as predictability_bench
from benchmarks import imitation_quality as il_bench
from benchmarks import imitation_speed as il_speed_bench
from benchmarks import latency as latency_bench
from benchmarks import nav2_ceiling as nav2_ceiling_bench
from benchmarks import real_logs as real_logs_bench
from benchmarks import seeds as seed_rules
from benchmarks import train_step as train_step_bench
from benchmarks.common import ROOT
from benchmarks.seeds import FIRST_SEED
from sb3_hdc import HDCQ, evaluation
from sb3_hdc.experiment import plot_learning_curves, reference_runs, run_job, summary_table
from sb3_hdc.imitation import from_carmen
from sb3_hdc.policy_maps import plot_policy_map, policy_map

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# NAV2 twice: on one fixed map (the paper's robot had one room) and on a new map each episode
LIDAR_RL_TASKS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2Fixed-v0", "LidarNav2-v0"]
RL_VARIANTS = ["HDCQ", "HDCQ-uniform", "DQN"]
ZOO_BUDGETS = {"CartPole-v1": 50_000, "Acrobot-v1": 100_000, "MountainCar-v0": 120_000}  # rl-zoo's n_timesteps
#: rl-zoo's published DQN scores at those budgets (its benchmark table), quoted beside ours
RL_ZOO_DQN = {"CartPole-v1": "500.0", "Acrobot-v1": "-76.6 ± 11.8", "MountainCar-v0": "-100.8 ± 9.9"}
#: Steps-to-score thresholds, fixed before the runs: the first evaluation at or above one (per seed) is "steps to score".
#: Survival tasks: steps survived of 300; navigation: the task's return (checkpoints); classic control: gymnasium's
#: reward_threshold.
THRESHOLDS = {
    "LidarAvoid-v0": 200.0,
    "LidarTrack-v0": 150.0,
    "LidarNav1-v0": 2.0,
    "LidarNav2Fixed-v0": 4.0,
    "LidarNav2-v0": 1.0,
    "CartPole-v1": 475.0,
    "Acrobot-v1": -100.0,
    "MountainCar-v0": -110.0,
}
PARTS = (
    "il",
    "il_fresh",
    "experts",
    "ablations",
    "rl",
    "nav2",
    "nav2_ceiling",
    "nav2_long",
    "efficiency",
    "robot",
    "categorical",
    "per",
    "per_sparse",
    "maps",
    "classic",
    "acrobot_readout",
    "real_logs",
)
BUDGETS = {
    "tiny": dict(
        seeds=1,
        parts=list(PARTS),
        il_tasks=["GridNav-v0"],
        il_episodes={"GridNav-v0": 6},
        il_test_episodes={"GridNav-v0": 4},
        il_epochs=2,
        il_closed_loop=1,
        il_fresh=dict(
            tasks=["LidarAvoid-v0"],
            seeds=1,
            seed_offset=1,
            episodes={"LidarAvoid-v0": 2},
            test_episodes={"LidarAvoid-v0": 1},
            epochs=2,
            closed_loop=1,
        ),
        rl_variants=RL_VARIANTS,
        rl_steps={"LidarNav1-v0": 1_200},
        rl_evaluations={"LidarNav1-v0": 2},
        rl_eval_episodes=1,
        nav2_steps={"LidarNav2-v0": 600},
        nav2_evaluations=1,
        nav2_long_steps={"LidarNav2-v0": 600},
        nav2_long_evaluations=1,
        nav2_ceiling=dict(
            tasks=["LidarNav2-v0"],
            seeds=1,
            episodes=1,
            il_episodes=(1, 2),
            il_epochs=1,
            il_test_episodes=1,
            bc_kwargs={"max_epochs": 2},
        ),
        map_budgets=[600, 1_200],
        map_resolution=1.0,
        per_steps={"LidarNav1-v0": 1_200},
        classic={"CartPole-v1": 1_200},
        classic_eval_episodes=1,
        acrobot_readout=dict(dqn_steps=200, episodes=2, eval_episodes=1, label_eps=0.1),
        latency_repeats=50,
        train_step=dict(fill=500, steps=2, rounds=1),
        busy_steps=200,
        env_speed_steps=200,
        il_speed_tasks=["LidarNav2-v0"],
        il_speed_episodes={"LidarNav2-v0": 1},
        il_speed_rounds=1,
        categorical=dict(seeds=1, episodes=6, test_episodes=4, epochs=2, closed_loop=1),
        real_logs=dict(seeds=1),
        experts=dict(
            seeds=1, variants={"as demonstrated": ["LidarAvoid-v0"]}, episodes=2, test_episodes=1, epochs=1, closed_loop=1
        ),
        ablations=dict(
            seeds=1,
            epochs=1,
            dim=256,
            n_values=2,
            train_episodes=2,
            test_episodes=1,
            widths=[180],
            held_out_episodes={"train": 2, "test": 1},
            bc_kwargs={"max_epochs": 1},
            similarity=dict(kappas=[1, 10], shifts=[0, 10], n_encoders=1, n_bearings=2),
        ),
    ),
    "short": dict(
        seeds=5,
        # under 2 hours on 2 cores by each part's recorded minutes (its section's line in RESULTS.md): il 34, il_fresh
        # 7, rl 66, efficiency and robot 3, categorical and real_logs about 1 each: 112. The rest only in --budget
        # full (SHORT_LEAVES_OUT): ablations 71, nav2 with per, per_sparse and maps about 100, classic 80,
        # nav2_long 32, acrobot_readout 32, experts 23, nav2_ceiling 18 minutes
        parts=["il", "il_fresh", "rl", "efficiency", "robot", "categorical", "real_logs"],
        il_tasks=list(il_bench.TASKS),
        il_episodes=None,
        il_test_episodes=None,
        il_epochs=20,
        il_closed_loop=10,
        # the per-task settings on AVO and TRA again, on ten seeds after the report's five (about 20 min)
        il_fresh=dict(
            tasks=list(il_bench.PER_TASK_SETTINGS),
            seeds=10,
            seed_offset=5,
            episodes=None,
            test_episodes=None,
            epochs=20,
            closed_loop=10,
        ),
        # PER against uniform replay is the per part's question (at 2.5x the budget): the rl part runs HDCQ and DQN
        # HDCQ-dense: the encoder option pivot_structure="dense" (the paper's), judged against HDCQ's default permuted pivots
        rl_variants=["HDCQ", "HDCQ-dense", "DQN"],
        # the navigation tasks get twice the steps: their episodes are 2-2.7x longer (600 and 800 steps); drawn-map
        # NAV2 (every method near zero at this budget) only in --budget full
        rl_steps={
            "LidarAvoid-v0": 10_000,
            "LidarTrack-v0": 10_000,
            "LidarNav1-v0": 20_000,
            "LidarNav2Fixed-v0": 20_000,
        },
        # points per learning curve; the navigation tasks' 10-episode evaluations cost up to 8,000 steps each
        rl_evaluations={"LidarAvoid-v0": 10, "LidarTrack-v0": 10, "LidarNav1-v0": 5, "LidarNav2Fixed-v0": 5},
        rl_eval_episodes=10,
        # NAV2 at the rl part's budget, both maps: the swept fixed-map entry, drawn maps through the map curriculum
        nav2_steps={"LidarNav2Fixed-v0": 20_000, "LidarNav2-v0": 20_000},
        nav2_evaluations=5,
        # the budget lever on drawn maps: HDCQ alone at 5x (DQN's 100k-step NAV2 runs take about 40 min each here)
        nav2_long_steps={"LidarNav2-v0": 100_000},
        nav2_long_evaluations=10,
        # benchmarks/nav2_ceiling.py on the learners' evaluation episodes; the imitators on 12 and 48 rule episodes
        nav2_ceiling=dict(
            tasks=list(nav2_ceiling_bench.TASKS), seeds=5, episodes=10, il_episodes=(12, 48), il_epochs=20, il_test_episodes=4
        ),
        map_budgets=[10_000, 25_000, 50_000],
        map_resolution=0.25,
        # the paper's Fig. 6 claim (PER learns NAV2, uniform replay is slower or fails) at 2.5x the rl budget
        per_steps={"LidarNav2Fixed-v0": 50_000},
        classic=ZOO_BUDGETS,
        classic_eval_episodes=10,
        # benchmarks/acrobot_readout.py at its defaults, on the report's first seed (about 20 min)
        acrobot_readout=dict(dqn_steps=100_000, episodes=40, eval_episodes=20, label_eps=0.1),
        latency_repeats=500,
        train_step=dict(fill=train_step_bench.FILL),
        busy_steps=3_000,
        env_speed_steps=3_000,
        il_speed_tasks=None,
        il_speed_episodes=None,
        il_speed_rounds=2,
        categorical=dict(seeds=5, episodes=60, test_episodes=40, epochs=20, closed_loop=10),
        real_logs=dict(seeds=5),
        # the evidence behind the AVO expert's change, and TRA's; 3 seeds (about 20 min)
        experts=dict(
            seeds=3,
            variants={
                "as demonstrated": ["LidarAvoid-v0", "LidarTrack-v0"],
                "AVO stop-scoring expert": ["LidarAvoid-v0"],
                "TRA one person": ["LidarTrack-v0"],
                "reactive experts": ["LidarTrack-v0"],
                "TRA 12 m hall (one person)": ["LidarTrack-v0"],
                "TRA 2.5 m range (one person)": ["LidarTrack-v0"],
                "TRA 12 m hall and 2.5 m range (one person)": ["LidarTrack-v0"],
            },
            episodes=None,
            test_episodes=None,
            epochs=20,
            closed_loop=10,
        ),
        # benchmarks/ablation_sweeps.py at its defaults (3 seeds, D = 10,000; about 30 min)
        ablations=dict(seeds=3, epochs=20, dim=10_000),
    ),
}
#: the headline rows' budget: every part, and 10 seeds where the short budget takes 5 (about twice its minutes)
BUDGETS["full"] = {
    **BUDGETS["short"],
    "seeds": 10,
    "il_fresh": {**BUDGETS["short"]["il_fresh"], "seed_offset": 10},
    "nav2_ceiling": {**BUDGETS["short"]["nav2_ceiling"], "seeds": 10},
    "categorical": {**BUDGETS["short"]["categorical"], "seeds": 10},
    "real_logs": {**BUDGETS["short"]["real_logs"], "seeds": 10},
    "parts": list(PARTS),
    "rl_variants": [*RL_VARIANTS[:-1], "HDCQ-dense", RL_VARIANTS[-1]],
    "rl_steps": {task: 50_000 for task in LIDAR_RL_TASKS},
    "rl_evaluations": {task: 10 for task in LIDAR_RL_TASKS},
    "per_steps": {"LidarNav2Fixed-v0": 100_000},
    "map_budgets": [25_000, 50_000, 100_000],
}
#: the parts only ``--budget full`` runs (the short budget keeps under 2 hours on 2 cores)
SHORT_LEAVES_OUT = tuple(part for part in PARTS if part not in BUDGETS["short"]["parts"])
CLASSIC_VARIANTS = ("HDCQ", "DQN")  # the classic part's learners (--classic-variants picks some)
#: The RESULTS.md section each part writes (a part neither redone nor saved keeps its section as it stands)
PART_HEADINGS = {
    "il": "Imitation (Fig. 5a) and its ablations (Fig. 6a)",
    "il_fresh": "Imitation on fresh seeds: AVO's and TRA's per-task settings again",
    "experts": "Can the experts be imitated from the LiDAR? AVO and TRA",
    "ablations": "Where do the paper's ablations show? Sweeps and held-out bearings",
    "rl": "Reinforcement learning on the LiDAR tasks (Fig. 5b)",
    "efficiency": "Efficiency of HDC over the DNN, side by side (Fig. 5c)",
    "robot": "On the robot: the exported controller file",
    "categorical": "Categorical features: GridNav-v0 as MultiDiscrete",
    "nav2": "NAV2 at the report's budget: the swept entry, and drawn maps with a curriculum",
    "nav2_ceiling": "What NAV2 allows: hand-written policies on the learners' episodes",
    "nav2_long": "Drawn-map NAV2 at five times the budget",
    "per": "Prioritized against uniform replay on NAV2, longer budget (Fig. 6)",
    "per_sparse": "Prioritized against uniform replay without reward shaping",
    "maps": "Policy maps on fixed-map NAV2 (Fig. 6b-e)",
    "classic": "Classic control",
    "acrobot_readout": "What holds HDCQ back on Acrobot: its hypervectors or its learning",
    "real_logs": "Real robots' logs and RORB's human demonstrations: the scoring parts",
}
NO_CURRICULUM = "HDCQ, no curriculum"  # the nav2 part's HDCQ runs on drawn maps without sb3_hdc.envs.curriculum.MapCurriculum
CORRIDORS = "HDCQ, corridor encoder"  # the nav2_long part's HDCQ runs with CORRIDOR_POLICY
#: the nav2_long part's other HDCQ row: the drawn-map entry with the corridor encoder (``encoder="corridors"``) in
#: place of its circular one, everything else the entry's; history and bandwidth from a 20k-step sweep on tuning
#: seeds 1 and 2 (zoo_configs/hdcq.yml, the LidarNav2-v0 entry's comment)
CORRIDOR_POLICY = dict(encoder="corridors", dim=4096, history=1, encoder_kwargs=dict(bandwidth=1.0))
NAV2_TARGET = 1.0  # the learning-quality issue's bar for NAV2: HDCQ's final return, mean over seeds
PER_REACHED = 0.8  # a variant "gets there" when its mean curve reaches this fraction of the best mean-curve value
PER_CLEARLY_FASTER = 2 / 3  # PER is "clearly faster" when it gets there in at most this fraction of uniform's steps
DEFAULT_EVALUATIONS = 10  # points per learning curve where a budget does not say
#: The evaluation protocol a saved part was made under (2: sb3_hdc.evaluation, reference rows, seeds from FIRST_SEED,
#: episode i of an evaluation from seed + i); --resume refuses parts of another one.
PROTOCOL = 2


def left_out(budget: dict) -> str:
    """What a budget leaves out of the rl part that ``--budget full`` runs, said where it is left out."""
    missing_tasks = [task for task in LIDAR_RL_TASKS if task not in budget["rl_steps"]]
    missing_variants = [variant for variant in RL_VARIANTS if variant not in budget["rl_variants"]]
    if not (missing_tasks or missing_variants or "classic" not in budget["parts"]):
        return ""
    return (
        f" **Left out of this budget** (in `--budget full`): {', '.join(missing_tasks + missing_variants) or 'nothing'} here"
        + (", and the classic-control part" if "classic" not in budget["parts"] else "")
        + " (drawn-map NAV2 and classic control have sections of their own below)."
    )


#: parts whose budget entry sets its own seed count (the others run the budget's ``seeds``)
OWN_SEEDS = ("il_fresh", "experts", "ablations", "real_logs", "categorical", "nav2_ceiling")
#: parts that train nothing on the report's seeds (timings of seed-0 models): they spend no sealed seed
SEEDLESS = ("efficiency", "robot")
#: the real_logs part's files, looked for in --real-logs DIR (not in the repository: docs/reproducing-the-paper.md,
#: "Real robots' logs", says where each comes from): name -> (reader of benchmarks/real_logs.py, file name)
REAL_LOG_FILES = {
    "FR079": ("carmen", "freiburg-079-corrected.log"),
    "ACES": ("carmen", "aces-corrected.log"),
    "Mines exp1": ("breezyslam", "exp1.dat"),
    "Mines exp2": ("breezyslam", "exp2.dat"),
    "RORB": ("rorb", "game_dat.out"),
}


def seeds_of(budget: dict) -> list[int]:
    """
    A budget's seeds: ``budget["seeds"]`` of them from :func:`benchmarks.seeds.first_seed` ``+ budget["seed_offset"]``
    (default 0): the sealed seeds under ``--final``, tuning seeds from 0 otherwise.
    """
    return seed_rules.run_seeds(budget["seeds"], budget.get("seed_offset", 0))


# --- running ----------------------------------------------------------------------------------


def run_pool(jobs: list[dict], workers: int) -> list[dict]:
    """Run training jobs (``experiment.run_job``), in ``workers`` processes of one thread each."""
    progress = tqdm(total=len(jobs), desc="training runs", unit="run")
    results = []
    if workers <= 1:
        for job in jobs:
            results.append(run_job(job))
            progress.set_postfix_str(f"{job['variant']} {job['env_id']} seed {job['seed']}")
            progress.update()
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            for job, future in zip(jobs, [pool.submit(run_job, job) for job in jobs]):
                results.append(future.result())
                progress.set_postfix_str(f"{job['variant']} {job['env_id']} seed {job['seed']}")
                progress.update()
    progress.close()
    return results


def group(runs: list[dict]) -> dict[str, dict[str, list[dict]]]:
    """Runs by env id, then variant."""
    grouped: dict[str, dict[str, list[dict]]] = {}
    for run in runs:
        grouped.setdefault(run["env_id"], {}).setdefault(run["variant"], []).append(run)
    return grouped


#: the rows the il_fresh part runs again (with the reference rows): the issue's per-task HDC-IL and BC
FRESH_METHODS = [il_bench.PER_TASK, "BC (3x512)"]


def part_il_fresh(budget: dict, workers: int) -> dict:
    """The IL part's per-task HDC-IL and BC on AVO and TRA again, on seeds the report's other parts do not use."""
    b = budget["il_fresh"]
    if set(seeds_of(b)) & set(seeds_of(budget)):
        raise ValueError(f"il_fresh's seeds {seeds_of(b)} must not overlap the report's seeds {seeds_of(budget)}")
    result = il_bench.run(
        b["tasks"],
        seeds_of(b),
        b["epochs"],
        b["episodes"],
        b["closed_loop"],
        test_episodes=b["test_episodes"],
        workers=workers,
        methods=FRESH_METHODS,
    )
    return {k: result[k] for k in ("runs", "mean", "checks", "table", "protocol")}


#: what two IL runs must share for their seeds to be pooled
POOLED_PROTOCOL = ("episodes", "env_kwargs", "test_episodes", "closed_loop_episodes", "epochs", "per_task_settings")


def il_protocol_of(part: dict) -> dict:
    """An IL run's protocol, with its epochs from the budget it was made with where it does not record them (IL
    parts made before the il_fresh part)."""
    protocol = dict(part.get("protocol", {}))
    budget = BUDGETS.get(part.get("made_by", {}).get("budget"), {})
    if "epochs" not in protocol and "il_epochs" in budget:
        # the budget as this code defines it: right while il_epochs has not changed since such a part was made
        protocol["epochs"] = budget["il_epochs"]
    return protocol


def is_sealed(part: dict) -> bool:
    """Whether a saved part is the final report's, on sealed seeds (``report --final``, clean tree)."""
    return bool(part.get("made_by", {}).get("sealed"))


def pooled_il_runs(il: dict, fresh: dict) -> tuple[dict, str]:
    """
    The il_fresh part's runs with the IL part's runs of the same tasks and rows, seeds side by side, and ''; or
    ``{}`` and the reason they cannot be pooled (a protocol setting differs, a seed is in both, a task is missing).
    """
    tasks = list(fresh["runs"])
    missing = [t for t in tasks if t not in il.get("runs", {})]
    if missing:
        return {}, f"the IL part has no runs of {', '.join(missing)}"
    mine, theirs = il_protocol_of(fresh), il_protocol_of(il)

    def setting(protocol: dict, key: str, task: str) -> Any:
        value = protocol.get(key)
        return json.dumps(value.get(task) if isinstance(value, dict) else value, default=float, sort_keys=True)

    differ = [key for key in POOLED_PROTOCOL if any(setting(mine, key, t) != setting(theirs, key, t) for t in tasks)]
    if differ:
        return {}, f"the IL part was run with other settings ({', '.join(differ)})"
    shared = set(mine.get("seeds", [])) & set(theirs.get("seeds", []))
    if shared:
        return {}, f"both parts ran seeds {sorted(shared)}"
    if is_sealed(il) != is_sealed(fresh):
        return {}, "one part ran on sealed seeds and the other before the seal"
    pooled = {
        task: {
            method: il["runs"][task][method] + runs
            for method, runs in fresh["runs"][task].items()
            if method in il["runs"][task]
        }
        for task in tasks
    }
    return pooled, ""


def part_il(budget: dict, out: Path, workers: int) -> dict:
    result = il_bench.run(
        budget["il_tasks"],
        seeds_of(budget),
        budget["il_epochs"],
        budget["il_episodes"],
        budget["il_closed_loop"],
        test_episodes=budget["il_test_episodes"],
        workers=workers,
    )
    return {k: result[k] for k in ("runs", "mean", "checks", "table", "protocol")}


def training_jobs(
    steps_by_task: dict[str, int], variants: list[str], seeds: list[int], eval_episodes: int, evaluations: dict[str, int]
) -> list[dict]:
    """Jobs for :func:`run_pool`: every task, variant and seed, scored ``evaluations[task]`` times over the budget."""
    return [
        dict(
            variant=variant,
            env_id=task,
            timesteps=steps,
            seed=seed,
            eval_freq=max(steps // evaluations.get(task, DEFAULT_EVALUATIONS), 1),
            eval_episodes=eval_episodes,
            threshold=THRESHOLDS.get(task),
        )
        for task, steps in steps_by_task.items()
        for variant in variants
        for seed in seeds
    ]


def references_of(tasks: list[str], seeds: list[int], eval_episodes: int) -> dict[str, dict[str, list[dict]]]:
    """The do-nothing and random policies on each task, on every run's evaluation episodes."""
    return {task: reference_runs(task, seeds, eval_episodes) for task in tasks}


def part_rl(budget: dict, out: Path, workers: int) -> dict:
    seeds = seeds_of(budget)
    jobs = training_jobs(
        budget["rl_steps"], budget["rl_variants"], seeds, budget["rl_eval_episodes"], budget.get("rl_evaluations", {})
    )
    # task by task, DQN's (slow) runs first: a task's HDCQ runs share the other core with its DQN runs,
    # so that the machine's drift over the part's hour affects both sides of each clock ratio alike
    tasks = list(budget["rl_steps"])
    jobs.sort(key=lambda job: (tasks.index(job["env_id"]), job["variant"] != "DQN"))
    return {"runs": run_pool(jobs, workers), "references": references_of(tasks, seeds, budget["rl_eval_episodes"])}


def part_nav2(budget: dict, workers: int) -> dict:
    """HDCQ and DQN on both NAV2s at ``nav2_steps`` (the rl part's budget), DQN's runs first as in the rl part."""
    seeds = seeds_of(budget)
    tasks = list(budget["nav2_steps"])
    evaluations = {task: budget["nav2_evaluations"] for task in tasks}
    jobs = training_jobs(budget["nav2_steps"], ["DQN", "HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
    if "LidarNav2-v0" in budget["nav2_steps"]:  # what the curriculum brings HDCQ: the same runs without it
        drawn = {"LidarNav2-v0": budget["nav2_steps"]["LidarNav2-v0"]}
        ablation = training_jobs(drawn, ["HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
        jobs += [{**job, "without_wrappers": ("MapCurriculum",)} for job in ablation]
    runs = run_pool(jobs, workers)
    for run in runs:
        if run.get("without_wrappers"):
            run["variant"] = NO_CURRICULUM
    return {"runs": runs, "references": references_of(tasks, seeds, budget["rl_eval_episodes"])}


def part_nav2_ceiling(budget: dict) -> dict:
    b = budget["nav2_ceiling"]
    return nav2_ceiling_bench.measure(
        tuple(b["tasks"]),
        b["seeds"],
        b["episodes"],
        il_episodes=b["il_episodes"],
        il_epochs=b["il_epochs"],
        il_test_episodes=b["il_test_episodes"],
        bc_kwargs=b.get("bc_kwargs"),
    )


def nav2_ceiling_checks(result: dict) -> list[str]:
    """The scan-only rule against always stop and against the NAV2 target, per task."""
    lines = []
    for task, rows in result["tasks"].items():
        rule, stop = rows["reactive, scan only"]["returns"], rows["always stop"]["returns"]
        lines.append(
            f"{task}: the scan-only rule against always stop: **{evaluation.verdict(rule, stop)}** "
            f"({evaluation.format_interval(rule, 2)} vs {evaluation.format_interval(stop, 2)}); against the learners' "
            f"target of {NAV2_TARGET:g} (the whole interval): **{evaluation.target_verdict(rule, NAV2_TARGET)}**"
        )
        majority = result.get("imitation", {}).get("majority", {}).get(task)
        imitation = result.get("imitation", {})
        sizes = tuple(imitation.get("sizes") or [imitation.get("episodes")])  # (None,): a result without its sizes
        named = [
            (name, learner, n)
            for n, pair in nav2_ceiling_bench.imitation_rows(sizes).items()
            for name, learner in zip(pair, ("HDC-IL", "BC"), strict=True)
        ]
        for name, learner, n in named:
            if name not in rows:
                continue
            imitated, count = rows[name]["returns"], f"{n} episodes of " if n else ""
            line = (
                f"{task}: {learner} on {count}the scan-only rule's demonstrations against the rule: "
                f"**{evaluation.verdict(imitated, rule)}** ({evaluation.format_interval(imitated, 2)} vs "
                f"{evaluation.format_interval(rule, 2)}); against always stop: **{evaluation.verdict(imitated, stop)}**"
            )
            if majority and "accuracy" in rows[name]:
                matched = 100 * np.asarray(rows[name]["accuracy"])
                line += (
                    f"; it matches {evaluation.format_interval(matched, 0)}% of the rule's actions on held-out rule "
                    f"episodes (majority action {100 * np.mean(majority):.0f}%)"
                )
                if "train_accuracy" in rows[name]:
                    line += f", {100 * np.mean(rows[name]['train_accuracy']):.0f}% on its training episodes"
            lines.append(line)
    return lines


def part_nav2_long(budget: dict, workers: int) -> dict:
    """HDCQ alone on ``nav2_long_steps`` (drawn maps, its zoo entry, curriculum included): does the budget help? And
    the same entry with the corridor encoder (:data:`CORRIDOR_POLICY`) in place of the circular one."""
    seeds, steps = seeds_of(budget), budget["nav2_long_steps"]
    evaluations = dict.fromkeys(steps, budget["nav2_long_evaluations"])
    entry = training_jobs(steps, ["HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
    jobs = entry + [{**job, "policy_kwargs": CORRIDOR_POLICY} for job in entry]
    runs = run_pool(jobs, workers)
    for run, job in zip(runs, jobs, strict=True):
        if "policy_kwargs" in job:
            run["variant"] = CORRIDORS
    return {"runs": runs, "references": references_of(list(steps), seeds, budget["rl_eval_episodes"])}


def score_at(run: dict, steps: int) -> float:
    """A run's score at its first evaluation at or after ``steps`` env steps (its final score if none)."""
    return next((score for at, score in zip(run["steps"], run["scores"]) if at >= steps), run["final_score"])


def nav2_long_checks(grouped: dict, references: dict, shorter: int = 20_000) -> list[str]:
    """:func:`rl_checks`; HDCQ's final return against NAV2_TARGET, and against its own score at ``shorter`` steps."""
    lines = rl_checks(grouped, references)
    for task, variants in grouped.items():
        for name in [n for n in ("HDCQ", CORRIDORS) if n in variants]:
            runs = variants[name]
            early, final = [score_at(run, shorter) for run in runs], finals(runs)
            lines.append(
                f"{task}: {name}'s final return against the target of {NAV2_TARGET:g} (the whole interval): "
                f"{evaluation.format_interval(final, 2)}: **{evaluation.target_verdict(final, NAV2_TARGET)}** "
                "(DQN not run at this budget)"
            )
            lines.append(
                f"{task}: {name} at the final evaluation vs at {shorter:,} steps (the nav2 part's budget): "
                f"**{evaluation.verdict(final, early)}** ({evaluation.format_interval(final)} vs "
                f"{evaluation.format_interval(early)})"
            )
        if "HDCQ" in variants and CORRIDORS in variants:
            corridor, circular = finals(variants[CORRIDORS]), finals(variants["HDCQ"])
            lines.append(
                f"{task}: the corridor encoder against the entry's circular encoding, final return: "
                f"**{evaluation.verdict(corridor, circular)}** ({evaluation.format_interval(corridor)} vs "
                f"{evaluation.format_interval(circular)})"
            )
    return lines


def nav2_checks(grouped: dict, references: dict) -> list[str]:
    """
    :func:`rl_checks`, and the NAV2 target by the interval rule: HDCQ's final return >= NAV2_TARGET for the whole
    interval (:func:`~sb3_hdc.evaluation.target_verdict`) and not behind DQN's (:func:`~sb3_hdc.evaluation.verdict`):
    met where both hold, MISSED where the interval lies below the target or HDCQ is behind, else undecided.
    """
    lines = rl_checks(grouped, references)
    for task, variants in grouped.items():
        if {"HDCQ", "DQN"} <= set(variants):
            hdcq, dqn = finals(variants["HDCQ"]), finals(variants["DQN"])
            bar, against = evaluation.target_verdict(hdcq, NAV2_TARGET), evaluation.verdict(hdcq, dqn)
            said = "MISSED" if bar == "MISSED" or against == "behind" else "met" if bar == "met" else "undecided"
            lines.append(
                f"{task}: target HDCQ final return >= {NAV2_TARGET:g} (the whole interval: {bar}) and not behind DQN "
                f"({against}): HDCQ {evaluation.format_interval(hdcq, 2)}, DQN {evaluation.format_interval(dqn, 2)}: "
                f"**{said}**"
            )
        if {"HDCQ", NO_CURRICULUM} <= set(variants):
            with_it, without = finals(variants["HDCQ"]), finals(variants[NO_CURRICULUM])
            lines.append(
                f"{task}: HDCQ with the map curriculum vs without, final return: **{evaluation.verdict(with_it, without)}** "
                f"({evaluation.format_interval(with_it)} vs {evaluation.format_interval(without)})"
            )
    return lines


def part_classic(budget: dict, out: Path, workers: int, variants: list[str], saved: dict | None = None) -> dict:
    """
    HDCQ and DQN at rl-zoo's budgets. Only ``variants`` are trained; the runs of the others come from the ``saved``
    part (``--resume``), which must hold them for the same tasks, budgets and seeds (e.g. DQN's, when only HDCQ's
    entry changed), and its provenance is kept as ``earlier``. Without a saved part, the part has ``variants`` only.
    The saved part's tasks that are not run are kept whole, each with its provenance (``kept_tasks``).
    """
    seeds = seeds_of(budget)
    others = [v for v in CLASSIC_VARIANTS if v not in variants]
    kept: list[dict] = []
    kept_tasks: dict[str, dict] = {}
    if saved is not None:
        saved_tasks = {run["env_id"] for run in saved["runs"]}
        kept_tasks = {task: provenance_of(saved, task) for task in ZOO_BUDGETS if task in saved_tasks - set(budget["classic"])}
    if others and saved is not None:  # checked before anything trains
        wanted = {(task, v, seed, steps) for task, steps in budget["classic"].items() for v in others for seed in seeds}
        kept = [r for r in saved["runs"] if (r["env_id"], r["variant"], r["seed"], r.get("timesteps")) in wanted]
        if len(kept) != len(wanted):
            raise SystemExit(
                f"The saved classic part lacks some {others} runs of tasks {list(budget['classic'])}, seeds {seeds}: "
                "leave out --resume to train the variants asked for alone"
            )
        provenances = [provenance_of(saved, task) for task in budget["classic"]]
        if any(provenance != provenances[0] for provenance in provenances):
            raise SystemExit(
                f"The saved classic part's runs of tasks {list(budget['classic'])} come from different runs of the part: "
                "keep the other variants' runs of one task at a time (--classic-tasks)"
            )
    jobs = training_jobs(budget["classic"], variants, seeds, budget["classic_eval_episodes"], {})
    references = references_of(list(budget["classic"]), seeds, budget["classic_eval_episodes"])
    saved = saved or {"runs": [], "budgets": {}, "references": {}}
    part: dict = {
        "runs": [run for run in saved["runs"] if run["env_id"] in kept_tasks] + kept + run_pool(jobs, workers),
        "budgets": {**{task: saved["budgets"][task] for task in kept_tasks}, **budget["classic"]},
        "references": {**{task: saved["references"][task] for task in kept_tasks}, **references},
    }
    if kept:
        part["earlier"] = {"variants": others, "made_by": made_by_of(provenances[0], others)}
    if kept_tasks:
        part["kept_tasks"] = kept_tasks
    return part


def provenance_of(part: dict, task: str) -> dict:
    """
    Which runs of the classic part made its runs of ``task``: ``{"made_by": ...}``, with ``"earlier"`` where some
    variants' runs were kept from a run before (``--classic-variants``): the part's own, or, where the part kept
    the task whole from an earlier run of it (a run of other tasks, ``--resume``), that run's.
    """
    if task in part.get("kept_tasks", {}):
        return part["kept_tasks"][task]
    return {"made_by": part["made_by"], **({"earlier": part["earlier"]} if "earlier" in part else {})}


def made_by_of(saved: dict, variants: list[str]) -> dict:
    """
    The provenance of the ``variants``' runs in a saved classic part (or one task's :func:`provenance_of` it): the
    run of the part that trained them, which is the saved part's own, or, where it kept them from a run before it
    (``earlier``), that one's.
    """
    origin = saved.get("earlier")
    if origin is None or not set(variants) & set(origin["variants"]):
        return saved["made_by"]
    if not set(variants) <= set(origin["variants"]):
        raise SystemExit(
            f"The saved classic part trained some of {variants} and kept the others from an earlier run: their "
            "runs have no one provenance; leave out --resume to train the variants asked for alone"
        )
    return origin["made_by"]


def part_acrobot_readout(budget: dict) -> dict:
    b = budget["acrobot_readout"]
    return acrobot_readout_bench.run(
        seed_rules.run_seeds(1)[0], b["dqn_steps"], b["episodes"], b["eval_episodes"], b["label_eps"]
    )


def acrobot_readout_checks(result: dict) -> list[str]:
    """The read-out against its teacher (episode scores), and what that says of the gap."""
    dqn, readout = (result["scores"][name] for name in acrobot_readout_bench.POLICIES)
    said = evaluation.verdict(readout, dqn)
    meaning = (
        "a linear read-out of the hypervectors acts as DQN does: HDCQ's gap is in its learning (TD targets, closed-form steps)"
        if said != "behind"
        else "the encoder cannot hold DQN's policy as a linear read-out: HDCQ's gap is (at least partly) its features"
    )
    return [
        f"Acrobot-v1: the read-out of DQN's Q on HDCQ's hypervectors against DQN: **{said}** "
        f"({evaluation.format_interval(readout)} vs {evaluation.format_interval(dqn)}); it keeps "
        f"{100 * result['agreement']:.0f}% of DQN's greedy actions on held-out states: {meaning}"
    ]


def per_jobs(budget: dict) -> list[dict]:
    """The jobs of the PER comparison: HDCQ with prioritized and with uniform replay on ``per_steps``."""
    return training_jobs(
        budget["per_steps"],
        ["HDCQ", "HDCQ-uniform"],
        seeds_of(budget),
        budget["rl_eval_episodes"],
        budget.get("rl_evaluations", {}),
    )


def part_per(budget: dict, out: Path, workers: int) -> dict:
    """PER against uniform replay; the first seed's runs keep checkpoints for the policy maps (Fig. 6b-e)."""
    checkpoint_root = out / "results" / "report" / "checkpoints"
    seeds = seeds_of(budget)
    jobs = per_jobs(budget)
    for job in jobs:
        if job["seed"] == seeds[0]:
            job["checkpoints"] = tuple(budget["map_budgets"])
            job["checkpoint_dir"] = checkpoint_root / f"{job['env_id']}_{job['variant']}"
    references = references_of(list(budget["per_steps"]), seeds, budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers), "checkpoints": str(checkpoint_root), "references": references}


def part_per_sparse(budget: dict, workers: int) -> dict:
    """The per part's runs (same tasks, budgets, seeds) trained on the task's own reward: no reward shaping."""
    jobs = [{**job, "reward_wrappers": False} for job in per_jobs(budget)]
    references = references_of(list(budget["per_steps"]), seeds_of(budget), budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers), "references": references}


def part_efficiency(budget: dict, out: Path, il: dict | None) -> dict:
    result: dict = {
        "train_step": train_step_bench.measure(64, threads=1, **budget["train_step"]),
        "latency": latency_bench.measure(budget["latency_repeats"]),
        "busy_machine": busy_bench.measure(budget["busy_steps"]),
        "il_speed": il_speed_bench.measure(budget["il_speed_tasks"], budget["il_speed_episodes"], budget["il_speed_rounds"]),
    }
    with_resets, without_resets, resets = env_speed_bench.steps_per_second("LidarNav2-v0", budget["env_speed_steps"], "numpy")
    result["env_speed"] = {"steps_per_s": with_resets, "steps_per_s_without_resets": without_resets, "resets": resets}
    lidar = [] if il is None else [task for task in il["mean"] if task in il_bench.LIDAR]
    if lidar:  # a budget whose il part ran no LiDAR task has no ratio to give
        for name, key in (("il_time_ratio", "seconds_to_final_validation_accuracy"), ("il_learn_ratio", "train_seconds")):
            ratios = {task: il["mean"][task]["BC (3x512)"][key] / il["mean"][task]["HDC-IL"][key] for task in lidar}
            result[name] = {"per_task": ratios, "mean": float(np.mean(list(ratios.values())))}
    return result


def part_experts(budget: dict, workers: int) -> dict:
    """How predictable AVO's and TRA's labels are, and what bounds imitation there (``benchmarks/expert_predictability``)."""
    b = budget["experts"]
    tasks = {t for ts in b["variants"].values() for t in ts}
    episodes, test_episodes = (None if n is None else dict.fromkeys(tasks, n) for n in (b["episodes"], b["test_episodes"]))
    result = predictability_bench.run(
        b["variants"], seeds_of(b), None, b["epochs"], b["closed_loop"], episodes, test_episodes, workers=workers
    )
    return {"runs": result["runs"], **b}


def ablation_sweep_defs(b: dict) -> dict:
    """The sweeps an ``ablations`` budget runs: all of them, or :func:`~benchmarks.ablation_sweeps.reduced_sweeps`."""
    return ablation_bench.reduced_sweeps(b["n_values"]) if "n_values" in b else ablation_bench.SWEEPS


def part_ablations(budget: dict) -> dict:
    """HDC-IL against kappa, bandwidth, episodes, mining, and on held-out bearings (``benchmarks/ablation_sweeps``)."""
    b = budget["ablations"]
    seeds, common = seeds_of(b), {"epochs": b["epochs"], "dim": b["dim"]}
    tasks = (ablation_bench.AVO, ablation_bench.TRA)  # those of reduced_sweeps; the full sweeps keep their defaults
    train, test = (None if n is None else dict.fromkeys(tasks, n) for n in (b.get("train_episodes"), b.get("test_episodes")))
    sweeps = ablation_bench.run_sweeps(
        seeds, sweep_defs=ablation_sweep_defs(b), train_episodes=train, test_episodes=test, **common
    )
    held_out = ablation_bench.run_held_out(
        seeds,
        widths=b.get("widths", ablation_bench.SECTOR_WIDTHS),
        episodes=b.get("held_out_episodes"),
        bc_kwargs=b.get("bc_kwargs"),
        **common,
    )
    similarity = ablation_bench.bearing_similarity(dim=b["dim"], **b.get("similarity", {}))
    return {"sweeps": sweeps, "held_out": held_out, "similarity": similarity}


def part_robot(budget: dict) -> dict:
    return controller_bench.measure(budget["latency_repeats"])


def part_categorical(budget: dict) -> dict:
    b = budget["categorical"]
    runs = [
        categorical_bench.run_seed(i, b["episodes"], b["test_episodes"], b["epochs"], b["closed_loop"])
        for i in range(b["seeds"])
    ]
    return {"runs": runs, **b}


def part_real_logs(budget: dict, directory: str | None) -> dict:
    """HDC-IL, BC, single-pass HDC and the majority class on the scoring part of each real log found in ``directory``
    (:func:`benchmarks.real_logs.scoring_part`), on the report's seeds."""
    readers = {"carmen": from_carmen, "breezyslam": real_logs_bench.from_breezyslam, "rorb": real_logs_bench.from_rorb}
    found = {
        name: Path(directory) / file
        for name, (_, file) in REAL_LOG_FILES.items()
        if directory is not None and (Path(directory) / file).is_file()
    }
    missing = [f"{name} ({REAL_LOG_FILES[name][1]})" for name in REAL_LOG_FILES if name not in found]
    logs = {name: readers[REAL_LOG_FILES[name][0]](path) for name, path in found.items()}
    results = real_logs_bench.measure(logs, tuple(seeds_of(budget["real_logs"])), part="scoring") if logs else {}
    return {"directory": directory, "missing": missing, "results": results}


def part_maps(budget: dict, out: Path, per: dict) -> dict:
    maps = {}
    for task in budget["per_steps"]:
        for variant in ("HDCQ", "HDCQ-uniform"):
            for steps in budget["map_budgets"]:
                path = Path(per["checkpoints"]) / f"{task}_{variant}" / f"steps_{steps}.zip"
                if not path.exists():
                    raise FileNotFoundError(f"No checkpoint {path}: run the per part with this budget first")
                grid = policy_map(HDCQ.load(path, device="cpu"), task, seed=0, resolution=budget["map_resolution"])
                maps[f"{task}|{variant}|{steps}"] = {
                    k: np.asarray(v).tolist() if k != "obstacles" else v for k, v in grid.items()
                }
    return {"maps": maps}


# --- figures and text -------------------------------------------------------------------------


def nearest_return_text(protocol: dict) -> str:
    """What the IL table's 'HDC-IL nearest return' row is, with the setting its run used ('' for runs without it)."""
    policy = protocol.get("nearest_return_policy")
    if policy is None:
        return ""
    margin = protocol.get("nearest_return_stop_margin")
    margin_text = (
        ""
        if margin is None
        else f"'{il_bench.NEAREST_RETURN} stop margin {margin}' is HDC-IL with the same encoder acting by "
        f"`stop_when_unsure` (stop unless the best action beats stop by {margin} of its similarity; one margin "
        "for every task, chosen on tuning seeds 0-2 by `python -m benchmarks.nearest_return_tuning --stop-margins ...`). "
    )
    per_task = protocol.get("per_task_settings")
    per_task_text = (
        ""
        if not per_task
        else f"'{il_bench.PER_TASK}' is the issue's one configuration per task: "
        + "; ".join(
            f"{task} `policy_kwargs={setting['policy_kwargs']}` acting by `stop_when_unsure` with margin "
            f"{setting['stop_margin']}"
            for task, setting in per_task.items()
        )
        + " ('nearest+circular' is `NearestAndCircularEncoder`: the nearest-return and the circular encodings side by "
        "side, so the read-out adds a term of the closest return to a term of the walls). Each chosen on tuning seeds "
        "0-2 by `python -m benchmarks.nearest_return_tuning --stop-margins 0,0.1,0.15,0.2,0.25,0.3,0.35,0.5 --policies "
        "nearest,nearest+circular`: per task the smallest margin meeting BC's targets, and of the two settings the one "
        "further ahead of the majority class; what each margin trades there, BC's negative-aware target against the "
        "majority class + 5 points, is plotted in [il_per_task_front.png](figures/il_per_task_front.png) (the table: "
        "`benchmarks/sweeps/il-per-task-margins.csv`). TRA's margin was then set on a finer grid where that front "
        "crosses BC's target (`--tasks LidarTrack-v0 --stop-margins 0,0.1,0.15,0.16,0.17,0.18,0.19,0.2,0.25 --policies "
        "nearest`: [il_tra_fine_margins_front.png](figures/il_tra_fine_margins_front.png)), and AVO's the same way "
        "(`--tasks LidarAvoid-v0 --stop-margins 0.2,0.21,0.22,0.23,0.24,0.25 --policies nearest+circular`, the table "
        "`benchmarks/sweeps/il-avo-fine-margins.csv`); a narrower kernel "
        "(bandwidth 8), level at margin 0 and higher on negative-aware accuracy there, met BC's targets only at margin "
        "0.5 and lost ([il_tra_bandwidth_front.png](figures/il_tra_bandwidth_front.png)). "
    )
    return (
        f"'{il_bench.NEAREST_RETURN}' (LiDAR tasks) is HDC-IL with the nearest-return encoder (ours, not the paper's: "
        f"each scan by the range and bearing of its closest return; `policy_kwargs={policy}`, one setting for every "
        "task, chosen on tuning seeds 0-2 by `python -m benchmarks.nearest_return_tuning`) instead of the circular "
        "encoding; the other HDC-IL rows use the circular encoding. " + margin_text + per_task_text
    )


#: the experts part's rows that show what negative-aware accuracy a policy that moves can reach
NEGATIVE_AWARE_SCALE = ("noise-free expert, current state", "MLP on the scan's closest return", "BC (3x512)", "always stop")


def experts_variant_of(task: str, env_kwargs: dict) -> str | None:
    """The experts part's variant that runs ``task`` as the IL part does: the same env arguments and the task's own
    expert (None where there is none)."""
    return next(
        (
            name
            for name, (variant_env, expert, factor) in predictability_bench.VARIANTS.items()
            if variant_env == env_kwargs and not expert and factor == 1
        ),
        None,
    )


def keyword_text(kwargs: dict) -> str:
    """Keyword arguments as a call writes them: ``n_people=1, arena=12.0``."""
    return ", ".join(f"{k}={v!r}" for k, v in kwargs.items())


def tra_change_text(env_kwargs: dict | None) -> str:
    """The experts section's sentence on the IL section's TRA where that section runs it with env arguments ('' where
    it runs TRA as registered, or has not run it)."""
    if not env_kwargs:
        return ""
    variant = experts_variant_of("LidarTrack-v0", env_kwargs)
    arguments = keyword_text(env_kwargs)
    return (
        "**And for TRA:** as demonstrated (three people walking), BC stops almost everywhere, so its negative-aware "
        "accuracy is always-stop's and above the noise-free expert's on the current state, and 'HDC-IL >= BC - 2 points' "
        f"asks HDC-IL to do nothing too; the first section runs TRA with `{arguments}` (`imitation_quality.TASK_KWARGS`)"
        + (f", this part's '{variant}'. " if variant else ". ")
    )


def negative_aware_scale(experts: dict, env_kwargs: dict[str, dict] | None = None) -> list[str]:
    """
    For reading the IL section's negative-aware targets: the negative-aware and plain accuracy of the
    noise-free expert on the current state, the closest-return MLP, BC and always-stop on the experts
    part's episodes of each task as the IL part runs it (``env_kwargs``, per task; default: as registered, the
    'as demonstrated' variant); means over its seeds, [] where the part lacks them.
    """
    lines = []
    tasks = {task for runs in experts.get("runs", {}).values() for task in runs}
    for task in sorted(tasks):
        variant = experts_variant_of(task, (env_kwargs or {}).get(task, {}))
        runs = experts.get("runs", {}).get(variant, {}).get(task)
        if not runs:
            continue
        cells = []
        for name in [n for n in NEGATIVE_AWARE_SCALE if all(n in run["rows"] for run in runs)]:
            row = {
                k: np.mean([run["rows"][name].get(k, np.nan) for run in runs]) for k in ("negative_aware_accuracy", "accuracy")
            }
            cells.append(f"{name} {100 * row['negative_aware_accuracy']:.1f}% ({100 * row['accuracy']:.1f}% plain)")
        if cells:
            lines.append(
                f"{task}, for scale ('{variant}' episodes of the experts part below, {len(runs)} seeds): negative-aware "
                f"accuracy of {'; '.join(cells)}"
            )
    return lines


def seeds_text(seeds: list[int]) -> str:
    """``100-114`` for consecutive seeds, else the list."""
    consecutive = len(seeds) > 1 and seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    return f"{seeds[0]}-{seeds[-1]}" if consecutive else str(seeds)


def il_fresh_section(fresh: dict, il: dict | None) -> list[str]:
    """The il_fresh part's section: its table and targets on its own seeds (the clean test), and the targets on its
    seeds pooled with the IL part's (where the two can be pooled: :func:`pooled_il_runs`)."""
    fresh_seeds = fresh.get("made_by", {}).get("seeds") or fresh.get("protocol", {}).get("seeds", [])
    pooled, why_not = pooled_il_runs(il, fresh) if il else ({}, "the IL part's saved runs are not at hand")
    sealed = is_sealed(fresh)
    il_seeds = il_protocol_of(il).get("seeds", []) if il else []
    if pooled:
        pooled_seeds = sorted([*il_seeds, *fresh_seeds])
        commits = il.get("made_by", {}).get("commit", "?"), fresh.get("made_by", {}).get("commit", "?")
        made = (
            f"the first section's and these (both made at commit {commits[0]})"
            if commits[0] == commits[1]
            else f"the first section's (made at commit {commits[0]}) and these (at {commits[1]})"
        )
        history = (
            f"; both sets of seeds are sealed, so the pooled lines are the same test with {len(pooled_seeds)} seeds"
            if sealed
            else f"; its first {len(il_seeds)} seeds are the ones both margins were refined after"
        )
        tail = [
            f"On all {len(pooled_seeds)} seeds ({seeds_text(pooled_seeds)}), {made}, for precision{history}:",
            "",
            *[f"- {c}" for c in il_bench.summarize(pooled)["checks"]],
        ]
        same = ", with the first section's demonstrations' recipe, split, epochs, env arguments and per-task settings"
    else:
        tail, same = [f"Not pooled with the first section's seeds: {why_not}."], ""
    if sealed:
        why = (
            "Why: a headline target needs an interval that clears it, and these seeds add to the first section's "
            f"{len(il_seeds) or 'own'} for that. Both are sealed seeds of the final report, which no tuning saw. "
        )
    else:
        why = (
            f"Why: with the first section's {len(il_seeds)} seeds the intervals of some of the issue's targets span the "
            "target (undecided), and both per-task margins were refined after that section's first test run (TRA's 0.2 "
            "to 0.17, AVO's 0.25 to 0.24, each from a finer grid on tuning seeds 0-2, not from the test seeds), so those "
            "seeds no longer test the settings cleanly. "
        )
    return [
        *section_head(PART_HEADINGS["il_fresh"], fresh),
        f"The first section's '{il_bench.PER_TASK}' and BC (3x512) rows, with its reference rows, on AVO and TRA again"
        f"{same}, on seeds {fresh_seeds} (their own training, test and closed-loop episodes: "
        f"`imitation_quality.seeds_for`), which no other part of this report and no tuning used. {why}"
        "The fresh seeds' lines are the test of the settings as they stand, and a target is said to "
        "be met on their reading; the pooled lines after them add the first section's seeds for precision. Values: "
        "mean over seeds [95% Student-t interval].",
        "",
        fresh["table"],
        f"On the fresh seeds {fresh_seeds}:",
        "",
        *[f"- {c}" for c in il_bench.summarize(fresh["runs"])["checks"]],
        "",
        *tail,
        "",
    ]


def fig_il(il: dict, figures: Path) -> list[str]:
    tasks = list(il["mean"])
    seeds = len(next(iter(next(iter(il["runs"].values())).values())))
    methods = ["HDC-IL", *il_bench.NEAREST_RETURN_ROWS, il_bench.PER_TASK, "BC (3x512)", "single-pass HDC"]
    il_bench.plot(
        il["runs"],
        tasks,
        seeds,
        figures / "fig5a_imitation.png",
        [m for m in methods if any(m in il["runs"][t] for t in tasks)],
    )
    il_bench.plot(
        il["runs"], tasks, seeds, figures / "fig6a_ablations.png", ["HDC-IL", "HDC-IL no circular", "HDC-IL no mining"]
    )
    return ["fig5a_imitation.png", "fig6a_ablations.png"]


def fig_rl(grouped: dict, references: dict, figures: Path, name: str) -> None:
    tasks = list(grouped)
    figure, axes = plt.subplots(2, len(tasks), figsize=(4.6 * len(tasks), 7.5), squeeze=False)
    for i, task in enumerate(tasks):
        plot_learning_curves(
            grouped[task], task, figures / name, axes=(axes[0, i], axes[1, i]), references=references.get(task)
        )
    figure.tight_layout()
    figure.savefig(figures / name, dpi=100)
    plt.close(figure)


def budget_of(part: dict) -> dict:
    """The budget a saved part was made with."""
    return BUDGETS[part.get("made_by", {}).get("budget", "short")]


def mean_of(runs: list[dict], key: str) -> float:
    """Mean of one figure over the seeds' runs."""
    return float(np.mean([run[key] for run in runs]))


def finals(runs: list[dict]) -> list[float]:
    return [run["final_score"] for run in runs]


def against_do_nothing(name: str, runs: list[dict], references: dict[str, list[dict]]) -> str:
    """The claim against the reference policies: ``learned`` only when ahead of every one of them (final scores)."""
    if not references:
        return f"{name}: no reference policy"
    claim, said = evaluation.learned_verdict(finals(runs), {ref: finals(ref_runs) for ref, ref_runs in references.items()})
    detail = "; ".join(
        f"{said[reference]} of {reference} ({evaluation.format_interval(finals(runs))} vs "
        f"{evaluation.format_interval(finals(ref_runs))})"
        for reference, ref_runs in references.items()
    )
    return f"{name} {claim}: {detail}"


def steps_to_threshold(runs: list[dict], threshold: float) -> str:
    reached = [evaluation.first_step_at(r["steps"], r["scores"], threshold) for r in runs]
    hit = [step for step in reached if step is not None]
    return f"{np.median(hit):,.0f} steps (median of {len(hit)}/{len(runs)} seeds)" if hit else f"never (0/{len(runs)} seeds)"


def updates_per_step(runs: list[dict]) -> float:
    return float(np.mean([r["updates_total"] / r["steps"][-1] for r in runs]))


def rl_checks(grouped: dict, references: dict) -> list[str]:
    """Per task: each method against doing nothing; HDCQ against DQN on final score (intervals), steps to the fixed
    threshold, updates per env step and wall-clock; PER against uniform where both ran. The metric of each claim is the
    final score, stated before the runs."""
    lines = []
    for task, variants in grouped.items():
        refs = references.get(task, {})
        for name, runs in variants.items():
            lines.append(f"{task}: {against_do_nothing(name, runs, refs)}")
        if "HDCQ" in variants and "DQN" in variants:
            hdcq, dqn = variants["HDCQ"], variants["DQN"]
            said = evaluation.verdict(finals(hdcq), finals(dqn))
            clock = mean_of(dqn, "train_seconds_total") / mean_of(hdcq, "train_seconds_total")
            threshold = THRESHOLDS.get(task)
            reach = (
                f"; first evaluation at >= {threshold:g}: HDCQ {steps_to_threshold(hdcq, threshold)}, "
                f"DQN {steps_to_threshold(dqn, threshold)}"
                if threshold is not None
                else ""
            )
            lines.append(
                f"{task}: HDCQ vs DQN, final score: **{said}** ({evaluation.format_interval(finals(hdcq))} vs "
                f"{evaluation.format_interval(finals(dqn))}){reach}; gradient steps per env step HDCQ "
                f"{updates_per_step(hdcq):.2f}, DQN {updates_per_step(dqn):.2f}; training wall-clock DQN / HDCQ = {clock:.2f}x"
            )
        if "HDCQ" in variants and "HDCQ-dense" in variants:
            # a part made before the default changed holds HDCQ-permuted runs: then HDCQ's are the dense ones
            permuted, hdcq = variants["HDCQ"], variants["HDCQ-dense"]
        elif "HDCQ" in variants and "HDCQ-permuted" in variants:
            permuted, hdcq = variants["HDCQ-permuted"], variants["HDCQ"]
        else:
            permuted = hdcq = None
        if permuted is not None and hdcq is not None:
            said = evaluation.verdict(finals(permuted), finals(hdcq))
            clock = mean_of(hdcq, "train_seconds_total") / mean_of(permuted, "train_seconds_total")
            against_dqn = ""
            if "DQN" in variants:
                ratio = mean_of(variants["DQN"], "train_seconds_total") / mean_of(permuted, "train_seconds_total")
                against_dqn = f", DQN / permuted = {ratio:.2f}x"
            lines.append(
                f"{task}: permuted vs dense pivots, final score: **{said}** ({evaluation.format_interval(finals(permuted))} "
                f"vs {evaluation.format_interval(finals(hdcq))}); training wall-clock dense / permuted = {clock:.2f}x"
                + against_dqn
            )
        if "HDCQ" in variants and "HDCQ-uniform" in variants:
            said = evaluation.verdict(finals(variants["HDCQ"]), finals(variants["HDCQ-uniform"]))
            lines.append(
                f"{task}: prioritized vs uniform replay, final score: **{said}** "
                f"({evaluation.format_interval(finals(variants['HDCQ']))} vs "
                f"{evaluation.format_interval(finals(variants['HDCQ-uniform']))})"
            )
    return lines


def per_checks(grouped: dict, references: dict) -> list[str]:
    """The PER target per task: prioritized replay gets there where uniform is clearly slower or fails (mean curves),
    and the final scores with their intervals."""
    lines = []
    for task, variants in grouped.items():
        if not {"HDCQ", "HDCQ-uniform"} <= set(variants):
            continue
        refs = references.get(task, {})
        for name in ("HDCQ", "HDCQ-uniform"):
            lines.append(f"{task}: {against_do_nothing(name, variants[name], refs)}")
        steps = variants["HDCQ"][0]["steps"]
        curves = {name: np.mean([r["scores"] for r in variants[name]], axis=0) for name in ("HDCQ", "HDCQ-uniform")}
        level = PER_REACHED * max(float(curve.max()) for curve in curves.values())
        # per seed, the steps each run takes to the level ("never": twice the budget, a bound in uniform's favour)
        never = 2 * steps[-1]
        reached = {
            name: [evaluation.first_step_at(steps, r["scores"], level) or never for r in variants[name]]
            for name in ("HDCQ", "HDCQ-uniform")
        }
        at = {name: f"{np.mean(value):,.0f} steps" for name, value in reached.items()}
        # uniform's steps over PER's, seed by seed (the same seeds): the target is 1.5x for the whole interval
        ratios = np.divide(reached["HDCQ-uniform"], reached["HDCQ"])
        target = evaluation.target_verdict(ratios, 1 / PER_CLEARLY_FASTER)
        said = evaluation.verdict(finals(variants["HDCQ"]), finals(variants["HDCQ-uniform"]))
        lines.append(
            f"{task}: runs first at {level:.2f} ({PER_REACHED:.0%} of the best mean-curve value), mean over seeds "
            f"(never: {never:,}): PER {at['HDCQ']}, uniform {at['HDCQ-uniform']} (target: uniform needs 1.5x PER's "
            f"steps, for the whole interval: {target}); final score PER vs uniform: **{said}** "
            f"({evaluation.format_interval(finals(variants['HDCQ']))} vs "
            f"{evaluation.format_interval(finals(variants['HDCQ-uniform']))})"
        )
    return lines


def classic_checks(grouped: dict, references: dict, earlier: dict | None = None) -> list[str]:
    """
    HDCQ against rl-zoo's tuned DQN per classic-control task: final return (intervals), updates, and wall-clock when
    both ran in one run of the part (``earlier``: the provenance of runs kept from another run; then no ratio).
    """
    lines = []
    for task, variants in grouped.items():
        for name, runs in variants.items():
            lines.append(f"{task}: {against_do_nothing(name, runs, references.get(task, {}))}")
        if {"HDCQ", "DQN"} <= set(variants):
            hdcq, dqn = variants["HDCQ"], variants["DQN"]
            if earlier is None:
                clock = f"{mean_of(dqn, 'train_seconds_total') / mean_of(hdcq, 'train_seconds_total'):.2f}x"
            else:  # a ratio of two runs, maybe on two machines, would not be a measurement
                clock = f"not compared ({', '.join(earlier['variants'])} from another run of the part)"
            lines.append(
                f"{task}: HDCQ vs DQN, final return: **{evaluation.verdict(finals(hdcq), finals(dqn))}** "
                f"({evaluation.format_interval(finals(hdcq))} vs {evaluation.format_interval(finals(dqn))}); first "
                f"evaluation at >= {THRESHOLDS[task]:g}: HDCQ {steps_to_threshold(hdcq, THRESHOLDS[task])}, DQN "
                f"{steps_to_threshold(dqn, THRESHOLDS[task])}; gradient steps per env step HDCQ {updates_per_step(hdcq):.2f}, "
                f"DQN {updates_per_step(dqn):.2f}; wall-clock DQN / HDCQ = {clock}"
            )
    return lines


def curves_section(
    part: dict, figures: Path, heading: str, figure: str, alt: str, description: str, checks: Callable[[dict, dict], list[str]]
) -> list[str]:
    """A report section of learning curves: figure, the method's description, one table per task, check lines."""
    grouped = group(part["runs"])
    references = part.get("references", {})
    fig_rl(grouped, references, figures, figure)
    tables = [summary_table(variants, task, references.get(task), THRESHOLDS.get(task)) for task, variants in grouped.items()]
    return [
        *section_head(heading, part),
        description,
        "",
        f"![{alt}](figures/{figure})",
        "",
        *tables,
        *[f"- {line}" for line in checks(grouped, references)],
        "",
    ]


def fig_efficiency(efficiency: dict, figures: Path) -> None:
    labels, ours, paper = [], [], []
    if "il_speed" in efficiency:
        labels.append("IL learn(), encoding incl.\n(BC / HDC-IL)")
        ours.append(efficiency["il_speed"]["learn_ratio_mean"])
        paper.append(14.2)
    elif "il_time_ratio" in efficiency:
        labels.append("IL training time\n(BC / HDC-IL)")
        ours.append(efficiency["il_time_ratio"]["mean"])
        paper.append(14.2)
    labels += ["RL minibatch update\n(DQN 3x512 / HDCQ)", "decision latency\n(MLP / HDC streaming)"]
    ours += [efficiency["train_step"]["speedup_vs_3x512"], efficiency["latency"]["ratio"]]
    paper += [5.3, 14.2]
    figure, axis = plt.subplots(figsize=(7.5, 4))
    x = np.arange(len(labels))
    axis.bar(x - 0.18, ours, 0.36, label="measured here")
    axis.bar(x + 0.18, paper, 0.36, label="paper (Raspberry Pi 4)")
    for xi, value in zip(x, ours):
        axis.text(xi - 0.18, value, f"{value:.1f}x", ha="center", va="bottom", fontsize=8)
    axis.axhline(1, color="k", lw=0.8)
    axis.set_xticks(x, labels, fontsize=8)
    axis.set_ylabel("HDC speed-up over the DNN (x)")
    axis.legend()
    figure.tight_layout()
    figure.savefig(figures / "fig5c_efficiency.png", dpi=110)
    plt.close(figure)


def fig_maps(maps: dict, budget: dict, figures: Path) -> None:
    rows = [(t, v) for t in budget["per_steps"] for v in ("HDCQ", "HDCQ-uniform")]
    columns = budget["map_budgets"]
    figure, axes = plt.subplots(len(rows), len(columns), figsize=(3.6 * len(columns), 2.9 * len(rows)), squeeze=False)
    for i, (task, variant) in enumerate(rows):
        for j, steps in enumerate(columns):
            plot_policy_map(
                maps[f"{task}|{variant}|{steps}"],
                axes[i, j],
                f"{task} {variant}, {steps:,} steps",
                stop_action=evaluation.task_facts(task).stop_action,
            )
    figure.suptitle("Greedy action over the map (arrows: direction of motion, red: stop, grey: no room)", fontsize=10)
    figure.tight_layout()
    figure.savefig(figures / "fig6be_policy_maps.png", dpi=100)
    plt.close(figure)


def git_commit(out: Path) -> str:
    """The checkout's commit (with ``+changes`` when tracked files other than the report's own outputs differ from it).

    ``out``/RESULTS.md and ``out``/figures are left out: a part redone with ``--resume`` rewrites them, so the next part would
    otherwise be marked as made from changed code.
    """
    root = ROOT.resolve()
    paths = [(out / name).resolve() for name in ("RESULTS.md", "figures")]
    outputs = [f":(exclude){path.relative_to(root)}" for path in paths if path.is_relative_to(root)]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *outputs],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
    except OSError:
        return "unknown"
    return (commit.strip() or "unknown") + ("+changes" if dirty.stdout.strip() else "")


#: what a configuration is, for the sealed-seed ledger: the code and settings a part's numbers depend on
CONFIGURATION_PATHS = ("sb3_hdc", "envs", "benchmarks", "zoo_configs")
#: the ledger of sealed seeds: which seeds each part has spent, on which configuration (kept in git)
LEDGER = ROOT / "benchmarks" / "sealed_seeds.json"


def tree_changes(out: Path) -> list[str]:
    """The checkout's changes, untracked files included, other than the report's own outputs under ``out``
    (``git status --porcelain`` lines; ``["git unavailable"]`` where git cannot say)."""
    root = ROOT.resolve()
    outputs = [out / "RESULTS.md", out / "figures", out / "results" / "report", LEDGER]
    excluded = [f":(exclude){p.resolve().relative_to(root)}" for p in outputs if p.resolve().is_relative_to(root)]
    try:
        status = subprocess.run(
            ["git", "status", "--porcelain", "--", ".", *excluded], cwd=ROOT, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return ["git unavailable"]
    return [line for line in status.stdout.splitlines() if line.strip()]


def configuration() -> dict[str, str]:
    """The git tree hash of each of :data:`CONFIGURATION_PATHS` at ``HEAD``: what a sealed part ran on (on a clean
    tree, the files themselves)."""
    hashes = {}
    for path in CONFIGURATION_PATHS:
        run = subprocess.run(["git", "rev-parse", f"HEAD:{path}"], cwd=ROOT, capture_output=True, text=True)
        hashes[path] = run.stdout.strip() or "unknown"
    return hashes


def read_ledger(path: Path | None = None) -> dict:
    """The sealed-seed ledger (default :data:`LEDGER`): ``{"spent": [{"part", "first_seed", "seeds", "configuration",
    "date"}, ...]}``, empty if absent."""
    path = LEDGER if path is None else path
    if not path.is_file():
        return {"spent": []}
    try:
        ledger = json.loads(path.read_text())
        assert isinstance(ledger.get("spent"), list)
    except (ValueError, AssertionError) as error:
        raise SystemExit(f"{path} is not a sealed-seed ledger ({error}); restore it from git") from error
    return ledger


def sealed_first_seed(ledger: dict, parts: list[str], config: dict[str, str]) -> int:
    """
    Where a final run's seeds start: where this configuration's parts last ran, if every part asked for was scored
    on exactly this configuration from one first seed (a rerun repeats them); otherwise after every sealed seed
    spent so far, so that a changed configuration is scored on seeds nothing has seen.
    """
    spent = ledger["spent"]
    starts = {entry["first_seed"] for entry in spent if entry["part"] in parts and entry["configuration"] == config}
    scored = {entry["part"] for entry in spent if entry["configuration"] == config}
    if len(starts) == 1 and set(parts) <= scored:
        return starts.pop()
    used = [seed for entry in spent for seed in entry["seeds"]]
    return max(used, default=FIRST_SEED - 1) + 1


def machine() -> str:
    import gymnasium
    import pymunk
    import stable_baselines3

    return (
        f"{platform.platform()}, {os.cpu_count()} CPUs ({cpu()}), no GPU used; "
        f"Python {platform.python_version()}, torch {th.__version__}, stable-baselines3 {stable_baselines3.__version__}, "
        f"gymnasium {gymnasium.__version__}, pymunk {pymunk.version}, numpy {np.__version__}"
    )


def cpu() -> str:
    """
    The processor and the float paths torch and MKL take on it. Seeded runs repeat exactly on one
    machine; on another CPU (another vector width) sums round differently and RL runs diverge, unless
    the paths are pinned (docs/reproducing-the-paper.md, "Reproducibility"), so each part records the CPU it ran on.
    """
    model = platform.processor() or platform.machine()
    try:
        names = [line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")]
        model = names[0].split(":", 1)[1].strip() if names else model
    except OSError:
        pass
    pinned = [f"{name}={os.environ[name]}" for name in ("ATEN_CPU_CAPABILITY", "MKL_CBWR") if name in os.environ]
    return f"{model}, torch kernels {th.backends.cpu.get_cpu_capability()}" + (f" ({', '.join(pinned)})" if pinned else "")


def section_head(heading: str, part: dict) -> list[str]:
    """The lines that open a part's section of RESULTS.md: its heading and how the part was made."""
    return [f"## {heading}", "", provenance(part), ""]


def provenance(part: dict) -> str:
    """The line under each section: the command, budget, seeds and date that made its numbers."""
    made = part.get("made_by", {})
    minutes = made.get("minutes", float("nan"))
    return (
        f"*Made by `{made.get('command', '?')}` (budget `{made.get('budget', '?')}`, "
        f"{'no seeds: timings of seed-0 models' if made.get('seeds') == [] else 'seeds ' + str(made.get('seeds', '?'))}, "
        f"{made.get('workers', '?')} worker processes, sb3-hdc commit {made.get('commit', '?')}) on {made.get('date', '?')} "
        f"in {minutes:.0f} min; machine as above, "
        f"{'CPU ' + made['cpu'] if 'cpu' in made else 'its CPU not recorded (parts made before 2e14330)'}"
        f"{'; ' + made['machine'] if 'machine' in made else ''}. {seed_status(made)}*"
    )


def seed_status(made: dict) -> str:
    """How a part's seeds stand under the seal: final on sealed seeds, a probe on tuning seeds, or made before it."""
    if made.get("sealed"):
        code = ", ".join(f"{path} {tree[:10]}" for path, tree in made.get("configuration", {}).items())
        return f"Final report on sealed seeds, clean tree ({code})."
    if "sealed" in made:
        return "A probe on tuning seeds (not the final report)."
    return (
        "Made before the seeds were sealed (2026-12-22): earlier tuning had seen some of these seeds "
        "(issue 38's audit), so read its verdicts as on tuning seeds."
    )


def earlier_runs(part: dict) -> str:
    """Where a part's runs of some variants were kept from an earlier run of it (``--classic-variants``), say which."""
    if "earlier" not in part:
        return ""
    made = part["earlier"]["made_by"]
    return (
        f" {' and '.join(part['earlier']['variants'])}'s runs are kept from an earlier run of this part, "
        f"`{made.get('command', '?')}` (sb3-hdc commit {made.get('commit', '?')}, {made.get('date', '?')}), "
        "on the same tasks, budgets and seeds."
    )


def write_report(parts: dict, out: Path) -> Path:
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    text = [
        "# ReactHD on our simulator: the paper's evaluation, reproduced",
        "",
        "Machines: 2-CPU Linux VMs, no GPU used, Python 3.11 and torch 2.13 (CPU). Each section was made on a machine "
        "of this kind (a fresh one per work session); its CPU is named under it where it was recorded, and its platform "
        "and library versions for parts made from 2026-12-22 (the text is rendered from the saved results alone, so it "
        "reads the same on any machine), since a seed repeats a run exactly only on one CPU "
        "(docs/reproducing-the-paper.md, Reproducibility). Training runs go several at a time in separate "
        "processes of one thread each, so "
        "wall-clock figures compare runs on one core each. Every number below comes from the runs named under each "
        "section; where HDC loses, the text says so.",
        "",
        f"**Protocol.** Seeds from {FIRST_SEED} on are sealed: only `python -m benchmarks.report --final`, on a clean "
        "tree, runs them, and `benchmarks/sealed_seeds.json` records which seeds each part spent on which code; a "
        "configuration changed after its sealed run is scored on seeds after every one spent. Tuning and probe runs "
        "(every script on its own, the report without `--final`) take seeds below it, and the line under each section "
        "says which kind made it. Parts made before the seal (2026-12-22) ran seeds 100-114 that earlier tuning had "
        "partly seen: their verdicts stand as tuning-seed results until rerun. Every table and plot has a do-nothing "
        "row ('always stop': "
        "the robot's stop action held for ever; 'do nothing': the no-op action of classic control, where it has one) and a "
        "random policy, scored on the same evaluation episodes; a method is said to have learned only when its interval "
        "lies above the do-nothing row's. Intervals are 95% Student-t intervals of the mean over seeds; 'ahead' and "
        "'behind' are said only when two intervals do not overlap, otherwise 'level'. One metric per claim, fixed before "
        "the runs: the final score (the last evaluation, 10 deterministic episodes) for every RL comparison, and the first "
        "evaluation at a fixed threshold (`THRESHOLDS` in `benchmarks/report.py`) for steps-to-score. No evaluation is taken "
        "before a model's first update. Both RL learners see LiDAR ranges divided by the max range, take one gradient step "
        "per 4 env steps on the LiDAR tasks (the tables show each side's) and have their libraries' default learning "
        "rates there (`zoo_configs/`). Imitation: model selection (best epoch, early stopping) sees only the validation "
        "episodes split from the training demonstrations; every accuracy and closed-loop score is on test episodes "
        "recorded from other seeds, next to the majority-class accuracy.",
        "",
    ]
    if "il" in parts:
        il = {**parts["il"], **il_bench.summarize(parts["il"]["runs"])}  # the text of today's checks, from the saved runs
        fig_il(il, figures)
        protocol = il.get("protocol", {})
        text += [
            *section_head(PART_HEADINGS["il"], il),
            "Scripted experts' demonstrations (`sb3_hdc.envs.experts`): the same training episodes, "
            "validation split (10% of them) "
            "and seeds for every method, and separate test episodes from other seeds ("
            + ", ".join(
                f"{task} {n} training / {protocol.get('test_episodes', {}).get(task, '?')} test"
                for task, n in protocol.get("episodes", {}).items()
            )
            + " episodes"
            + "".join(
                f"; {task} with `{keyword_text(kwargs)}`" for task, kwargs in protocol.get("env_kwargs", {}).items() if kwargs
            )
            + f"). Accuracies on the test episodes; closed-loop score: the learned policy driving its env for "
            f"{protocol.get('closed_loop_episodes', '?')} episodes (steps survived on AVO/TRA, return on the others). "
            "'majority class' predicts the training demonstrations' most frequent action everywhere, 'always stop' the "
            "stop action, 'random' a uniform draw. "
            + nearest_return_text(protocol)
            + "Negative-aware accuracy counts 'stop' as correct for any label, so "
            "always-stop scores 100% on it: read it next to plain accuracy and the closed-loop score. Values: mean over "
            "seeds [95% Student-t interval].",
            "",
            "![Fig. 5a](figures/fig5a_imitation.png)",
            "",
            "![Fig. 6a](figures/fig6a_ablations.png)",
            "",
            il["table"],
            *[f"- {c}" for c in il["checks"]],
            *[f"- {line}" for line in negative_aware_scale(parts.get("experts", {}), protocol.get("env_kwargs"))],
            "",
        ]
    if "il_fresh" in parts:
        text += il_fresh_section(parts["il_fresh"], parts.get("il"))
    if "experts" in parts:
        experts = parts["experts"]
        tables, checks = predictability_bench.summarize(experts["runs"])
        variants = ", ".join(f"'{v}' on {', '.join(tasks)}" for v, tasks in experts["variants"].items())
        text += [
            *section_head(PART_HEADINGS["experts"], experts),
            "On AVO's and TRA's former demonstrations always-stop matched both learners. "
            "`benchmarks/expert_predictability.py` asks whether the demonstrations allow better: how far the labels are "
            "from the expert's own noise-free decision (reaction delay, hesitation, neighbouring-direction noise), and "
            "how well stronger predictors do on the same test episodes: the noise-free expert (the ceiling), an MLP on the "
            "true state the expert sees (positions and velocities), the same on a snapshot without velocities (at best what "
            "one scan shows), a kNN on the observation, the same MLP on the scan's closest return (the range and bearing "
            "of the nearest return in the two newest scans: a learner on the same scans as BC and HDC-IL that is told "
            "what to look at), BC and HDC-IL. Targets (the issue's): plain accuracy >= majority "
            "class + 5 points, closed loop >= 1.3x always stop, 'met' only where the whole interval clears it. "
            f"Variants: {variants}. **The change this led to:** AVO's expert used to score 'stop' among its choices "
            "inside its 1.5 m trigger, and 'stop' won every tie of its capped scores, so it stood still whenever the "
            "obstacle's predicted course passed by, which only the obstacle's velocity tells ('AVO stop-scoring expert' "
            "below). It now always moves inside the trigger (`AvoidExpert.first_scored = 1`, `envs/experts.py`), so "
            "'stop' means what one scan shows; the first section's AVO rows are on the new expert's demonstrations. "
            + tra_change_text(parts.get("il", {}).get("protocol", {}).get("env_kwargs", {}).get("LidarTrack-v0"))
            + "TRA's expert is unchanged; its variants look for what hides its labels from the learners: 'TRA one "
            "person' (one walker "
            "instead of three: the crowd), 'reactive experts' (an expert that always moves outside its comfort band, "
            "aiming at where the person is, not where it will be: the person's velocity), 'TRA 12 m hall (one person)' "
            "(a 12 m arena instead of 7 m: walls mostly beyond the band the robot keeps), 'TRA 2.5 m range (one person)' "
            "(the LiDAR limited to 2.5 m, half a metre past where the task loses the person: farther walls read as no "
            "return) and 'TRA 12 m hall and 2.5 m range (one person)', where in most scans the person is the only "
            "return. Read the closest-return MLP against BC and HDC-IL: where it clears the majority and they do not, "
            "the scans hold what the labels need, and what defeats the learners is finding the person among the other "
            "returns from the whole scan (HDC-IL's encoding is a kernel over the whole scan, as the kNN's distance is). "
            "**What this led to for HDC-IL:** an encoder that keeps only each scan's nearest return "
            "(`NearestReturnEncoder`, `encoder=\"nearest\"`); the first section's 'HDC-IL nearest return' row is "
            "HDC-IL with it on the tasks as that section runs them, and the tables below have it for every variant. "
            "It and the "
            "closest-return MLP see only the "
            "closest return, which while the task runs is inside 2.5 m, so their rows with the 2.5 m range repeat "
            "those without it. 'HDC-IL nearest+circular' (where the part has it) is HDC-IL with that encoding and "
            "the paper's circular encoding of the whole scan side by side (`NearestAndCircularEncoder`, "
            '`encoder="nearest+circular"`, no stop margin): the closest return plus the walls. '
            f"{experts['seeds']} seeds; mean [95% CI] over seeds.",
            "",
            tables,
            *[f"- {c}" for c in checks],
            "",
        ]
    if "ablations" in parts:
        ablations = parts["ablations"]
        defs = ablation_sweep_defs(budget_of(ablations)["ablations"])
        ablation_bench.plot(
            ablations["sweeps"], ablations["held_out"], ablations["similarity"], figures / "ablation_sweeps.png", defs
        )
        text += [
            *section_head(PART_HEADINGS["ablations"], ablations),
            "`benchmarks/ablation_sweeps.py` (see its docstring): HDC-IL's test accuracy against the circular "
            "encoding's `kappa` (`kappa=1`: an independent base hypervector per beam, the 'no circular encoding' "
            "ablation), the bandwidth, the number of demonstration episodes and hard-negative mining on TRA, each with "
            "and without early stopping; and the paper's generalisation argument for circular encoding tested directly: "
            "on AVO the training samples show the obstacle only in some sectors of bearing, the test samples only in the "
            "others. 'move accuracy' is plain accuracy on the samples the expert labelled with a move, where the stop "
            "majority cannot hide a difference. The last panel is what the encoding does: the similarity of the "
            "encodings of one obstacle moved across beams.",
            "",
            "![Ablation sweeps](figures/ablation_sweeps.png)",
            "",
            ablation_bench.sweep_table(ablations["sweeps"], defs).strip(),
            "",
            ablation_bench.held_out_table(ablations["held_out"]).strip(),
            "",
            ablation_bench.similarity_table(ablations["similarity"]).strip(),
            "",
        ]
    if "rl" in parts:
        budget = budget_of(parts["rl"])
        text += curves_section(
            parts["rl"],
            figures,
            PART_HEADINGS["rl"],
            "fig5b_rl.png",
            "Fig. 5b",
            f"{', '.join(budget['rl_variants'])} (HDCQ: its defaults, permuted pivots and prioritized replay by "
            "surprise; HDCQ-uniform: uniform replay; "
            "HDCQ-dense: HDCQ with the encoder option `pivot_structure='dense'`, the paper's pivots; DQN: "
            "SB3's with the paper's 3x512 MLP), hyperparameters from `zoo_configs/`, "
            + ", ".join(
                f"{task} {steps:,} steps ({budget.get('rl_evaluations', {}).get(task, DEFAULT_EVALUATIONS)} evaluations)"
                for task, steps in budget["rl_steps"].items()
            )
            + f", each evaluation the mean over {budget['rl_eval_episodes']} deterministic episodes "
            "(steps survived on AVO/TRA, the task's return on NAV1/NAV2). The navigation tasks train through "
            "`sb3_hdc.envs.shaping.ProgressShaping` (a reward for progress towards the next checkpoint, the same for "
            "both learners) and are scored on the task's own reward. `LidarNav2Fixed-v0` drives one map every episode, as "
            "the paper's robot did. Lines: mean over seeds; bands: 95% Student-t interval; dashed: the reference policies."
            + left_out(budget),
            rl_checks,
        )
    if "efficiency" in parts:
        efficiency = parts["efficiency"]
        fig_efficiency(efficiency, figures)
        step, latency = efficiency["train_step"], efficiency["latency"]
        text += [
            *section_head(PART_HEADINGS["efficiency"], efficiency),
            "![Fig. 5c](figures/fig5c_efficiency.png)",
            "",
            "| measure (one thread) | HDC | DNN (3x512) | HDC speed-up | paper |",
            "|---|---|---|---|---|",
        ]
        if "il_speed" in efficiency:
            speed = efficiency["il_speed"]
            hdc = np.mean([r["hdc_learn_s"] for r in speed["per_task"].values()])
            bc = np.mean([r["bc_learn_s"] for r in speed["per_task"].values()])
            text += [
                f"| IL, whole `learn()`, encoding included (`imitation_speed.py`, mean over {len(speed['per_task'])} "
                f"LiDAR tasks) | {hdc:.1f} s | {bc:.1f} s | {speed['learn_ratio_mean']:.1f}x | 14.2x |",
                f"| IL, time to the final validation accuracy (same runs) | | | {speed['to_final_ratio_mean']:.1f}x | 14.2x |",
            ]
        if "il_learn_ratio" in efficiency:
            workers = parts.get("il", {}).get("made_by", {}).get("workers", "?")
            text.append(
                f"| IL, whole `learn()`, from the imitation part's runs ({workers} at a time; mean over the LiDAR tasks) | | "
                "| "
                f"{efficiency['il_learn_ratio']['mean']:.1f}x | 14.2x |"
            )
        text += [
            f"| RL minibatch update (batch 64) | {step['hdcq_ms']:.2f} ms | {step['dqn_3x512_ms']:.2f} ms | "
            f"{step['speedup_vs_3x512']:.1f}x | 5.3x |",
        ]
        if "us" in latency:  # latency.py's table, as it prints it
            text += latency_bench.rows(latency)
        else:  # a part saved before the default actor was measured
            text.append(
                f"| decision per LiDAR scan: numpy runtime vs SB3's q_net in torch | {latency['hdc_streaming_us']:.0f} us | "
                f"{latency['mlp_3x512_forward_us']:.0f} us | {latency['ratio']:.1f}x | 14.2x |"
            )
        if "mlp_3x512_numpy_us" in latency:
            text += [
                f"| decision: numpy runtime vs the same MLP in numpy | {latency['hdc_streaming_us']:.0f} us | "
                f"{latency['mlp_3x512_numpy_us']:.0f} us | {latency['ratio_numpy_mlp']:.1f}x | |",
                f"| decision: torch streaming actor vs q_net in torch | {latency['hdc_torch_streaming_us']:.0f} us | "
                f"{latency['mlp_3x512_forward_us']:.0f} us | {latency['ratio_torch_hdc']:.1f}x | |",
                f"| decision: numpy runtime, `pivot_structure='permuted'` (then an option, now the default) | "
                f"{latency['hdc_permuted_pivots_us']:.0f} us | {latency['mlp_3x512_forward_us']:.0f} us | "
                f"{latency['ratio_permuted_pivots']:.1f}x | |",
            ]
        text.append("")
        if "busy_machine" in efficiency:
            busy = efficiency["busy_machine"]
            ours, default = busy["n_threads_1"], busy["torch_default"]
            text += [
                f"- On a busy machine (one other CPU-bound process on the {busy['cpus']} cores), HDCQ on `LidarEnv` keeps "
                f"{ours['busy_over_idle']:.0%} of its idle speed ({ours['busy_steps_per_s']:.0f} against "
                f"{ours['idle_steps_per_s']:.0f} steps/s) with its default `n_threads=1`; with "
                f"{busy['torch_default_threads']} threads (one per CPU, torch's default) it keeps "
                f"{default['busy_over_idle']:.0%} (target: within 25%).",
            ]
        if "env_speed" in efficiency:
            speed = efficiency["env_speed"]
            text += [
                f"- `LidarNav2-v0` runs {speed['steps_per_s']:.0f} steps/s counting its {speed['resets']} resets "
                f"({speed['steps_per_s_without_resets']:.0f} without them), random actions, one core "
                f"(target >= {env_speed_bench.TARGET}).",
            ]
        text.append("")
    if "robot" in parts:
        robot = parts["robot"]
        us = robot["us"]
        text += [
            *section_head(PART_HEADINGS["robot"], robot),
            f"`benchmarks/controller_speed.py`: default HDCQ on `LidarEnv` (D = {robot['dim']}, L = 7, F = 720) exported with "
            "`sb3_hdc.deploy.export` and loaded by `HDCController.load`; one decision per new scan on one thread, "
            "against SB3's 3x512 `q_net` in torch and the same MLP in numpy (alternating rounds, best round each). "
            "Memory: the arrays a loaded controller holds (tracemalloc), and the resident memory of a fresh "
            "numpy-only process that imports `sb3_hdc.deploy`, loads the file and decides once.",
            "",
            "| controller | decision | vs MLP torch | vs MLP numpy | file | load | arrays held | resident (numpy alone) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for structure in [name for name in controller_bench.CONTROLLERS if name in robot]:
            s, mine = robot[structure], us[f"controller_{structure}"]
            process = s.get("process") or {}
            resident = (
                f"{process['with_controller'] / 1e6:.1f} MB ({process['numpy_alone'] / 1e6:.1f} MB)" if process else "n/a"
            )
            text.append(
                f"| {controller_bench.CONTROLLER_NAMES[structure]} | {mine:.0f} us | {us['mlp_torch'] / mine:.1f}x | "
                f"{us['mlp_numpy'] / mine:.1f}x | "
                f"{s['file_bytes'] / 1e6:.2f} MB | {s['load_s'] * 1e3:.1f} ms | {s['array_bytes'] / 1e6:.2f} MB | {resident} |"
            )
        text += [
            "",
            f"The MLP: {us['mlp_torch']:.0f} us in torch, {us['mlp_numpy']:.0f} us in numpy. The RPLidar A1 delivers a "
            f"scan every 118 ms (paper V-A): the slowest controller's decision is "
            f"{max(v for k, v in us.items() if k.startswith('controller_')) / 118e3:.2%} of that period on this machine. "
            "The nearest-return controller encodes a scan with F comparisons and 3 x D multiply-adds, where the circular "
            "one needs C x D (C = 72 pivots).",
            "",
        ]
    if "categorical" in parts:
        cat = parts["categorical"]
        runs = cat["runs"]
        md, rff, bc = "HDC-IL, MultiDiscrete encoding", "HDC-IL, RFF on the Box form", "BC (3x512), Box form"
        text += [
            *section_head(PART_HEADINGS["categorical"], cat),
            "`benchmarks/categorical.py`: HDC-IL with the `MultiDiscreteEncoder` on "
            '`GridNav-v0(observation="multidiscrete")` '
            "(the seven features as categories) against HDC-IL with random Fourier features and BC (3x512) on the Box form "
            f"of the same episodes; {len(runs)} seeds, {cat['episodes']} training and {cat['test_episodes']} test episodes, "
            f"{cat['closed_loop']} closed-loop episodes per seed; mean [95% CI] over seeds.",
            "",
            "| | test accuracy % | closed-loop return |",
            "|---|---|---|",
        ]
        for name in runs[0]:
            accuracy = [100 * run[name]["accuracy"] for run in runs]
            closed = [run[name]["closed_loop"] for run in runs]
            text.append(f"| {name} | {evaluation.format_interval(accuracy)} | {evaluation.format_interval(closed, 2)} |")
        text.append("")
        for other in (rff, bc):
            verdicts = [
                evaluation.verdict([r[md][key] for r in runs], [r[other][key] for r in runs])
                for key in ("accuracy", "closed_loop")
            ]
            text.append(f"- MultiDiscrete HDC-IL against {other}: accuracy {verdicts[0]}, closed-loop return {verdicts[1]}.")
        text.append("")
    if "real_logs" in parts:
        real = parts["real_logs"]
        text += [*section_head(PART_HEADINGS["real_logs"], real)]
        if not real["results"]:
            text += [
                f"Not run: none of the files was found (folder {real['directory']!r}). The logs are not in the repository "
                '(their licences do not allow it); docs/reproducing-the-paper.md, "Real robots\' logs", says where each '
                "comes from. Pass their folder with `--real-logs DIR`.",
                "",
            ]
        else:
            text += [
                "`benchmarks/real_logs.py`: each learner with its defaults, trained on the first 80% of each log (RORB: "
                "its first 800 rows) and scored on the rest, which no choice of a default saw (the defaults were chosen "
                "on the tuning parts, each log's first half). Labels from the robot's motion to the next scan "
                "(differential table); RORB's are a person's moves. Accuracy mean [95% interval] over seeds; fit CPU "
                "seconds, one thread, means.",
                "",
                *real_logs_bench.table(real["results"]),
                "",
                "The issue's targets, by the interval over seeds:",
                "",
                *real_logs_bench.checks(real["results"]),
                "",
            ]
            if real["missing"]:
                text += [f"Not found, so not run: {', '.join(real['missing'])}.", ""]
    if "nav2" in parts:
        budget = budget_of(parts["nav2"])
        text += curves_section(
            parts["nav2"],
            figures,
            PART_HEADINGS["nav2"],
            "nav2.png",
            "NAV2",
            "HDCQ and DQN (3x512 MLP) on "
            + ", ".join(f"{task} {steps:,} steps" for task, steps in budget["nav2_steps"].items())
            + f" ({budget['nav2_evaluations']} evaluations, each the mean over {budget['rl_eval_episodes']} deterministic "
            "episodes of the task's own reward), hyperparameters from `zoo_configs/`. Both train through "
            "`sb3_hdc.envs.shaping.ProgressShaping`. HDCQ's NAV2 entries take the Q-function of "
            "the q-function sweep on the fixed "
            "map (study 'hdcq-nav2fixed-20k', tuning seeds 1 and 2; the schedule stays DQN's; see `zoo_configs/hdcq.yml`; "
            "an rl section made before commit f37c2bb has HDCQ's earlier fixed-map entry). "
            "On drawn maps both also train through `sb3_hdc.envs.curriculum.MapCurriculum`: "
            "the first maps hold a share of the "
            "task's objects that grows with the steps taken, the task's own maps from 10,000 steps; evaluations are on "
            "the task's own maps; the row '"
            + NO_CURRICULUM
            + "' is HDCQ on drawn maps without it. Lines: mean over seeds; bands: 95% Student-t interval; "
            "dashed: the reference policies.",
            nav2_checks,
        )
    if "nav2_ceiling" in parts:
        ceiling = parts["nav2_ceiling"]
        ceiling_sizes = ceiling.get("imitation", {}).get("sizes") or [ceiling.get("imitation", {}).get("episodes", "?")]
        text += [
            *section_head(PART_HEADINGS["nav2_ceiling"], ceiling),
            "`benchmarks/nav2_ceiling.py`: is drawn-map NAV2 out of the learners' reach because of what their LiDAR "
            "observation holds? Hand-written policies on the learners' evaluation episodes (seeds "
            f"{ceiling['seeds'][0]}-{ceiling['seeds'][-1]}, {ceiling['episodes']} episodes each, the task's own reward): "
            "the shortest-path expert without its human noise (it reads the path from the env: the ceiling); a "
            "reactive rule that sees obstacles only through the newest scan and takes, of the moves whose corridor is "
            "free for 0.35 m, the one closest to its aim, once aiming at the goal's true bearing (a fact no observation "
            "holds) and once at 45 degrees throughout ('scan only': the goal's direction from the start in every map, "
            "the robot's heading staying 0), which uses nothing a learner does not see; and, on drawn maps, HDC-IL "
            "(the imitation part's settings) and BC (the paper's 3 x 512 MLP) trained on "
            + " and on ".join(str(n) for n in ceiling_sizes)
            + " episodes of the scan-only rule's demonstrations (other seeds"
            + ("; the smaller set the first episodes of the larger" if len(ceiling_sizes) > 1 else "")
            + "): can a policy on the learners' observation represent what the rule does? Their share of the rule's "
            f"actions on {ceiling.get('imitation', {}).get('test_episodes', 'a few')} held-out rule episodes tells not "
            "fitting the rule apart from fitting it but drifting off its states when driving"
            + (
                "; their share on their own training episodes (less the validation split), and more demonstrations, tell "
                "a rule the encoding cannot hold from one the data does not pin down"
                if len(ceiling_sizes) > 1
                else ""
            )
            + ". Mean over seeds [95% CI]; goal reached: share of episodes.",
            "",
            *nav2_ceiling_bench.table(ceiling),
            *[f"- {line}" for line in nav2_ceiling_checks(ceiling)],
            "",
        ]
    if "nav2_long" in parts:
        budget = budget_of(parts["nav2_long"])
        text += curves_section(
            parts["nav2_long"],
            figures,
            PART_HEADINGS["nav2_long"],
            "nav2_long.png",
            "NAV2, longer budget",
            "The budget lever on drawn maps: HDCQ with its `zoo_configs/hdcq.yml` entry (progress shaping and the map "
            f"curriculum, as in the previous section), and '{CORRIDORS}': the same entry with `policy_kwargs="
            f"{CORRIDOR_POLICY}` (`CorridorEncoder`, ours, not the paper's: each scan by the free corridor length in "
            "each of the 8 move directions, what the scan-only rule of the section above reads; where present), on "
            + ", ".join(f"{task} {steps:,} steps" for task, steps in budget["nav2_long_steps"].items())
            + f" ({budget['nav2_long_evaluations']} evaluations, each the mean over {budget['rl_eval_episodes']} "
            "deterministic episodes of the task's own reward). DQN is not run here: at this budget its runs take about "
            "40 minutes each on one core. Lines: mean over seeds; bands: 95% Student-t interval; dashed: the reference "
            "policies.",
            nav2_long_checks,
        )
    if "per" in parts:
        budget = budget_of(parts["per"])
        text += curves_section(
            parts["per"],
            figures,
            PART_HEADINGS["per"],
            "fig6_per.png",
            "Fig. 6",
            "HDCQ with the paper's prioritized replay by surprise and with uniform replay (otherwise the same "
            "`zoo_configs/hdcq.yml` entry), "
            + ", ".join(
                f"{task} {steps:,} steps ({budget.get('rl_evaluations', {}).get(task, DEFAULT_EVALUATIONS)} evaluations)"
                for task, steps in budget["per_steps"].items()
            )
            + f", each evaluation the mean over {budget['rl_eval_episodes']} deterministic episodes of the task's own "
            "reward. Lines: mean over seeds; bands: 95% Student-t interval; dashed: the reference policies.",
            per_checks,
        )
    if "per_sparse" in parts:
        budget = budget_of(parts["per_sparse"])
        text += curves_section(
            parts["per_sparse"],
            figures,
            PART_HEADINGS["per_sparse"],
            "fig6_per_sparse.png",
            "PER without shaping",
            "The previous section's runs (the same tasks, budgets, seeds and `zoo_configs/hdcq.yml` entries) trained on "
            "the task's own reward, without the entry's `sb3_hdc.envs.shaping.ProgressShaping`: a sparser reward, where the "
            "transitions that reach a checkpoint are rare and surprising, the textbook case for prioritized replay. "
            + ", ".join(f"{task} {steps:,} steps" for task, steps in budget["per_steps"].items())
            + f"; each evaluation the mean over {budget['rl_eval_episodes']} deterministic episodes of the task's reward. "
            "Lines: mean over seeds; bands: 95% Student-t interval; dashed: the reference policies.",
            per_checks,
        )
    if "maps" in parts:
        budget = budget_of(parts["maps"])
        fig_maps(parts["maps"]["maps"], budget, figures)
        text += [
            *section_head(PART_HEADINGS["maps"], parts["maps"]),
            "The greedy action at each point of a grid over the map (seed-0 layout), for HDCQ with and without prioritized "
            f"replay (the per part's first seed, {FIRST_SEED}) after {', '.join(f'{b:,}' for b in budget['map_budgets'])} "
            "steps. The robot is placed at each point with `reset(options={'robot_pose': ...})` and acts on what its LiDAR "
            "sees there.",
            "",
            "![Fig. 6b-e](figures/fig6be_policy_maps.png)",
            "",
        ]
    if "classic" in parts:
        classic = parts["classic"]
        budget = budget_of(classic)
        ran = {run["env_id"] for run in classic["runs"]}
        for task in [task for task in ZOO_BUDGETS if task in ran]:
            of_task = {key: value for key, value in classic.items() if key not in ("earlier", "kept_tasks")}
            of_task.update(provenance_of(classic, task), runs=[run for run in classic["runs"] if run["env_id"] == task])
            text += curves_section(
                of_task,
                figures,
                classic_heading(task),
                f"classic_{task}.png",
                f"classic control, {task}",
                "HDCQ and DQN (rl-zoo's tuned hyperparameters, `zoo_configs/dqn.yml`; HDCQ takes as many gradient steps per "
                f"env step as DQN's entry) at rl-zoo's step budget, scored every tenth of it by the mean return of "
                f"{budget['classic_eval_episodes']} deterministic episodes. rl-zoo's DQN benchmark: {task} "
                f"{RL_ZOO_DQN[task]}." + earlier_runs(of_task),
                functools.partial(classic_checks, earlier=of_task.get("earlier")),
            )
    if "acrobot_readout" in parts:
        readout = parts["acrobot_readout"]
        text += [
            *section_head(PART_HEADINGS["acrobot_readout"], readout),
            "`benchmarks/acrobot_readout.py`: HDCQ's Q-function is linear in its hypervectors, and on Acrobot-v1 it was "
            "behind DQN with the paper's squared-error step (the history is in the entry's comment in "
            "`zoo_configs/hdcq.yml`; the previous section has today's entry). Could any action hypervectors over "
            "HDCQ's own encoder (its entry's dimension, bandwidth and input scaling) act as well as DQN? DQN is "
            "trained with its entry at the budget below; the states it visits with "
            f"{100 * budget_of(readout)['acrobot_readout']['label_eps']:.0f}% random actions are "
            "labelled with its Q-values; action hypervectors are fitted to them by ridge regression (the ridge that best "
            "keeps DQN's greedy action on held-out labelled episodes), and both policies are scored on the same "
            "deterministic evaluation episodes. Return: mean over episodes [95% CI].",
            "",
            *acrobot_readout_bench.table(readout).splitlines(),
            "",
            *[f"- {line}" for line in acrobot_readout_checks(readout)],
            "",
        ]
    path = out / "RESULTS.md"
    path.write_text(with_summary(with_kept_sections("\n".join(text), parts, path), parts))
    return path


def sections_of(text: str) -> tuple[str, dict[str, str]]:
    """The text before its first ``## `` heading, and each ``## `` section's text by its heading."""
    head, *chunks = re.split(r"^(?=## )", text, flags=re.MULTILINE)
    return head, {chunk.splitlines()[0][3:].strip(): chunk for chunk in chunks}


def classic_heading(task: str) -> str:
    """The classic part's section for one task: each task its own, so a run of some tasks keeps the others'."""
    return f"{PART_HEADINGS['classic']}: {task}"


def headings_of(name: str, sections: dict[str, str]) -> list[str]:
    """The headings among ``sections`` that part ``name`` writes: its own, or, for the classic part, one per task."""
    if name != "classic":
        return [PART_HEADINGS[name]] if PART_HEADINGS[name] in sections else []
    return [classic_heading(task) for task in ZOO_BUDGETS if classic_heading(task) in sections]


#: The one-screen summary at the top of RESULTS.md: per part, the check lines of its section that carry its headline
#: claims (the first line matching each pattern), each with its figure, 95% interval and verdict as the section says it
SUMMARY_CLAIMS: dict[str, tuple[str, ...]] = {
    "il_fresh": tuple(
        rf"^- {task}: HDC-IL one setting per task {claim}"
        for task in ("LidarAvoid-v0", "LidarTrack-v0")
        for claim in ("- BC plain accuracy", "- BC closed-loop score", "plain accuracy - majority class")
    ),
    "rl": tuple(rf"^- {task}: HDCQ vs DQN" for task in LIDAR_RL_TASKS),
    "nav2": tuple(rf"^- {task}: target HDCQ final return" for task in ("LidarNav2Fixed-v0", "LidarNav2-v0")),
    "nav2_ceiling": (r"^- LidarNav2-v0: the scan-only rule against always stop",),
    "nav2_long": (r"^- LidarNav2-v0: HDCQ's final return against the target",),
    "per": (r"^- \S+: runs first at",),
    "classic": tuple(rf"^- {task}: HDCQ vs DQN, final return" for task in ZOO_BUDGETS),
    "acrobot_readout": (r"^- Acrobot-v1: the read-out",),
}


def anchor(heading: str) -> str:
    """The link a markdown renderer (GitHub's) gives a ``## heading``."""
    return "#" + re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def seeds_note(part: dict) -> str:
    """How many seeds a summary row stands on, and whether they are the final report's sealed seeds."""
    seeds = part.get("made_by", {}).get("seeds") or []
    return f"{len(seeds)} sealed" if is_sealed(part) else f"{len(seeds)}, before the seal"


def summary_of(parts: dict, sections: dict[str, str]) -> str:
    """
    The summary that opens RESULTS.md: the headline check lines (:data:`SUMMARY_CLAIMS`) of the sections rendered
    from saved results (``parts``), each linked to its section; the kept sections are named, not summarized.
    """
    rows = []
    for name, patterns in SUMMARY_CLAIMS.items():
        if name not in parts:
            continue
        lines = [line for heading in headings_of(name, sections) for line in sections[heading].splitlines()]
        headings = headings_of(name, sections)
        for pattern in patterns:
            found = [(i, line) for i, line in enumerate(lines) if re.match(pattern, line)]
            if found:
                line = found[0][1]
                heading = next(h for h in headings if line in sections[h])
                rows.append(f"| [{heading}]({anchor(heading)}) | {line[2:].replace('|', '/')} | {seeds_note(parts[name])} |")
    kept = [PART_HEADINGS[name] for name in PARTS if name not in parts and headings_of(name, sections)]
    return (
        "\n".join(
            [
                "## At a glance",
                "",
                "The headline claims, each as its section states it (claim, figure, 95% Student-t interval over seeds, "
                "verdict by `sb3_hdc.evaluation`), from the sections rendered from saved results. "
                + (
                    f"Not summarized, kept as older commits wrote them (their own interval method, seeds that tuning had "
                    f"partly seen) until rerun: {'; '.join(kept)}."
                    if kept
                    else ""
                ),
                "",
                "| section | claim, figure [interval]: verdict | seeds |",
                "|---|---|---|",
                *rows,
                "",
            ]
        )
        + "\n"
    )


def with_kept_sections(text: str, parts: dict, path: Path) -> str:
    """
    The report ``text`` of the ``parts`` at hand, with the sections of the other parts kept as they stand in
    the RESULTS.md at ``path`` (each with its own provenance line), in the order of :data:`PARTS`: a part
    whose saved results are not here (a fresh checkout, where ``results/`` is not kept) is not dropped. The
    classic part writes a section per task, and keeps those of the tasks it did not run.
    """
    head, fresh = sections_of(text)
    _, kept = sections_of(path.read_text()) if path.exists() else ("", {})
    body = []
    for name in PARTS:
        if name not in parts:
            sections = kept
        else:  # the classic part keeps the sections of the tasks it did not run
            sections = {**kept, **fresh} if name == "classic" else fresh
        for heading in headings_of(name, sections):
            body.append(sections[heading].rstrip("\n") + "\n")
    return head + "\n".join(body)


def with_summary(text: str, parts: dict) -> str:
    """The report ``text`` with :func:`summary_of` its sections between its head and its first section."""
    head, sections = sections_of(text)
    return head + summary_of(parts, sections) + "\n" + text[len(head) :]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="short")
    parser.add_argument("--parts", default=None, help=f"comma-separated, of {', '.join(PARTS)} (default: the budget's)")
    parser.add_argument("--workers", type=int, default=2, help="training processes at a time (one thread each)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks"), help="where RESULTS.md and figures/ go")
    parser.add_argument("--resume", action="store_true", help="reuse the saved results of parts not asked for again")
    parser.add_argument(
        "--final",
        action="store_true",
        help=f"the final report: on a clean tree, on sealed seeds (from {FIRST_SEED}; a changed configuration gets "
        "new ones), recorded in benchmarks/sealed_seeds.json; without it the parts run on tuning seeds from 0 and "
        "need an --out of their own",
    )
    parser.add_argument(
        "--classic-tasks", default=None, help=f"comma-separated, of {', '.join(ZOO_BUDGETS)}: the classic part on these only"
    )
    parser.add_argument(
        "--classic-variants",
        default=",".join(CLASSIC_VARIANTS),
        help="the classic part trains these only (of HDCQ, DQN); with --resume the others' saved runs are kept",
    )
    parser.add_argument(
        "--real-logs",
        default=os.environ.get("SB3_HDC_REAL_LOGS"),
        help=f"folder of the real_logs part's files ({', '.join(f for _, f in REAL_LOG_FILES.values())}); "
        "default $SB3_HDC_REAL_LOGS",
    )
    args = parser.parse_args(argv)
    budget, out = BUDGETS[args.budget], Path(args.out)
    if args.classic_tasks is not None:
        tasks = [task for task in args.classic_tasks.split(",") if task]
        if not tasks or any(task not in ZOO_BUDGETS for task in tasks):
            parser.error(f"--classic-tasks takes names of {', '.join(ZOO_BUDGETS)}, got {args.classic_tasks!r}")
        budget = {**budget, "classic": {task: ZOO_BUDGETS[task] for task in tasks}}
    variants = [variant for variant in args.classic_variants.split(",") if variant]
    if not variants or any(variant not in CLASSIC_VARIANTS for variant in variants):
        parser.error(f"--classic-variants takes HDCQ and/or DQN, got {args.classic_variants!r}")
    store = out / "results" / "report"
    store.mkdir(parents=True, exist_ok=True)
    requested = ",".join(budget["parts"]) if args.parts is None else args.parts
    wanted = [part for part in requested.split(",") if part]  # "" with --resume: rewrite the text only
    unknown = set(wanted) - set(PARTS)
    if unknown:
        raise SystemExit(f"Unknown parts {sorted(unknown)}; choose from {', '.join(PARTS)}")
    command = "python -m benchmarks.report " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.final:
        changes = tree_changes(out)
        if changes:
            raise SystemExit(
                "report --final runs on a clean tree only (commit or stash these first): " + "; ".join(changes[:10])
            )
    elif wanted and out.resolve() == (ROOT / "benchmarks").resolve():
        raise SystemExit(
            "Without --final the report runs tuning seeds (from 0): give it an --out of its own so that it does not "
            "overwrite the final report's results in benchmarks/ (the final report: python -m benchmarks.report --final)"
        )
    ledger = read_ledger() if args.final else None
    config = configuration() if args.final else {}
    first = sealed_first_seed(ledger, wanted, config) if args.final else 0
    commit = git_commit(out)
    parts: dict = {}
    for name in PARTS:
        saved = store / f"{name}.json"
        if name not in wanted:
            if args.resume and saved.exists():
                parts[name] = json.loads(saved.read_text())
                made_under = parts[name].get("made_by", {}).get("protocol", 1)
                if made_under != PROTOCOL:
                    raise SystemExit(
                        f"{saved} was made under evaluation protocol {made_under}, this report is protocol {PROTOCOL}: "
                        f"redo it (--parts {name}) or delete it"
                    )
            continue
        print(f"== {name} ({args.budget}{f', sealed seeds from {first}' if args.final else ''})", flush=True)
        start = time.perf_counter()
        with seed_rules.sealed(first) if args.final else contextlib.nullcontext():
            parts[name] = run_part(name, budget, out, args, parts, variants, saved)
            seeds = [] if name in SEEDLESS else seeds_of(budget[name] if name in OWN_SEEDS else budget)
        parts[name]["made_by"] = {
            "command": command.strip(),
            "budget": args.budget,
            "seeds": seeds,
            "workers": args.workers,
            "commit": commit,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "minutes": (time.perf_counter() - start) / 60,
            "protocol": PROTOCOL,
            "cpu": cpu(),
            "machine": machine(),
            "sealed": args.final,
            **({"configuration": config} if args.final else {}),
        }
        saved.write_text(json.dumps(parts[name], default=float))
        if args.final:
            date = parts[name]["made_by"]["date"]
            ledger["spent"].append({"part": name, "first_seed": first, "seeds": seeds, "configuration": config, "date": date})
            LEDGER.write_text(json.dumps(ledger, indent=1) + "\n")
    path = write_report(parts, out)
    print(f"report: {path}")


def run_part(
    name: str, budget: dict, out: Path, args: argparse.Namespace, parts: dict, variants: list[str], saved: Path
) -> dict:
    """One part's runs, on the seeds :func:`seeds_of` gives where it is called."""
    if name == "il":
        return part_il(budget, out, args.workers)
    elif name == "il_fresh":
        return part_il_fresh(budget, args.workers)
    elif name == "rl":
        return part_rl(budget, out, args.workers)
    elif name == "efficiency":
        return part_efficiency(budget, out, parts.get("il"))
    elif name == "experts":
        return part_experts(budget, args.workers)
    elif name == "ablations":
        return part_ablations(budget)
    elif name == "robot":
        return part_robot(budget)
    elif name == "categorical":
        return part_categorical(budget)
    elif name == "maps":
        if "per" not in parts:
            raise SystemExit("The maps part needs the per part's checkpoints: add per to --parts, or --resume")
        return part_maps(budget, out, parts["per"])
    elif name == "per":
        return part_per(budget, out, args.workers)
    elif name == "nav2":
        return part_nav2(budget, args.workers)
    elif name == "per_sparse":
        return part_per_sparse(budget, args.workers)
    elif name == "nav2_long":
        return part_nav2_long(budget, args.workers)
    elif name == "nav2_ceiling":
        return part_nav2_ceiling(budget)
    elif name == "acrobot_readout":
        return part_acrobot_readout(budget)
    elif name == "real_logs":
        return part_real_logs(budget, args.real_logs)
    else:
        earlier = json.loads(saved.read_text()) if args.resume and saved.exists() else None
        return part_classic(budget, out, args.workers, variants, earlier)


if __name__ == "__main__":
    main()
