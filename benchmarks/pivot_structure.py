"""
Does the encoder option ``pivot_structure="permuted"`` keep imitation quality? HDC-IL with the
default dense pivots and with permuted ones on the four LiDAR tasks as registered (TRA with three people), the
imitation report's protocol (training and test demonstrations from disjoint seeds, model selection on the training
episodes' validation split only), accuracies on the test episodes. One thread.

    python -m benchmarks.pivot_structure [--seeds 100 101 102]

(For RL, ``python -m benchmarks.sweep --grid policy_kwargs.encoder_kwargs.pivot_structure="'dense'","'permuted'"``.)
"""

import argparse

import numpy as np
import torch as th

from benchmarks.common import save_result
from benchmarks.imitation_quality import LIDAR, TASKS, TEST_EPISODES, seeds_for
from benchmarks.seeds import check_tuning_seeds
from sb3_hdc import HDCImitation
from sb3_hdc.envs import demonstrations
from sb3_hdc.evaluation import format_interval, verdict
from sb3_hdc.imitation import scores_on_test_episodes

STRUCTURES = ("dense", "permuted")


def run(seeds: list[int], closed_loop_episodes: int = 3) -> dict:
    th.set_num_threads(1)
    results: dict = {task: {s: [] for s in STRUCTURES} for task in LIDAR}
    for task in LIDAR:
        for seed in seeds:
            data = demonstrations.record(task, TASKS[task], seed=seeds_for(seed)["train"])
            test = demonstrations.record(task, TEST_EPISODES[task], seed=seeds_for(seed)["test"])
            for structure in STRUCTURES:
                kwargs = dict(encoder_kwargs=dict(pivot_structure=structure))
                model = HDCImitation(task, seed=seed, policy_kwargs=kwargs).learn(data)
                scores = scores_on_test_episodes(model, test, task, 0, closed_loop_episodes, seeds_for(seed)["closed_loop"])
                results[task][structure].append({**scores, "train_seconds": model.train_seconds})
                print(
                    f"{task:14} seed {seed} {structure:8} acc {scores['accuracy']:.3f} "
                    f"NA-acc {scores['negative_aware_accuracy']:.3f} train {model.train_seconds:.1f}s",
                    flush=True,
                )
    return results


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="tuning seeds, below 100")
    args = parser.parse_args(argv)
    try:
        check_tuning_seeds(args.seeds)
    except ValueError as error:
        parser.error(str(error))
    results = run(args.seeds)
    print(f"\nHDC-IL test accuracy (%), mean [95% CI] over seeds {args.seeds}")
    for task in LIDAR:
        cells = []
        samples = {}
        for structure in STRUCTURES:
            samples[structure] = 100 * np.array([r["accuracy"] for r in results[task][structure]])
            cells.append(f"{structure} {format_interval(samples[structure])}")
        print(f"  {task:14} " + "   ".join(cells) + f"   permuted vs dense: {verdict(samples['permuted'], samples['dense'])}")
    print(f"  written to {save_result('pivot_structure', {'seeds': args.seeds, 'results': results})}")


if __name__ == "__main__":
    main()
