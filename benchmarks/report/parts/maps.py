"""Fig. 6b-e: fixed-map NAV2 policy maps of HDCQ with and without PER after several budgets."""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from benchmarks.report.budgets import PART_HEADINGS, budget_of
from benchmarks.report.common import Context, prose, section_head
from benchmarks.seeds import FIRST_SEED
from sb3_hdc import HDCQ, evaluation
from sb3_hdc.policy_maps import plot_policy_map, policy_map


def run(budget: dict, context: Context) -> dict:
    if "per" not in context.parts:
        raise SystemExit("The maps part needs the per part's checkpoints: add per to --parts, or --resume")
    per = context.parts["per"]
    maps = {}
    for task in budget["per_steps"]:
        for variant in ("HDCQ", "HDCQ-uniform"):
            for steps in budget["map_budgets"]:
                path = Path(per["checkpoints"]) / f"{task}_{variant}" / f"steps_{steps}.zip"
                if not path.exists():
                    raise FileNotFoundError(f"No checkpoint {path}: run the per part with this budget first")
                grid = policy_map(HDCQ.load(path, device="cpu"), task, seed=0, resolution=budget["map_resolution"])
                maps[f"{task}|{variant}|{steps}"] = {
                    k: np.asarray(v).tolist() if k != "obstacles" else v for k, v in grid.items()
                }
    return {"maps": maps}


def fig_maps(maps: dict, budget: dict, figures: Path) -> None:
    rows = [(t, v) for t in budget["per_steps"] for v in ("HDCQ", "HDCQ-uniform")]
    columns = budget["map_budgets"]
    figure, axes = plt.subplots(len(rows), len(columns), figsize=(3.6 * len(columns), 2.9 * len(rows)), squeeze=False)
    for i, (task, variant) in enumerate(rows):
        for j, steps in enumerate(columns):
            plot_policy_map(
                maps[f"{task}|{variant}|{steps}"],
                axes[i, j],
                f"{task} {variant}, {steps:,} steps",
                stop_action=evaluation.task_facts(task).stop_action,
            )
    figure.suptitle("Greedy action over the map (arrows: direction of motion, red: stop, grey: no room)", fontsize=10)
    figure.tight_layout()
    figure.savefig(figures / "fig6be_policy_maps.png", dpi=100)
    plt.close(figure)


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    budget = budget_of(parts["maps"])
    fig_maps(parts["maps"]["maps"], budget, figures)
    text += [
        *section_head(PART_HEADINGS["maps"], parts["maps"]),
        prose(
            "maps",
            first_seed=FIRST_SEED,
            budgets=", ".join(f"{b:,}" for b in budget["map_budgets"]),
        ),
        "",
        "![Fig. 6b-e](figures/fig6be_policy_maps.png)",
        "",
    ]
    return text
