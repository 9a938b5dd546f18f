"""
Is HDCQ's gap to DQN on Acrobot-v1 in its hypervectors or in its learning?

    python -m benchmarks.acrobot_readout                  # DQN 100k steps, seed 1 (about 20 min on one core)
    python -m benchmarks.acrobot_readout --dqn-steps 2000 --episodes 4 --eval-episodes 2   # a quick look

HDCQ's Q-function is linear in its hypervectors, ``Q(s, a) = <A_a, E(s)>``, and on Acrobot it plateaus
near -100 where DQN's MLP reaches -75 (RESULTS.md, Classic control). This script asks whether *any*
``A`` over HDCQ's own encoder could act as well as DQN:

1. train DQN with its ``zoo_configs/dqn.yml`` entry (a tuning seed, not the report's);
2. drive it with ``--label-eps`` random actions for ``--episodes`` episodes and label every visited state
   with DQN's Q-values (the random actions widen the states beyond DQN's own path);
3. fit ``A`` by ridge regression of those Q-values on ``E(s)`` (:func:`ridge_readout`; the ridge
   strength that best keeps DQN's greedy action on held-out episodes), with HDCQ's entry's encoder
   (``configs.make_model("HDCQ", ...)``: its dimension, bandwidth and input scaling);
4. score DQN and the read-out, as an HDCQ model with those action hypervectors, on the same
   deterministic episodes (``experiment.episode_scores``), and the read-out's share of DQN's greedy
   actions on held-out states.

A read-out near DQN's score says the hypervectors can hold a DQN-grade policy and the gap is in
HDCQ's learning (its TD targets and closed-form steps); a read-out near HDCQ's -100 says the encoder
is what holds it back.
"""

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th

from benchmarks.seeds import check_tuning_seeds
from sb3_hdc import evaluation
from sb3_hdc.configs import make_model
from sb3_hdc.experiment import EVAL_SEED_OFFSET, episode_scores

ENV_ID = "Acrobot-v1"
LABEL_SEED_BASE = 50_000  # the labelled episodes: far from the evaluation episodes (seed + EVAL_SEED_OFFSET on)
RIDGES = (1e-4, 1e-3, 1e-2, 1e-1, 1.0)
POLICIES = ("DQN (the teacher)", "read-out of DQN's Q on HDCQ's hypervectors")


def ridge_readout(encodings: th.Tensor, q_values: th.Tensor, ridge: float) -> th.Tensor:
    """
    The action hypervectors ``A`` minimising ``||E A^T - Q||^2 + ridge * ||A||^2``, in the dual form
    (``A^T = E^T (E E^T + ridge I)^-1 Q``: ``N`` samples, usually fewer than ``D`` dimensions), in float64.

    :param encodings: ``(N, D)`` hypervectors ``E(s)``
    :param q_values: ``(N, n_actions)`` targets
    :param ridge: regularisation strength (> 0)
    :return: ``(n_actions, D)`` float32
    """
    if ridge <= 0:
        raise ValueError(f"ridge must be > 0, got {ridge}")
    e, q = encodings.double(), q_values.double()
    gram = e @ e.T + ridge * th.eye(len(e), dtype=th.float64)
    return (e.T @ th.linalg.solve(gram, q)).T.float()


