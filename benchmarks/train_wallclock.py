"""
HDCQ's training wall-clock and CPU time against SB3 DQN's at equal steps, both on one thread (torch's intra-op
threads set to 1 for DQN; HDCQ's default ``n_threads=1``), on each LiDAR task with its zoo entry (DQN's: the paper's
3x512 MLP), the env's cost included: what ``learn(steps)`` takes a user with one core. The two alternate on each
task, in one process (target: DQN / HDCQ >= 8x on every task). A timing, not a score: tuning seeds only.

    python -m benchmarks.train_wallclock [--steps 5000] [--seed 0] [--tasks LidarAvoid-v0 ...]
"""

import argparse
import time

import torch as th

from benchmarks.common import save_result
from benchmarks.seeds import check_tuning_seeds
from sb3_hdc.configs import make_model
from sb3_hdc.evaluation import target_verdict

TASKS = ("LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0")
TARGET = 8.0


def timed_learn(variant: str, env_id: str, steps: int, seed: int) -> dict[str, float]:
    """Wall-clock and process CPU seconds of ``learn(steps)`` (the model is built before the clock starts)."""
    model = make_model(variant, env_id, seed=seed)
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(steps)
    return {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu, "updates": model._n_updates}


def measure(tasks: tuple[str, ...] = TASKS, steps: int = 5000, seed: int = 0) -> dict:
    check_tuning_seeds([seed])
    th.set_num_threads(1)
    rows = {}
    for env_id in tasks:
        hdcq = timed_learn("HDCQ", env_id, steps, seed)
        dqn = timed_learn("DQN", env_id, steps, seed)
        rows[env_id] = {
            "HDCQ": hdcq,
            "DQN": dqn,
            "wall_ratio": dqn["wall_s"] / hdcq["wall_s"],
            "cpu_ratio": dqn["cpu_s"] / hdcq["cpu_s"],
        }
    return {"steps": steps, "seed": seed, "threads": th.get_num_threads(), "target_ratio": TARGET, "tasks": rows}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=5000, help="env steps each learner takes (default 5000)")
    parser.add_argument("--seed", type=int, default=0, help="a tuning seed, below the report's")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    args = parser.parse_args(argv)
    try:
        result = measure(tuple(args.tasks), args.steps, args.seed)
    except ValueError as error:
        parser.error(str(error))
    print(f"learn({args.steps}) with each task's zoo entry, one thread each, seed {args.seed}")
    print(f"  {'task':<16} {'HDCQ s (CPU)':>14} {'DQN s (CPU)':>14} {'wall ratio':>11} {'CPU ratio':>10}")
    for env_id, row in result["tasks"].items():
        hdcq, dqn = row["HDCQ"], row["DQN"]
        verdict = target_verdict([row["wall_ratio"]], TARGET)
        print(
            f"  {env_id:<16} {hdcq['wall_s']:6.1f} ({hdcq['cpu_s']:5.1f}) {dqn['wall_s']:6.1f} ({dqn['cpu_s']:5.1f}) "
            f"{row['wall_ratio']:10.1f}x {row['cpu_ratio']:9.1f}x  (target >= {TARGET:g}x: {verdict})"
        )
    print(f"  written to {save_result('train_wallclock', result)}")


if __name__ == "__main__":
    main()
