"""
Experiments: HDCQ and DQN trained from the rl-zoo configs of ``zoo_configs/``, scored as they learn,
compared side by side (tensorboard, a PNG of the learning curves, a markdown table), and the policy
maps of the paper's Figure 6. The ``sb3-hdc`` command and ``benchmarks/report.py`` are built on it.

The score of an episode is the number of steps survived on the survival tasks (obstacle avoidance
and tracking, as in the paper) and the return elsewhere.
"""

import importlib
import importlib.resources
import inspect
import os
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from stable_baselines3 import DQN
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from sb3_hdc import evaluation
from sb3_hdc.buffers import HDCReplayBuffer
from sb3_hdc.hdcq import HDCQ

# keys of an rl-zoo entry that rl-zoo3 handles itself (wrappers, vectorisation): run those with python -m sb3_hdc.zoo
ZOO_ONLY_KEYS = (
    "n_envs",
    "normalize",
    "normalize_kwargs",
    "frame_stack",
    "callback",
    "vec_env_wrapper",
    "env_kwargs",
    "eval_env_kwargs",
    "monitor_kwargs",
    "noise_type",
    "noise_std",
)
ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"hdcq": HDCQ, "dqn": DQN}
# name -> (config of zoo_configs/, constructor arguments on top of it)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "HDCQ": ("hdcq", {}),
    "HDCQ-uniform": ("hdcq", {"replay_buffer_class": HDCReplayBuffer}),  # no prioritized replay (paper Fig. 6)
    # the circular encoder's pivots drawn as one shared block with signed permutations (encoder option)
    "HDCQ-permuted": ("hdcq", {"encoder_kwargs": {"pivot_structure": "permuted"}}),
    "DQN": ("dqn", {}),
}


def config_dir() -> Path:
    """
    The rl-zoo configs: ``$SB3_HDC_CONFIGS`` if set, else the package's ``sb3_hdc.zoo_configs`` (the
    repository's top-level ``zoo_configs/``, shipped inside the wheel).
    """
    if "SB3_HDC_CONFIGS" in os.environ:
        path = Path(os.environ["SB3_HDC_CONFIGS"])
    else:
        path = Path(str(importlib.resources.files("sb3_hdc.zoo_configs")))
    if not path.is_dir():
        raise FileNotFoundError(f"No rl-zoo config folder at {path}; set SB3_HDC_CONFIGS to the zoo_configs/ folder")
    return path


def _zoo_entry(algo: str, env_id: str) -> tuple[Path, dict[str, Any]]:
    """``zoo_configs/ALGO.yml`` and its entry for an env id (empty if it has none)."""
    path = config_dir() / f"{algo}.yml"
    if not path.exists():
        raise FileNotFoundError(f"No config {path}: the algorithms with configs are {sorted(ALGORITHMS)}")
    return path, dict((yaml.safe_load(path.read_text()) or {}).get(env_id, {}))


def load_hyperparameters(algo: str, env_id: str) -> tuple[int | None, str | None, dict[str, Any]]:
    """
    The entry of ``zoo_configs/ALGO.yml`` for an env id, as rl-zoo reads it.

    :param algo: ``"hdcq"`` or ``"dqn"``
    :param env_id: the env id (an env without an entry gets the algorithm's defaults)
    :return: ``(n_timesteps or None, policy or None, constructor arguments)``; ``policy_kwargs``
        given as a string (rl-zoo's convention) is evaluated
    """
    path, entry = _zoo_entry(algo, env_id)
    n_timesteps = entry.pop("n_timesteps", None)
    policy = entry.pop("policy", None)
    entry.pop("env_wrapper", None)  # see load_env_wrappers
    zoo_only = sorted(set(entry) & set(ZOO_ONLY_KEYS))
    if zoo_only:
        raise ValueError(
            f"{path.name}'s {env_id} entry uses {zoo_only}, which only rl-zoo3 handles: "
            f"run it with python -m sb3_hdc.zoo train --algo {algo} --env {env_id}"
        )
    if isinstance(entry.get("policy_kwargs"), str):
        entry["policy_kwargs"] = eval(entry["policy_kwargs"], {"dict": dict})  # rl-zoo's convention
    if isinstance(entry.get("train_freq"), list):
        entry["train_freq"] = tuple(entry["train_freq"])  # e.g. [1, "episode"], as rl-zoo does
    return (int(n_timesteps) if n_timesteps is not None else None), policy, entry


