"""
Time of one train() gradient step: HDCQ (PER, D=10000, L=7) against SB3 DQN with the paper's
3x512 MLP and with DQN's default MlpPolicy, on the same (7, 720) LiDAR-shaped observations and
batch size (targets: >= 5.3x, the paper's RL minibatch figure; aim 20x).

    python -m benchmarks.train_step [--batch-size 64] [--threads N]
"""

import argparse

import torch as th
from stable_baselines3 import DQN

from benchmarks.common import DIM, lidar_env, save_result, time_per_call
from sb3_hdc import HDCQ
from sb3_hdc.evaluation import target_verdict

FILL = 5000


def per_step(model, batch_size: int, steps: int = 20, fill: int = FILL, rounds: int = 5) -> float:
    model.learn(fill)  # fills the buffer (train is timed below, with gradient_steps=0 here)

    def train() -> None:
        model.train(gradient_steps=steps, batch_size=batch_size)

    return time_per_call(train, repeats=3, warmup=1, rounds=rounds) / steps


def measure(batch_size: int = 64, threads: int | None = None, fill: int = FILL, steps: int = 20, rounds: int = 5) -> dict:
    """
    Mean time of one gradient step of HDCQ and of DQN (3x512 and 64x64 MLPs), in ms, from buffers of ``fill``
    steps: the best of ``rounds`` rounds of 3 calls of ``steps`` gradient steps each (smaller values: a smoke run).
    """
    if threads is not None:
        th.set_num_threads(threads)
    common = dict(buffer_size=fill, batch_size=batch_size, learning_starts=fill, gradient_steps=0, seed=0)
    timing = dict(steps=steps, fill=fill, rounds=rounds)
    hdcq = per_step(HDCQ("HDCPolicy", lidar_env(), policy_kwargs=dict(dim=DIM), **common), batch_size, **timing)
    dqn_paper = per_step(
        DQN("MlpPolicy", lidar_env(), policy_kwargs=dict(net_arch=[512, 512, 512]), **common), batch_size, **timing
    )
    dqn_default = per_step(DQN("MlpPolicy", lidar_env(), **common), batch_size, **timing)
    return {
        "batch_size": batch_size,
        "threads": th.get_num_threads(),
        "hdcq_ms": hdcq * 1e3,
        "dqn_3x512_ms": dqn_paper * 1e3,
        "dqn_default_64x64_ms": dqn_default * 1e3,
        "speedup_vs_3x512": dqn_paper / hdcq,
        "speedup_vs_default": dqn_default / hdcq,
        "target_speedup": 5.3,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--threads", type=int, default=1, help="torch threads for both (default 1, as the targets are)")
    args = parser.parse_args()
    result = measure(args.batch_size, args.threads)
    hdcq, dqn_paper, dqn_default = result["hdcq_ms"] / 1e3, result["dqn_3x512_ms"] / 1e3, result["dqn_default_64x64_ms"] / 1e3
    print(f"one train() gradient step, batch {args.batch_size}, (7, 720) observations, {args.threads} threads")
    print(f"  HDCQ (D={DIM}, PER):          {hdcq * 1e3:7.2f} ms")
    print(
        f"  DQN, paper's 3x512 MLP:       {dqn_paper * 1e3:7.2f} ms   -> HDCQ {dqn_paper / hdcq:.1f}x faster "
        f"(target >= 5.3x: {target_verdict([dqn_paper / hdcq], 5.3)}; aim 20x: {target_verdict([dqn_paper / hdcq], 20)})"
    )
    print(f"  DQN, default MlpPolicy 64x64: {dqn_default * 1e3:7.2f} ms   -> HDCQ {dqn_default / hdcq:.1f}x faster")
    print(f"  written to {save_result('train_step', result)}")


if __name__ == "__main__":
    main()
