"""
Hand sweep of hyperparameters around a zoo-config entry: every combination of the given values,
trained and scored as the report does (``experiment.run_job``: one thread per worker process,
final score = mean of deterministic episodes on the task's own reward).

    python -m benchmarks.sweep --env LidarNav2Fixed-v0 --steps 20000 --seeds 0 1 \\
        --grid learning_rate=0.1,0.2 policy_kwargs.encoder_kwargs.bandwidth=0.2,0.4

A dotted key sets one entry inside a dict argument of the config (``policy_kwargs.dim=4096``
keeps the entry's other policy_kwargs). Values are Python literals. ``--setting`` instead names
whole settings, one per flag, e.g. a study's best trials against the entry (``--setting ""`` is
the entry itself), all trained in one pool of workers:

    python -m benchmarks.sweep --env MountainCar-v0 --steps 120000 --seeds 1 2 --setting "" \
        --setting "learning_rate=1.2 policy_kwargs.dim=10000"

Prints a table sorted by mean final score and writes ``benchmarks/results/sweep_ENV.json``.
"""

import argparse
import ast
import copy
import itertools
import sys
from typing import Any

import numpy as np

from benchmarks.common import save_result
from benchmarks.report.common import run_pool
from benchmarks.seeds import check_tuning_seeds
from sb3_hdc.configs import VARIANTS, load_hyperparameters


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    grid = {}
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not values:
            raise SystemExit(f"--grid items look like key=v1,v2; got {item!r}")
        try:  # one Python list of literals, so that a value may itself be a list: bandwidth=[0.3,1.2],[1,2]
            grid[key] = list(ast.literal_eval(f"[{values}]"))
        except (ValueError, SyntaxError) as error:
            raise SystemExit(f"--grid {key}: values must be Python literals separated by commas, got {values!r}") from error
    return grid


def parse_setting(text: str) -> dict[str, Any]:
    """One ``--setting``: space-separated ``key=value`` pairs, values Python literals; ``""`` is the config."""
    setting = {}
    for item in text.split():
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise SystemExit(f"--setting items look like key=value, separated by spaces; got {item!r}")
        try:
            setting[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError) as error:
            raise SystemExit(f"--setting {key}: the value must be a Python literal, got {value!r}") from error
    return setting


def overrides_for(variant: str, env_id: str, setting: dict[str, Any]) -> dict[str, Any]:
    """The constructor arguments that differ from the config: dotted keys merged into its dicts."""
    _, _, config = load_hyperparameters(VARIANTS[variant][0], env_id)
    overrides: dict[str, Any] = {}
    for key, value in setting.items():
        top, *path = key.split(".")
        if not path:
            overrides[top] = value
            continue
        target = overrides.setdefault(top, copy.deepcopy(config.get(top, {})))
        for part in path[:-1]:
            target = target.setdefault(part, {})
        target[path[-1]] = value
    return overrides


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--variant", default="HDCQ", choices=sorted(VARIANTS))
    parser.add_argument("--steps", type=int, required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="tuning seeds, below 100")
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--evaluations", type=int, default=4, help="points per learning curve")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--grid", nargs="*", default=[], help="key=v1,v2 ...")
    parser.add_argument(
        "--setting", action="append", default=[], help='one whole setting, "key=v key2=v2" ("" is the config); repeatable'
    )
    args = parser.parse_args(argv)
    try:
        check_tuning_seeds(args.seeds)
    except ValueError as error:
        parser.error(str(error))

    if args.grid and args.setting:
        raise SystemExit("give either --grid (every combination) or --setting (each one named), not both")
    if args.setting:
        settings = [parse_setting(text) for text in args.setting]
    else:
        grid = parse_grid(args.grid)
        settings = [dict(zip(grid, values)) for values in itertools.product(*grid.values())] or [{}]
    jobs = [
        dict(
            variant=args.variant,
            env_id=args.env,
            timesteps=args.steps,
            seed=seed,
            eval_freq=max(args.steps // args.evaluations, 1),
            eval_episodes=args.eval_episodes,
            **overrides_for(args.variant, args.env, setting),
        )
        for setting in settings
        for seed in args.seeds
    ]
    runs = run_pool(jobs, args.workers)
    rows = []
    for index, setting in enumerate(settings):
        mine = runs[index * len(args.seeds) : (index + 1) * len(args.seeds)]
        final = [run["final_score"] for run in mine]
        best = [run["best_score"] for run in mine]
        seconds = [run["train_seconds_total"] for run in mine]
        rows.append(
            dict(
                setting=setting,
                final=float(np.mean(final)),
                final_std=float(np.std(final)),
                finals=final,
                best=float(np.mean(best)),
                seconds=float(np.mean(seconds)),
                curves=[run["scores"] for run in mine],
            )
        )
    rows.sort(key=lambda row: -row["final"])
    print(f"{args.variant} on {args.env}, {args.steps} steps, seeds {args.seeds}")
    print("| setting | final | per seed | best | train s |\n|---|---|---|---|---|")
    for row in rows:
        setting = ", ".join(f"{k}={v}" for k, v in row["setting"].items()) or "(config)"
        finals = " ".join(f"{v:.2f}" for v in row["finals"])
        final = f"{row['final']:.2f} ± {row['final_std']:.2f}"
        print(f"| {setting} | {final} | {finals} | {row['best']:.2f} | {row['seconds']:.0f} |")
    path = save_result(f"sweep_{args.env}", dict(argv=sys.argv[1:], rows=rows))
    print(f"written to {path}")


if __name__ == "__main__":
    main()
