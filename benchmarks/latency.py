"""
Decision latency for one new 720-beam scan, one thread, on ``LidarEnv`` (F = 720, L = 7): encode the new scan,
update the temporal window, argmax over the action hypervectors. HDC's side is what a user gets by default,
``HDCQ("LidarEnv").policy.streaming_actor()`` (on the CPU: the numpy runtime, its circular decision compiled
where numba is installed, :mod:`sb3_hdc.deploy.kernels`), with the numpy path (``kernel="numpy"``) and the torch
:class:`~sb3_hdc.hdcq.policies.StreamingActor` beside it; the DNN's side is SB3 DQN's 3x512 ``q_net`` forward +
argmax on the (7, 720) stack at batch 1 in torch, and the same MLP written in numpy (the paper reports 14.2x).
Rounds of every contender alternate, and each takes its best round, so a machine's drift affects all sides alike;
wall-clock and process CPU time are both measured (CPU time: the stand-in for energy). numpy's BLAS is held to
one thread, as torch is.

    python -m benchmarks.latency [--repeats 500]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads its BLAS
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3 import DQN  # noqa: E402

from benchmarks.common import lidar_env, save_result  # noqa: E402
from sb3_hdc import HDCQ  # noqa: E402
from sb3_hdc.deploy import NumpyStreamingActor  # noqa: E402
from sb3_hdc.encoders.registry import numpy_encoder  # noqa: E402
from sb3_hdc.evaluation import target_verdict  # noqa: E402
from sb3_hdc.hdcq.policies import StreamingActor  # noqa: E402


def best_of_alternating_rounds(
    contenders: dict[str, Callable[[], object]], repeats: int, rounds: int = 7
) -> tuple[dict[str, float], dict[str, float]]:
    """Wall-clock and process CPU seconds per call of each contender: rounds of ``repeats`` calls alternate between
    them; each keeps its best round of each."""
    wall, cpu = dict.fromkeys(contenders, float("inf")), dict.fromkeys(contenders, float("inf"))
    for fn in contenders.values():
        for _ in range(5):
            fn()
    for _ in range(rounds):
        for name, fn in contenders.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            for _ in range(repeats):
                fn()
            wall[name] = min(wall[name], (time.perf_counter() - start) / repeats)
            cpu[name] = min(cpu[name], (time.process_time() - start_cpu) / repeats)
    return wall, cpu


def numpy_mlp(q_net: th.nn.Module) -> Callable[[np.ndarray], int]:
    """The same MLP (Linear-ReLU layers, then the output layer) with its weights in numpy; returns the argmax."""
    linear = [m for m in q_net.modules() if isinstance(m, th.nn.Linear)]
    layers = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in linear]

    def decide(observation: np.ndarray) -> int:
        x = observation.reshape(-1)
        for weight, bias in layers[:-1]:
            x = np.maximum(x @ weight + bias, 0.0)
        weight, bias = layers[-1]
        return int(np.argmax(x @ weight + bias))

    return decide


def recorded_scans(env: object, n: int = 64) -> tuple[np.ndarray, list[np.ndarray]]:
    """The first observation of a seeded episode and the newest scans of ``n`` random steps after it."""
    obs, _ = env.reset(seed=0)
    return obs, [env.step(a)[0][0] for a in np.random.default_rng(0).integers(0, 9, n)]


def mlp_decisions(env: object, obs: np.ndarray) -> dict[str, Callable[[], int]]:
    """SB3 DQN's 3x512 ``q_net`` forward + argmax on ``obs`` in torch (batch 1), and the same MLP in numpy."""
    dqn = DQN("MlpPolicy", env, policy_kwargs=dict(net_arch=[512, 512, 512]), seed=0)
    q_net, obs_tensor = dqn.policy.q_net, th.as_tensor(obs)[None]
    mlp_in_numpy = numpy_mlp(q_net)

    def mlp_torch() -> int:
        with th.no_grad():
            return int(q_net(obs_tensor).argmax())

    assert mlp_in_numpy(obs) == mlp_torch()
    return {"mlp_torch": mlp_torch, "mlp_numpy": lambda: mlp_in_numpy(obs)}


