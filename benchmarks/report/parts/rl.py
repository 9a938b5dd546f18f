"""Fig. 5b: HDCQ and DQN with the paper's 3x512 MLP on the LiDAR tasks."""

from pathlib import Path

from benchmarks.report.budgets import (
    BUDGETS,
    DEFAULT_EVALUATIONS,
    PART_HEADINGS,
    THRESHOLDS,
    budget_of,
    seeds_of,
)
from benchmarks.report.common import (
    Context,
    against_do_nothing,
    curves_section,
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
from sb3_hdc.configs import is_redundant


def left_out(budget: dict) -> str:
    """What a budget leaves out of the rl part that ``--budget full`` runs, said where it is left out."""
    full = BUDGETS["full"]
    missing = [task for task in full["rl_steps"] if task not in budget["rl_steps"]]
    missing += [variant for variant in full["rl_variants"] if variant not in budget["rl_variants"]]
    pieces = [f"{', '.join(missing)} here"] if missing else []
    pieces += ["the classic-control part (its section is below)"] if "classic" not in budget["parts"] else []
    if not pieces:
        return ""
    return f" **Left out of this budget** (in `--budget full`): {' and '.join(pieces)}."


def run(budget: dict, context: Context) -> dict:
    workers = context.workers
    seeds = seeds_of(budget)
    jobs = training_jobs(
        budget["rl_steps"], budget["rl_variants"], seeds, budget["rl_eval_episodes"], budget.get("rl_evaluations", {})
    )
    # a variant that leaves a task's entry as it is (HDCQ-dense where the entry sets dense pivots) would be HDCQ again
    jobs = [job for job in jobs if not is_redundant(job["variant"], job["env_id"])]
    # task by task, DQN's (slow) runs first: a task's HDCQ runs share the other core with its DQN runs,
    # so that the machine's drift over the part's hour affects both sides of each clock ratio alike
    tasks = list(budget["rl_steps"])
    jobs.sort(key=lambda job: (tasks.index(job["env_id"]), job["variant"] != "DQN"))
    references = references_of(tasks, seeds, budget["rl_eval_episodes"])
    return {"runs": run_pool(jobs, workers, context.cache), "references": references}


def checks(grouped: dict, references: dict) -> list[str]:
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
        if "HDCQ" in variants and "HDCQ-dense" in variants and is_redundant("HDCQ-dense", task):
            lines.append(
                f"{task}: permuted vs dense pivots: not compared, HDCQ's entry for this task sets "
                "`pivot_structure='dense'` itself, so HDCQ and HDCQ-dense are the same runs here"
            )
        elif "HDCQ" in variants and "HDCQ-dense" in variants:
            permuted, dense = variants["HDCQ"], variants["HDCQ-dense"]
            said = evaluation.verdict(finals(permuted), finals(dense))
            clock = mean_of(dense, "train_seconds_total") / mean_of(permuted, "train_seconds_total")
            against_dqn = ""
            if "DQN" in variants:
                ratio = mean_of(variants["DQN"], "train_seconds_total") / mean_of(permuted, "train_seconds_total")
                against_dqn = f", DQN / permuted = {ratio:.2f}x"
            lines.append(
                f"{task}: permuted vs dense pivots, final score: **{said}** ({evaluation.format_interval(finals(permuted))} "
                f"vs {evaluation.format_interval(finals(dense))}); training wall-clock dense / permuted = {clock:.2f}x"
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


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["rl"])
    text += curves_section(
        parts["rl"],
        figures,
        PART_HEADINGS["rl"],
        "fig5b_rl.png",
        "Fig. 5b",
        prose(
            "rl",
            variants=", ".join(budget["rl_variants"]),
            budgets=", ".join(
                f"{task} {steps:,} steps ({budget.get('rl_evaluations', {}).get(task, DEFAULT_EVALUATIONS)} evaluations)"
                for task, steps in budget["rl_steps"].items()
            ),
            eval_episodes=budget["rl_eval_episodes"],
            left_out=left_out(budget),
        ),
        checks,
    )
    return text
