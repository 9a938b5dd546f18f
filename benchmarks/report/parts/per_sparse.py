"""The per part's runs without reward shaping."""

from pathlib import Path

from benchmarks.report.budgets import PART_HEADINGS, budget_of, seeds_of
from benchmarks.report.common import Context, curves_section, prose, references_of, run_pool
from benchmarks.report.parts import per
from benchmarks.report.parts.per import per_jobs


def run(budget: dict, context: Context) -> dict:
    """The per part's runs (same tasks, budgets, seeds) trained on the task's own reward: no reward shaping."""
    workers = context.workers
    jobs = [{**job, "reward_wrappers": False} for job in per_jobs(budget)]
    references = references_of(list(budget["per_steps"]), seeds_of(budget), budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers, context.cache), "references": references}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["per_sparse"])
    text += curves_section(
        parts["per_sparse"],
        figures,
        PART_HEADINGS["per_sparse"],
        "fig6_per_sparse.png",
        "PER without shaping",
        prose(
            "per_sparse",
            budgets=", ".join(f"{task} {steps:,} steps" for task, steps in budget["per_steps"].items()),
            eval_episodes=budget["rl_eval_episodes"],
        ),
        per.checks,
    )
    return text