def load_env_wrappers(algo: str, env_id: str) -> list[tuple[type[gym.Wrapper], dict[str, Any]]]:
    """
    The ``env_wrapper`` of the ``zoo_configs/ALGO.yml`` entry for an env id, in rl-zoo's format (a
    ``"module.Class"`` string, or a list of them or of ``{"module.Class": kwargs}``), as
    ``(wrapper class, kwargs)`` pairs, innermost first (as rl-zoo applies them); empty without one.
    """
    path, entry = _zoo_entry(algo, env_id)
    spec = entry.get("env_wrapper")
    wrappers = []
    for item in [] if spec is None else spec if isinstance(spec, list) else [spec]:
        if isinstance(item, dict) and len(item) != 1:
            raise ValueError(f"{path.name}'s {env_id} entry: each env_wrapper item names one wrapper, got {sorted(item)}")
        name, kwargs = next(iter(item.items())) if isinstance(item, dict) else (item, {})
        module_name, _, class_name = str(name).rpartition(".")
        try:
            wrapper_class = getattr(importlib.import_module(module_name), class_name)
        except (ImportError, AttributeError, ValueError) as error:
            raise ValueError(f"{path.name}'s {env_id} entry names env_wrapper {name!r}, which cannot be imported") from error
        wrappers.append((wrapper_class, dict(kwargs or {})))
    return wrappers


def make_training_env(algo: str, env_id: str, gamma: float | None = None) -> gym.Env | str:
    """
    The env a model of ``algo`` trains on: the env id itself, or, where the config names an
    ``env_wrapper``, ``wrapper(Monitor(gym.make(env_id)))`` (Monitor innermost, as SB3's
    ``make_vec_env`` does, so that logged episode returns stay the task's own).

    :param gamma: the algorithm's discount, given to wrappers that take a ``gamma`` (reward
        shaping must discount as the learner does)
    :raises ValueError: if a wrapper's configured ``gamma`` differs from the algorithm's
    """
    wrappers = load_env_wrappers(algo, env_id)
    if not wrappers:
        return env_id
    env: gym.Env = Monitor(gym.make(env_id))
    for wrapper_class, kwargs in wrappers:
        if gamma is not None and "gamma" in inspect.signature(wrapper_class).parameters:
            if kwargs.setdefault("gamma", gamma) != gamma:
                raise ValueError(
                    f"{wrapper_class.__name__} in {algo}.yml's {env_id} entry has gamma={kwargs['gamma']}, but the "
                    f"algorithm's gamma is {gamma}: shaping must use the learner's discount"
                )
        env = wrapper_class(env, **kwargs)
    return env


def add_observation_wrappers(algo: str, env_id: str, env: gym.Env) -> gym.Env:
    """``env`` inside the config's observation wrappers (e.g. ``envs.scaling.ScaleRanges``), none of its reward wrappers."""
    for wrapper_class, kwargs in load_env_wrappers(algo, env_id):
        if issubclass(wrapper_class, gym.ObservationWrapper):
            env = wrapper_class(env, **kwargs)
    return env


def make_eval_env(algo: str, env_id: str) -> gym.Env:
    """
    The env a model of ``algo`` is scored on: ``Monitor(gym.make(env_id))`` with the config's
    observation wrappers on top (the model must see what it trained on, e.g. ranges scaled by
    ``envs.scaling.ScaleRanges``), but none of its reward wrappers: the score is the task's.
    """
    return add_observation_wrappers(algo, env_id, Monitor(gym.make(env_id)))


