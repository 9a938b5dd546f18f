"""
Cost of prioritized replay: sample + priority update of a batch of 64 from a 100k buffer
(PrioritizedHDCReplayBuffer), beside SB3's uniform ReplayBuffer.sample on the raw 7x720 stacks
(target: within 2x) and beside the uniform HDCReplayBuffer (same encodings, no priorities).

    python -m benchmarks.per_cost [--size 100000] [--batch-size 64]

The HDC buffers are filled through ``add`` (8 envs at once, to fill faster) from the robot's
obstacle-avoidance env at D=10000, L=7; each sample rebuilds E_t and E_(t+1) from the packed frames.
"""

import argparse

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from tqdm import tqdm

from benchmarks.common import DIM, lidar_env, save_result, time_per_call
from sb3_hdc import HDCReplayBuffer, PrioritizedHDCReplayBuffer, make_encoder
from sb3_hdc.evaluation import target_verdict

N_ENVS = 8


def fill(buffer: HDCReplayBuffer, size: int) -> None:
    envs = [lidar_env() for _ in range(N_ENVS)]
    obs = np.stack([env.reset(seed=i)[0] for i, env in enumerate(envs)])
    rng = np.random.default_rng(0)
    for _ in tqdm(range(size // N_ENVS), desc=f"filling {type(buffer).__name__}", mininterval=2):
        actions = rng.integers(0, 9, N_ENVS)
        steps = [env.step(a) for env, a in zip(envs, actions)]
        next_obs = np.stack([s[0] for s in steps])
        dones = np.array([s[2] or s[3] for s in steps], dtype=np.float32)
        buffer.add(obs, next_obs, actions[:, None], np.array([s[1] for s in steps]), dones, [{}] * N_ENVS)
        obs = next_obs.copy()
        for i, done in enumerate(dones):
            if done:
                obs[i] = envs[i].reset()[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=100_000)
    parser.add_argument("--batch-size", type=int, default=64)
    args = parser.parse_args()
    th.manual_seed(0)
    np.random.seed(0)
    env = lidar_env()
    encoder = make_encoder(env.observation_space, dim=DIM)

    sb3 = ReplayBuffer(args.size, env.observation_space, env.action_space, device="cpu")
    sb3.full = True  # sampling cost does not depend on the contents
    sb3_sample = time_per_call(lambda: sb3.sample(args.batch_size), repeats=100)

    uniform = HDCReplayBuffer(args.size, env.observation_space, env.action_space, device="cpu", n_envs=N_ENVS)
    uniform.attach(encoder)
    fill(uniform, args.size)
    hdc_uniform = time_per_call(lambda: uniform.sample(args.batch_size), repeats=100)

    prioritized = PrioritizedHDCReplayBuffer(args.size, env.observation_space, env.action_space, device="cpu", n_envs=N_ENVS)
    prioritized.attach(encoder)  # no surprise function: new transitions get the max priority
    fill(prioritized, args.size)
    rng = np.random.default_rng(1)
    prioritized.update_priorities(np.arange(args.size), rng.exponential(1.0, args.size))

    def sample_and_update() -> None:
        batch = prioritized.sample(args.batch_size)
        prioritized.update_priorities(batch.indices, rng.exponential(1.0, args.batch_size))

    def per_bookkeeping() -> None:  # the prioritization alone: tree sampling, weights, priority update
        flat, _ = prioritized.draw(args.batch_size)
        prioritized.update_priorities(flat, rng.exponential(1.0, args.batch_size))

    per_total = time_per_call(sample_and_update, repeats=100)
    per_only = time_per_call(per_bookkeeping, repeats=200)
    result = {
        "size": args.size,
        "batch_size": args.batch_size,
        "threads": th.get_num_threads(),
        "sb3_uniform_sample_us": sb3_sample * 1e6,
        "hdc_uniform_sample_us": hdc_uniform * 1e6,
        "per_sample_and_update_us": per_total * 1e6,
        "per_bookkeeping_us": per_only * 1e6,
        "ratio_per_vs_sb3_uniform": per_total / sb3_sample,
        "ratio_per_vs_hdc_uniform": per_total / hdc_uniform,
        "target_ratio": 2.0,
    }
    print(f"batch {args.batch_size} from a {args.size:,} buffer, D={DIM}, {th.get_num_threads()} threads")
    print(f"  SB3 ReplayBuffer.sample (raw 7x720 stacks):        {sb3_sample * 1e6:8.0f} us")
    print(f"  HDCReplayBuffer.sample (uniform, rebuilds E):      {hdc_uniform * 1e6:8.0f} us")
    print(f"  PrioritizedHDCReplayBuffer sample + update:        {per_total * 1e6:8.0f} us")
    print(f"    of which sum-tree sampling, weights and update:  {per_only * 1e6:8.0f} us")
    verdict = target_verdict([per_total], 2 * sb3_sample, at_most=True)
    print(
        f"  PER / SB3 uniform = {per_total / sb3_sample:.2f}x (target <= 2x: {verdict}); "
        f"PER / HDC uniform = {per_total / hdc_uniform:.2f}x"
    )
    print(f"  written to {save_result('per_cost', result)}")


if __name__ == "__main__":
    main()
