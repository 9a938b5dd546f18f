"""
Imitation training time, one thread: HDCImitation's whole ``learn()`` (encoding included) against
BehaviorCloning's ``learn()`` (the paper's 3x512 MLP) on the same demonstrations of each LiDAR task
(the imitation benchmark's training episodes of tuning seed 0, with TRA as registered: three people, where the
report's IL part runs one; a timing, not a score), the process CPU time of each (the energy proxy), and the time each
takes to reach its final validation accuracy. The two learners alternate, round by round, and each keeps its best
round, so a machine's drift affects both alike (target: BC / HDC-IL >= 14.2x, mean over the tasks, in wall-clock and
in CPU seconds).

    python -m benchmarks.imitation_speed [--rounds 2]
"""

import argparse
import time

import numpy as np
import torch as th

from benchmarks.common import save_result
from benchmarks.imitation_quality import LIDAR, TASKS, seeds_for
from sb3_hdc import BehaviorCloning, HDCImitation
from sb3_hdc.envs import demonstrations
from sb3_hdc.evaluation import target_verdict, task_facts

SEED = 0  # a tuning seed: the report's seeds, from benchmarks.seeds.FIRST_SEED on, are sealed


def time_learners(task: str, data: dict, rounds: int) -> dict:
    """
    Best-round seconds of each learner's learn(): wall-clock, process CPU time and the time to its final validation
    accuracy.
    """
    best = {"HDC-IL": (np.inf, np.inf, np.inf), "BC": (np.inf, np.inf, np.inf)}
    for _ in range(rounds):
        start, cpu = time.perf_counter(), time.process_time()
        hdc = HDCImitation(task, seed=SEED).learn(data)
        hdc_times = (time.perf_counter() - start, time.process_time() - cpu)
        hdc_final = max(hdc.epoch_log, key=lambda r: r["val_accuracy"])["seconds"]
        start, cpu = time.perf_counter(), time.process_time()
        bc = BehaviorCloning(task, seed=SEED, negative_action=task_facts(task).stop_action).learn(data)
        bc_times = (time.perf_counter() - start, time.process_time() - cpu)
        bc_final = bc.epoch_log[bc.best_epoch - 1]["seconds"]
        best["HDC-IL"] = tuple(map(min, best["HDC-IL"], (*hdc_times, hdc_final)))
        best["BC"] = tuple(map(min, best["BC"], (*bc_times, bc_final)))
    return {
        "samples": int(len(data["actions"])),
        "hdc_learn_s": best["HDC-IL"][0],
        "bc_learn_s": best["BC"][0],
        "hdc_learn_cpu_s": best["HDC-IL"][1],
        "bc_learn_cpu_s": best["BC"][1],
        "hdc_to_final_s": best["HDC-IL"][2],
        "bc_to_final_s": best["BC"][2],
        "learn_ratio": best["BC"][0] / best["HDC-IL"][0],
        "learn_cpu_ratio": best["BC"][1] / best["HDC-IL"][1],
        "to_final_ratio": best["BC"][2] / best["HDC-IL"][2],
    }


def measure(tasks: list[str] | None = None, episodes: dict[str, int] | None = None, rounds: int = 2) -> dict:
    previous = th.get_num_threads()
    th.set_num_threads(1)  # BehaviorCloning runs on torch's setting; HDCImitation on its n_threads=1
    try:
        per_task = {}
        for task in tasks or LIDAR:
            data = demonstrations.record(task, (episodes or TASKS)[task], seed=seeds_for(SEED)["train"])
            per_task[task] = time_learners(task, data, rounds)
    finally:
        th.set_num_threads(previous)
    return {
        "threads": 1,
        "rounds": rounds,
        "per_task": per_task,
        "learn_ratio_mean": float(np.mean([r["learn_ratio"] for r in per_task.values()])),
        "learn_cpu_ratio_mean": float(np.mean([r["learn_cpu_ratio"] for r in per_task.values()])),
        "to_final_ratio_mean": float(np.mean([r["to_final_ratio"] for r in per_task.values()])),
        "target": 14.2,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    result = measure(rounds=args.rounds)
    print(f"imitation learn() time, 1 thread, best of {args.rounds} alternating rounds, training episodes of seed {SEED}")
    for task, r in result["per_task"].items():
        print(
            f"  {task:14} {r['samples']:5d} samples: HDC-IL {r['hdc_learn_s']:5.1f} s, BC {r['bc_learn_s']:5.1f} s "
            f"-> {r['learn_ratio']:.1f}x (CPU {r['hdc_learn_cpu_s']:.1f} s vs {r['bc_learn_cpu_s']:.1f} s -> "
            f"{r['learn_cpu_ratio']:.1f}x); to final validation accuracy {r['hdc_to_final_s']:.1f} s vs "
            f"{r['bc_to_final_s']:.1f} s -> {r['to_final_ratio']:.1f}x"
        )
    for label, key in (("whole learn()", "learn_ratio_mean"), ("CPU seconds of learn()", "learn_cpu_ratio_mean")):
        verdict = target_verdict([result[key]], 14.2)
        print(f"  mean BC / HDC-IL, {label}: {result[key]:.1f}x (target >= 14.2x: {verdict})")
    print(f"  mean BC / HDC-IL, to final validation accuracy: {result['to_final_ratio_mean']:.1f}x")
    print(f"  written to {save_result('imitation_speed', result)}")


if __name__ == "__main__":
    main()