def make_model(
    variant: str, env: gym.Env | str, seed: int | None = None, tensorboard_log: str | None = None, **overrides: Any
) -> BaseAlgorithm:
    """
    A model of one of :data:`VARIANTS` with its zoo-config hyperparameters for the env.

    :param variant: ``"HDCQ"``, ``"HDCQ-uniform"``, ``"HDCQ-permuted"`` or ``"DQN"`` (a variant's
        ``encoder_kwargs`` are merged into the config's ``policy_kwargs``)
    :param env: env id (the config's ``env_wrapper``, if any, is applied: :func:`make_training_env`),
        or an env, used as given (its spec id picks the config entry)
    :param overrides: constructor arguments that replace the config's
    """
    if variant not in VARIANTS:
        raise ValueError(f"Unknown variant {variant!r}; choose from {sorted(VARIANTS)}")
    algo, extra = VARIANTS[variant]
    env_id = env if isinstance(env, str) else env.spec.id if env.spec else ""
    _, policy, hyperparameters = load_hyperparameters(algo, env_id)
    extra = dict(extra)
    encoder_kwargs = extra.pop("encoder_kwargs", None)
    hyperparameters.update(extra)
    if encoder_kwargs:
        policy_kwargs = dict(hyperparameters.get("policy_kwargs") or {})
        policy_kwargs["encoder_kwargs"] = {**policy_kwargs.get("encoder_kwargs", {}), **encoder_kwargs}
        hyperparameters["policy_kwargs"] = policy_kwargs
    hyperparameters.update(overrides)
    policy = policy or ("HDCPolicy" if algo == "hdcq" else "MlpPolicy")
    if isinstance(env, str):
        gamma = hyperparameters.get("gamma", inspect.signature(ALGORITHMS[algo]).parameters["gamma"].default)
        env = make_training_env(algo, env, gamma)
    return ALGORITHMS[algo](policy, env, seed=seed, tensorboard_log=tensorboard_log, **hyperparameters)


def episode_scores(model: Any, env_id: str, n_episodes: int, seed: int, env: gym.Env | None = None) -> np.ndarray:
    """
    Scores of ``n_episodes`` deterministic episodes (steps survived, or returns), episode ``i`` from
    seed ``seed + i`` (:func:`sb3_hdc.evaluation.run_episodes`): every model scored with a seed meets
    the same episodes.
    """
    env = env if env is not None else Monitor(gym.make(env_id))
    played = evaluation.run_episodes(model, env, n_episodes, seed)
    return evaluation.task_facts(env if env is not None else env_id).episode_scores(played)


class LearningCurve(BaseCallback):
    """
    Every ``eval_freq`` steps: the mean deterministic score, with the training wall-clock so far
    (evaluations excluded); optionally saves the model at given step counts (for policy maps).

    An evaluation due before the model's first update is not taken: it would score the untrained
    model (for HDCQ, whose action hypervectors start at zero, the tie-breaking action 'stop').

    :param env_id: the env to evaluate on
    :param eval_freq: steps between evaluations
    :param n_eval_episodes: episodes per evaluation
    :param seed: evaluation episodes use seeds from ``seed + 1000``
    :param checkpoints: step counts at which to save the model into ``checkpoint_dir``
    :param checkpoint_dir: where checkpoints go (``steps_N.zip``)
    :param eval_env: the env to score on (default ``Monitor(gym.make(env_id))``; see :func:`make_eval_env`)
    """

    def __init__(
        self,
        env_id: str,
        eval_freq: int,
        n_eval_episodes: int,
        seed: int,
        checkpoints: tuple[int, ...] = (),
        checkpoint_dir: Path | None = None,
        eval_env: gym.Env | None = None,
    ) -> None:
        super().__init__()
        if eval_freq <= 0 or n_eval_episodes <= 0:
            raise ValueError(f"eval_freq and n_eval_episodes must be positive, got {eval_freq}, {n_eval_episodes}")
        self.env_id, self.seed = env_id, seed
        self.eval_env = eval_env if eval_env is not None else Monitor(gym.make(env_id))
        self.eval_freq, self.n_eval_episodes = eval_freq, n_eval_episodes
        self.checkpoints, self.checkpoint_dir = set(checkpoints), checkpoint_dir
        self.points: list[tuple[int, float, float, int, list[float]]] = []  # (steps, train s, mean score, updates, scores)
        self.eval_seconds = 0.0

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.eval_freq == 0 and self.model._n_updates > 0:
            self.evaluate()
        if self.num_timesteps in self.checkpoints and self.checkpoint_dir is not None:
            self.model.save(self.checkpoint_dir / f"steps_{self.num_timesteps}")
        return True

    def evaluate(self) -> None:
        started = time.perf_counter()
        scores = episode_scores(self.model, self.env_id, self.n_eval_episodes, self.seed + 1000, self.eval_env)
        train_seconds = started - self.start - self.eval_seconds  # earlier evaluations excluded
        self.eval_seconds += time.perf_counter() - started
        self.points.append((self.num_timesteps, train_seconds, float(scores.mean()), self.model._n_updates, scores.tolist()))
        self.logger.record("eval/mean_score", float(scores.mean()))
        self.logger.dump(self.num_timesteps)  # as SB3's EvalCallback: one point per evaluation, at its step


