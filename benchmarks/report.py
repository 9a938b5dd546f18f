"""
The paper's evaluation (section V, Figures 5 and 6) on our simulator: writes RESULTS.md and its PNG
figures, every number from runs made by this script.

    python benchmarks/report.py                       # the "short" budget, 2 worker processes
    python benchmarks/report.py --budget tiny --out /tmp/report   # a smoke run (the tests use it)
    sb3-hdc bench report --parts rl,maps --resume     # redo some parts, reuse the others' results

Parts: ``il`` (Fig. 5a imitation, 6a ablations), ``rl`` (Fig. 5b: HDCQ, HDCQ without prioritized
replay, DQN with the paper's 3x512 MLP on AVO, TRA, NAV1, NAV2 on a fixed map and on a new map
each episode), ``efficiency`` (Fig. 5c: IL training time, RL minibatch update time, decision
latency), ``maps`` (Fig. 6b-e: NAV1 and fixed-map NAV2 policy maps of HDCQ with and without PER
after several budgets; needs ``rl``), ``per`` (Fig. 6: prioritized against uniform replay on the
fixed-map NAV2 at a longer budget), ``classic`` (CartPole-v1, Acrobot-v1, MountainCar-v0 at
rl-zoo's step budgets). Each part's raw results go to
``OUT/results/report/PART.json`` (``--resume`` reuses them).
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import imitation as il_bench
import latency as latency_bench
import matplotlib
import numpy as np
import torch as th
import train_step as train_step_bench
from common import ROOT
from tqdm import tqdm

from sb3_hdc import HDCQ
from sb3_hdc.experiment import plot_learning_curves, plot_policy_map, policy_map, run_job, summary_table

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# NAV2 twice: on one fixed map (the paper's robot had one room) and on a new map each episode
LIDAR_RL_TASKS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2Fixed-v0", "LidarNav2-v0"]
RL_VARIANTS = ["HDCQ", "HDCQ-uniform", "DQN"]
RL_EVALUATIONS = 10  # points per learning curve
ZOO_BUDGETS = {"CartPole-v1": 50_000, "Acrobot-v1": 100_000, "MountainCar-v0": 120_000}  # rl-zoo's n_timesteps
BUDGETS = {
    "tiny": dict(
        seeds=1,
        il_tasks=["GridNav-v0"],
        il_episodes={"GridNav-v0": 6},
        il_epochs=2,
        il_closed_loop=1,
        rl_steps={"LidarNav1-v0": 300},
        rl_eval_episodes=1,
        map_tasks=["LidarNav1-v0"],
        map_budgets=[150, 300],
        map_resolution=1.0,
        per_steps={"LidarNav1-v0": 300},
        classic={"CartPole-v1": 300},
        classic_eval_episodes=1,
        latency_repeats=50,
        train_step_fill=500,
    ),
    "short": dict(
        seeds=3,
        il_tasks=list(il_bench.TASKS),
        il_episodes=None,
        il_epochs=20,
        il_closed_loop=3,
        # the navigation tasks get twice the steps: their episodes are 2-2.7x longer (600 and 800 steps)
        rl_steps={
            "LidarAvoid-v0": 10_000,
            "LidarTrack-v0": 10_000,
            "LidarNav1-v0": 20_000,
            "LidarNav2Fixed-v0": 20_000,
            "LidarNav2-v0": 20_000,
        },
        rl_eval_episodes=3,
        map_tasks=["LidarNav1-v0", "LidarNav2Fixed-v0"],
        map_budgets=[5000, 10_000, 20_000],
        map_resolution=0.25,
        # the paper's Fig. 6 claim (PER learns NAV2, uniform replay is slower or fails) at 2.5x the rl budget
        per_steps={"LidarNav2Fixed-v0": 50_000},
        classic=ZOO_BUDGETS,
        classic_eval_episodes=5,
        latency_repeats=500,
        train_step_fill=train_step_bench.FILL,
    ),
}
BUDGETS["full"] = {
    **BUDGETS["short"],
    "rl_steps": {task: 50_000 for task in LIDAR_RL_TASKS},
    "map_budgets": [10_000, 25_000, 50_000],
    "per_steps": {"LidarNav2Fixed-v0": 100_000},
}
PARTS = ("il", "rl", "efficiency", "maps", "per", "classic")
PER_REACHED = 0.8  # a variant "gets there" when its mean curve reaches this fraction of the best mean-curve value
PER_CLEARLY_FASTER = 2 / 3  # PER is "clearly faster" when it gets there in at most this fraction of uniform's steps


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


def part_il(budget: dict, out: Path) -> dict:
    result = il_bench.run(
        budget["il_tasks"], budget["seeds"], budget["il_epochs"], budget["il_episodes"], budget["il_closed_loop"]
    )
    return {k: result[k] for k in ("runs", "mean", "checks", "table")}


def training_jobs(steps_by_task: dict[str, int], variants: list[str], seeds: int, eval_episodes: int) -> list[dict]:
    """Jobs for :func:`run_pool`: every task, variant and seed, scored at every tenth of the budget."""
    return [
        dict(
            variant=variant,
            env_id=task,
            timesteps=steps,
            seed=seed,
            eval_freq=max(steps // RL_EVALUATIONS, 1),
            eval_episodes=eval_episodes,
        )
        for task, steps in steps_by_task.items()
        for variant in variants
        for seed in range(seeds)
    ]


def part_rl(budget: dict, out: Path, workers: int) -> dict:
    checkpoint_root = out / "results" / "report" / "checkpoints"
    jobs = training_jobs(budget["rl_steps"], RL_VARIANTS, budget["seeds"], budget["rl_eval_episodes"])
    for job in jobs:
        if job["env_id"] in budget["map_tasks"] and job["variant"] != "DQN" and job["seed"] == 0:
            job["checkpoints"] = tuple(budget["map_budgets"])
            job["checkpoint_dir"] = checkpoint_root / f"{job['env_id']}_{job['variant']}"
    # task by task, DQN's (slow) runs first: a task's HDCQ runs share the other core with its DQN runs,
    # so that the machine's drift over the part's hour affects both sides of each clock ratio alike
    tasks = list(budget["rl_steps"])
    jobs.sort(key=lambda job: (tasks.index(job["env_id"]), job["variant"] != "DQN"))
    return {"runs": run_pool(jobs, workers), "checkpoints": str(checkpoint_root)}


def part_classic(budget: dict, out: Path, workers: int) -> dict:
    jobs = training_jobs(budget["classic"], ["HDCQ", "DQN"], budget["seeds"], budget["classic_eval_episodes"])
    return {"runs": run_pool(jobs, workers), "budgets": budget["classic"]}


def part_per(budget: dict, out: Path, workers: int) -> dict:
    jobs = training_jobs(budget["per_steps"], ["HDCQ", "HDCQ-uniform"], budget["seeds"], budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers)}


def part_efficiency(budget: dict, out: Path, il: dict | None) -> dict:
    result: dict = {
        "train_step": train_step_bench.measure(64, threads=1, fill=budget["train_step_fill"]),
        "latency": latency_bench.measure(budget["latency_repeats"]),
    }
    if il is not None:
        ratios = {
            task: methods["BC (3x512)"]["seconds_to_final_validation_accuracy"]
            / methods["HDC-IL"]["seconds_to_final_validation_accuracy"]
            for task, methods in il["mean"].items()
        }
        result["il_time_ratio"] = {"per_task": ratios, "mean": float(np.mean(list(ratios.values())))}
    return result


def part_maps(budget: dict, out: Path, rl: dict) -> dict:
    maps = {}
    for task in budget["map_tasks"]:
        for variant in ("HDCQ", "HDCQ-uniform"):
            for steps in budget["map_budgets"]:
                path = Path(rl["checkpoints"]) / f"{task}_{variant}" / f"steps_{steps}.zip"
                if not path.exists():
                    raise FileNotFoundError(f"No checkpoint {path}: run the rl part with this budget first")
                grid = policy_map(HDCQ.load(path, device="cpu"), task, seed=0, resolution=budget["map_resolution"])
                maps[f"{task}|{variant}|{steps}"] = {
                    k: np.asarray(v).tolist() if k != "obstacles" else v for k, v in grid.items()
                }
    return {"maps": maps}


# --- figures and text -------------------------------------------------------------------------


def fig_il(il: dict, figures: Path) -> list[str]:
    tasks = list(il["mean"])
    seeds = len(next(iter(next(iter(il["runs"].values())).values())))
    il_bench.plot(il["mean"], tasks, seeds, figures / "fig5a_imitation.png", ["HDC-IL", "BC (3x512)", "single-pass HDC"])
    il_bench.plot(
        il["mean"], tasks, seeds, figures / "fig6a_ablations.png", ["HDC-IL", "HDC-IL no circular", "HDC-IL no mining"]
    )
    return ["fig5a_imitation.png", "fig6a_ablations.png"]


def fig_rl(grouped: dict, figures: Path, name: str) -> None:
    tasks = list(grouped)
    figure, axes = plt.subplots(2, len(tasks), figsize=(4.6 * len(tasks), 7.5), squeeze=False)
    for i, task in enumerate(tasks):
        plot_learning_curves(grouped[task], task, figures / name, axes=(axes[0, i], axes[1, i]))
    figure.tight_layout()
    figure.savefig(figures / name, dpi=100)
    plt.close(figure)


def budget_of(part: dict) -> dict:
    """The budget a saved part was made with."""
    return BUDGETS[part.get("made_by", {}).get("budget", "short")]


def mean_of(runs: list[dict], key: str) -> float:
    """Mean of one figure over the seeds' runs."""
    return float(np.mean([run[key] for run in runs]))


