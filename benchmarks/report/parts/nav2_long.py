"""HDCQ on drawn-map NAV2 at five times the rl part's budget."""

from pathlib import Path

from benchmarks.report.budgets import CORRIDOR_POLICY, CORRIDORS, NAV2_TARGET, PART_HEADINGS, budget_of, seeds_of
from benchmarks.report.common import Context, curves_section, finals, prose, references_of, run_pool, training_jobs
from benchmarks.report.parts import rl
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    """HDCQ alone on ``nav2_long_steps`` (drawn maps, its zoo entry, curriculum included): does the budget help? And
    the same entry with the corridor encoder (:data:`CORRIDOR_POLICY`) in place of the circular one."""
    workers = context.workers
    seeds, steps = seeds_of(budget), budget["nav2_long_steps"]
    evaluations = dict.fromkeys(steps, budget["nav2_long_evaluations"])
    entry = training_jobs(steps, ["HDCQ"], seeds, budget["rl_eval_episodes"], evaluations)
    jobs = entry + [{**job, "policy_kwargs": CORRIDOR_POLICY} for job in entry]
    runs = run_pool(jobs, workers, context.cache)
    for run, job in zip(runs, jobs, strict=True):
        if "policy_kwargs" in job:
            run["variant"] = CORRIDORS
    return {"runs": runs, "references": references_of(list(steps), seeds, budget["rl_eval_episodes"])}


def score_at(run: dict, steps: int) -> float:
    """A run's score at its first evaluation at or after ``steps`` env steps (its final score if none)."""
    return next((score for at, score in zip(run["steps"], run["scores"]) if at >= steps), run["final_score"])


def checks(grouped: dict, references: dict, shorter: int = 20_000) -> list[str]:
    """:func:`rl.checks`; HDCQ's final return against NAV2_TARGET, and against its own score at ``shorter`` steps."""
    lines = rl.checks(grouped, references)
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


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["nav2_long"])
    text += curves_section(
        parts["nav2_long"],
        figures,
        PART_HEADINGS["nav2_long"],
        "nav2_long.png",
        "NAV2, longer budget",
        prose(
            "nav2_long",
            corridors=CORRIDORS,
            corridor_policy=CORRIDOR_POLICY,
            budgets=", ".join(f"{task} {steps:,} steps" for task, steps in budget["nav2_long_steps"].items()),
            evaluations=budget["nav2_long_evaluations"],
            eval_episodes=budget["rl_eval_episodes"],
        ),
        checks,
    )
    return text