def train_and_evaluate(
    variant: str,
    env_id: str,
    timesteps: int,
    seed: int = 0,
    eval_freq: int = 4000,
    eval_episodes: int = 10,
    log_dir: str | Path | None = None,
    checkpoints: tuple[int, ...] = (),
    checkpoint_dir: Path | None = None,
    progress_bar: bool = False,
    tb_log_name: str | None = None,
    threshold: float | None = None,
    **overrides: Any,
) -> dict[str, Any]:
    """
    Train one variant with its config, scoring it every ``eval_freq`` steps.

    :param tb_log_name: tensorboard run name (default: the variant's name)
    :param threshold: the score whose first crossing gives ``steps_to_threshold`` (default: the env
        spec's ``reward_threshold``; none on the survival tasks)

    :return: the learning curve (``steps``, ``train_seconds``, ``scores``, ``updates``: gradient
        steps so far, ``episode_scores``: each evaluation's episodes) and summary figures
    """
    model = make_model(variant, env_id, seed=seed, tensorboard_log=None if log_dir is None else str(log_dir), **overrides)
    if checkpoint_dir is not None:
        Path(checkpoint_dir).mkdir(parents=True, exist_ok=True)
    eval_env = make_eval_env(VARIANTS[variant][0], env_id)
    curve = LearningCurve(env_id, eval_freq, eval_episodes, seed, checkpoints, checkpoint_dir, eval_env)
    model.learn(timesteps, callback=curve, tb_log_name=tb_log_name or variant, progress_bar=progress_bar)
    if not curve.points or curve.points[-1][0] != model.num_timesteps:
        curve.evaluate()  # the budget is not a multiple of eval_freq: score the final model too
    steps, seconds, scores, updates, per_episode = (list(v) for v in zip(*curve.points))
    if threshold is None and evaluation.task_facts(env_id).score != "steps survived":
        threshold = gym.spec(env_id).reward_threshold
    first = evaluation.first_step_at(steps, scores, threshold) if threshold is not None else None
    return {
        "variant": variant,
        "env_id": env_id,
        "seed": seed,
        "steps": [int(s) for s in steps],
        "train_seconds": [float(s) for s in seconds],
        "scores": [float(s) for s in scores],
        "updates": [int(u) for u in updates],
        "episode_scores": per_episode,
        "final_score": float(scores[-1]),
        "best_score": float(max(scores)),
        "train_seconds_total": float(seconds[-1]),
        "updates_total": int(model._n_updates),
        "reward_threshold": threshold,
        "steps_to_threshold": first,
        "seconds_to_threshold": float(seconds[steps.index(first)]) if first is not None else None,
        "model": model,
    }