def rl_checks(grouped: dict) -> list[str]:
    """The issue's RL targets per task, met or missed."""
    lines = []
    for task, variants in grouped.items():
        if "HDCQ" not in variants or "DQN" not in variants:
            continue
        hdcq, dqn = variants["HDCQ"], variants["DQN"]
        hdcq_final, dqn_final = mean_of(hdcq, "final_score"), mean_of(dqn, "final_score")
        n = min(len(r["scores"]) for r in hdcq)  # runs of one budget have equal curves; mixed --resume runs may not
        curve = np.mean([r["scores"][:n] for r in hdcq], axis=0)
        reached = np.flatnonzero(curve >= dqn_final)
        steps = f"after {hdcq[0]['steps'][reached[0]]:,} steps" if reached.size else "never"
        clock = mean_of(dqn, "train_seconds_total") / mean_of(hdcq, "train_seconds_total")
        verdict = "met" if hdcq_final >= dqn_final and clock >= 5 else "MISSED"
        ahead = "HDCQ ahead" if hdcq_final > dqn_final else "level" if hdcq_final == dqn_final else "HDCQ behind"
        lines.append(
            f"{task}: HDCQ final {hdcq_final:.2f} vs DQN {dqn_final:.2f} ({ahead}); "
            f"HDCQ's mean curve reaches DQN's final score {steps} (of {hdcq[0]['steps'][-1]:,}); "
            f"training wall-clock DQN / HDCQ = {clock:.2f}x (target: final >= DQN and >= 5x: {verdict})"
        )
        if "HDCQ-uniform" in variants:
            uniform = variants["HDCQ-uniform"]
            area = np.mean([np.mean(r["scores"]) for r in hdcq]), np.mean([np.mean(r["scores"]) for r in uniform])
            final_uniform = mean_of(uniform, "final_score")
            lines.append(
                f"{task}: prioritized vs uniform replay: mean score over training {area[0]:.2f} vs {area[1]:.2f}, "
                f"final {hdcq_final:.2f} vs {final_uniform:.2f} ({'PER ahead' if area[0] > area[1] else 'PER not ahead'})"
            )
    return lines


