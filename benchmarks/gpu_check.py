"""
The CUDA path end to end, in under a minute: HDCQ with prioritized replay, save/load, predict, imitation, export.

    python -m benchmarks.gpu_check [--device cuda] [--dim 10000] [--steps 400]

It trains HDCQ with ``device="cuda"`` on ``LidarAvoid-v0`` with the :class:`~sb3_hdc.PrioritizedHDCReplayBuffer`
(every priority update then reads a surprise that lies on the GPU), saves and loads the model and its replay buffer
(the hypervectors must come back equal), checks that ``predict`` on the GPU equals ``predict`` of the same model
moved to the CPU, fits :class:`~sb3_hdc.HDCImitation` on a few recorded demonstrations on the GPU, and exports
both models with :func:`sb3_hdc.deploy.export`, so that :class:`~sb3_hdc.deploy.HDCController` (numpy) must act as
``predict`` does for some steps. It prints one line per check, PASS or FAIL, and exits with status 1 if any
failed. Without CUDA it says the checks are skipped and exits 0 (``--device cpu`` runs them on the CPU instead,
to try the script where there is no GPU). It writes only to a temporary folder, and no results file.

Where two devices are compared (GPU and CPU, torch and the numpy controller), float32 sums round differently:
a component of a frame hypervector whose ``cos`` is within rounding of 0 may take the other sign, which moves the
scores by a small fraction of their size. So the scores must agree within ``1e-3 * max(1, max |score|)``, at most
1e-3 of the encodings' components may differ, and an action may differ only where the two best scores are that
close (a near tie, counted in the line).
"""

import argparse
import copy
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th

from sb3_hdc.tensors import to_numpy

ENV_ID = "LidarAvoid-v0"
SEED = 0  # this script takes SEED, SEED + 1 and SEED + 2: all below benchmarks.seeds.FIRST_SEED, the report's
LEARNING_STARTS = 100
RELATIVE_TOLERANCE = 1e-3  # of max(1, max |score|): see the module docstring


class Failed(AssertionError):
    """A check's condition that does not hold."""


def require(condition: bool, message: str) -> None:
    if not condition:
        raise Failed(message)


def scores_of(policy: Any, observations: np.ndarray) -> np.ndarray:
    """The policy's scores ``<A_a, E>`` of a batch of observations, on the policy's device, as a CPU array."""
    with th.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(observations)
        return to_numpy(policy.q_values(policy.encode(obs_tensor)))


def compare_actions(reference: np.ndarray, other: np.ndarray, scores: np.ndarray, what: str) -> int:
    """
    Refuse actions that differ other than in near ties of ``scores`` (the reference's); returns the near ties.
    """
    differ = np.flatnonzero(np.asarray(reference) != np.asarray(other))
    ties = 0
    for i in differ:
        tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.abs(scores[i]).max()))
        gap = float(scores[i].max() - scores[i][int(other[i])])
        require(gap <= tolerance, f"{what}: action {int(other[i])} != {int(reference[i])} at {i}, score gap {gap:.3g}")
        ties += 1
    return ties


def require_close_scores(reference: np.ndarray, other: np.ndarray, what: str) -> None:
    tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.abs(reference).max()))
    difference = float(np.abs(reference - other).max())
    require(difference <= tolerance, f"{what}: scores differ by {difference:.3g} (tolerance {tolerance:.3g})")


def rollout_observations(n: int, seed: int) -> np.ndarray:
    """``n`` observations of ``ENV_ID`` under random actions (seeded), as a batch."""
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    observations = []
    for _ in range(n):
        observations.append(obs)
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.stack(observations)


def same_state(a: th.nn.Module, b: th.nn.Module) -> list[str]:
    """The state-dict entries of ``a`` and ``b`` that are not equal (compared on the CPU)."""
    sa, sb = a.state_dict(), b.state_dict()
    if sa.keys() != sb.keys():
        return sorted(set(sa) ^ set(sb))
    return [name for name in sa if not th.equal(sa[name].cpu(), sb[name].cpu())]


class Checks:
    """Runs named checks, prints one line for each, and remembers the failures."""

    def __init__(self) -> None:
        self.failed: list[str] = []
        self.state: dict[str, Any] = {}

    def run(self, name: str, check: Callable[[], str], needs: tuple[str, ...] = ()) -> None:
        start = time.perf_counter()
        missing = [key for key in needs if key not in self.state]
        try:
            if missing:
                raise Failed(f"not run: it needs {', '.join(missing)}, which an earlier check did not make")
            detail, ok = check(), True
        except Failed as error:
            detail, ok = str(error), False
        except Exception as error:  # a crash is a failure of the check, reported with where it happened
            where = traceback.extract_tb(error.__traceback__)[-1]
            detail, ok = f"{type(error).__name__}: {error} ({Path(where.filename).name}:{where.lineno})", False
        seconds = time.perf_counter() - start
        print(f"{'PASS' if ok else 'FAIL'}  {name} ({seconds:.1f} s){': ' + detail if detail else ''}", flush=True)
        if not ok:
            self.failed.append(name)


