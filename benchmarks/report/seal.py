"""The seal on seeds from FIRST_SEED: a clean tree, the configuration a part ran on, the ledger of spent seeds."""

import hashlib
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np
import torch as th

from benchmarks.common import ROOT
from benchmarks.seeds import FIRST_SEED

#: what a configuration is, for the sealed-seed ledger: the code and settings a part's numbers depend on
CONFIGURATION_PATHS = ("sb3_hdc", "envs", "benchmarks", "zoo_configs")


#: the ledger of sealed seeds: which seeds each part has spent, on which configuration (kept in git)
LEDGER_IN_TREE = "benchmarks/sealed_seeds.json"
LEDGER = ROOT / LEDGER_IN_TREE


#: the report's outputs, relative to its ``--out`` (a final run writes them); with the :data:`LEDGER`, not part of any
#: configuration, nor a change of the tree
REPORT_OUTPUTS = ("RESULTS.md", "figures", "results/report")


def outputs_in_tree(out: Path) -> list[str]:
    """The report's outputs under ``out``, and the ledger, as paths relative to the checkout (those inside it)."""
    root = ROOT.resolve()
    paths = [(out / name).resolve() for name in REPORT_OUTPUTS]
    return [str(path.relative_to(root)) for path in paths if path.is_relative_to(root)] + [LEDGER_IN_TREE]


def excluded_outputs(out: Path) -> list[str]:
    """The git pathspecs that leave the report's outputs under ``out``, and the ledger, out of ``git status``."""
    return [f":(exclude){path}" for path in outputs_in_tree(out)]


def is_within(path: str, places: list[str]) -> bool:
    """Whether the checkout path ``path`` is one of ``places`` or lies in one of them (folders)."""
    return any(path == place or path.startswith(place.rstrip("/") + "/") for place in places)


def git_commit(out: Path) -> str:
    """The checkout's commit (with ``+changes`` when tracked files other than the report's own outputs differ from it:
    a part redone with ``--resume`` rewrites them, so the next part would otherwise be marked as made from changed code).
    """
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", *excluded_outputs(out)],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
    except OSError:
        return "unknown"
    return (commit.strip() or "unknown") + ("+changes" if dirty.stdout.strip() else "")


def tree_changes(out: Path) -> list[str]:
    """The checkout's changes, untracked files included, other than the report's own outputs under ``out``
    (``git status --porcelain`` lines; ``["git unavailable"]`` where git cannot say)."""
    try:
        status = subprocess.run(
            ["git", "status", "--porcelain", "--", ".", *excluded_outputs(out)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return ["git unavailable"]
    return [line for line in status.stdout.splitlines() if line.strip()]


def configuration() -> dict[str, str]:
    """
    What a sealed part ran on: per path of :data:`CONFIGURATION_PATHS`, a hash of its files at ``HEAD`` (their git
    blob hashes, a sha1 over the listing) without the final report's own outputs in ``benchmarks/`` (see
    :func:`outputs_in_tree`), so that committing a final run's results leaves its configuration as it was. On a clean
    tree, the files themselves.
    """
    outputs = outputs_in_tree(ROOT / "benchmarks")
    hashes = {}
    for path in CONFIGURATION_PATHS:
        run = subprocess.run(["git", "ls-tree", "-r", "HEAD", "--", path], cwd=ROOT, capture_output=True, text=True)
        files = [line for line in run.stdout.splitlines() if not is_within(line.split("\t", 1)[-1], outputs)]
        hashes[path] = hashlib.sha1("\n".join(files).encode()).hexdigest() if files else "unknown"
    return hashes


def read_ledger(path: Path | None = None) -> dict:
    """The sealed-seed ledger (default :data:`LEDGER`): ``{"spent": [{"part", "first_seed", "seeds", "configuration",
    "date"}, ...]}``, empty if absent."""
    path = LEDGER if path is None else path
    if not path.is_file():
        return {"spent": []}
    try:
        ledger = json.loads(path.read_text())
        assert isinstance(ledger.get("spent"), list)
    except (ValueError, AssertionError) as error:
        raise SystemExit(f"{path} is not a sealed-seed ledger ({error}); restore it from git") from error
    return ledger


def reserve(ledger: dict, part: str, first_seed: int, seeds: list[int], config: dict[str, str]) -> dict:
    """
    The ledger's entry for a final part about to run: the entry of its run that was cut off on this configuration and
    first seed, if there is one (the part resumes on its seeds), else a new one, ``"finished": False`` until the part is
    saved. Entries from before reservations have no ``finished``: they were written once their part was saved.
    """
    for entry in ledger["spent"]:
        same = (entry["part"], entry["first_seed"], entry["configuration"]) == (part, first_seed, config)
        if same and entry.get("finished") is False:
            return entry
    date = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    entry = {"part": part, "first_seed": first_seed, "seeds": seeds, "configuration": config, "date": date, "finished": False}
    ledger["spent"].append(entry)
    return entry


def sealed_first_seed(ledger: dict, parts: list[str], config: dict[str, str]) -> int:
    """
    Where a final run's seeds start: where this configuration's parts last ran, if every part asked for was scored
    on exactly this configuration from one first seed (a rerun repeats them); otherwise after every sealed seed
    spent so far, so that a changed configuration is scored on seeds nothing has seen.
    """
    spent = ledger["spent"]
    starts = {entry["first_seed"] for entry in spent if entry["part"] in parts and entry["configuration"] == config}
    scored = {entry["part"] for entry in spent if entry["configuration"] == config}
    if len(starts) == 1 and set(parts) <= scored:
        return starts.pop()
    used = [seed for entry in spent for seed in entry["seeds"]]
    return max(used, default=FIRST_SEED - 1) + 1


def machine() -> str:
    import gymnasium
    import pymunk
    import stable_baselines3

    return (
        f"{platform.platform()}, {os.cpu_count()} CPUs ({cpu()}), no GPU used; "
        f"Python {platform.python_version()}, torch {th.__version__}, stable-baselines3 {stable_baselines3.__version__}, "
        f"gymnasium {gymnasium.__version__}, pymunk {pymunk.version}, numpy {np.__version__}"
    )


def cpu() -> str:
    """
    The processor and the float paths torch and MKL take on it. Seeded runs repeat exactly on one
    machine; on another CPU (another vector width) sums round differently and RL runs diverge, unless
    the paths are pinned (docs/reproducing-the-paper.md, "Reproducibility"), so each part records the CPU it ran on.
    """
    model = platform.processor() or platform.machine()
    try:
        names = [line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")]
        model = names[0].split(":", 1)[1].strip() if names else model
    except OSError:
        pass
    pinned = [f"{name}={os.environ[name]}" for name in ("ATEN_CPU_CAPABILITY", "MKL_CBWR") if name in os.environ]
    return f"{model}, torch kernels {th.backends.cpu.get_cpu_capability()}" + (f" ({', '.join(pinned)})" if pinned else "")
