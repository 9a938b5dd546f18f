"""
HDCQ's training speed on ``LidarEnv`` on an idle machine and beside one other CPU-bound process
(target: within 25% of the idle figure), with HDCQ's default ``n_threads=1`` and, for comparison,
with as many threads as the machine has CPUs (torch's default on this VM). Each run is a fresh HDCQ learning for
``--steps`` steps (1000 of them before learning starts, as by default), one env, the same seed.

    python -m benchmarks.busy_machine [--steps 3000]
"""

import argparse
import multiprocessing as mp
import os
import time

import gymnasium as gym

from benchmarks.common import save_result
from sb3_hdc import (
    HDCQ,
)
from sb3_hdc.evaluation import target_verdict


def spin(stop: "mp.synchronize.Event") -> None:
    """The other work: one core's worth of pure-Python arithmetic until told to stop."""
    x = 0
    while not stop.is_set():
        for i in range(100_000):
            x += i * i


def steps_per_second(steps: int, n_threads: int | None) -> float:
    model = HDCQ("HDCPolicy", gym.make("LidarEnv"), n_threads=n_threads, seed=0)
    start = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - start)


def measure(steps: int) -> dict:
    """Steps/s idle and busy, for HDCQ's thread default and for torch's."""
    all_cpus = os.cpu_count() or 1
    result: dict = {"steps": steps, "torch_default_threads": all_cpus, "cpus": mp.cpu_count()}
    for label, n_threads in (("n_threads_1", 1), ("torch_default", all_cpus)):
        idle = steps_per_second(steps, n_threads)
        stop = mp.Event()
        other = mp.Process(target=spin, args=(stop,), daemon=True)
        other.start()
        try:
            busy = steps_per_second(steps, n_threads)
        finally:
            stop.set()
            other.join()
        result[label] = {"idle_steps_per_s": idle, "busy_steps_per_s": busy, "busy_over_idle": busy / idle}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    result = measure(args.steps)
    print(f"HDCQ on LidarEnv, {args.steps} steps, {result['cpus']} CPUs, one other CPU-bound process when busy")
    for label, name in (
        ("n_threads_1", "n_threads=1 (default)"),
        ("torch_default", f"torch's {result['torch_default_threads']} threads"),
    ):
        row = result[label]
        verdict = target_verdict([row["busy_over_idle"]], 0.75)
        print(
            f"  {name:24s} idle {row['idle_steps_per_s']:6.0f} steps/s, busy {row['busy_steps_per_s']:6.0f} steps/s "
            f"({row['busy_over_idle']:.0%} of idle; target >= 75%: {verdict})"
        )
    print(f"  written to {save_result('busy_machine', result)}")


if __name__ == "__main__":
    main()
