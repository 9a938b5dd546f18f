"""The real robots' logs and RORB, their scoring parts (benchmarks/real_logs.py)."""

from pathlib import Path

from benchmarks import real_logs as real_logs_bench
from benchmarks.report.budgets import PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, prose, section_head
from sb3_hdc.imitation import from_carmen

#: the real_logs part's files, looked for in --real-logs DIR (not in the repository: docs/reproducing-the-paper.md,
#: "Real robots' logs", says where each comes from): name -> (reader of benchmarks/real_logs.py, file name)
REAL_LOG_FILES = {
    "FR079": ("carmen", "freiburg-079-corrected.log"),
    "ACES": ("carmen", "aces-corrected.log"),
    "Mines exp1": ("breezyslam", "exp1.dat"),
    "Mines exp2": ("breezyslam", "exp2.dat"),
    "RORB": ("rorb", "game_dat.out"),
}


def run(budget: dict, context: Context) -> dict:
    """HDC-IL, BC, single-pass HDC and the majority class on the scoring part of each real log found in ``directory``
    (:func:`benchmarks.real_logs.scoring_part`), on the report's seeds."""
    directory = context.real_logs
    readers = {"carmen": from_carmen, "breezyslam": real_logs_bench.from_breezyslam, "rorb": real_logs_bench.from_rorb}
    found = {
        name: Path(directory) / file
        for name, (_, file) in REAL_LOG_FILES.items()
        if directory is not None and (Path(directory) / file).is_file()
    }
    missing = [f"{name} ({REAL_LOG_FILES[name][1]})" for name in REAL_LOG_FILES if name not in found]
    logs = {name: readers[REAL_LOG_FILES[name][0]](path) for name, path in found.items()}
    results = real_logs_bench.measure(logs, tuple(seeds_of(budget["real_logs"])), part="scoring") if logs else {}
    return {"directory": directory, "missing": missing, "results": results}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    real = parts["real_logs"]
    text += [*section_head(PART_HEADINGS["real_logs"], real)]
    if not real["results"]:
        text += [
            f"Not run: none of the files was found (folder {real['directory']!r}). The logs are not in the repository "
            '(their licences do not allow it); docs/reproducing-the-paper.md, "Real robots\' logs", says where each '
            "comes from. Pass their folder with `--real-logs DIR`.",
            "",
        ]
    else:
        text += [
            prose("real_logs"),
            "",
            *real_logs_bench.table(real["results"]),
            "",
            "The issue's targets, by the interval over seeds:",
            "",
            *real_logs_bench.checks(real["results"]),
            "",
        ]
        if real["missing"]:
            text += [f"Not found, so not run: {', '.join(real['missing'])}.", ""]
    return text
