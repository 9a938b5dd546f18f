"""
Experiments: HDCQ and DQN trained from the rl-zoo configs (:mod:`sb3_hdc.configs`), scored as they
learn (:class:`LearningCurve`), compared side by side (tensorboard, a PNG of the learning curves, a
markdown table), and :func:`run_job`, one training run for a process pool. The ``sb3-hdc`` command
and ``benchmarks/report/`` are built on it; policy maps are in :mod:`sb3_hdc.policy_maps`.

The score of an episode is what its env declares (:func:`sb3_hdc.evaluation.task_facts`): steps
survived on obstacle avoidance and tracking, as in the paper, the return elsewhere.
"""

import os
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from sb3_hdc import evaluation
from sb3_hdc.checks import check_int
from sb3_hdc.configs import VARIANTS, make_eval_env, make_model
from sb3_hdc.serialization import save_algorithm

#: A run of seed ``s`` is scored on the episodes of seeds from ``s + EVAL_SEED_OFFSET``, apart from its training ones
EVAL_SEED_OFFSET = 1000


def episode_scores(model: Any, env_id: str, n_episodes: int, seed: int, env: gym.Env | None = None) -> np.ndarray:
    """
    Scores of ``n_episodes`` deterministic episodes (steps survived, or returns), episode ``i`` from
    seed ``seed + i`` (:func:`sb3_hdc.evaluation.run_episodes`): every model scored with a seed meets
    the same episodes.
    """
    env = env if env is not None else Monitor(gym.make(env_id))
    played = evaluation.run_episodes(model, env, n_episodes, seed)
    return evaluation.task_facts(env).episode_scores(played)


class LearningCurve(BaseCallback):
    """
    Every ``eval_freq`` steps: the mean deterministic score, with the training wall-clock so far
    (evaluations excluded); optionally saves the model at given step counts (for policy maps).

    An evaluation due before the model's first update is not taken: it would score the untrained
    model (for HDCQ, whose action hypervectors start at zero, the tie-breaking action 'stop').

    :param env_id: the env to evaluate on
    :param eval_freq: steps between evaluations (a positive integer)
    :param n_eval_episodes: episodes per evaluation (a positive integer)
    :param seed: evaluation episodes use seeds from ``seed + EVAL_SEED_OFFSET``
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
        check_int("eval_freq", eval_freq, 1, accepted="a positive integer")
        check_int("n_eval_episodes", n_eval_episodes, 1, accepted="a positive integer")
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
            save_algorithm(self.model, self.checkpoint_dir / f"steps_{self.num_timesteps}")  # DQN too: no pickle
        return True

    def evaluate(self) -> None:
        started = time.perf_counter()
        scores = episode_scores(self.model, self.env_id, self.n_eval_episodes, self.seed + EVAL_SEED_OFFSET, self.eval_env)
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
    reward_wrappers: bool = True,
    without_wrappers: tuple[str, ...] = (),
    **overrides: Any,
) -> dict[str, Any]:
    """
    Train one variant with its config, scoring it every ``eval_freq`` steps.

    :param tb_log_name: tensorboard run name (default: the variant's name)
    :param threshold: the score whose first crossing gives ``steps_to_threshold`` (default: the env
        spec's ``reward_threshold``; none on the survival tasks)
    :param reward_wrappers: train through all of the config entry's ``env_wrapper`` (on the navigation
        tasks, reward shaping); False: through its observation wrappers only, i.e. on the task's own
        (sparse) reward, as the evaluations score it either way
    :param without_wrappers: class names of the config's wrappers to leave out of training (e.g.
        ``("MapCurriculum",)``); evaluations are unchanged

    :return: the learning curve (``steps``, ``train_seconds``, ``scores``, ``updates``: gradient
        steps so far, ``episode_scores``: each evaluation's episodes) and summary figures
    """
    check_int("eval_freq", eval_freq, 1, accepted="a positive integer")  # before the model is built, not after
    env = env_id if reward_wrappers else make_eval_env(VARIANTS[variant][0], env_id)
    if without_wrappers and not reward_wrappers:
        raise ValueError("without_wrappers leaves some of the config's wrappers out; reward_wrappers=False leaves them all")
    log = None if log_dir is None else str(log_dir)
    model = make_model(variant, env, seed=seed, tensorboard_log=log, without_wrappers=tuple(without_wrappers), **overrides)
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
        "reward_wrappers": reward_wrappers,
        "without_wrappers": list(without_wrappers),
        "timesteps": int(timesteps),  # the budget asked for (the last evaluation may come later: train_freq chunks)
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
    :class:`LearningCurve` scores a run of each seed: the same episodes (seeds from ``seed + EVAL_SEED_OFFSET``).

    :return: runs shaped like :func:`train_and_evaluate`'s (``final_score``, ``episode_scores``), by policy name
    """
    runs: dict[str, list[dict[str, Any]]] = {}
    for seed in seeds:
        for name, policy in evaluation.reference_policies(env_id, seed).items():
            scores = episode_scores(policy, env_id, eval_episodes, seed + EVAL_SEED_OFFSET)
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
    Mean over seeds of each variant's score, with its 95% Student-t interval over seeds as a band,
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
        intervals = np.array([evaluation.mean_interval(scores[:, i]) for i in range(n)])
        for axis, x in ((by_steps, steps), (by_time, seconds)):
            (line,) = axis.plot(x, intervals[:, 0], marker="o", markersize=3, label=f"{variant} ({len(seeds)} seeds)")
            if len(seeds) > 1:
                axis.fill_between(x, intervals[:, 1], intervals[:, 2], color=line.get_color(), alpha=0.2)
    for (name, seeds), color in zip((references or {}).items(), ("tab:red", "0.4", "tab:brown")):
        mean, low, high = evaluation.mean_interval([r["final_score"] for r in seeds])
        for axis in (by_steps, by_time):
            axis.axhline(mean, color=color, ls="--", lw=1, label=f"{name} ({len(seeds)} seeds)")
            axis.axhspan(low, high, color=color, alpha=0.08)
    for axis, label in ((by_steps, "environment steps"), (by_time, "training wall-clock (s)")):
        axis.set_xlabel(label)
        axis.set_ylabel(f"mean {score_name(env_id)}")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    by_steps.set_title(f"{env_id} (bands: 95% Student-t interval over seeds)", fontsize=9)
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
    A markdown table: the final score (mean over seeds and its 95% Student-t interval), the verdict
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
    n_jobs: int = 1,
) -> dict[str, list[dict[str, Any]]]:
    """
    Train each variant on the same env, step budget and seeds; log them into one tensorboard folder
    (``log_dir/ENV``, runs named after the variant, ``HDCQ_1`` and ``DQN_1``, or with several seeds
    after variant and seed, ``HDCQ_seed0_1``, ...), then write
    ``out_dir/compare_ENV.png`` (learning curves) and ``out_dir/compare_ENV.md`` (the table), both
    with the do-nothing and random policies scored on the same evaluation episodes.

    Every run trains on one thread, so that the table's wall-clock columns compare one core with one
    core whatever ``n_jobs`` is, and a seed gives the same run either way.

    :param n_jobs: runs trained at a time, each in a process of its own (default 1: one after another
        in this process); more than the machine's cores only makes each slower
    :return: the runs of each variant (without the models)
    """
    check_int("n_jobs", n_jobs, 1, accepted="a positive integer")
    log_path, out_path = Path(log_dir) / env_id, Path(out_dir)
    out_path.mkdir(parents=True, exist_ok=True)
    jobs = [
        dict(
            variant=variant,
            env_id=env_id,
            timesteps=timesteps,
            seed=seed,
            eval_freq=eval_freq,
            eval_episodes=eval_episodes,
            log_dir=log_path,
            tb_log_name=variant if len(seeds) == 1 else f"{variant}_seed{seed}",
        )
        for variant in variants
        for seed in seeds
    ]
    runs: dict[str, list[dict[str, Any]]] = {variant: [] for variant in variants}
    if n_jobs == 1:  # SB3's own bar in each run, where runs go one after another
        jobs = [{**job, "progress_bar": progress_bar} for job in jobs]
    for run in run_jobs(jobs, n_jobs, progress_bar=progress_bar and n_jobs > 1):
        runs[run["variant"]].append(run)
    references = reference_runs(env_id, seeds, eval_episodes)
    plot_learning_curves(runs, env_id, out_path / f"compare_{env_id}.png", references=references)
    threshold = None if evaluation.task_facts(env_id).score == "steps survived" else gym.spec(env_id).reward_threshold
    header = (
        f"{env_id}: {timesteps:,} steps, seeds {list(seeds)}, score = mean {score_name(env_id)} over "
        f"{eval_episodes} deterministic episodes every {eval_freq:,} steps (none before the first update)\n\n"
    )
    (out_path / f"compare_{env_id}.md").write_text(header + summary_table(runs, env_id, references, threshold))
    return runs


