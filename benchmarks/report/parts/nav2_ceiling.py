"""What hand-written policies score on NAV2 (benchmarks/nav2_ceiling.py)."""

from pathlib import Path

import numpy as np

from benchmarks import nav2_ceiling as nav2_ceiling_bench
from benchmarks.report.budgets import NAV2_TARGET, PART_HEADINGS
from benchmarks.report.common import Context, prose, section_head
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    b = budget["nav2_ceiling"]
    return nav2_ceiling_bench.measure(
        tuple(b["tasks"]),
        b["seeds"],
        b["episodes"],
        il_episodes=b["il_episodes"],
        il_epochs=b["il_epochs"],
        il_test_episodes=b["il_test_episodes"],
        bc_kwargs=b.get("bc_kwargs"),
    )


def checks(result: dict) -> list[str]:
    """The scan-only rule against always stop and against the NAV2 target, per task."""
    lines = []
    for task, rows in result["tasks"].items():
        rule, stop = rows["reactive, scan only"]["returns"], rows["always stop"]["returns"]
        lines.append(
            f"{task}: the scan-only rule against always stop: **{evaluation.verdict(rule, stop)}** "
            f"({evaluation.format_interval(rule, 2)} vs {evaluation.format_interval(stop, 2)}); against the learners' "
            f"target of {NAV2_TARGET:g} (the whole interval): **{evaluation.target_verdict(rule, NAV2_TARGET)}**"
        )
        majority = result.get("imitation", {}).get("majority", {}).get(task)
        imitation = result.get("imitation", {})
        sizes = tuple(imitation.get("sizes") or [imitation.get("episodes")])  # (None,): a result without its sizes
        named = [
            (name, learner, n)
            for n, pair in nav2_ceiling_bench.imitation_rows(sizes).items()
            for name, learner in zip(pair, ("HDC-IL", "BC"), strict=True)
        ]
        for name, learner, n in named:
            if name not in rows:
                continue
            imitated, count = rows[name]["returns"], f"{n} episodes of " if n else ""
            line = (
                f"{task}: {learner} on {count}the scan-only rule's demonstrations against the rule: "
                f"**{evaluation.verdict(imitated, rule)}** ({evaluation.format_interval(imitated, 2)} vs "
                f"{evaluation.format_interval(rule, 2)}); against always stop: **{evaluation.verdict(imitated, stop)}**"
            )
            if majority and "accuracy" in rows[name]:
                matched = 100 * np.asarray(rows[name]["accuracy"])
                line += (
                    f"; it matches {evaluation.format_interval(matched, 0)}% of the rule's actions on held-out rule "
                    f"episodes (majority action {100 * np.mean(majority):.0f}%)"
                )
                if "train_accuracy" in rows[name]:
                    line += f", {100 * np.mean(rows[name]['train_accuracy']):.0f}% on its training episodes"
            lines.append(line)
    return lines


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    ceiling = parts["nav2_ceiling"]
    ceiling_sizes = ceiling.get("imitation", {}).get("sizes") or [ceiling.get("imitation", {}).get("episodes", "?")]
    text += [
        *section_head(PART_HEADINGS["nav2_ceiling"], ceiling),
        prose(
            "nav2_ceiling",
            first_seed=ceiling["seeds"][0],
            last_seed=ceiling["seeds"][-1],
            episodes=ceiling["episodes"],
            sizes=" and on ".join(str(n) for n in ceiling_sizes),
            smaller_set="; the smaller set the first episodes of the larger" if len(ceiling_sizes) > 1 else "",
            test_episodes=ceiling.get("imitation", {}).get("test_episodes", "a few"),
            training_share="; their share on their own training episodes (less the validation split), and more "
            "demonstrations, tell a rule the encoding cannot hold from one the data does not pin down"
            if len(ceiling_sizes) > 1
            else "",
        ),
        "",
        *nav2_ceiling_bench.table(ceiling),
        *[f"- {line}" for line in checks(ceiling)],
        "",
    ]
    return text
