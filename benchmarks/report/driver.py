"""The report's command line: which parts run, on which seeds, and where their results are saved."""

import argparse
import contextlib
import json
import os
import shutil
import sys
import time
from pathlib import Path

from benchmarks import report as report_package
from benchmarks import seeds as seed_rules
from benchmarks.common import ROOT
from benchmarks.report import seal
from benchmarks.report.budgets import BUDGETS, CLASSIC_VARIANTS, OWN_SEEDS, PARTS, PROTOCOL, SEEDLESS, ZOO_BUDGETS, seeds_of
from benchmarks.report.common import Context
from benchmarks.report.parts import PART_MODULES
from benchmarks.report.parts.real_logs import REAL_LOG_FILES
from benchmarks.report.render import write_report
from benchmarks.report.seal import cpu, git_commit, machine, sealed_first_seed
from benchmarks.seeds import FIRST_SEED


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.report",
        description=report_package.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="short")
    parser.add_argument("--parts", default=None, help=f"comma-separated, of {', '.join(PARTS)} (default: the budget's)")
    parser.add_argument("--workers", type=int, default=2, help="training processes at a time (one thread each)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks"), help="where RESULTS.md and figures/ go")
    parser.add_argument("--resume", action="store_true", help="reuse the saved results of parts not asked for again")
    parser.add_argument(
        "--final",
        action="store_true",
        help=f"the final report: on a clean tree, on sealed seeds (from {FIRST_SEED}; a changed configuration gets "
        "new ones), recorded in benchmarks/sealed_seeds.json; without it the parts run on tuning seeds from 0 and "
        "need an --out of their own",
    )
    parser.add_argument(
        "--classic-tasks", default=None, help=f"comma-separated, of {', '.join(ZOO_BUDGETS)}: the classic part on these only"
    )
    parser.add_argument(
        "--classic-variants",
        default=",".join(CLASSIC_VARIANTS),
        help="the classic part trains these only (of HDCQ, DQN); with --resume the others' saved runs are kept",
    )
    parser.add_argument(
        "--real-logs",
        default=os.environ.get("SB3_HDC_REAL_LOGS"),
        help=f"folder of the real_logs part's files ({', '.join(f for _, f in REAL_LOG_FILES.values())}); "
        "default $SB3_HDC_REAL_LOGS",
    )
    args = parser.parse_args(argv)
    budget, out = BUDGETS[args.budget], Path(args.out)
    if args.classic_tasks is not None:
        tasks = [task for task in args.classic_tasks.split(",") if task]
        if not tasks or any(task not in ZOO_BUDGETS for task in tasks):
            parser.error(f"--classic-tasks takes names of {', '.join(ZOO_BUDGETS)}, got {args.classic_tasks!r}")
        budget = {**budget, "classic": {task: ZOO_BUDGETS[task] for task in tasks}}
    variants = [variant for variant in args.classic_variants.split(",") if variant]
    if not variants or any(variant not in CLASSIC_VARIANTS for variant in variants):
        parser.error(f"--classic-variants takes HDCQ and/or DQN, got {args.classic_variants!r}")
    store = out / "results" / "report"
    store.mkdir(parents=True, exist_ok=True)
    requested = ",".join(budget["parts"]) if args.parts is None else args.parts
    wanted = [part for part in requested.split(",") if part]  # "" with --resume: rewrite the text only
    unknown = set(wanted) - set(PARTS)
    if unknown:
        raise SystemExit(f"Unknown parts {sorted(unknown)}; choose from {', '.join(PARTS)}")
    command = "python -m benchmarks.report " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.final:
        changes = seal.tree_changes(out)
        if changes:
            raise SystemExit(
                "report --final runs on a clean tree only (commit or stash these first): " + "; ".join(changes[:10])
            )
    elif wanted and out.resolve() == (ROOT / "benchmarks").resolve():
        raise SystemExit(
            "Without --final the report runs tuning seeds (from 0): give it an --out of its own so that it does not "
            "overwrite the final report's results in benchmarks/ (the final report: python -m benchmarks.report --final)"
        )
    ledger = seal.read_ledger(seal.LEDGER) if args.final else None
    config = seal.configuration() if args.final else {}
    first = sealed_first_seed(ledger, wanted, config) if args.final else 0
    commit = git_commit(out)
    parts: dict = {}
    entries: dict[str, dict] = {}
    if args.final:
        # every part asked for is entered in the ledger before the first runs: from here its seeds count as seen (a
        # part cut off has shown rows of them), and the same command on the same code resumes on them
        with seed_rules.sealed(first):
            for name in (name for name in PARTS if name in wanted):
                seeds = [] if name in SEEDLESS else seeds_of(budget[name] if name in OWN_SEEDS else budget)
                entries[name] = seal.reserve(ledger, name, first, seeds, config)
        seal.LEDGER.write_text(json.dumps(ledger, indent=1) + "\n")
    for name in PARTS:
        saved = store / f"{name}.json"
        if name not in wanted:
            if args.resume and saved.exists():
                parts[name] = json.loads(saved.read_text())
                made_under = parts[name].get("made_by", {}).get("protocol", 1)
                if made_under != PROTOCOL:
                    raise SystemExit(
                        f"{saved} was made under evaluation protocol {made_under}, this report is protocol {PROTOCOL}: "
                        f"redo it (--parts {name}) or delete it"
                    )
            continue
        print(f"== {name} ({args.budget}{f', sealed seeds from {first}' if args.final else ''})", flush=True)
        start = time.perf_counter()
        cache = store / "unfinished" / name if args.final else None
        with seed_rules.sealed(first) if args.final else contextlib.nullcontext():
            seeds = [] if name in SEEDLESS else seeds_of(budget[name] if name in OWN_SEEDS else budget)
            context = Context(out, args.workers, parts, tuple(variants), args.resume, args.real_logs, cache)
            parts[name] = PART_MODULES[name].run(budget, context)
        parts[name]["made_by"] = {
            "command": command.strip(),
            "budget": args.budget,
            "seeds": seeds,
            "workers": args.workers,
            "commit": commit,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "minutes": (time.perf_counter() - start) / 60,
            "protocol": PROTOCOL,
            "cpu": cpu(),
            "machine": machine(),
            "sealed": args.final,
            **({"configuration": config} if args.final else {}),
        }
        saved.write_text(json.dumps(parts[name], default=float))
        if args.final:
            entries[name].update(date=parts[name]["made_by"]["date"], finished=True)
            seal.LEDGER.write_text(json.dumps(ledger, indent=1) + "\n")
            shutil.rmtree(cache, ignore_errors=True)  # its runs are in the saved part now
    path = write_report(parts, out)
    print(f"report: {path}")
