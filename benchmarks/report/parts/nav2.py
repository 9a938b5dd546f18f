"""HDCQ and DQN on both NAV2s at the rl part's budget, drawn maps through the map curriculum."""

from pathlib import Path

from benchmarks.report.budgets import NAV2_TARGET, NO_CURRICULUM, PART_HEADINGS, budget_of, seeds_of
from benchmarks.report.common import Context, curves_section, finals, prose, references_of, run_pool, training_jobs
from benchmarks.report.parts import rl
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    """HDCQ and DQN on both NAV2s at ``nav2_steps`` (the rl part's budget), DQN's runs first as in the rl part."""
    workers = context.workers
    seeds = seeds_of(budget)
    tasks = list(budget["nav2_steps"])
    evaluations = {task: budget["nav2_evaluations"] for task in tasks}
    jobs = training_jobs(budget["nav2_steps"], ["DQN", "HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
    if "LidarNav2-v0" in budget["nav2_steps"]:  # what the curriculum brings HDCQ: the same runs without it
        drawn = {"LidarNav2-v0": budget["nav2_steps"]["LidarNav2-v0"]}
        ablation = training_jobs(drawn, ["HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
        jobs += [{**job, "without_wrappers": ("MapCurriculum",)} for job in ablation]
    runs = run_pool(jobs, workers, context.cache)
    for run in runs:
        if run.get("without_wrappers"):
            run["variant"] = NO_CURRICULUM
    return {"runs": runs, "references": references_of(tasks, seeds, budget["rl_eval_episodes"])}


def checks(grouped: dict, references: dict) -> list[str]:
    """
    :func:`rl.checks`, and the NAV2 target by the interval rule: HDCQ's final return >= NAV2_TARGET for the whole
    interval (:func:`~sb3_hdc.evaluation.target_verdict`) and not behind DQN's (:func:`~sb3_hdc.evaluation.verdict`):
    met where both hold, MISSED where the interval lies below the target or HDCQ is behind, else undecided.
    """
    lines = rl.checks(grouped, references)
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


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["nav2"])
    text += curves_section(
        parts["nav2"],
        figures,
        PART_HEADINGS["nav2"],
        "nav2.png",
        "NAV2",
        prose(
            "nav2",
            budgets=", ".join(f"{task} {steps:,} steps" for task, steps in budget["nav2_steps"].items()),
            evaluations=budget["nav2_evaluations"],
            eval_episodes=budget["rl_eval_episodes"],
            no_curriculum=NO_CURRICULUM,
        ),
        checks,
    )
    return text
