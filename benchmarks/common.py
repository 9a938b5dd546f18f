"""Shared pieces of the benchmark scripts: timing, the LiDAR-shaped env, result files."""

import json
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym

import envs  # noqa: F401  (registers the robot world)

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"

N_BEAMS, HISTORY, DIM = 720, 7, 10_000


def lidar_env() -> gym.Env:
    """The robot's obstacle-avoidance task with the paper's F = 720 beams and L = 7 scans."""
    return gym.make("LidarEnv", n_beams=N_BEAMS, history=HISTORY)


def time_per_call(fn: Callable[[], object], repeats: int, warmup: int = 5, rounds: int = 5) -> float:
    """Best of ``rounds`` mean times of ``repeats`` calls, in seconds (the least disturbed round)."""
    for _ in range(warmup):
        fn()
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - start) / repeats)
    return best


def save_result(name: str, result: dict) -> Path:
    """Write a benchmark's figures to benchmarks/results/NAME.json."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(result, indent=2))
    return path
