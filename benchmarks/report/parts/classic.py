"""CartPole-v1, Acrobot-v1 and MountainCar-v0 at rl-zoo's step budgets, a section per task."""

import functools
import json
from pathlib import Path

from benchmarks.report.budgets import CLASSIC_VARIANTS, PART_HEADINGS, RL_ZOO_DQN, THRESHOLDS, ZOO_BUDGETS, budget_of, seeds_of
from benchmarks.report.common import (
    Context,
    against_do_nothing,
    curves_section,
    earlier_runs,
    finals,
    mean_of,
    prose,
    references_of,
    run_pool,
    steps_to_threshold,
    training_jobs,
    updates_per_step,
)
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    """
    HDCQ and DQN at rl-zoo's budgets. Only ``variants`` are trained; the runs of the others come from the saved
    part (``context.resume``: ``out/results/report/classic.json``), which must hold them for the same tasks, budgets
    and seeds (e.g. DQN's, when only HDCQ's entry changed), and its provenance is kept as ``earlier``. Without a saved
    part, the part has ``variants`` only. The saved part's tasks that are not run are kept whole, each with its
    provenance (``kept_tasks``).
    """
    workers, variants = context.workers, list(context.classic_variants)
    path = context.out / "results" / "report" / "classic.json"
    saved = json.loads(path.read_text()) if context.resume and path.is_file() else None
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
        "runs": [run for run in saved["runs"] if run["env_id"] in kept_tasks] + kept + run_pool(jobs, workers, context.cache),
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


def checks(grouped: dict, references: dict, earlier: dict | None = None) -> list[str]:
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


def classic_heading(task: str) -> str:
    """The classic part's section for one task: each task its own, so a run of some tasks keeps the others'."""
    return f"{PART_HEADINGS['classic']}: {task}"


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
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
            prose(
                "classic",
                eval_episodes=budget["classic_eval_episodes"],
                task=task,
                rl_zoo_dqn=RL_ZOO_DQN[task],
                earlier_runs=earlier_runs(of_task),
            ),
            functools.partial(checks, earlier=of_task.get("earlier")),
        )
    return text
