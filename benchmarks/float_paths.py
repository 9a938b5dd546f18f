"""
One seeded run under different float paths: why a seed repeats a run on one CPU but not on another.

    python -m benchmarks.float_paths                          # HDCQ Acrobot-v1, seed 100, 10k steps
    python -m benchmarks.float_paths --steps 2000 --seed 1

The run is the report's classic-control job (``experiment.run_job``: its zoo entry, one thread,
scored on 10 deterministic episodes at the end), each time in a fresh process whose only difference
is the environment: MKL's instruction set (left to MKL, or capped by ``MKL_ENABLE_INSTRUCTIONS``,
standing in for another CPU's vector width), with and without the pins of "Reproducibility" in docs/reproducing-the-paper.md
(``MKL_CBWR=COMPATIBLE ATEN_CPU_CAPABILITY=default``). Unpinned scores that differ show the rounding
carried into a different run; pinned scores that agree show the pins remove it.
"""

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

from benchmarks.seeds import check_tuning_seeds

INSTRUCTION_SETS = ("", "SSE4_2", "AVX2", "AVX512")  # "": MKL picks for this CPU, as a user runs
PINS = {"MKL_CBWR": "COMPATIBLE", "ATEN_CPU_CAPABILITY": "default"}

_JOB = """
import json, sys
from sb3_hdc.experiment import run_job
job = json.loads(sys.argv[1])
print(json.dumps(run_job(job)["final_score"]))
"""


def score(job: dict, instructions: str, pinned: bool) -> float:
    """The job's final score in a fresh process with MKL limited to ``instructions`` (and the pins, if ``pinned``)."""
    env = {name: value for name, value in os.environ.items() if name not in (*PINS, "MKL_ENABLE_INSTRUCTIONS")}
    env.update(OMP_NUM_THREADS="1", **(PINS if pinned else {}))
    if instructions:
        env["MKL_ENABLE_INSTRUCTIONS"] = instructions
    run = subprocess.run([sys.executable, "-c", _JOB, json.dumps(job)], env=env, capture_output=True, text=True, check=True)
    return float(run.stdout.split()[-1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="Acrobot-v1")
    parser.add_argument("--variant", default="HDCQ")
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0, help="a tuning seed, below 100")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    try:
        check_tuning_seeds([args.seed])
    except ValueError as error:
        parser.error(str(error))
    job = dict(
        variant=args.variant, env_id=args.env, timesteps=args.steps, seed=args.seed, eval_freq=args.steps, eval_episodes=10
    )
    settings = [(instructions, pinned) for pinned in (False, True) for instructions in INSTRUCTION_SETS]
    with ThreadPoolExecutor(args.workers) as pool:  # each score is its own process
        scores = list(pool.map(lambda setting: score(job, *setting), settings))
    print(f"{args.variant} on {args.env}, seed {args.seed}, {args.steps:,} steps: final return per float path")
    print("| MKL instruction set | unpinned | pinned |\n|---|---|---|")
    for index, instructions in enumerate(INSTRUCTION_SETS):
        name = instructions or "MKL's own choice"
        print(f"| {name} | {scores[index]:.1f} | {scores[index + len(INSTRUCTION_SETS)]:.1f} |")


if __name__ == "__main__":
    main()