def reference_runs(env_id: str, seeds: list[int] | tuple[int, ...], eval_episodes: int) -> dict[str, list[dict[str, Any]]]:
    """
    The do-nothing and random policies (:func:`sb3_hdc.evaluation.reference_policies`) scored as
    :class:`LearningCurve` scores a run of each seed: the same episodes (seeds from ``seed + 1000``).

    :return: runs shaped like :func:`train_and_evaluate`'s (``final_score``, ``episode_scores``), by policy name
    """
    runs: dict[str, list[dict[str, Any]]] = {}
    for seed in seeds:
        for name, policy in evaluation.reference_policies(env_id, seed).items():
            scores = episode_scores(policy, env_id, eval_episodes, seed + 1000)
            runs.setdefault(name, []).append(
                {
                    "variant": name,
                    "env_id": env_id,
                    "seed": seed,
                    "final_score": float(scores.mean()),
                    "episode_scores": [scores.tolist()],
                }
            )
    return runs


def score_name(env_id: str) -> str:
    return evaluation.task_facts(env_id).score


def plot_learning_curves(
    runs: dict[str, list[dict[str, Any]]],
    env_id: str,
    path: Path,
    axes: Any = None,
    references: dict[str, list[dict[str, Any]]] | None = None,
) -> None:
    """
    Mean over seeds of each variant's score, with its 95% bootstrap interval over seeds as a band,
    against steps and wall-clock; the reference policies (:func:`reference_runs`) as dashed lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    own_figure = axes is None
    if own_figure:
        figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    by_steps, by_time = axes
    for variant, seeds in runs.items():
        n = min(len(r["scores"]) for r in seeds)
        scores = np.array([r["scores"][:n] for r in seeds])
        steps = np.asarray(seeds[0]["steps"][:n])
        seconds = np.mean([r["train_seconds"][:n] for r in seeds], axis=0)
        intervals = np.array([evaluation.bootstrap_interval(scores[:, i]) for i in range(n)])
        for axis, x in ((by_steps, steps), (by_time, seconds)):
            (line,) = axis.plot(x, intervals[:, 0], marker="o", markersize=3, label=f"{variant} ({len(seeds)} seeds)")
            if len(seeds) > 1:
                axis.fill_between(x, intervals[:, 1], intervals[:, 2], color=line.get_color(), alpha=0.2)
    for (name, seeds), color in zip((references or {}).items(), ("tab:red", "0.4", "tab:brown")):
        mean, low, high = evaluation.bootstrap_interval([r["final_score"] for r in seeds])
        for axis in (by_steps, by_time):
            axis.axhline(mean, color=color, ls="--", lw=1, label=f"{name} ({len(seeds)} seeds)")
            axis.axhspan(low, high, color=color, alpha=0.08)
    for axis, label in ((by_steps, "environment steps"), (by_time, "training wall-clock (s)")):
        axis.set_xlabel(label)
        axis.set_ylabel(f"mean {score_name(env_id)}")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    by_steps.set_title(f"{env_id} (bands: 95% bootstrap interval over seeds)", fontsize=9)
    if own_figure:
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)


def summary_table(
    runs: dict[str, list[dict[str, Any]]],
    env_id: str,
    references: dict[str, list[dict[str, Any]]] | None = None,
    threshold: float | None = None,
) -> str:
    """
    A markdown table: the final score (mean over seeds and its 95% bootstrap interval), the verdict
    against doing nothing (:func:`sb3_hdc.evaluation.verdict` against the first reference policy),
    the first step at ``threshold`` (median over the seeds that reach it, and how many do), gradient
    steps per env step, and training wall-clock; then the reference policies' rows.
    """
    references = references or {}
    do_nothing = next(iter(references.values()), None)
    versus = next(iter(references), "do nothing")

    def solved(run: dict[str, Any]) -> int | None:
        return evaluation.first_step_at(run["steps"], run["scores"], threshold) if threshold is not None else None

    heading = f"steps to {threshold:g}" if threshold is not None else "steps to threshold"
    lines = [
        f"| {env_id} | final {score_name(env_id)} [95% CI] | vs {versus} | {heading} | updates / env step | train s total |",
        "|---|---|---|---|---|---|",
    ]
    for variant, seeds in runs.items():
        finals = [r["final_score"] for r in seeds]
        against = evaluation.verdict(finals, [r["final_score"] for r in do_nothing]) if do_nothing else "-"
        reached = [step for step in (solved(r) for r in seeds) if step is not None]
        steps = f"{np.median(reached):,.0f} ({len(reached)}/{len(seeds)})" if reached else f"never (0/{len(seeds)})"
        per_step = np.mean([r["updates_total"] / r["steps"][-1] for r in seeds]) if "updates_total" in seeds[0] else np.nan
        lines.append(
            f"| {variant} | {evaluation.format_interval(finals)} | {against} | {steps if threshold is not None else '-'} | "
            f"{per_step:.2f} | {np.mean([r['train_seconds_total'] for r in seeds]):.1f} |"
        )
    for name, seeds in references.items():
        lines.append(f"| {name} | {evaluation.format_interval([r['final_score'] for r in seeds])} | | | 0 | 0 |")
    return "\n".join(lines) + "\n"


def compare(
    env_id: str,
    timesteps: int,
    seeds: tuple[int, ...] = (0,),
    variants: tuple[str, ...] = ("HDCQ", "DQN"),
    eval_freq: int = 4000,
    eval_episodes: int = 10,
    log_dir: str | Path = "runs/compare",
    out_dir: str | Path = "runs/compare",
    progress_bar: bool = True,
) -> dict[str, list[dict[str, Any]]]:
    """
    Train each variant on the same env, step budget and seeds; log them into one tensorboard folder
    (``log_dir/ENV``, runs named after the variant, ``HDCQ_1`` and ``DQN_1``, or with several seeds
    after variant and seed, ``HDCQ_seed0_1``, ...), then write
    ``out_dir/compare_ENV.png`` (learning curves) and ``out_dir/compare_ENV.md`` (the table), both
    with the do-nothing and random policies scored on the same evaluation episodes.

    :return: the runs of each variant (without the models)
    """
    log_path, out_path = Path(log_dir) / env_id, Path(out_dir)
    out_path.mkdir(parents=True, exist_ok=True)
    runs: dict[str, list[dict[str, Any]]] = {}
    for variant in variants:
        for seed in seeds:
            name = variant if len(seeds) == 1 else f"{variant}_seed{seed}"
            run = train_and_evaluate(
                variant,
                env_id,
                timesteps,
                seed,
                eval_freq,
                eval_episodes,
                log_path,
                progress_bar=progress_bar,
                tb_log_name=name,
            )
            run.pop("model")
            runs.setdefault(variant, []).append(run)
    references = reference_runs(env_id, seeds, eval_episodes)
    plot_learning_curves(runs, env_id, out_path / f"compare_{env_id}.png", references=references)
    threshold = None if evaluation.task_facts(env_id).score == "steps survived" else gym.spec(env_id).reward_threshold
    header = (
        f"{env_id}: {timesteps:,} steps, seeds {list(seeds)}, score = mean {score_name(env_id)} over "
        f"{eval_episodes} deterministic episodes every {eval_freq:,} steps (none before the first update)\n\n"
    )
    (out_path / f"compare_{env_id}.md").write_text(header + summary_table(runs, env_id, references, threshold))
    return runs


def policy_map(model: Any, env_id: str, seed: int = 0, resolution: float = 0.25) -> dict[str, np.ndarray]:
    """
    The greedy action at each point of a grid over a LiDAR task's arena (the paper's Figure 6):
    the robot is placed there (``reset(options={"robot_pose": ...})``, same seed: same layout) and
    the model acts on the resulting observation.

    :param model: anything with SB3's ``predict``
    :param env_id: a LiDAR task
    :param seed: the layout's seed
    :param resolution: grid spacing (m)
    :return: ``xs``, ``ys`` (grid coordinates), ``actions`` (``(len(ys), len(xs))``, -1 where the
        robot does not fit) and ``obstacles`` (outlines of the static obstacles, for drawing)
    """
    env = gym.make(env_id)
    env.reset(seed=seed)
    world = env.unwrapped
    if not hasattr(world, "is_free"):
        raise ValueError(f"{env_id} is not a LiDAR world task; policy maps need robot_pose placement")
    xs = np.arange(resolution / 2, world.width, resolution)
    ys = np.arange(resolution / 2, world.height, resolution)
    actions = np.full((len(ys), len(xs)), -1, dtype=np.int64)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if world.is_free((x, y)):
                obs, _ = env.reset(seed=seed, options={"robot_pose": (float(x), float(y))})
                actions[i, j] = int(model.predict(obs, deterministic=True)[0])
    return {"xs": xs, "ys": ys, "actions": actions, "obstacles": obstacle_outlines(world)}


def obstacle_outlines(world: Any) -> list[list[list[float]]]:
    """Closed outlines (lists of ``[x, y]``) of a LiDAR world's static obstacles: polygons, circles, segments."""
    import pymunk

    outlines = []
    for shape in world.obstacle_shapes():
        if shape.body.body_type != pymunk.Body.STATIC:
            continue
        if isinstance(shape, pymunk.Poly):
            points = [shape.body.local_to_world(v) for v in shape.get_vertices()]
            outlines.append([[p.x, p.y] for p in points + points[:1]])
        elif isinstance(shape, pymunk.Circle):
            centre = shape.body.local_to_world(shape.offset)
            angles = np.linspace(0, 2 * np.pi, 25)
            outlines.append([[centre.x + shape.radius * np.cos(a), centre.y + shape.radius * np.sin(a)] for a in angles])
        elif isinstance(shape, pymunk.Segment):
            a, b = shape.body.local_to_world(shape.a), shape.body.local_to_world(shape.b)
            outlines.append([[a.x, a.y], [b.x, b.y]])
    return outlines


