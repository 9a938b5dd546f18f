"""
Hashes of seeded HDCQ runs and of each encoder's output on a fixed input, to check that a refactor changes no
behaviour: run it on the commit before and the commit after, and compare the two outputs (they must be equal).

    python -m benchmarks.behaviour_hashes [--out hashes.json]

Runs: HDCQ (D = 512, 300 steps, seed 0) on CartPole-v1, on LidarAvoid-v0 with the circular encoder (dense and
permuted pivots), the nearest-return, corridor and nearest-and-circular encoders, and on GridNav-v0; the
encodings of 4 random scan stacks (seed 0) by every scan encoder and by RFF. Seeds below 100 only (100 on are sealed
for the report). The sb3-hdc renovation (issue 35) left all 14 unchanged.
"""

import argparse
import hashlib
import json
import warnings

import gymnasium as gym
import numpy as np
import torch as th

from sb3_hdc import HDCQ, make_encoder
from sb3_hdc.tensors import to_numpy

RUNS = {
    "cartpole": ("CartPole-v1", {}),
    "avoid_dense": ("LidarAvoid-v0", {}),
    "avoid_perm": ("LidarAvoid-v0", {"encoder_kwargs": {"pivot_structure": "permuted"}}),
    "avoid_nearest": ("LidarAvoid-v0", {"encoder": "nearest"}),
    "avoid_corr": ("LidarAvoid-v0", {"encoder": "corridors"}),
    "avoid_nc": ("LidarAvoid-v0", {"encoder": "nearest+circular"}),
    "grid": ("GridNav-v0", {}),
}


def digest(array: object) -> str:
    return hashlib.sha256(np.ascontiguousarray(to_numpy(array)).tobytes()).hexdigest()[:16]


def measure() -> dict[str, str]:
    th.set_num_threads(1)
    warnings.filterwarnings("ignore")
    hashes = {}
    for name, (env_id, kwargs) in RUNS.items():
        model = HDCQ(
            "HDCPolicy",
            env_id,
            seed=0,
            learning_starts=50,
            buffer_size=1000,
            batch_size=32,
            policy_kwargs=dict(dim=512, **kwargs),
        )
        model.learn(300)
        hashes[name] = digest(model.policy.action_hypervectors)
    space = gym.spaces.Box(0, 12, (3, 720), np.float32)
    scans = th.as_tensor(np.random.default_rng(0).uniform(0, 12, (4, 3, 720)).astype(np.float32))
    for kind, kwargs in [("circular", {}), ("nearest", {}), ("corridors", {}), ("nearest+circular", {}), ("level", {})]:
        th.manual_seed(0)
        hashes[f"enc_{kind}"] = digest(make_encoder(space, kind, dim=1024, **kwargs)(scans))
    th.manual_seed(0)
    hashes["enc_circular_perm"] = digest(make_encoder(space, "circular", dim=1024, pivot_structure="permuted")(scans))
    th.manual_seed(0)
    flat = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, (4, 5)).astype(np.float32))
    hashes["enc_rff"] = digest(make_encoder(gym.spaces.Box(-1, 1, (5,)), "rff", dim=1024)(flat))
    return hashes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", help="also write the hashes to this JSON file")
    args = parser.parse_args()
    hashes = measure()
    for name, value in hashes.items():
        print(f"{name:20s} {value}")
    if args.out:
        with open(args.out, "w") as file:
            json.dump(hashes, file, indent=1)


if __name__ == "__main__":
    main()
