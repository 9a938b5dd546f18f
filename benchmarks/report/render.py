"""RESULTS.md from the parts' saved results: the head, each part's section, the kept sections, the summary."""

import re
from pathlib import Path

from benchmarks.report.budgets import BUDGETS, LIDAR_RL_TASKS, PART_HEADINGS, PARTS, ZOO_BUDGETS
from benchmarks.report.common import is_sealed, prose
from benchmarks.report.parts import PART_MODULES
from benchmarks.report.parts.classic import classic_heading
from benchmarks.seeds import FIRST_SEED


def write_report(parts: dict, out: Path) -> Path:
    """RESULTS.md (and its figures) under ``out`` from the saved results of ``parts``: the head, each part's section
    (:data:`benchmarks.report.parts.PART_MODULES`), the sections of the parts not at hand as they stand, the summary."""
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    text = [prose("head", first_seed=FIRST_SEED), ""]
    for name, module in PART_MODULES.items():
        if name in parts:
            text += module.section(parts, figures)
    path = out / "RESULTS.md"
    path.write_text(with_summary(with_kept_sections("\n".join(text), parts, path), parts))
    return path


def sections_of(text: str) -> tuple[str, dict[str, str]]:
    """The text before its first ``## `` heading, and each ``## `` section's text by its heading."""
    head, *chunks = re.split(r"^(?=## )", text, flags=re.MULTILINE)
    return head, {chunk.splitlines()[0][3:].strip(): chunk for chunk in chunks}


def headings_of(name: str, sections: dict[str, str]) -> list[str]:
    """The headings among ``sections`` that part ``name`` writes: its own, or, for the classic part, one per task."""
    if name != "classic":
        return [PART_HEADINGS[name]] if PART_HEADINGS[name] in sections else []
    return [classic_heading(task) for task in ZOO_BUDGETS if classic_heading(task) in sections]


#: The one-screen summary at the top of RESULTS.md: per part, the check lines of its section that carry its headline
#: claims (the first line matching each pattern), each with its figure, 95% interval and verdict as the section says it
SUMMARY_CLAIMS: dict[str, tuple[str, ...]] = {
    "il_fresh": tuple(
        rf"^- {task}: HDC-IL one setting per task {claim}"
        for task in ("LidarAvoid-v0", "LidarTrack-v0")
        for claim in ("- BC plain accuracy", "- BC closed-loop score", "plain accuracy - majority class")
    ),
    "rl": tuple(rf"^- {task}: HDCQ vs DQN" for task in LIDAR_RL_TASKS),
    "nav2": tuple(rf"^- {task}: target HDCQ final return" for task in ("LidarNav2Fixed-v0", "LidarNav2-v0")),
    "nav2_ceiling": (r"^- LidarNav2-v0: the scan-only rule against always stop",),
    "nav2_long": (r"^- LidarNav2-v0: HDCQ's final return against the target",),
    "per": (r"^- \S+: runs first at",),
    "classic": tuple(rf"^- {task}: HDCQ vs DQN, final return" for task in ZOO_BUDGETS),
    "equal_compute": tuple(rf"^- {task}: HDCQ vs DQN after" for task in BUDGETS["full"]["equal_compute"]["tasks"]),
    "acrobot_readout": (r"^- Acrobot-v1: the read-out",),
}


def anchor(heading: str) -> str:
    """The link a markdown renderer (GitHub's) gives a ``## heading``."""
    return "#" + re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def latest_configuration(parts: dict) -> dict | None:
    """The configuration of the newest final part among ``parts`` (by its date), or None where none is final."""
    final = [part["made_by"] for part in parts.values() if is_sealed(part)]
    return max(final, key=lambda made: made.get("date", ""))["configuration"] if final else None


def seeds_note(part: dict, latest: dict | None = None) -> str:
    """How many seeds a summary row stands on, whether they are the final report's sealed seeds, and whether its code
    is the ``latest`` final part's configuration (:func:`latest_configuration`)."""
    made = part.get("made_by", {})
    seeds = made.get("seeds") or []
    if not is_sealed(part):
        return f"{len(seeds)}, before the seal"
    return f"{len(seeds)} sealed" + ("" if made.get("configuration") == latest else ", earlier code")


def summary_of(parts: dict, sections: dict[str, str]) -> str:
    """
    The summary that opens RESULTS.md: the headline check lines (:data:`SUMMARY_CLAIMS`) of the sections rendered
    from saved results (``parts``), each linked to its section; the kept sections are named, not summarized.
    """
    rows, latest = [], latest_configuration(parts)
    for name, patterns in SUMMARY_CLAIMS.items():
        if name not in parts:
            continue
        lines = [line for heading in headings_of(name, sections) for line in sections[heading].splitlines()]
        headings = headings_of(name, sections)
        for pattern in patterns:
            found = [(i, line) for i, line in enumerate(lines) if re.match(pattern, line)]
            if found:
                line = found[0][1]
                heading = next(h for h in headings if line in sections[h])
                rows.append(
                    f"| [{heading}]({anchor(heading)}) | {line[2:].replace('|', '/')} | {seeds_note(parts[name], latest)} |"
                )
    kept = [PART_HEADINGS[name] for name in PARTS if name not in parts and headings_of(name, sections)]
    return (
        "\n".join(
            [
                "## At a glance",
                "",
                "The headline claims, each as its section states it (claim, figure, 95% Student-t interval over seeds, "
                "verdict by `sb3_hdc.evaluation`), from the sections rendered from saved results. "
                + (
                    "'Earlier code': a final part whose configuration (on its section's line) a later final part's "
                    "differs from; its verdicts hold for the code it ran on, and the changed code is scored on new "
                    "sealed seeds when its part is rerun. "
                    if any(note.endswith("earlier code |") for note in rows)
                    else ""
                )
                + (
                    f"Not summarized, kept as older commits wrote them (their own interval method, seeds that tuning had "
                    f"partly seen) until rerun: {'; '.join(kept)}."
                    if kept
                    else ""
                ),
                "",
                "| section | claim, figure [interval]: verdict | seeds |",
                "|---|---|---|",
                *rows,
                "",
            ]
        )
        + "\n"
    )


def with_kept_sections(text: str, parts: dict, path: Path) -> str:
    """
    The report ``text`` of the ``parts`` at hand, with the sections of the other parts kept as they stand in
    the RESULTS.md at ``path`` (each with its own provenance line), in the order of :data:`PARTS`: a part
    whose saved results are not here (a fresh checkout, where ``results/`` is not kept) is not dropped. The
    classic part writes a section per task, and keeps those of the tasks it did not run.
    """
    head, fresh = sections_of(text)
    _, kept = sections_of(path.read_text()) if path.exists() else ("", {})
    body = []
    for name in PARTS:
        if name not in parts:
            sections = kept
        else:  # the classic part keeps the sections of the tasks it did not run
            sections = {**kept, **fresh} if name == "classic" else fresh
        for heading in headings_of(name, sections):
            body.append(sections[heading].rstrip("\n") + "\n")
    return head + "\n".join(body)


def with_summary(text: str, parts: dict) -> str:
    """The report ``text`` with :func:`summary_of` its sections between its head and its first section."""
    head, sections = sections_of(text)
    return head + summary_of(parts, sections) + "\n" + text[len(head) :]
