"""
The rl-zoo configs of ``zoo_configs/`` (shipped as ``sb3_hdc.zoo_configs``), read once for every
caller (the experiments, ``sb3-hdc train``, ``python -m sb3_hdc.zoo``): each algorithm's entry for
an env, its ``env_wrapper``, and the model built from it. :data:`ALGORITHMS` and :data:`VARIANTS`
are the one table of algorithm names.
"""

import importlib
import importlib.resources
import inspect
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from stable_baselines3 import DQN
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import LinearSchedule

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


#: the algorithms this package adds (to rl-zoo3 too), and with SB3's DQN those the configs hold
OUR_ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"hdcq": HDCQ}
ALGORITHMS: dict[str, type[BaseAlgorithm]] = {**OUR_ALGORITHMS, "dqn": DQN}


# name -> (config of zoo_configs/, constructor arguments on top of it)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "HDCQ": ("hdcq", {}),
    "HDCQ-uniform": ("hdcq", {"replay_buffer_class": HDCReplayBuffer}),  # no prioritized replay (paper Fig. 6)
    # the circular encoder's pivots each drawn on their own (the paper's; the default is one permuted block)
    "HDCQ-dense": ("hdcq", {"encoder_kwargs": {"pivot_structure": "dense"}}),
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


def read_entries(path: str | Path) -> dict[str, Any]:
    """
    The entries of an rl-zoo yaml file (env id -> hyperparameters), as rl-zoo3 reads them.

    :raises FileNotFoundError: if there is no such file
    :raises ValueError: if the file is not a mapping of env ids to entries
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No zoo config {path}")
    entries = yaml.safe_load(path.read_text()) or {}
    if not isinstance(entries, dict):
        raise ValueError(f"{path} is not an rl-zoo config (a mapping of env ids to entries)")
    return entries


def algorithm_config(algo: str) -> Path:
    """``ALGO.yml`` of :func:`config_dir` (it may not exist: rl-zoo's own configs then apply)."""
    return config_dir() / f"{algo}.yml"


def _zoo_entry(algo: str, env_id: str) -> tuple[Path, dict[str, Any]]:
    """``zoo_configs/ALGO.yml`` and its entry for an env id (empty if it has none)."""
    path = algorithm_config(algo)
    if not path.exists():
        raise FileNotFoundError(f"No config {path}: the algorithms with configs are {sorted(ALGORITHMS)}")
    return path, dict(read_entries(path).get(env_id, {}))


def parse_schedules(hyperparameters: dict[str, Any], source: str) -> dict[str, Any]:
    """
    rl-zoo's schedule strings, in place: ``learning_rate: lin_0.06`` is a step size falling linearly
    from 0.06 at the start of training to 0 at its end (rl-zoo's ``linear_schedule``, as SB3's
    :class:`~stable_baselines3.common.utils.LinearSchedule`, which pickles and saves with the model).

    :param source: where the values came from, for the error message
    :raises ValueError: for a string that is not ``lin_<number>``
    """
    value = hyperparameters.get("learning_rate")
    if isinstance(value, str):
        kind, _, initial = value.partition("_")
        try:
            start = float(initial)
        except ValueError:
            start = None
        if kind != "lin" or start is None:
            raise ValueError(
                f"{source}: learning_rate {value!r} is not understood; give a number or rl-zoo's 'lin_<initial value>' "
                "(a linear decay to 0 over training)"
            )
        hyperparameters["learning_rate"] = LinearSchedule(start, 0.0, 1.0)
    return hyperparameters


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
    parse_schedules(entry, f"{path.name}'s {env_id} entry")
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


def make_training_env(
    algo: str, env_id: str, gamma: float | None = None, without_wrappers: tuple[str, ...] = ()
) -> gym.Env | str:
    """
    The env a model of ``algo`` trains on: the env id itself, or, where the config names an
    ``env_wrapper``, ``wrapper(Monitor(gym.make(env_id)))`` (Monitor innermost, as SB3's
    ``make_vec_env`` does, so that logged episode returns stay the task's own).

    :param gamma: the algorithm's discount, given to wrappers that take a ``gamma`` (reward
        shaping must discount as the learner does)
    :param without_wrappers: class names of the config's wrappers to leave out (e.g.
        ``("MapCurriculum",)``, to measure what one training aid brings)
    :raises ValueError: if a wrapper's configured ``gamma`` differs from the algorithm's, or a name
        of ``without_wrappers`` is not among the entry's wrappers
    """
    wrappers = load_env_wrappers(algo, env_id)
    unknown = sorted(set(without_wrappers) - {wrapper_class.__name__ for wrapper_class, _ in wrappers})
    if unknown:
        names = [wrapper_class.__name__ for wrapper_class, _ in wrappers]
        raise ValueError(f"without_wrappers {unknown}: {algo}.yml's {env_id} entry has the wrappers {names}")
    wrappers = [(w, kwargs) for w, kwargs in wrappers if w.__name__ not in without_wrappers]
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
    """``env`` inside the config's observation wrappers (``sb3_hdc.envs.scaling.ScaleRanges``...), not its reward wrappers."""
    for wrapper_class, kwargs in load_env_wrappers(algo, env_id):
        if issubclass(wrapper_class, gym.ObservationWrapper):
            env = wrapper_class(env, **kwargs)
    return env


def make_eval_env(algo: str, env_id: str) -> gym.Env:
    """
    The env a model of ``algo`` is scored on: ``Monitor(gym.make(env_id))`` with the config's
    observation wrappers on top (the model must see what it trained on, e.g. ranges scaled by
    ``sb3_hdc.envs.scaling.ScaleRanges``), but none of its reward wrappers: the score is the task's.
    """
    return add_observation_wrappers(algo, env_id, Monitor(gym.make(env_id)))


def is_redundant(variant: str, env_id: str) -> bool:
    """
    Whether a variant of :data:`VARIANTS` that changes settings of the env's zoo entry changes none: every one is the
    entry's already (``"HDCQ-dense"`` where the entry sets ``pivot_structure='dense'`` itself). Such a variant is the
    entry's learner again, so comparing the two compares a learner with itself. The plain variants (``"HDCQ"``,
    ``"DQN"``) change nothing and are never redundant.
    """
    if variant not in VARIANTS:
        raise ValueError(f"Unknown variant {variant!r}; choose from {sorted(VARIANTS)}")
    algo, extra = VARIANTS[variant]
    if not extra:
        return False
    _, _, hyperparameters = load_hyperparameters(algo, env_id)
    extra = dict(extra)
    encoder_kwargs = extra.pop("encoder_kwargs", {})
    entry_encoder = (hyperparameters.get("policy_kwargs") or {}).get("encoder_kwargs", {})
    return all(hyperparameters.get(key) == value for key, value in extra.items()) and all(
        entry_encoder.get(key) == value for key, value in encoder_kwargs.items()
    )


def make_model(
    variant: str,
    env: gym.Env | str,
    seed: int | None = None,
    tensorboard_log: str | None = None,
    without_wrappers: tuple[str, ...] = (),
    **overrides: Any,
) -> BaseAlgorithm:
    """
    A model of one of :data:`VARIANTS` with its zoo-config hyperparameters for the env.

    :param variant: ``"HDCQ"``, ``"HDCQ-uniform"``, ``"HDCQ-dense"`` or ``"DQN"`` (a variant's
        ``encoder_kwargs`` are merged into the config's ``policy_kwargs``)
    :param env: env id (the config's ``env_wrapper``, if any, is applied: :func:`make_training_env`),
        or an env, used as given (its spec id picks the config entry)
    :param without_wrappers: for an env id, class names of the config's wrappers to leave out
        (:func:`make_training_env`)
    :param overrides: constructor arguments that replace the config's (``learning_rate`` may be
        rl-zoo's ``"lin_<initial value>"``, as in the config: :func:`parse_schedules`)
    """
    if variant not in VARIANTS:
        raise ValueError(f"Unknown variant {variant!r}; choose from {sorted(VARIANTS)}")
    algo, extra = VARIANTS[variant]
    env_id = env if isinstance(env, str) else env.spec.id if env.spec else ""
    _, policy, hyperparameters = load_hyperparameters(algo, env_id)
    extra = dict(extra)
    encoder_kwargs = extra.pop("encoder_kwargs", None)
    if "replay_buffer_class" in extra and hyperparameters.get("replay_buffer_kwargs"):
        # a variant with another buffer (HDCQ-uniform): the entry's settings of the buffer it replaces that this
        # one has no use for (the priority exponent of prioritized replay) do not apply
        taken = inspect.signature(extra["replay_buffer_class"]).parameters
        hyperparameters["replay_buffer_kwargs"] = {
            key: value for key, value in hyperparameters["replay_buffer_kwargs"].items() if key in taken
        }
    hyperparameters.update(extra)
    if encoder_kwargs:
        policy_kwargs = dict(hyperparameters.get("policy_kwargs") or {})
        policy_kwargs["encoder_kwargs"] = {**policy_kwargs.get("encoder_kwargs", {}), **encoder_kwargs}
        hyperparameters["policy_kwargs"] = policy_kwargs
    hyperparameters.update(parse_schedules(dict(overrides), "make_model's overrides"))
    policy = policy or ("HDCPolicy" if algo == "hdcq" else "MlpPolicy")
    if isinstance(env, str):
        gamma = hyperparameters.get("gamma", inspect.signature(ALGORITHMS[algo]).parameters["gamma"].default)
        env = make_training_env(algo, env, gamma, tuple(without_wrappers))
    elif without_wrappers:
        raise ValueError("without_wrappers applies to an env id, whose config wrappers make_model applies, not to an env")
    return ALGORITHMS[algo](policy, env, seed=seed, tensorboard_log=tensorboard_log, **hyperparameters)
