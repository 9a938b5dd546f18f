"""
Bytes per stored transition of PrioritizedHDCReplayBuffer at D=10000, L=7, 720 beams (target <= 4 KB),
beside SB3's ReplayBuffer holding the raw float32 (obs, next_obs) stacks.

    python -m benchmarks.memory [--transitions 20000]
"""

import argparse

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from tqdm import tqdm

from benchmarks.common import DIM, HISTORY, N_BEAMS, lidar_env, save_result
from sb3_hdc import HDCQ, PrioritizedHDCReplayBuffer
from sb3_hdc.evaluation import target_verdict


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--transitions", type=int, default=20_000)
    args = parser.parse_args()
    th.manual_seed(0)
    env = lidar_env()
    model = HDCQ("HDCPolicy", env, buffer_size=args.transitions, policy_kwargs=dict(dim=DIM), seed=0)
    buffer = model.replay_buffer
    assert isinstance(buffer, PrioritizedHDCReplayBuffer)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    episodes = 0
    for _ in tqdm(range(args.transitions), desc="filling", mininterval=1):
        action = rng.integers(9)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        buffer.add(obs[None], next_obs[None], np.array([[action]]), np.array([reward]), np.array([terminated]), [{}])
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
            episodes += 1
    assert buffer.full
    hdc_bytes = buffer.nbytes() / args.transitions
    raw_bytes = 2 * HISTORY * N_BEAMS * np.dtype(np.float32).itemsize
    sb3 = ReplayBuffer(1000, env.observation_space, env.action_space, device="cpu")
    sb3_bytes = sum(v.nbytes for v in vars(sb3).values() if isinstance(v, np.ndarray)) / 1000
    result = {
        "dim": DIM,
        "history": HISTORY,
        "beams": N_BEAMS,
        "transitions": args.transitions,
        "episodes": episodes,
        "frames_allocated": len(buffer.frames),
        "hdc_bytes_per_transition": hdc_bytes,
        "raw_obs_pair_bytes": raw_bytes,
        "sb3_replay_buffer_bytes_per_transition": sb3_bytes,
        "target_bytes": 4096,
        "target_met": hdc_bytes <= 4096,
    }
    shape = f"D={DIM}, L={HISTORY}, {N_BEAMS} beams"
    print(f"PrioritizedHDCReplayBuffer, {shape}, {args.transitions} transitions ({episodes} episodes)")
    print(f"  bytes per transition: {hdc_bytes:,.0f}  (target <= 4,096: {target_verdict([hdc_bytes], 4096, at_most=True)})")
    print(
        f"  SB3 ReplayBuffer (raw float32 stacks): {sb3_bytes:,.0f} bytes per transition ({sb3_bytes / hdc_bytes:.1f}x more)"
    )
    print(f"  written to {save_result('memory', result)}")


if __name__ == "__main__":
    main()
