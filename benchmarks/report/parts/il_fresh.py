"""The il part's per-task HDC-IL and BC on AVO and TRA again, on seeds of their own."""

import json
from pathlib import Path
from typing import Any

from benchmarks import imitation_quality as il_bench
from benchmarks.report.budgets import BUDGETS, PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, is_sealed, prose, section_head, seeds_text

#: the rows the il_fresh part runs again (with the reference rows): the issue's per-task HDC-IL and BC
FRESH_METHODS = [il_bench.PER_TASK, "BC (3x512)"]


def run(budget: dict, context: Context) -> dict:
    """The IL part's per-task HDC-IL and BC on AVO and TRA again, on seeds the report's other parts do not use."""
    workers = context.workers
    b = budget["il_fresh"]
    if set(seeds_of(b)) & set(seeds_of(budget)):
        raise ValueError(f"il_fresh's seeds {seeds_of(b)} must not overlap the report's seeds {seeds_of(budget)}")
    result = il_bench.run(
        b["tasks"],
        seeds_of(b),
        b["epochs"],
        b["episodes"],
        b["closed_loop"],
        test_episodes=b["test_episodes"],
        workers=workers,
        methods=FRESH_METHODS,
    )
    return {k: result[k] for k in ("runs", "mean", "checks", "table", "protocol")}


#: what two IL runs must share for their seeds to be pooled
POOLED_PROTOCOL = ("episodes", "env_kwargs", "test_episodes", "closed_loop_episodes", "epochs", "per_task_settings")


def il_protocol_of(part: dict) -> dict:
    """An IL run's protocol, with its epochs from the budget it was made with where it does not record them (IL
    parts made before the il_fresh part)."""
    protocol = dict(part.get("protocol", {}))
    budget = BUDGETS.get(part.get("made_by", {}).get("budget"), {})
    if "epochs" not in protocol and "il_epochs" in budget:
        # the budget as this code defines it: right while il_epochs has not changed since such a part was made
        protocol["epochs"] = budget["il_epochs"]
    return protocol


def pooled_il_runs(il: dict, fresh: dict) -> tuple[dict, str]:
    """
    The il_fresh part's runs with the IL part's runs of the same tasks and rows, seeds side by side, and ''; or
    ``{}`` and the reason they cannot be pooled (a protocol setting differs, a seed is in both, a task is missing, the
    two ran on different code).
    """
    tasks = list(fresh["runs"])
    missing = [t for t in tasks if t not in il.get("runs", {})]
    if missing:
        return {}, f"the IL part has no runs of {', '.join(missing)}"
    mine, theirs = il_protocol_of(fresh), il_protocol_of(il)

    def setting(protocol: dict, key: str, task: str) -> Any:
        value = protocol.get(key)
        return json.dumps(value.get(task) if isinstance(value, dict) else value, default=float, sort_keys=True)

    differ = [key for key in POOLED_PROTOCOL if any(setting(mine, key, t) != setting(theirs, key, t) for t in tasks)]
    if differ:
        return {}, f"the IL part was run with other settings ({', '.join(differ)})"
    shared = set(mine.get("seeds", [])) & set(theirs.get("seeds", []))
    if shared:
        return {}, f"both parts ran seeds {sorted(shared)}"
    if is_sealed(il) != is_sealed(fresh):
        return {}, "one part ran on sealed seeds and the other before the seal"
    if il.get("made_by", {}).get("configuration") != fresh.get("made_by", {}).get("configuration"):
        return {}, "the two parts ran on different code (their configurations, on their sections' lines, differ)"
    pooled = {
        task: {
            method: il["runs"][task][method] + runs
            for method, runs in fresh["runs"][task].items()
            if method in il["runs"][task]
        }
        for task in tasks
    }
    return pooled, ""


def il_fresh_section(fresh: dict, il: dict | None) -> list[str]:
    """The il_fresh part's section: its table and targets on its own seeds (the clean test), and the targets on its
    seeds pooled with the IL part's (where the two can be pooled: :func:`pooled_il_runs`)."""
    fresh_seeds = fresh.get("made_by", {}).get("seeds") or fresh.get("protocol", {}).get("seeds", [])
    pooled, why_not = pooled_il_runs(il, fresh) if il else ({}, "the IL part's saved runs are not at hand")
    sealed = is_sealed(fresh)
    il_seeds = il_protocol_of(il).get("seeds", []) if il else []
    if pooled:
        pooled_seeds = sorted([*il_seeds, *fresh_seeds])
        commits = il.get("made_by", {}).get("commit", "?"), fresh.get("made_by", {}).get("commit", "?")
        made = (
            f"the first section's and these (both made at commit {commits[0]})"
            if commits[0] == commits[1]
            else f"the first section's (made at commit {commits[0]}) and these (at {commits[1]})"
        )
        history = (
            f"; both sets of seeds are sealed, so the pooled lines are the same test with {len(pooled_seeds)} seeds"
            if sealed
            else f"; its first {len(il_seeds)} seeds are the ones both margins were refined after"
        )
        tail = [
            f"On all {len(pooled_seeds)} seeds ({seeds_text(pooled_seeds)}), {made}, for precision{history}:",
            "",
            *[f"- {c}" for c in il_bench.summarize(pooled)["checks"]],
        ]
        same = ", with the first section's demonstrations' recipe, split, epochs, env arguments and per-task settings"
    else:
        tail, same = [f"Not pooled with the first section's seeds: {why_not}."], ""
    # why these seeds: on sealed seeds, precision; before the seal, a cleaner test than the first section's seeds
    why = prose("il_fresh_why_sealed" if sealed else "il_fresh_why_before_seal", il_seeds=len(il_seeds) or "own")
    return [
        *section_head(PART_HEADINGS["il_fresh"], fresh),
        prose("il_fresh", per_task_row=il_bench.PER_TASK, same=same, fresh_seeds=fresh_seeds, why=why),
        "",
        fresh["table"],
        f"On the fresh seeds {fresh_seeds}:",
        "",
        *[f"- {c}" for c in il_bench.summarize(fresh["runs"])["checks"]],
        "",
        *tail,
        "",
    ]


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    text += il_fresh_section(parts["il_fresh"], parts.get("il"))
    return text
