"""
Decision latency for one new 720-beam scan, single thread: HDCQ's streaming actor (encode the new
scan, update the L=7 temporal window, argmax over the action hypervectors) against a forward pass
of the paper's 3x512 MLP on the same 7x720 input (the paper reports 14.2x). One run, one ratio.

    python benchmarks/latency.py
"""

import argparse

import numpy as np
import torch as th
from common import DIM, lidar_env, save_result, time_per_call
from stable_baselines3 import DQN

from sb3_hdc import HDCQ


def measure(repeats: int = 500) -> dict:
    """Single-thread decision latency for one new scan: HDC streaming actor and 3x512 MLP forward, in us."""
    th.set_num_threads(1)
    env = lidar_env()
    obs, _ = env.reset(seed=0)
    scans = [env.step(a)[0][0] for a in np.random.default_rng(0).integers(0, 9, 64)]

    hdcq = HDCQ("HDCPolicy", env, policy_kwargs=dict(dim=DIM), seed=0)
    hdcq.policy.action_hypervectors.normal_()
    actor = hdcq.policy.streaming_actor()
    actor.reset(obs)
    scan_iter = iter(scans * (repeats // len(scans) + 20))
    hdc_latency = time_per_call(lambda: actor.act(next(scan_iter)), repeats=repeats // 5, rounds=5)

    dqn = DQN("MlpPolicy", env, policy_kwargs=dict(net_arch=[512, 512, 512]), seed=0)
    obs_tensor = th.as_tensor(obs)[None]
    q_net = dqn.policy.q_net

    def mlp_decision() -> int:
        with th.no_grad():
            return int(q_net(obs_tensor).argmax())

    mlp_latency = time_per_call(mlp_decision, repeats=repeats // 5, rounds=5)
    hdc_predict = time_per_call(lambda: hdcq.predict(obs, deterministic=True), repeats=repeats // 5, rounds=5)
    dqn_predict = time_per_call(lambda: dqn.predict(obs, deterministic=True), repeats=repeats // 5, rounds=5)
    return {
        "threads": 1,
        "hdc_streaming_us": hdc_latency * 1e6,
        "mlp_3x512_forward_us": mlp_latency * 1e6,
        "ratio": mlp_latency / hdc_latency,
        "hdcq_predict_full_stack_us": hdc_predict * 1e6,
        "dqn_predict_us": dqn_predict * 1e6,
        "paper_ratio": 14.2,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=500)
    args = parser.parse_args()
    result = measure(args.repeats)
    hdc_latency, mlp_latency = result["hdc_streaming_us"] / 1e6, result["mlp_3x512_forward_us"] / 1e6
    hdc_predict, dqn_predict = result["hdcq_predict_full_stack_us"] / 1e6, result["dqn_predict_us"] / 1e6
    print(f"decision for one new 720-beam scan, 1 thread, D={DIM}, L=7")
    print(f"  HDC streaming actor (encode 1 scan + window + argmax): {hdc_latency * 1e6:7.0f} us")
    print(f"  3x512 MLP forward + argmax on the 7x720 stack:         {mlp_latency * 1e6:7.0f} us")
    print(f"  ratio MLP / HDC = {mlp_latency / hdc_latency:.1f}x (paper: 14.2x)")
    print(f"  for reference, SB3 predict() on the full stack: HDCQ {hdc_predict * 1e6:.0f} us, DQN {dqn_predict * 1e6:.0f} us")
    print(f"  written to {save_result('latency', result)}")


if __name__ == "__main__":
    main()
