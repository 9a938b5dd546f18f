"""
Env steps per second on one core for LidarNav2-v0 with 720 beams and history 7, render off
(target >= 2000), as the env is made by default (the LiDAR's compiled cast where numba is installed), beside the
numpy cast and pymunk's per-ray segment queries, all three in one run. Random actions; the time counts the resets
(each one draws a map and plans its checkpoint path), as a user's training loop meets them; steps/s without them is
printed beside. The compiled cast is compiled once per process, before the timing; that one-off time is printed.

    python -m benchmarks.env_speed [--steps 3000] [--env LidarNav2-v0]
"""

import argparse
import time

import gymnasium as gym
import numpy as np
import torch as th

from benchmarks.common import save_result
from sb3_hdc.envs.lidar import Lidar
from sb3_hdc.evaluation import target_verdict

TARGET = 2000


def compile_seconds() -> float:
    """Seconds to compile the LiDAR's cast (once per process; 0 where numba is missing)."""
    lidar = Lidar()
    if not lidar.compiled:
        return 0.0
    start = time.perf_counter()
    lidar.true_ranges((0.0, 0.0), 0.0, np.zeros((1, 2, 2)), np.ones(1), np.ones((1, 3)))
    return time.perf_counter() - start


def steps_per_second(env_id: str, steps: int, caster: str, compiled: bool | None = None) -> tuple[float, float, int]:
    """Steps/s counting resets, steps/s of ``step`` alone, and the number of resets."""
    env = gym.make(env_id, lidar_caster=caster)
    if compiled is not None:
        env.unwrapped.lidar.compiled = compiled
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 9, steps)
    stepping = 0.0
    start = time.perf_counter()
    env.reset(seed=0)
    resets = 1
    for action in actions:
        step_start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(int(action))
        stepping += time.perf_counter() - step_start
        if terminated or truncated:
            env.reset()
            resets += 1
    return steps / (time.perf_counter() - start), steps / stepping, resets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="LidarNav2-v0")
    parser.add_argument("--steps", type=int, default=3000)
    args = parser.parse_args()
    th.set_num_threads(1)
    compiling = compile_seconds()
    default_rate, default_step_rate, resets = steps_per_second(args.env, args.steps, "numpy")
    numpy_rate, numpy_step_rate, _ = steps_per_second(args.env, args.steps, "numpy", compiled=False)
    pymunk_rate, _, _ = steps_per_second(args.env, max(args.steps // 5, 200), "pymunk")
    result = {
        "env": args.env,
        "beams": 720,
        "history": 7,
        "steps": args.steps,
        "resets": resets,
        "compiled_cast": compiling > 0,
        "compile_seconds": compiling,
        "default_steps_per_s": default_rate,
        "default_steps_per_s_without_resets": default_step_rate,
        "numpy_lidar_steps_per_s": numpy_rate,
        "numpy_lidar_steps_per_s_without_resets": numpy_step_rate,
        "pymunk_per_ray_steps_per_s": pymunk_rate,
        "speedup": default_rate / pymunk_rate,
        "target_steps_per_s": TARGET,
    }
    print(f"{args.env}, 720 beams, history 7, render off, one core, random actions, {resets} resets in {args.steps} steps")
    verdict = target_verdict([default_rate], TARGET)
    cast = f"compiled cast, compiled once in {compiling:.1f} s" if compiling else "numba missing: the numpy cast"
    print(f"  default ({cast}):")
    print(f"                             {default_rate:7.0f} steps/s counting resets (target >= {TARGET}: {verdict})")
    print(f"                             {default_step_rate:7.0f} steps/s of step() alone")
    print(f"  numpy cast:                {numpy_rate:7.0f} steps/s counting resets ({numpy_step_rate:.0f} without)")
    print(f"  pymunk per-ray queries:    {pymunk_rate:7.0f} steps/s counting resets ({default_rate / pymunk_rate:.1f}x fewer)")
    print(f"  written to {save_result('env_speed', result)}")


if __name__ == "__main__":
    main()
