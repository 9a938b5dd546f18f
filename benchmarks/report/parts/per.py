"""Fig. 6: prioritized against uniform replay on the fixed-map NAV2 at a longer budget."""

from pathlib import Path

import numpy as np

from benchmarks.report.budgets import DEFAULT_EVALUATIONS, PART_HEADINGS, PER_CLEARLY_FASTER, PER_REACHED, budget_of, seeds_of
from benchmarks.report.common import (
    Context,
    against_do_nothing,
    curves_section,
    finals,
    prose,
    references_of,
    run_pool,
    training_jobs,
)
from sb3_hdc import evaluation


def per_jobs(budget: dict) -> list[dict]:
    """The jobs of the PER comparison: HDCQ with prioritized and with uniform replay on ``per_steps``."""
    return training_jobs(
        budget["per_steps"],
        ["HDCQ", "HDCQ-uniform"],
        seeds_of(budget),
        budget["rl_eval_episodes"],
        budget.get("rl_evaluations", {}),
    )


def run(budget: dict, context: Context) -> dict:
    """PER against uniform replay; the first seed's runs keep checkpoints for the policy maps (Fig. 6b-e)."""
    out, workers = context.out, context.workers
    checkpoint_root = out / "results" / "report" / "checkpoints"
    seeds = seeds_of(budget)
    jobs = per_jobs(budget)
    for job in jobs:
        if job["seed"] == seeds[0]:
            job["checkpoints"] = tuple(budget["map_budgets"])
            job["checkpoint_dir"] = checkpoint_root / f"{job['env_id']}_{job['variant']}"
    references = references_of(list(budget["per_steps"]), seeds, budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers, context.cache), "checkpoints": str(checkpoint_root), "references": references}


def checks(grouped: dict, references: dict) -> list[str]:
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


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["per"])
    text += curves_section(
        parts["per"],
        figures,
        PART_HEADINGS["per"],
        "fig6_per.png",
        "Fig. 6",
        prose(
            "per",
            budgets=", ".join(
                f"{task} {steps:,} steps ({budget.get('rl_evaluations', {}).get(task, DEFAULT_EVALUATIONS)} evaluations)"
                for task, steps in budget["per_steps"].items()
            ),
            eval_episodes=budget["rl_eval_episodes"],
        ),
        checks,
    )
    return text
