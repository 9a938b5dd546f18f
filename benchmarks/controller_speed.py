"""
The robot's controller file, loaded: decision latency per scan against the 3x512 MLP in torch and in
numpy (one thread, alternating rounds, best round each), the file's size, its load time, the
memory a loaded controller holds (``tracemalloc``, which numpy reports its allocations to) and the
resident memory of the robot's process: a fresh interpreter with numpy alone that imports
``sb3_hdc.deploy``, loads the file and decides once (Linux ``VmRSS``, against numpy imported alone).
The default file (HDCQ's defaults on ``LidarEnv``, L = 7, F = 720; its decision compiled where numba is installed),
and beside it both pivot structures at the default D and the nearest-return encoder (``encoder="nearest"``, L = 7);
wall-clock and process CPU time.

    python -m benchmarks.controller_speed [--repeats 500]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads its BLAS
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import torch as th  # noqa: E402

from benchmarks.common import lidar_env, save_result  # noqa: E402
from benchmarks.latency import best_of_alternating_rounds, mlp_decisions, recorded_scans  # noqa: E402
from sb3_hdc import HDCQ  # noqa: E402
from sb3_hdc.deploy import HDCController, export  # noqa: E402

ROBOT_PROCESS = """
import json, sys
import numpy as np
def rss():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS"))
numpy_alone = rss()
from sb3_hdc.deploy import HDCController
controller = HDCController.load(sys.argv[1])
controller.reset()
controller.act(np.ones(controller.n_features))
loaded = sys.modules.get("torch") is None and sys.modules.get("gymnasium") is None
print(json.dumps({"numpy_alone": numpy_alone, "with_controller": rss(), "numpy_only": loaded}))
"""


#: the controllers measured: name -> HDCQ's policy_kwargs beside ``dim``
CONTROLLERS = {
    "default": {},
    "dense": dict(encoder_kwargs=dict(pivot_structure="dense")),
    "permuted": dict(encoder_kwargs=dict(pivot_structure="permuted")),
    "nearest": dict(encoder="nearest"),
}
CONTROLLER_NAMES = {
    "default": "the default",
    "dense": "dense pivots",
    "permuted": "permuted pivots",
    "nearest": "nearest return",
}


def robot_process_rss(path: Path) -> dict:
    """Resident memory of a numpy-only process that loads the controller and decides once (Linux)."""
    if not Path("/proc/self/status").exists():
        return {}
    out = subprocess.run([sys.executable, "-c", ROBOT_PROCESS, str(path)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def measure(repeats: int = 500) -> dict:
    previous = th.get_num_threads()
    th.set_num_threads(1)
    env = lidar_env()
    obs, scans = recorded_scans(env)
    result: dict = {"threads": 1}
    contenders = {}
    with tempfile.TemporaryDirectory() as folder:
        for structure, policy_kwargs in CONTROLLERS.items():
            model = HDCQ("HDCPolicy", env, policy_kwargs=policy_kwargs, seed=0)
            result.setdefault("dim", model.policy.encoder.dim)
            model.policy.action_hypervectors.normal_()
            path = export(model, Path(folder) / f"{structure}.hdc")
            loads = []
            for _ in range(5):
                start = time.perf_counter()
                controller = HDCController.load(path)
                loads.append(time.perf_counter() - start)
            tracemalloc.start()  # numpy reports its allocations to tracemalloc
            held_controller = HDCController.load(path)
            held_controller.reset()
            held_controller.act(obs[0])
            held = tracemalloc.get_traced_memory()[0]
            tracemalloc.stop()
            del held_controller
            result[structure] = {
                "file_bytes": path.stat().st_size,
                "load_s": min(loads),
                "array_bytes": held,
                "process": robot_process_rss(path),
            }
            controller.reset()
            controller.act(obs[0])
            stream = iter(scans * 10_000)
            contenders[f"controller_{structure}"] = lambda c=controller, s=stream: c.act(next(s))
    contenders.update(mlp_decisions(env, obs))
    seconds, cpu = best_of_alternating_rounds(contenders, repeats=max(repeats // 5, 1))
    th.set_num_threads(previous)
    result["us"] = {name: value * 1e6 for name, value in seconds.items()}
    result["cpu_us"] = {name: value * 1e6 for name, value in cpu.items()}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=500)
    args = parser.parse_args()
    r = measure(args.repeats)
    us = r["us"]
    print(f"loaded controller, one decision per new scan, 1 thread, D={r['dim']}, L=7, F=720")
    for structure in CONTROLLERS:
        s = r[structure]
        print(
            f"  {CONTROLLER_NAMES[structure]:15}: {us[f'controller_{structure}']:6.0f} us per decision "
            f"({us['mlp_torch'] / us[f'controller_{structure}']:.1f}x faster than the torch MLP, "
            f"{r['cpu_us']['mlp_torch'] / r['cpu_us'][f'controller_{structure}']:.1f}x in CPU time, "
            f"{us['mlp_numpy'] / us[f'controller_{structure}']:.1f}x than the numpy MLP); "
            f"file {s['file_bytes'] / 1e6:.2f} MB, load {s['load_s'] * 1e3:.1f} ms, "
            f"arrays held {s['array_bytes'] / 1e6:.2f} MB"
        )
        if s["process"]:
            p = s["process"]
            print(
                f"           robot process (numpy only: {p['numpy_only']}): resident {p['with_controller'] / 1e6:.1f} MB, "
                f"of which numpy alone {p['numpy_alone'] / 1e6:.1f} MB"
            )
    print(f"  3x512 MLP: torch {us['mlp_torch']:.0f} us, numpy {us['mlp_numpy']:.0f} us")
    print(f"  written to {save_result('controller', r)}")


if __name__ == "__main__":
    main()
