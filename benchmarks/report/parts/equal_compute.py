"""HDCQ against DQN at equal compute: the policy each has after the same CPU-seconds on one thread
(benchmarks/equal_compute.py)."""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from benchmarks import equal_compute as equal_compute_bench
from benchmarks.report.budgets import PART_HEADINGS, budget_of
from benchmarks.report.common import Context, prose, section_head
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    """Every task of the budget's ``equal_compute`` entry, HDCQ and DQN on the report's seeds, ``cpu_seconds`` each."""
    settings = budget["equal_compute"]
    return equal_compute_bench.measure(
        tuple(settings["tasks"]),
        n_seeds=budget["seeds"],
        cpu_seconds=settings["cpu_seconds"],
        eval_episodes=settings["eval_episodes"],
        workers=context.workers,
        cache=context.cache,
    )


def table(result: dict) -> list[str]:
    """One row per task: each learner's final score [interval] and its env steps in the budget (mean over seeds), and
    the reference policies' scores on the same episodes."""
    lines = [
        "| task | HDCQ | HDCQ env steps | DQN | DQN env steps | reference policies |",
        "|---|---|---|---|---|---|",
    ]
    for env_id, task in result["tasks"].items():
        cells = []
        for name in equal_compute_bench.LEARNERS:
            runs = task["runs"][name]
            cells += [
                evaluation.format_interval([run["score"] for run in runs]),
                f"{np.mean([run['steps'] for run in runs]):,.0f}",
            ]
        references = "; ".join(f"{name} {evaluation.format_interval(scores)}" for name, scores in task["references"].items())
        lines.append(f"| {env_id} | {' | '.join(cells)} | {references} |")
    return lines


def figure(result: dict, path: Path) -> None:
    """Per task, each learner's and reference policy's mean final score with its 95% interval."""
    tasks = list(result["tasks"])
    fig, axes = plt.subplots(1, len(tasks), figsize=(3.2 * len(tasks), 3.4), squeeze=False)
    for ax, env_id in zip(axes[0], tasks, strict=True):
        task = result["tasks"][env_id]
        rows = {name: [run["score"] for run in runs] for name, runs in task["runs"].items()}
        rows.update(task["references"])
        for i, scores in enumerate(rows.values()):
            mean, low, high = evaluation.mean_interval(scores)
            ax.errorbar([i], [mean], yerr=[[mean - low], [high - mean]], fmt="o", capsize=4)
        ax.set_xticks(range(len(rows)), list(rows), rotation=30, ha="right", fontsize=8)
        ax.set_title(env_id, fontsize=9)
    axes[0, 0].set_ylabel(f"final score after {result['cpu_seconds']:g} CPU-s")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    result = parts["equal_compute"]
    settings = budget_of(result)["equal_compute"]
    figure(result, figures / "equal_compute.png")
    return [
        *section_head(PART_HEADINGS["equal_compute"], result),
        prose(
            "equal_compute",
            cpu_seconds=f"{result['cpu_seconds']:g}",
            eval_episodes=result["eval_episodes"],
            tasks=", ".join(settings["tasks"]),
        ),
        "",
        prose("equal_compute_stretched" if equal_compute_bench.schedules_stretched(result) else "equal_compute_calibrated"),
        "",
        "![equal compute](figures/equal_compute.png)",
        "",
        *table(result),
        "",
        *[f"- {line}" for line in equal_compute_bench.checks(result)],
        "",
    ]