def per_checks(grouped: dict) -> list[str]:
    """The issue's PER target per task: prioritized replay gets there where uniform is clearly slower or fails."""
    lines = []
    for task, variants in grouped.items():
        if not {"HDCQ", "HDCQ-uniform"} <= set(variants):
            continue
        steps = variants["HDCQ"][0]["steps"]
        curves = {name: np.mean([r["scores"] for r in variants[name]], axis=0) for name in ("HDCQ", "HDCQ-uniform")}
        level = PER_REACHED * max(float(curve.max()) for curve in curves.values())
        reached = {}
        for name, curve in curves.items():
            hits = np.flatnonzero(curve >= level)
            reached[name] = int(steps[hits[0]]) if hits.size else None
        per, uniform = reached["HDCQ"], reached["HDCQ-uniform"]
        met = per is not None and (uniform is None or per <= PER_CLEARLY_FASTER * uniform)
        at = {name: f"{value:,} steps" if value is not None else "never" for name, value in reached.items()}
        lines.append(
            f"{task}: mean curve first at {level:.2f} ({PER_REACHED:.0%} of the best mean-curve value): "
            f"PER {at['HDCQ']}, uniform {at['HDCQ-uniform']}; mean score over training "
            f"{np.mean(curves['HDCQ']):.2f} vs {np.mean(curves['HDCQ-uniform']):.2f}; final "
            f"{mean_of(variants['HDCQ'], 'final_score'):.2f} vs {mean_of(variants['HDCQ-uniform'], 'final_score'):.2f} "
            f"(target: PER gets there, uniform fails or needs 1.5x the steps: {'met' if met else 'MISSED'})"
        )
    return lines