def labelled_states(dqn: Any, n_episodes: int, eps: float, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per episode, the states DQN visits acting epsilon-greedily, and its Q-values there: ``(obs, q)``."""
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(seed)
    episodes = []
    for episode in range(n_episodes):
        observation, _ = env.reset(seed=LABEL_SEED_BASE + 1000 * seed + episode)
        states, done = [], False
        while not done:
            states.append(observation)
            greedy, _ = dqn.predict(observation, deterministic=True)
            action = int(rng.integers(env.action_space.n)) if rng.random() < eps else int(greedy)
            observation, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        obs = np.asarray(states, dtype=np.float32)
        with th.no_grad():
            q = dqn.q_net(th.as_tensor(obs, device=dqn.device)).cpu().numpy()
        episodes.append((obs, q))
    return episodes


def run(seed: int, dqn_steps: int, n_episodes: int, eval_episodes: int, label_eps: float) -> dict[str, Any]:
    if n_episodes < 2:
        raise SystemExit(f"--episodes must be at least 2 (some are held out to choose the ridge), got {n_episodes}")
    start = time.perf_counter()
    dqn = make_model("DQN", ENV_ID, seed=seed)
    dqn.learn(dqn_steps)
    dqn_seconds = time.perf_counter() - start
    episodes = labelled_states(dqn, n_episodes, label_eps, seed)
    held_out = max(1, n_episodes // 5)
    train, test = episodes[:-held_out], episodes[-held_out:]

    hdcq = make_model("HDCQ", ENV_ID, seed=seed)  # the entry's encoder, drawn from the seed
    encoder = hdcq.policy.encoder

    def encode(part: list[tuple[np.ndarray, np.ndarray]]) -> tuple[th.Tensor, th.Tensor]:
        obs = np.concatenate([o for o, _ in part])
        return encoder(th.as_tensor(obs)), th.as_tensor(np.concatenate([q for _, q in part]))

    train_e, train_q = encode(train)
    test_e, test_q = encode(test)
    dqn_greedy = test_q.argmax(dim=1)
    held_out_q = {ridge: test_e @ ridge_readout(train_e, train_q, ridge).T for ridge in RIDGES}
    agreement = {ridge: float((q.argmax(dim=1) == dqn_greedy).float().mean()) for ridge, q in held_out_q.items()}
    best = max(RIDGES, key=lambda r: agreement[r])
    readout = ridge_readout(*encode(episodes), best)  # refit on every labelled episode
    with th.no_grad():
        hdcq.policy.action_hypervectors.copy_(readout)
        hdcq.policy.target_action_hypervectors.copy_(readout)
    fitted = held_out_q[best]
    r2 = 1.0 - float(((fitted - test_q) ** 2).sum() / ((test_q - test_q.mean(dim=0)) ** 2).sum())

    eval_seed = seed + EVAL_SEED_OFFSET
    return {
        "seed": seed,
        "dqn_steps": dqn_steps,
        "dim": encoder.dim,
        "bandwidth": encoder.bandwidth,
        "samples": len(train_e) + len(test_e),
        "ridge": best,
        "agreement_by_ridge": {str(ridge): share for ridge, share in agreement.items()},  # JSON keys are strings
        "agreement": agreement[best],
        "held_out_r2": r2,
        "dqn_seconds": dqn_seconds,
        "scores": {
            name: episode_scores(policy, ENV_ID, eval_episodes, eval_seed).tolist()
            for name, policy in zip(POLICIES, (dqn, hdcq))
        },
    }


def table(result: dict[str, Any]) -> str:
    lines = [
        f"Acrobot-v1, seed {result['seed']}: DQN {result['dqn_steps']:,} steps; read-out over D = {result['dim']}, "
        f"bandwidth {result['bandwidth']:.3g} (HDCQ's entry), {result['samples']} labelled states, ridge {result['ridge']:g}",
        "",
        "| policy | return [95% CI] | DQN's greedy action on held-out states |",
        "|---|---|---|",
    ]
    for name, scores in result["scores"].items():
        share = "" if name == POLICIES[0] else f"{100 * result['agreement']:.0f}% (Q's R^2 {result['held_out_r2']:.2f})"
        lines.append(f"| {name} | {evaluation.format_interval(scores)} | {share} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument(
        "--seed", type=int, default=1, help="a tuning seed, below 100 (the sealed ones are the final report's)"
    )
    parser.add_argument("--dqn-steps", type=int, default=100_000, help="DQN's training steps (rl-zoo's budget)")
    parser.add_argument("--episodes", type=int, default=40, help="labelled episodes (a fifth held out)")
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--label-eps", type=float, default=0.1, help="share of random actions while labelling")
    args = parser.parse_args(argv)
    try:
        check_tuning_seeds([args.seed])
    except ValueError as error:
        parser.error(str(error))
    th.set_num_threads(1)
    result = run(args.seed, args.dqn_steps, args.episodes, args.eval_episodes, args.label_eps)
    print(table(result))
    return result


if __name__ == "__main__":
    main()