def measure(repeats: int = 500) -> dict:
    """One-thread latency of a decision for one new scan, in us: HDC (the default actor, its numpy path, the torch
    actor) and the 3x512 MLP (torch, numpy); wall-clock and CPU time."""
    previous_threads = th.get_num_threads()
    th.set_num_threads(1)
    env = lidar_env()
    obs, scans = recorded_scans(env)
    hdcq = HDCQ("HDCPolicy", env, seed=0)  # the defaults, as HDCQ("LidarEnv") has them
    hdcq.policy.action_hypervectors.normal_()
    actors = {
        "hdc_default": hdcq.policy.streaming_actor(),
        "hdc_numpy_path": NumpyStreamingActor(
            numpy_encoder(hdcq.policy.encoder), hdcq.policy.action_hypervectors.numpy(), hdcq.policy.encoder.history,
            kernel="numpy",
        ),
        "hdc_torch": StreamingActor(hdcq.policy),
    }  # fmt: skip
    streams = {name: iter(scans * 10_000) for name in actors}
    for actor in actors.values():
        actor.reset(obs)

    def decide(name: str) -> Callable[[], int]:
        actor, stream = actors[name], streams[name]
        return lambda: actor.act(next(stream))

    wall, cpu = best_of_alternating_rounds(
        {**{name: decide(name) for name in actors}, **mlp_decisions(env, obs)}, repeats=max(repeats // 5, 1)
    )
    us, cpu_us = ({name: value * 1e6 for name, value in d.items()} for d in (wall, cpu))
    th.set_num_threads(previous_threads)
    encoder = hdcq.policy.encoder
    return {
        "threads": 1,
        "dim": encoder.dim,
        "history": encoder.history,
        "pivot_structure": getattr(encoder, "pivot_structure", None),
        "compiled": bool(getattr(actors["hdc_default"], "_compiled", False)),
        "us": us,
        "cpu_us": cpu_us,
        "ratio": us["mlp_torch"] / us["hdc_default"],
        "ratio_cpu": cpu_us["mlp_torch"] / cpu_us["hdc_default"],
        "ratio_numpy_mlp": us["mlp_numpy"] / us["hdc_default"],
        "ratio_numpy_path": us["mlp_torch"] / us["hdc_numpy_path"],
        "ratio_torch_hdc": us["mlp_torch"] / us["hdc_torch"],
        "paper_ratio": 14.2,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=500)
    args = parser.parse_args()
    r = measure(args.repeats)
    verdict = target_verdict([r["ratio"]], 14.2)
    print(
        f"decision for one new 720-beam scan, 1 thread, D={r['dim']}, L={r['history']}, pivots {r['pivot_structure']}, "
        f"compiled kernel {'on' if r['compiled'] else 'off (numba not installed)'} (best of alternating rounds)"
    )
    print("| decision for one new scan | HDC | 3x512 MLP | ratio | paper |\n|---|---|---|---|---|")
    print("\n".join(rows(r)))
    print(f"MLP (torch) / HDC (default) = {r['ratio']:.1f}x wall, {r['ratio_cpu']:.1f}x CPU (target >= 14.2x: {verdict})")
    print(f"written to {save_result('latency', r)}")


def rows(r: dict) -> list[str]:
    """The table rows of a :func:`measure` result, as this script and RESULTS.md's efficiency section show them."""
    us, cpu = r["us"], r["cpu_us"]
    mlp, mlp_cpu = us["mlp_torch"], cpu["mlp_torch"]
    return [
        f"| default `streaming_actor()` vs SB3's q_net in torch, wall | {us['hdc_default']:.0f} us | {mlp:.0f} us | "
        f"{r['ratio']:.1f}x | 14.2x |",
        f"| the same, process CPU time | {cpu['hdc_default']:.0f} us | {mlp_cpu:.0f} us | {r['ratio_cpu']:.1f}x | "
        "15.3x (energy) |",
        f"| default actor vs the same MLP in numpy | {us['hdc_default']:.0f} us | {us['mlp_numpy']:.0f} us | "
        f"{r['ratio_numpy_mlp']:.1f}x | |",
        f"| the numpy path (`kernel='numpy'`) vs q_net in torch | {us['hdc_numpy_path']:.0f} us | {mlp:.0f} us | "
        f"{r['ratio_numpy_path']:.1f}x | |",
        f"| the torch `StreamingActor` vs q_net in torch | {us['hdc_torch']:.0f} us | {mlp:.0f} us | "
        f"{r['ratio_torch_hdc']:.1f}x | |",
    ]


if __name__ == "__main__":
    main()