def run_jobs(
    jobs: list[dict[str, Any]],
    n_jobs: int = 1,
    progress_bar: bool = True,
    work: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
    on_finished: Callable[[int, dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """
    ``work`` for each job, the results in the jobs' order: one after another in this process, or ``n_jobs`` at a time
    in spawned processes (each ended with this one: :func:`end_with_parent`). Either way torch runs on one thread
    (:func:`run_job` sets it), and this process gets its thread count back afterwards.

    :param work: a function of one job, importable by name for the worker processes (default :func:`run_job`)
    :param progress_bar: a tqdm bar over the jobs
    :param on_finished: called with each job's index and result as soon as it finishes, in the order they finish
        (the report keeps each run the moment it is done)
    """
    import torch as th
    from tqdm import tqdm

    work = run_job if work is None else work
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    progress = tqdm(total=len(jobs), desc="training runs", unit="run", disable=not progress_bar)

    def finished(i: int, result: dict[str, Any]) -> None:
        results[i] = result
        if on_finished is not None:
            on_finished(i, result)
        progress.set_postfix_str(
            " ".join(str(jobs[i].get(key, "")) for key in ("variant", "env_id")) + f" seed {jobs[i].get('seed')}"
        )
        progress.update()

    if n_jobs <= 1 or len(jobs) <= 1:
        threads = th.get_num_threads()
        try:
            for i, job in enumerate(jobs):
                finished(i, work(job))
        finally:
            th.set_num_threads(threads)
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from multiprocessing import get_context

        with ProcessPoolExecutor(
            max_workers=min(n_jobs, len(jobs)),
            mp_context=get_context("spawn"),
            initializer=end_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futures = {pool.submit(work, job): i for i, job in enumerate(jobs)}
            for future in as_completed(futures):
                finished(futures[future], future.result())
    progress.close()
    return results  # type: ignore[return-value]


def end_with_parent(parent: int) -> None:
    """
    A worker process's initializer: on Linux the worker is sent SIGTERM when the process that started it dies, so
    that a killed ``compare`` or report leaves no training runs behind to share the cores with the next one. Elsewhere
    it does nothing.

    :param parent: the starting process's pid (``initargs=(os.getpid(),)``), to catch a parent gone before the request
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the parent died before the request was made
        os.kill(os.getpid(), signal.SIGTERM)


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
