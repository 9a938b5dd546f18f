"""
Success of the scripted experts over 50 seeded episodes per task (targets: at least 90% success
on NAV1, NAV2 and GridNav; AVO and TRA experts survive the step limit in at least 90%), with the
action statistics of their demonstrations ('stop' against the most frequent other action).

    python -m benchmarks.expert_success [--episodes 50]
"""

import argparse

import numpy as np

from benchmarks.common import save_result
from sb3_hdc.envs import demonstrations
from sb3_hdc.evaluation import target_verdict

TASKS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0", "GridNav-v0"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    results = {}
    print(f"scripted experts, {args.episodes} seeded episodes each (seeds {args.seed}..{args.seed + args.episodes - 1})")
    for env_id in TASKS:
        data = demonstrations.record(env_id, args.episodes, seed=args.seed, progress_bar=False)
        success = float(data["episode_successes"].mean())
        counts = np.bincount(data["actions"])
        lengths = np.diff(np.flatnonzero(np.append(data["episode_starts"], True)))
        stop_ratio = float(counts[0] / counts[1:].max()) if env_id != "GridNav-v0" and counts[1:].max() else None
        results[env_id] = {
            "success_rate": success,
            "mean_episode_length": float(lengths.mean()),
            "action_counts": counts.tolist(),
            "stop_vs_most_frequent_move": stop_ratio,
            "target_met": success >= 0.9,
        }
        ratio = "" if stop_ratio is None else f", stop / most frequent move = {stop_ratio:.2f}x"
        print(
            f"  {env_id:14} success {success:6.1%} (target >= 90%: {target_verdict([success], 0.9)}), "
            f"mean length {lengths.mean():6.1f}{ratio}"
        )
    print(f"  written to {save_result('experts', results)}")


if __name__ == "__main__":
    main()
