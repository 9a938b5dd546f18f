"""HDC-IL against kappa, bandwidth, episodes and mining, and on held-out bearings (ablation_sweeps.py)."""

from pathlib import Path

from benchmarks import ablation_sweeps as ablation_bench
from benchmarks.report.budgets import PART_HEADINGS, budget_of, seeds_of
from benchmarks.report.common import Context, prose, section_head


def ablation_sweep_defs(b: dict) -> dict:
    """The sweeps an ``ablations`` budget runs: all of them, or :func:`~benchmarks.ablation_sweeps.reduced_sweeps`."""
    return ablation_bench.reduced_sweeps(b["n_values"]) if "n_values" in b else ablation_bench.SWEEPS


def run(budget: dict, context: Context) -> dict:
    """HDC-IL against kappa, bandwidth, episodes, mining, and on held-out bearings (``benchmarks/ablation_sweeps``)."""
    b = budget["ablations"]
    seeds, common = seeds_of(b), {"epochs": b["epochs"], "dim": b["dim"]}
    tasks = (ablation_bench.AVO, ablation_bench.TRA)  # those of reduced_sweeps; the full sweeps keep their defaults
    train, test = (None if n is None else dict.fromkeys(tasks, n) for n in (b.get("train_episodes"), b.get("test_episodes")))
    sweeps = ablation_bench.run_sweeps(
        seeds, sweep_defs=ablation_sweep_defs(b), train_episodes=train, test_episodes=test, **common
    )
    held_out = ablation_bench.run_held_out(
        seeds,
        widths=b.get("widths", ablation_bench.SECTOR_WIDTHS),
        episodes=b.get("held_out_episodes"),
        bc_kwargs=b.get("bc_kwargs"),
        **common,
    )
    similarity = ablation_bench.bearing_similarity(dim=b["dim"], **b.get("similarity", {}))
    return {"sweeps": sweeps, "held_out": held_out, "similarity": similarity}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    ablations = parts["ablations"]
    defs = ablation_sweep_defs(budget_of(ablations)["ablations"])
    ablation_bench.plot(
        ablations["sweeps"], ablations["held_out"], ablations["similarity"], figures / "ablation_sweeps.png", defs
    )
    text += [
        *section_head(PART_HEADINGS["ablations"], ablations),
        prose("ablations"),
        "",
        "![Ablation sweeps](figures/ablation_sweeps.png)",
        "",
        ablation_bench.sweep_table(ablations["sweeps"], defs).strip(),
        "",
        ablation_bench.held_out_table(ablations["held_out"]).strip(),
        "",
        ablation_bench.similarity_table(ablations["similarity"]).strip(),
        "",
    ]
    return text