def plot_policy_map(grid: dict[str, np.ndarray], axis: Any, title: str, stop_action: int | None = None) -> None:
    """
    Arrows in each action's direction (robot frame, heading +x; actions ``1..8`` 45 degrees apart),
    dots for the stop action, grey where blocked.

    :param stop_action: the task's stop action (``task_facts(env_id).stop_action``; None: the LiDAR robot's)
    """
    from envs.robot import STOP

    stop_action = STOP if stop_action is None else stop_action
    xs, ys, actions = np.asarray(grid["xs"]), np.asarray(grid["ys"]), np.asarray(grid["actions"])
    for outline in grid.get("obstacles", []):
        outline = np.asarray(outline)
        axis.plot(outline[:, 0], outline[:, 1], color="0.3", lw=1)
    gx, gy = np.meshgrid(xs, ys)
    blocked = actions < 0
    axis.scatter(gx[blocked], gy[blocked], marker="s", s=12, color="0.75")
    stop = actions == stop_action
    axis.scatter(gx[stop], gy[stop], marker="o", s=6, color="tab:red")
    moving = (actions >= 0) & ~stop
    angle = np.deg2rad((actions[moving] - 1) * 45.0)
    step = 0.8 * (xs[1] - xs[0] if len(xs) > 1 else 1.0)
    axis.quiver(
        gx[moving], gy[moving], np.cos(angle) * step, np.sin(angle) * step, angles="xy", scale_units="xy", scale=1, width=0.004
    )
    axis.set_aspect("equal")
    axis.set_xlim(0, xs[-1] + xs[0])
    axis.set_ylim(0, ys[-1] + ys[0])
    axis.set_title(title, fontsize=9)


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """
    :func:`train_and_evaluate` for a process pool: one thread per worker (so parallel runs do not
    fight over cores and their wall-clocks stay comparable), the model dropped from the result.

    :param job: keyword arguments of :func:`train_and_evaluate`
    """
    import torch as th

    th.set_num_threads(1)
    result = train_and_evaluate(**job)
    result.pop("model")
    return result
