"""
Decision latency for one new 720-beam scan, one thread, default HDCQ on ``LidarEnv`` (D = 10000,
L = 7, F = 720): encode the new scan, update the temporal window, argmax over the action
hypervectors. HDC's side is the robot's numpy runtime (:class:`sb3_hdc.deploy.NumpyStreamingActor`)
and, beside it, the torch streaming actor; the DNN's side is SB3 DQN's 3x512 ``q_net`` forward +
argmax on the (7, 720) stack at batch 1 in torch, and the same MLP written in numpy (the paper
reports 14.2x). The numpy runtime with the encoder option ``pivot_structure="permuted"`` is timed
beside the default. Rounds of every contender alternate, and each takes its best round, so a machine's
drift affects all sides alike. numpy's BLAS is held to one thread, as torch is.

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

from benchmarks.common import DIM, HISTORY, lidar_env, save_result  # noqa: E402
from sb3_hdc import HDCQ  # noqa: E402
from sb3_hdc.deploy import NumpyStreamingActor  # noqa: E402


def best_of_alternating_rounds(contenders: dict[str, Callable[[], object]], repeats: int, rounds: int = 7) -> dict[str, float]:
    """Seconds per call of each contender: rounds of ``repeats`` calls alternate between them; each keeps its best."""
    best = dict.fromkeys(contenders, float("inf"))
    for fn in contenders.values():
        for _ in range(5):
            fn()
    for _ in range(rounds):
        for name, fn in contenders.items():
            start = time.perf_counter()
            for _ in range(repeats):
                fn()
            best[name] = min(best[name], (time.perf_counter() - start) / repeats)
    return best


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
    """One-thread latency of a decision for one new scan, in us: HDC (numpy runtime, torch actor), 3x512 MLP (torch, numpy)."""
    previous_threads = th.get_num_threads()
    th.set_num_threads(1)
    env = lidar_env()
    obs, scans = recorded_scans(env)

    hdcq = HDCQ("HDCPolicy", env, policy_kwargs=dict(dim=DIM), seed=0)
    hdcq.policy.action_hypervectors.normal_()
    torch_actor, numpy_actor = hdcq.policy.streaming_actor(), NumpyStreamingActor.from_policy(hdcq.policy)
    torch_actor.reset(obs)
    numpy_actor.reset(obs)
    # the same decision with the encoder option pivot_structure="permuted" (not the default)
    permuted_kwargs = dict(dim=DIM, encoder_kwargs=dict(pivot_structure="permuted"))
    permuted = HDCQ("HDCPolicy", env, policy_kwargs=permuted_kwargs, seed=0)
    permuted.policy.action_hypervectors.normal_()
    permuted_actor = NumpyStreamingActor.from_policy(permuted.policy)
    permuted_actor.reset(obs)
    torch_scans, numpy_scans, permuted_scans = (iter(scans * 10_000) for _ in range(3))

    seconds = best_of_alternating_rounds(
        {
            "hdc_numpy": lambda: numpy_actor.act(next(numpy_scans)),
            "hdc_torch": lambda: torch_actor.act(next(torch_scans)),
            "hdc_numpy_permuted": lambda: permuted_actor.act(next(permuted_scans)),
            **mlp_decisions(env, obs),
        },
        repeats=max(repeats // 5, 1),
    )
    us = {name: value * 1e6 for name, value in seconds.items()}
    th.set_num_threads(previous_threads)
    return {
        "threads": 1,
        "dim": DIM,
        "history": HISTORY,
        "hdc_streaming_us": us["hdc_numpy"],
        "hdc_torch_streaming_us": us["hdc_torch"],
        "hdc_permuted_pivots_us": us["hdc_numpy_permuted"],
        "mlp_3x512_forward_us": us["mlp_torch"],
        "mlp_3x512_numpy_us": us["mlp_numpy"],
        "ratio": us["mlp_torch"] / us["hdc_numpy"],
        "ratio_numpy_mlp": us["mlp_numpy"] / us["hdc_numpy"],
        "ratio_torch_hdc": us["mlp_torch"] / us["hdc_torch"],
        "ratio_permuted_pivots": us["mlp_torch"] / us["hdc_numpy_permuted"],
        "paper_ratio": 14.2,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=500)
    args = parser.parse_args()
    r = measure(args.repeats)
    verdict = "met" if r["ratio"] >= 14.2 else "MISSED"
    print(f"decision for one new 720-beam scan, 1 thread, D={r['dim']}, L={r['history']} (best of alternating rounds)")
    print(f"  HDC, numpy runtime (encode 1 scan + window + argmax): {r['hdc_streaming_us']:7.0f} us")
    print(f"  HDC, torch streaming actor:                          {r['hdc_torch_streaming_us']:7.0f} us")
    print(f"  HDC, numpy runtime, pivot_structure='permuted':      {r['hdc_permuted_pivots_us']:7.0f} us")
    print(f"  3x512 MLP forward + argmax on the 7x720 stack, torch: {r['mlp_3x512_forward_us']:7.0f} us")
    print(f"  the same MLP in numpy:                               {r['mlp_3x512_numpy_us']:7.0f} us")
    print(f"  MLP (torch) / HDC (numpy) = {r['ratio']:.1f}x (target >= 14.2x: {verdict})")
    print(f"  MLP (numpy) / HDC (numpy) = {r['ratio_numpy_mlp']:.1f}x")
    print(f"  MLP (torch) / HDC (torch) = {r['ratio_torch_hdc']:.1f}x")
    print(f"  MLP (torch) / HDC (numpy, permuted pivots) = {r['ratio_permuted_pivots']:.1f}x")
    print(f"  written to {save_result('latency', r)}")


if __name__ == "__main__":
    main()