def run_checks(device: th.device, dim: int, steps: int, folder: Path) -> list[str]:
    """All the checks on ``device``; returns the names of those that failed."""
    from sb3_hdc import HDCQ, HDCImitation, PrioritizedHDCReplayBuffer
    from sb3_hdc.deploy import HDCController, export
    from sb3_hdc.envs import demonstrations

    checks = Checks()
    state = checks.state
    observations = rollout_observations(200, seed=SEED + 1)

    def learn() -> str:
        start = time.perf_counter()
        model = HDCQ(
            "HDCPolicy",
            ENV_ID,
            learning_starts=LEARNING_STARTS,
            buffer_size=5000,
            batch_size=64,
            target_update_interval=100,
            replay_buffer_class=PrioritizedHDCReplayBuffer,
            policy_kwargs=dict(dim=dim),
            seed=SEED,
            device=device,
        )
        model.learn(steps)
        seconds = time.perf_counter() - start
        hypervectors = model.policy.action_hypervectors
        require(model.policy.device.type == device.type, f"the policy is on {model.policy.device}, not {device}")
        require(model.replay_buffer.device.type == device.type, f"the replay buffer samples on {model.replay_buffer.device}")
        require(model._n_updates == steps - LEARNING_STARTS, f"{model._n_updates} updates, not {steps - LEARNING_STARTS}")
        require(bool(th.isfinite(hypervectors).all()) and bool(hypervectors.abs().sum() > 0), "hypervectors not learned")
        tree = model.replay_buffer.tree
        require(np.isfinite(tree.total) and tree.total > 0, f"the priorities sum to {tree.total}")
        batch = model.replay_buffer.sample(8)
        require(batch.encodings.device.type == device.type, f"samples on {batch.encodings.device}")
        state["hdcq"] = model
        return f"{steps} steps, {model._n_updates} updates, {steps / seconds:.0f} steps/s, D={dim}"

    def save_load() -> str:
        model = state["hdcq"]
        model.save(folder / "hdcq.zip")
        model.save_replay_buffer(folder / "replay.pkl")
        loaded = HDCQ.load(folder / "hdcq.zip", env=gym.make(ENV_ID), device=device)
        require(loaded.policy.device.type == device.type, f"loaded onto {loaded.policy.device}")
        differ = same_state(model.policy, loaded.policy)
        require(not differ, f"not equal after loading: {differ}")
        require(loaded.num_timesteps == model.num_timesteps, f"num_timesteps {loaded.num_timesteps} != {model.num_timesteps}")
        loaded.load_replay_buffer(folder / "replay.pkl")
        for name in ("frames", "obs_serials", "next_serials", "actions", "rewards"):
            require(np.array_equal(getattr(model.replay_buffer, name), getattr(loaded.replay_buffer, name)), name)
        require(np.array_equal(model.replay_buffer.tree.nodes, loaded.replay_buffer.tree.nodes), "priorities differ")
        updates = loaded._n_updates
        loaded.learn(100, reset_num_timesteps=False)  # training goes on, on the device, from the loaded buffer
        require(loaded._n_updates == updates + 100, f"{loaded._n_updates - updates} updates after loading, not 100")
        require(bool(th.isfinite(loaded.policy.action_hypervectors).all()), "non-finite hypervectors after loading")
        cpu = HDCQ.load(folder / "hdcq.zip", device="cpu")
        require(not same_state(model.policy, cpu.policy), "the model loaded onto the CPU differs")
        state["hdcq_cpu_loaded"] = cpu
        return f"{len(model.policy.state_dict())} tensors equal, buffer of {model.replay_buffer.size()} equal"

    def predict_on_cpu() -> str:
        model = state["hdcq"]
        actions, _ = model.predict(observations, deterministic=True)
        scores = scores_of(model.policy, observations)
        moved = copy.deepcopy(model.policy).to("cpu")
        require(moved.device.type == "cpu", "the copy did not move")
        ties = 0
        for what, policy in (("moved to the CPU", moved), ("loaded onto the CPU", state["hdcq_cpu_loaded"].policy)):
            cpu_actions, _ = policy.predict(observations, deterministic=True)
            require_close_scores(scores, scores_of(policy, observations), what)
            ties += compare_actions(actions, cpu_actions, scores, what)
        single = np.array([int(model.predict(obs, deterministic=True)[0]) for obs in observations[:20]])
        ties += compare_actions(actions[:20], single, scores[:20], "single observations against the batch")
        with th.no_grad():
            here = to_numpy(model.policy.encode(model.policy.obs_to_tensor(observations)[0]))
            there = to_numpy(moved.encode(moved.obs_to_tensor(observations)[0]))
        flipped = float(np.mean(here != there))
        require(flipped <= 1e-3, f"{flipped:.2%} of the encodings' components differ between the devices")
        return f"{len(observations)} observations, {ties} near ties, {flipped:.1e} of encoding components differ"

    def imitation() -> str:
        data = demonstrations.record(ENV_ID, n_episodes=4, seed=SEED)
        learner = HDCImitation(ENV_ID, policy_kwargs=dict(dim=dim), seed=SEED, device=device)
        learner.learn(data, epochs=5)
        require(learner.policy.device.type == device.type, f"the imitation policy is on {learner.policy.device}")
        require(bool(th.isfinite(learner.policy.action_hypervectors).all()), "non-finite action hypervectors")
        accuracy = learner.evaluate(data)["accuracy"]
        n_actions = int(learner.action_space.n)
        chance = 1.0 / n_actions
        require(accuracy > chance, f"accuracy {accuracy:.2f} on its own demonstrations, chance is {chance:.2f}")
        actions, _ = learner.predict(observations, deterministic=True)
        moved = copy.deepcopy(learner.policy).to("cpu")
        scores = scores_of(learner.policy, observations)
        require_close_scores(scores, scores_of(moved, observations), "imitation moved to the CPU")
        ties = compare_actions(actions, moved.predict(observations, deterministic=True)[0], scores, "imitation on the CPU")
        learner.save(folder / "imitation.zip")
        loaded = HDCImitation.load(folder / "imitation.zip", device=device)
        differ = same_state(learner.policy, loaded.policy)
        require(not differ, f"imitation model not equal after loading: {differ}")
        state["imitation"] = learner
        return f"{len(data['actions'])} samples, accuracy {accuracy:.2f}, {ties} near ties against the CPU"

    def controller() -> str:
        details = []
        for name in ("hdcq", "imitation"):
            if name not in state:
                raise Failed(f"not run for {name}: an earlier check did not make it")
            model = state[name]
            controller = HDCController.load(export(model, folder / f"{name}.hdc"))
            env = gym.make(ENV_ID)
            rng = np.random.default_rng(SEED + 2)
            obs, _ = env.reset(seed=SEED + 2)
            controller.reset()
            ties = 0
            for step in range(100):
                expected = int(model.predict(obs, deterministic=True)[0])
                action = controller.act(obs[0])  # the newest scan; the first one fills the window
                scores = scores_of(model.policy, obs[None])
                require_close_scores(scores[0], controller.scores(), f"{name} controller at step {step}")
                ties += compare_actions(np.array([expected]), np.array([action]), scores, f"{name} controller at step {step}")
                obs, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
                if terminated or truncated:
                    obs, _ = env.reset()
                    controller.reset()
            env.close()
            details.append(f"{name}: 100 steps, {ties} near ties")
        return "; ".join(details)

    checks.run("HDCQ learns on the device with prioritized replay", learn)
    checks.run("save/load round trip (model and replay buffer)", save_load, needs=("hdcq",))
    checks.run("predict on the device equals the model moved to the CPU", predict_on_cpu, needs=("hdcq", "hdcq_cpu_loaded"))
    checks.run("HDCImitation fits demonstrations on the device", imitation)
    checks.run("export, then HDCController acts as predict", controller, needs=("hdcq",))
    return checks.failed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cuda", help="cuda (default; skipped without CUDA), cuda:N, or cpu")
    parser.add_argument("--dim", type=int, default=10_000, help="hypervector dimension D (default 10000, the paper's)")
    parser.add_argument("--steps", type=int, default=400, help=f"HDCQ's env steps (> {LEARNING_STARTS}; default 400)")
    args = parser.parse_args(argv)
    if args.steps <= LEARNING_STARTS:
        parser.error(f"--steps must be > {LEARNING_STARTS} (learning starts after {LEARNING_STARTS} steps)")
    device = th.device(args.device)
    if device.type == "cuda" and not th.cuda.is_available():
        print(f"SKIP  gpu_check: CUDA is not available (torch {th.__version__}); no check was run", flush=True)
        return 0
    name = th.cuda.get_device_name(device) if device.type == "cuda" else "CPU"
    print(f"gpu_check on {device} ({name}), torch {th.__version__}, D={args.dim}, {args.steps} HDCQ steps", flush=True)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="sb3-hdc-gpu-check-") as folder:
        failed = run_checks(device, args.dim, args.steps, Path(folder))
    seconds = time.perf_counter() - start
    verdict = f"{len(failed)} FAILED: {', '.join(failed)}" if failed else "all passed"
    print(f"gpu_check: {verdict} in {seconds:.0f} s", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
