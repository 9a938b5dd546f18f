"""Shared pieces of the benchmark scripts: timing, the LiDAR-shaped env, result files."""

import json
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import gymnasium as gym

from sb3_hdc.encoders.base import DEFAULT_DIM

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"

N_BEAMS, HISTORY = 720, 7
DIM = DEFAULT_DIM  # the benchmarks measure the library's default D


def lidar_env() -> gym.Env:
    """The robot's obstacle-avoidance task with the paper's F = 720 beams and L = 7 scans."""
    return gym.make("LidarEnv", n_beams=N_BEAMS, history=HISTORY)


def map_jobs(function: Callable[[Any], Any], jobs: list, workers: int) -> list:
    """``[function(job) for job in jobs]``, in ``workers`` spawned processes where ``workers > 1`` (results in order)."""
    if workers <= 1:
        return [function(job) for job in jobs]
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        return list(pool.map(function, jobs))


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
