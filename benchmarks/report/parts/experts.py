"""How predictable the AVO and TRA experts' labels are (benchmarks/expert_predictability.py)."""

from pathlib import Path

from benchmarks import expert_predictability as predictability_bench
from benchmarks.report.budgets import PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, prose, section_head
from benchmarks.report.parts.il import tra_change_text


def run(budget: dict, context: Context) -> dict:
    """How predictable AVO's and TRA's labels are, and what bounds imitation there (``benchmarks/expert_predictability``)."""
    workers = context.workers
    b = budget["experts"]
    tasks = {t for ts in b["variants"].values() for t in ts}
    episodes, test_episodes = (None if n is None else dict.fromkeys(tasks, n) for n in (b["episodes"], b["test_episodes"]))
    result = predictability_bench.run(
        b["variants"], seeds_of(b), None, b["epochs"], b["closed_loop"], episodes, test_episodes, workers=workers
    )
    return {"runs": result["runs"], **b}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    experts = parts["experts"]
    tables, checks = predictability_bench.summarize(experts["runs"])
    variants = ", ".join(f"'{v}' on {', '.join(tasks)}" for v, tasks in experts["variants"].items())
    text += [
        *section_head(PART_HEADINGS["experts"], experts),
        prose(
            "experts",
            variants=variants,
            tra_change=tra_change_text(parts.get("il", {}).get("protocol", {}).get("env_kwargs", {}).get("LidarTrack-v0")),
            seeds=experts["seeds"],
        ),
        "",
        tables,
        *[f"- {c}" for c in checks],
        "",
    ]
    return text