def classic_checks(grouped: dict) -> list[str]:
    """HDCQ against rl-zoo's tuned DQN per classic-control task: final return and wall-clock."""
    lines = []
    for task, variants in grouped.items():
        if {"HDCQ", "DQN"} <= set(variants):
            h, d = mean_of(variants["HDCQ"], "final_score"), mean_of(variants["DQN"], "final_score")
            clock = mean_of(variants["DQN"], "train_seconds_total") / mean_of(variants["HDCQ"], "train_seconds_total")
            lines.append(
                f"{task}: HDCQ {h:.1f} vs DQN {d:.1f} ({'HDCQ ahead or level' if h >= d else 'HDCQ behind'}), "
                f"wall-clock DQN / HDCQ = {clock:.2f}x"
            )
    return lines


def curves_section(
    part: dict, figures: Path, heading: str, figure: str, alt: str, description: str, checks: Callable[[dict], list[str]]
) -> list[str]:
    """A report section of learning curves: figure, the method's description, one table per task, check lines."""
    grouped = group(part["runs"])
    fig_rl(grouped, figures, figure)
    tables = [summary_table(variants, task) for task, variants in grouped.items()]
    return [
        f"## {heading}",
        "",
        provenance(part),
        "",
        description,
        "",
        f"![{alt}](figures/{figure})",
        "",
        *tables,
        *[f"- {line}" for line in checks(grouped)],
        "",
    ]


def fig_efficiency(efficiency: dict, figures: Path) -> None:
    labels, ours, paper = [], [], []
    if "il_time_ratio" in efficiency:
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
    rows = [(t, v) for t in budget["map_tasks"] for v in ("HDCQ", "HDCQ-uniform")]
    columns = budget["map_budgets"]
    figure, axes = plt.subplots(len(rows), len(columns), figsize=(3.6 * len(columns), 2.9 * len(rows)), squeeze=False)
    for i, (task, variant) in enumerate(rows):
        for j, steps in enumerate(columns):
            plot_policy_map(maps[f"{task}|{variant}|{steps}"], axes[i, j], f"{task} {variant}, {steps:,} steps")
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


def machine() -> str:
    import gymnasium
    import pymunk
    import stable_baselines3

    return (
        f"{platform.platform()}, {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), no GPU used; "
        f"Python {platform.python_version()}, torch {th.__version__}, stable-baselines3 {stable_baselines3.__version__}, "
        f"gymnasium {gymnasium.__version__}, pymunk {pymunk.version}, numpy {np.__version__}"
    )


def provenance(part: dict) -> str:
    """The line under each section: the command, budget, seeds and date that made its numbers."""
    made = part.get("made_by", {})
    minutes = made.get("minutes", float("nan"))
    return (
        f"*Made by `{made.get('command', '?')}` (budget `{made.get('budget', '?')}`, seeds {made.get('seeds', '?')}, "
        f"{made.get('workers', '?')} worker processes, sb3-hdc commit {made.get('commit', '?')}) on {made.get('date', '?')} "
        f"in {minutes:.0f} min; machine as above.*"
    )


