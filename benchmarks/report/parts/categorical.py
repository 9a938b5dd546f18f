"""GridNav-v0 as MultiDiscrete: HDC-IL with both encodings against BC (benchmarks/categorical.py)."""

from pathlib import Path

from benchmarks import categorical as categorical_bench
from benchmarks.report.budgets import PART_HEADINGS
from benchmarks.report.common import Context, prose, section_head
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    b = budget["categorical"]
    runs = [
        categorical_bench.run_seed(i, b["episodes"], b["test_episodes"], b["epochs"], b["closed_loop"])
        for i in range(b["seeds"])
    ]
    return {"runs": runs, **b}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    cat = parts["categorical"]
    runs = cat["runs"]
    md, rff, bc = "HDC-IL, MultiDiscrete encoding", "HDC-IL, RFF on the Box form", "BC (3x512), Box form"
    text += [
        *section_head(PART_HEADINGS["categorical"], cat),
        prose(
            "categorical",
            seeds=len(runs),
            episodes=cat["episodes"],
            test_episodes=cat["test_episodes"],
            closed_loop=cat["closed_loop"],
        ),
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
    return text