def write_report(parts: dict, out: Path) -> Path:
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    text = [
        "# ReactHD on our simulator: the paper's evaluation, reproduced",
        "",
        f"Machine: {machine()}. Training runs go several at a time in separate processes of one thread each, so "
        "wall-clock figures compare runs on one core each. Every number below comes from the runs named under each "
        "section; where HDC loses, the text says so.",
        "",
    ]
    if "il" in parts:
        il = parts["il"]
        fig_il(il, figures)
        text += [
            "## Imitation (Fig. 5a) and its ablations (Fig. 6a)",
            "",
            provenance(il),
            "",
            "Scripted experts' demonstrations (`envs.experts`), the same episodes, split (10% of the episodes held out) "
            "and seeds for every method; accuracies on the held-out episodes; closed-loop score: the learned policy "
            "driving its env (steps survived on AVO/TRA, return on the others). Negative-aware accuracy counts 'stop' as "
            "correct for any label, so a policy that always stops scores 100%: read it next to plain accuracy and "
            "the closed-loop score.",
            "",
            "![Fig. 5a](figures/fig5a_imitation.png)",
            "",
            "![Fig. 6a](figures/fig6a_ablations.png)",
            "",
            il["table"],
            *[f"- {c}" for c in il["checks"]],
            "",
        ]
    if "rl" in parts:
        budget = budget_of(parts["rl"])
        text += curves_section(
            parts["rl"],
            figures,
            "Reinforcement learning on the LiDAR tasks (Fig. 5b)",
            "fig5b_rl.png",
            "Fig. 5b",
            "HDCQ (prioritized replay by surprise), HDCQ-uniform (the same with uniform replay) and SB3's DQN with the "
            "paper's 3x512 MLP, hyperparameters from `zoo_configs/`, "
            + ", ".join(f"{task} {steps:,} steps" for task, steps in budget["rl_steps"].items())
            + f", scored at every tenth of the budget by the mean over {budget['rl_eval_episodes']} deterministic episodes "
            "(steps survived on AVO/TRA, the task's return on NAV1/NAV2). The navigation tasks train through "
            "`envs.shaping.ProgressShaping` (a reward for progress towards the next checkpoint, the same for "
            "all three) and are scored on the task's own reward; their HDCQ entries average the step per action "
            "(`average_per_action`, see `zoo_configs/hdcq.yml`). `LidarNav2Fixed-v0` drives one map every episode, as the "
            "paper's robot did; `LidarNav2-v0` a new map each episode. Lines: mean over seeds; bands: min-max.",
            rl_checks,
        )
    if "efficiency" in parts:
        efficiency = parts["efficiency"]
        fig_efficiency(efficiency, figures)
        step, latency = efficiency["train_step"], efficiency["latency"]
        text += [
            "## Efficiency of HDC over the DNN, side by side (Fig. 5c)",
            "",
            provenance(efficiency),
            "",
            "![Fig. 5c](figures/fig5c_efficiency.png)",
            "",
            "| measure (one thread) | HDC | DNN (3x512) | HDC speed-up | paper |",
            "|---|---|---|---|---|",
        ]
        if "il_time_ratio" in efficiency:
            text.append(
                f"| IL training time to final validation accuracy, encoding included (mean over tasks) | | | "
                f"{efficiency['il_time_ratio']['mean']:.1f}x | 14.2x |"
            )
        text += [
            f"| RL minibatch update (batch 64) | {step['hdcq_ms']:.2f} ms | {step['dqn_3x512_ms']:.2f} ms | "
            f"{step['speedup_vs_3x512']:.1f}x | 5.3x |",
            f"| decision latency per LiDAR scan | {latency['hdc_streaming_us']:.0f} us | "
            f"{latency['mlp_3x512_forward_us']:.0f} us | {latency['ratio']:.1f}x | 14.2x |",
            "",
        ]
    if "maps" in parts:
        budget = budget_of(parts["maps"])
        fig_maps(parts["maps"]["maps"], budget, figures)
        text += [
            "## Policy maps on NAV1 and fixed-map NAV2 (Fig. 6b-e)",
            "",
            provenance(parts["maps"]),
            "",
            "The greedy action at each point of a grid over the map (seed-0 layout), for HDCQ with and without prioritized "
            f"replay (seed 0) after {', '.join(f'{b:,}' for b in budget['map_budgets'])} steps. The robot is placed at "
            "each point with `reset(options={'robot_pose': ...})` and acts on what its LiDAR sees there.",
            "",
            "![Fig. 6b-e](figures/fig6be_policy_maps.png)",
            "",
        ]
    if "per" in parts:
        budget = budget_of(parts["per"])
        text += curves_section(
            parts["per"],
            figures,
            "Prioritized against uniform replay on NAV2, longer budget (Fig. 6)",
            "fig6_per.png",
            "Fig. 6",
            "HDCQ with the paper's prioritized replay by surprise and with uniform replay (otherwise the same "
            "`zoo_configs/hdcq.yml` entry), "
            + ", ".join(f"{task} {steps:,} steps" for task, steps in budget["per_steps"].items())
            + f", scored at every tenth of the budget by the mean over {budget['rl_eval_episodes']} deterministic "
            "episodes of the task's own reward. Lines: mean over seeds; bands: min-max.",
            per_checks,
        )
    if "classic" in parts:
        budget = budget_of(parts["classic"])
        text += curves_section(
            parts["classic"],
            figures,
            "Classic control",
            "classic_control.png",
            "classic control",
            "HDCQ and DQN (rl-zoo's tuned hyperparameters, `zoo_configs/dqn.yml`) at rl-zoo's step budgets, scored every "
            f"tenth of the budget by the mean return of {budget['classic_eval_episodes']} deterministic episodes; "
            "final and best: mean ± std over seeds. rl-zoo's DQN benchmark: CartPole-v1 500.0, Acrobot-v1 -76.6 ± 11.8, "
            "MountainCar-v0 -100.8 ± 9.9.",
            classic_checks,
        )
    path = out / "RESULTS.md"
    path.write_text("\n".join(text))
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="short")
    parser.add_argument("--parts", default=",".join(PARTS))
    parser.add_argument("--workers", type=int, default=2, help="training processes at a time (one thread each)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks"), help="where RESULTS.md and figures/ go")
    parser.add_argument("--resume", action="store_true", help="reuse the saved results of parts not asked for again")
    args = parser.parse_args(argv)
    budget, out = BUDGETS[args.budget], Path(args.out)
    store = out / "results" / "report"
    store.mkdir(parents=True, exist_ok=True)
    wanted = [part for part in args.parts.split(",") if part]  # "" with --resume: rewrite the text only
    unknown = set(wanted) - set(PARTS)
    if unknown:
        raise SystemExit(f"Unknown parts {sorted(unknown)}; choose from {', '.join(PARTS)}")
    command = "python benchmarks/report.py " + " ".join(argv if argv is not None else sys.argv[1:])
    commit = git_commit(out)
    parts: dict = {}
    for name in PARTS:
        saved = store / f"{name}.json"
        if name not in wanted:
            if args.resume and saved.exists():
                parts[name] = json.loads(saved.read_text())
            continue
        print(f"== {name} ({args.budget})", flush=True)
        start = time.perf_counter()
        if name == "il":
            parts[name] = part_il(budget, out)
        elif name == "rl":
            parts[name] = part_rl(budget, out, args.workers)
        elif name == "efficiency":
            parts[name] = part_efficiency(budget, out, parts.get("il"))
        elif name == "maps":
            if "rl" not in parts:
                raise SystemExit("The maps part needs the rl part's checkpoints: add rl to --parts, or --resume")
            parts[name] = part_maps(budget, out, parts["rl"])
        elif name == "per":
            parts[name] = part_per(budget, out, args.workers)
        else:
            parts[name] = part_classic(budget, out, args.workers)
        parts[name]["made_by"] = {
            "command": command.strip(),
            "budget": args.budget,
            "seeds": list(range(budget["seeds"])),
            "workers": args.workers,
            "commit": commit,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "minutes": (time.perf_counter() - start) / 60,
        }
        saved.write_text(json.dumps(parts[name], default=float))
    path = write_report(parts, out)
    print(f"report: {path}")


if __name__ == "__main__":
    main()
