"""
Run rl-zoo3 with the HDC algorithms registered (rl-zoo3 has no plugin mechanism).

.. code-block:: bash

    pip install "sb3-hdc[zoo]"
    python -m sb3_hdc.zoo train --algo hdcq --env LidarNav2-v0
    python -m sb3_hdc.zoo enjoy --algo hdcq --env LidarNav2-v0 -f logs/ --no-render
    # a hyperparameter sweep that several machines share through optuna's storage
    python -m sb3_hdc.zoo train --algo hdcq --env CartPole-v1 -optimize --n-trials 50 \
        --storage postgresql://user@host/optuna --study-name hdcq-cartpole
    # the study's best trial as a zoo_configs entry (printed; merged into the file with --out)
    python -m sb3_hdc.zoo best --storage postgresql://user@host/optuna --study-name hdcq-cartpole \
        --env CartPole-v1 --out zoo_configs/hdcq.yml

Everything after ``train`` / ``enjoy`` goes to rl-zoo3's own command line. What the wrapper adds
unless given: ``-conf zoo_configs/ALGO.yml`` (our configs, for ``train``) and
``--gym-packages sb3_hdc.envs`` (the robot world). ``-optimize`` samples HDCQ's hyperparameters with
:func:`sample_hdcq_params` (``--search-space q-function``, the wrapper's own option: only those of
HDCQ's Q-function, keeping the entry's schedule) and notes on each trial which worker ran it (the user attribute
``"worker"``, ``host:pid``); ``--enqueue-entry`` (ours too) makes the config entry itself the
study's first trial (:func:`enqueue_entry`), so that a sweep starts from it. ``--storage`` is what
rl-zoo3 takes: an SQLAlchemy URL for optuna's RDB storage (``postgresql://...``, which needs
``psycopg2``; ``sqlite:///file.db``), or a path ending in ``.log`` for optuna's journal file.
``best`` is ours: :func:`best_trial_config` and :func:`write_zoo_config`.
"""

import argparse
import ast
import functools
import os
import random
import re
import socket
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from sb3_hdc.configs import OUR_ALGORITHMS


def sample_hdcq_params(
    trial: Any,
    n_actions: int,
    n_envs: int,
    additional_args: dict,
    search_space: str = "all",
    sample_kappa: bool = False,
) -> dict[str, Any]:
    """
    rl-zoo3's sampler for HDCQ (``-optimize``).

    ``search_space="all"`` samples the closed-form step, how it is averaged (``average_per_action``)
    and clipped (``huber_delta``), the hypervector dimension and encoder bandwidth, the priority
    exponent, and DQN's schedule parameters and n-step return length (``n_steps``).
    ``"q-function"`` samples only what HDCQ has and DQN has not (step, averaging, the Huber threshold
    of the step or none, dimension, bandwidth, ``kappa``, priority exponent) and keeps the config
    entry's schedule (buffer, batch, train frequency, target interval, exploration, gamma):
    on the LiDAR tasks that schedule is DQN's, so a q-function sweep leaves the two algorithms
    differing only in the Q-function.

    It samples a bandwidth, which the RFF and circular encoders take: use it on ``Box``
    observations (LiDAR tasks, classic control). rl-zoo3 replaces the config's ``policy_kwargs``
    with the sampled ones, so a trial of ``"all"`` runs with the default ``kappa`` and ``history``
    (``sample_kappa`` samples it: only the circular encoder of LiDAR scans takes it).

    :param trial: the optuna trial
    :param search_space: ``"all"`` (default) or ``"q-function"`` (see above)
    :param sample_kappa: also sample ``kappa`` (default False); the wrapper sets it for an env whose
        observation is a stack of scans (a 2-D ``Box``, which ``"auto"`` encodes with pivots)
    :return: HDCQ constructor arguments
    :raises ValueError: for another ``search_space``
    """
    if search_space not in SEARCH_SPACES:
        raise ValueError(f"search_space must be one of {list(SEARCH_SPACES)}, not {search_space!r}")
    params = {
        "learning_rate": trial.suggest_float("learning_rate", 0.01, 1.0 if search_space == "all" else 3.0, log=True),
        "dim": trial.suggest_categorical("dim", [2048, 4096, 10000]),
        "bandwidth": trial.suggest_float("bandwidth", BANDWIDTH_RANGE[0], BANDWIDTH_RANGE[1], log=True),
    }
    if search_space == "all":
        params.update(
            {
                "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.001, 0.05, log=True),
                "batch_size_pow": trial.suggest_int("batch_size_pow", 5, 8),
                "train_freq": trial.suggest_categorical("train_freq", [1, 4, 8, 16]),
                "target_update_interval": trial.suggest_int("target_update_interval", 50, 5000, log=True),
                "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
                "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.0, 0.1),
                "n_steps": trial.suggest_categorical("n_steps", [1, 3, 5, 8]),
            }
        )
    if sample_kappa:
        params["kappa"] = trial.suggest_categorical("kappa", [1, 5, 10, 20])
    params["alpha"] = trial.suggest_float("alpha", 0.0, 1.0)
    params["average_per_action"] = trial.suggest_categorical("average_per_action", [False, True])
    params["huber_delta"] = trial.suggest_categorical("huber_delta", [None, 0.5, 1.0, 2.0])
    return convert_hdcq_params(params)


# what -optimize may sample (the wrapper's --search-space)
SEARCH_SPACES = ("all", "q-function")

# the encoder bandwidths a sweep draws (log-uniform): up to 20, since MountainCar-v0's value function
# changes over small velocity differences and a hand probe did best at 8, above the former bound of 5
BANDWIDTH_RANGE = (0.05, 20.0)


# the sampler's parameters that are HDCQ constructor arguments of the same name and value
SAME_NAMED_PARAMS = (
    "learning_rate",
    "train_freq",
    "target_update_interval",
    "exploration_fraction",
    "exploration_final_eps",
    "average_per_action",
    "huber_delta",
    "n_steps",
)


def convert_hdcq_params(params: dict[str, Any]) -> dict[str, Any]:
    """The optuna parameters of :func:`sample_hdcq_params` as HDCQ constructor arguments."""
    hyperparameters = {key: params[key] for key in SAME_NAMED_PARAMS if key in params}
    if "one_minus_gamma" in params:
        hyperparameters["gamma"] = 1 - params["one_minus_gamma"]
    if "batch_size_pow" in params:
        hyperparameters["batch_size"] = 2 ** params["batch_size_pow"]
    if "train_freq" in params:
        hyperparameters["gradient_steps"] = params["train_freq"]  # one update per step on average
    policy_kwargs: dict[str, Any] = {}
    if "dim" in params:
        policy_kwargs["dim"] = params["dim"]
    if "kappa" in params:
        policy_kwargs["kappa"] = params["kappa"]
    if "bandwidth" in params:
        policy_kwargs["encoder_kwargs"] = {"bandwidth": params["bandwidth"]}
    if policy_kwargs:
        hyperparameters["policy_kwargs"] = policy_kwargs
    if "alpha" in params:
        hyperparameters["replay_buffer_kwargs"] = {"alpha": params["alpha"]}
    return hyperparameters


# the optuna parameters that sample_hdcq_params draws (a study whose trials have others is not an HDCQ sweep)
HDCQ_PARAM_NAMES = frozenset(
    {
        "learning_rate",
        "dim",
        "bandwidth",
        "kappa",
        "one_minus_gamma",
        "batch_size_pow",
        "train_freq",
        "target_update_interval",
        "exploration_fraction",
        "exploration_final_eps",
        "alpha",
        "average_per_action",
        "huber_delta",
        "n_steps",
    }
)


def worker_name() -> str:
    """The name this process gives the trials it runs in a sweep (user attribute ``"worker"``): ``host:pid``."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _sample_hdcq_params_of_worker(
    trial: Any,
    n_actions: int,
    n_envs: int,
    additional_args: dict,
    search_space: str = "all",
    sample_kappa: bool = False,
) -> dict[str, Any]:
    """
    :func:`sample_hdcq_params`, noting on the trial which worker ran it (user attribute ``"worker"``)
    and in which search space (``"search_space"``).
    """
    trial.set_user_attr("worker", worker_name())
    trial.set_user_attr("search_space", search_space)
    return sample_hdcq_params(trial, n_actions, n_envs, additional_args, search_space, sample_kappa)


def _shown(storage: str) -> str:
    """A ``--storage`` value fit for a message: a URL without its password."""
    if "://" not in storage:
        return storage
    try:
        import sqlalchemy

        return sqlalchemy.engine.make_url(storage).render_as_string(hide_password=True)
    except Exception:  # not a URL sqlalchemy reads: optuna will say so
        return re.sub(r"://([^:/@]*):[^@/]*@", r"://\1:***@", storage)


def storage_url(storage: str) -> str:
    """
    A ``--storage`` value with a PostgreSQL driver that is installed. A bare ``postgresql://`` URL
    means psycopg2 to SQLAlchemy before 2.1, psycopg (3) from 2.1 on: where that one is missing and
    psycopg2 (which ``sb3-hdc[zoo]`` installs) is there, the URL is given as ``postgresql+psycopg2://``.
    Any other storage is returned as it is.

    :param storage: the ``--storage`` value (a URL, or a journal file path)
    :return: the storage to open
    :raises ImportError: for a PostgreSQL URL whose driver is not installed
    """
    import importlib.util

    scheme, separator, rest = storage.partition("://")
    if not separator or scheme.partition("+")[0] != "postgresql":
        return storage
    import sqlalchemy

    try:
        driver = sqlalchemy.engine.make_url(storage).get_dialect().driver
    except Exception:  # not a URL sqlalchemy reads (or a driver it does not know): optuna will say so
        return storage
    if importlib.util.find_spec(driver) is not None:
        return storage
    if scheme == "postgresql" and importlib.util.find_spec("psycopg2") is not None:
        return f"postgresql+psycopg2://{rest}"
    raise ImportError(
        f"The storage {_shown(storage)} is PostgreSQL through {driver}, which is not installed: "
        'pip install "sb3-hdc[zoo]" (psycopg2, for postgresql:// and postgresql+psycopg2:// URLs), or pip install '
        f"{driver}"
    )


def open_storage(storage: str) -> Any:
    """
    The optuna storage that a ``--storage`` value names, read as rl-zoo3 reads it: a path ending in
    ``.log`` is a journal file (``JournalStorage``), anything else the URL of optuna's RDB storage
    (``postgresql://user@host/db``, ``sqlite:///file.db``, ...).

    :param storage: the ``--storage`` value of the sweep
    :return: the optuna storage
    :raises FileNotFoundError: for a journal file or an sqlite file that does not exist (opening
        either would create an empty one)
    :raises ImportError: for a PostgreSQL URL without its driver (see :func:`storage_url`)
    """
    import optuna

    if storage.endswith(".log"):
        if not Path(storage).is_file():
            raise FileNotFoundError(f"No optuna journal file {storage}")
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    if storage.startswith("sqlite:///"):
        database = storage[len("sqlite:///") :].split("?", 1)[0]
        if database not in ("", ":memory:") and not Path(database).is_file():
            raise FileNotFoundError(f"No sqlite database {database} (storage {storage})")
    return optuna.storages.RDBStorage(storage_url(storage))


def create_tables(storage: str, attempts: int = 5) -> None:
    """
    Create optuna's tables in the database of an RDB storage (nothing for a journal file, nor where
    they exist). Workers that start together on an empty database race to create them, and the
    database refuses all but one (PostgreSQL: a duplicate key of ``pg_type``): a refused try is
    tried again, when the tables are there. ``python -m sb3_hdc.zoo train -optimize`` does this
    before rl-zoo3 opens the storage.

    :param storage: the ``--storage`` value of the sweep
    :param attempts: how many times to try
    """
    if storage.endswith(".log") or "://" not in storage:
        return
    import optuna
    import sqlalchemy.exc

    for attempt in range(attempts):
        try:
            optuna.storages.RDBStorage(storage_url(storage)).engine.dispose()
            return
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            if attempt == attempts - 1:
                raise
            time.sleep(0.2 * (attempt + 1) + random.random() * 0.3)


def load_study(storage: Any, study_name: str) -> Any:
    """
    An optuna study of a sweep.

    :param storage: the ``--storage`` value of the sweep (see :func:`open_storage`), or an optuna storage
    :param study_name: the ``--study-name`` of the sweep
    :return: the ``optuna.Study``
    :raises ValueError: if the storage has no study of that name (the message lists those it has)
    """
    import optuna

    opened = open_storage(storage) if isinstance(storage, str) else storage
    try:
        return optuna.load_study(study_name=study_name, storage=opened)
    except KeyError as error:
        where = _shown(storage) if isinstance(storage, str) else type(storage).__name__
        names = sorted(optuna.get_all_study_names(opened))
        raise ValueError(f"No study {study_name!r} in {where}; its studies are {names}") from error


def _python_source(value: Any) -> str:
    """
    ``value`` as the Python rl-zoo's configs write ``policy_kwargs`` in (``"dict(dim=2048, ...)"``),
    which rl-zoo3 and :func:`sb3_hdc.configs.load_hyperparameters` evaluate.

    :raises ValueError: for a value that literal Python cannot give back
    """
    if isinstance(value, dict):
        if all(isinstance(key, str) and key.isidentifier() for key in value):
            return "dict(" + ", ".join(f"{key}={_python_source(item)}" for key, item in value.items()) + ")"
        return "{" + ", ".join(f"{_python_source(key)}: {_python_source(item)}" for key, item in value.items()) + "}"
    if isinstance(value, list | tuple):
        items = ", ".join(_python_source(item) for item in value)
        return f"[{items}]" if isinstance(value, list) else f"({items}{',' if len(value) == 1 else ''})"
    source = repr(value)
    try:
        same = ast.literal_eval(source) == value
    except (ValueError, SyntaxError):
        same = False
    if not same:
        raise ValueError(f"Cannot write {value!r} ({type(value).__name__}) in a zoo config")
    return source


def _base_entry(env_id: str, base_config: str | Path | None) -> dict[str, Any]:
    """The entry of an rl-zoo yaml that rl-zoo3 runs ``env_id`` on (its own, else ``default``; empty without either)."""
    from sb3_hdc.configs import algorithm_config, read_entries

    if base_config is None:
        base_config = algorithm_config("hdcq")
        if not base_config.is_file():
            return {}
    entries = read_entries(base_config)
    return dict(entries.get(env_id, entries.get("default")) or {})


class _RecordingTrial:
    """A stand-in for an optuna trial that records the distribution of each parameter asked for."""

    def __init__(self) -> None:
        self.distributions: dict[str, Any] = {}

    def suggest_float(self, name: str, low: float, high: float, log: bool = False) -> float:
        from optuna.distributions import FloatDistribution

        self.distributions[name] = FloatDistribution(low, high, log=log)
        return low

    def suggest_int(self, name: str, low: int, high: int, log: bool = False) -> int:
        from optuna.distributions import IntDistribution

        self.distributions[name] = IntDistribution(low, high, log=log)
        return low

    def suggest_categorical(self, name: str, choices: list[Any]) -> Any:
        from optuna.distributions import CategoricalDistribution

        self.distributions[name] = CategoricalDistribution(choices)
        return choices[0]


def sampler_distributions(search_space: str = "all", sample_kappa: bool = False) -> dict[str, Any]:
    """The optuna distribution of every parameter :func:`sample_hdcq_params` draws in a search space."""
    trial = _RecordingTrial()
    sample_hdcq_params(trial, n_actions=2, n_envs=1, additional_args={}, search_space=search_space, sample_kappa=sample_kappa)
    return trial.distributions


def entry_params(entry: dict[str, Any], search_space: str = "all", sample_kappa: bool = False) -> dict[str, Any]:
    """
    The sampler's parameters that a zoo_configs entry sets: the inverse of :func:`convert_hdcq_params`,
    for ``--enqueue-entry`` (a sweep's first trial is the entry itself, so the study starts from it).
    Parameters of the search space that the entry leaves to HDCQ's defaults are not set: the sampler
    draws them.

    :param entry: the entry, as in the yaml file (``policy_kwargs`` a ``"dict(...)"`` string or a dict)
    :param search_space: ``"all"`` or ``"q-function"`` (:func:`sample_hdcq_params`)
    :param sample_kappa: the space has ``kappa``
    :return: parameter name -> value, each inside the sampler's distribution
    :raises ValueError: for a value the sampler could not draw (out of its range, not among its choices, a
        schedule string, ``gradient_steps`` other than ``train_freq``, a batch size that is no power of 2)
    """
    policy_kwargs = entry.get("policy_kwargs") or {}
    if isinstance(policy_kwargs, str):
        policy_kwargs = eval(policy_kwargs, {"dict": dict})  # rl-zoo's convention, as configs.load_hyperparameters
    found: dict[str, Any] = {key: entry[key] for key in SAME_NAMED_PARAMS if key in entry}
    if "gamma" in entry:
        found["one_minus_gamma"] = 1 - entry["gamma"]
    if "batch_size" in entry:
        found["batch_size_pow"] = int(entry["batch_size"]).bit_length() - 1
    for key in ("dim", "kappa"):
        if key in policy_kwargs:
            found[key] = policy_kwargs[key]
    if "bandwidth" in (policy_kwargs.get("encoder_kwargs") or {}):
        found["bandwidth"] = policy_kwargs["encoder_kwargs"]["bandwidth"]
    if "alpha" in (entry.get("replay_buffer_kwargs") or {}):
        found["alpha"] = entry["replay_buffer_kwargs"]["alpha"]
    distributions = sampler_distributions(search_space, sample_kappa)
    if "batch_size_pow" in distributions and "batch_size" in entry and 2 ** found["batch_size_pow"] != entry["batch_size"]:
        raise ValueError(f"The entry's batch_size {entry['batch_size']} is no power of 2, which the sampler draws")
    if "train_freq" in distributions and "train_freq" in found and entry.get("gradient_steps", 1) != found["train_freq"]:
        raise ValueError(
            f"The entry's gradient_steps {entry.get('gradient_steps', 1)} differs from its train_freq "
            f"{found['train_freq']}; the sampler ties gradient_steps to train_freq"
        )
    params = {}
    for name, value in found.items():
        if name not in distributions:
            continue  # the search space keeps it from the entry
        distribution = distributions[name]
        if hasattr(distribution, "choices"):
            inside = value in distribution.choices
            accepted = f"one of {list(distribution.choices)}"
        else:
            inside = isinstance(value, (int, float)) and not isinstance(value, bool)
            inside = inside and distribution.low <= value <= distribution.high
            accepted = f"a number in [{distribution.low}, {distribution.high}]"
        if not inside:
            raise ValueError(f"The entry's {name} {value!r} is not a value the sampler draws: it draws {accepted}")
        params[name] = value
    return params


def enqueue_entry(
    storage: str, study_name: str, env_id: str, base_config: str | Path | None, search_space: str, sample_kappa: bool
) -> dict[str, Any]:
    """
    Enqueue the zoo_configs entry an ``-optimize`` run starts from as the study's next trial (creating the
    study, maximizing, as rl-zoo3 does), unless the study holds a trial of these parameters already: so
    each worker of a sweep may pass ``--enqueue-entry``, and the entry is tried once. Start one worker
    first: workers that start at the same moment may each enqueue it.

    :return: the parameters enqueued (or found there)
    """
    import optuna

    params = entry_params(_base_entry(env_id, base_config), search_space, sample_kappa)
    if storage.endswith(".log"):  # a journal file, created where missing, as rl-zoo3 does
        Path(storage).parent.mkdir(parents=True, exist_ok=True)
        opened: Any = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    else:
        opened = storage_url(storage)
    study = optuna.create_study(study_name=study_name, storage=opened, direction="maximize", load_if_exists=True)
    study.enqueue_trial(params, user_attrs={"enqueued": "the zoo_configs entry"}, skip_if_exists=True)
    return params


def best_of(study: Any) -> Any:
    """
    The best finished trial of a maximizing study: the highest value; among trials tied at it (a sweep
    whose best trials all reach a task's ceiling), the one whose reported evaluations (optuna's
    intermediate values) have the highest mean, i.e. the one that got there soonest; then the
    earliest. optuna's own ``best_trial`` takes the first trial at the highest value.
    """
    from optuna.trial import TrialState

    finished = [trial for trial in study.get_trials(deepcopy=False) if trial.state == TrialState.COMPLETE]
    top = max(trial.value for trial in finished)
    tied = [trial for trial in finished if trial.value == top]

    def soonest(trial: Any) -> tuple[float, int]:
        reported = list(trial.intermediate_values.values())
        return (sum(reported) / len(reported) if reported else top, -trial.number)

    return max(tied, key=soonest)


def best_trial_config(
    storage: Any,
    study_name: str,
    env_id: str,
    n_timesteps: int | None = None,
    base_config: str | Path | None = None,
) -> dict[str, dict[str, Any]]:
    """
    The best trial (:func:`best_of`) of an rl-zoo3 sweep of HDCQ (``-optimize``) as a ``zoo_configs`` entry: the entry
    the trials ran on (``env_id``'s entry of ``base_config``) with the trial's hyperparameters
    (:func:`convert_hdcq_params`) in place, as rl-zoo3 ran the trial (the sampled ``policy_kwargs``
    replace the entry's whole, so e.g. a ``kappa`` of the entry is not kept).

    :param storage: the ``--storage`` value of the sweep (see :func:`open_storage`), or an optuna storage
    :param study_name: the ``--study-name`` of the sweep
    :param env_id: the env id of the sweep, the entry's key
    :param n_timesteps: the entry's training budget (default: the base entry's; trials often run
        shorter, with ``-n``)
    :param base_config: the rl-zoo yaml the sweep ran on (its ``-conf``); default ``zoo_configs/hdcq.yml``,
        the wrapper's
    :return: ``{env_id: entry}``, ready for yaml: ``n_timesteps`` and ``policy`` first, ``policy_kwargs``
        as a ``"dict(...)"`` string (rl-zoo's convention)
    :raises ValueError: for an unknown study, one with no finished trial, one that does not maximize
        (rl-zoo3's studies maximize the mean return), a trial that is not of HDCQ's sampler, or no
        ``n_timesteps`` to give the entry
    """
    from optuna.study import StudyDirection
    from optuna.trial import TrialState

    study = load_study(storage, study_name)
    if study.directions != [StudyDirection.MAXIMIZE]:
        directions = [direction.name.lower() for direction in study.directions]
        raise ValueError(
            f"Study {study_name!r} optimizes {directions}, but rl-zoo3 maximizes the mean return: create the study "
            "with direction maximize (optuna create-study --direction maximize), or let rl-zoo3 create it"
        )
    trials = study.get_trials(deepcopy=False)
    finished = [trial for trial in trials if trial.state == TrialState.COMPLETE]
    if not finished:
        states = sorted({trial.state.name.lower() for trial in trials})
        raise ValueError(
            f"Study {study_name!r} has no finished trial yet ({len(trials)} trials{': ' if states else ''}"
            f"{', '.join(states)}): run a sweep on it first (python -m sb3_hdc.zoo train --algo hdcq -optimize ...)"
        )
    best = best_of(study)
    foreign = sorted(set(best.params) - HDCQ_PARAM_NAMES)
    if foreign:
        raise ValueError(
            f"Study {study_name!r}'s best trial (number {best.number}) has parameters {foreign} that HDCQ's sampler "
            "does not draw: is it a sweep of another algorithm?"
        )
    base = _base_entry(env_id, base_config)
    budget = n_timesteps if n_timesteps is not None else base.get("n_timesteps")
    if budget is None:
        raise ValueError(f"The base entry for {env_id} has no n_timesteps: give n_timesteps (-n) for the entry")
    entry: dict[str, Any] = {"n_timesteps": int(float(budget)), "policy": base.get("policy", "HDCPolicy")}
    entry.update({key: value for key, value in base.items() if key not in entry})
    entry.update(convert_hdcq_params(best.params))
    if isinstance(entry.get("policy_kwargs"), dict):
        entry["policy_kwargs"] = _python_source(entry["policy_kwargs"])
    return {env_id: entry}


def _entry_span(lines: list[str], env_id: str) -> tuple[int, int] | None:
    """
    The lines ``[start, end)`` of the block of ``env_id``'s entry in a block-style yaml file: its key
    line and the indented (and blank) lines under it, less trailing blank lines; None if not found.
    """
    key = re.compile(rf"^(?:{re.escape(env_id)}|'{re.escape(env_id)}'|\"{re.escape(env_id)}\")\s*:(?:\s|$)")
    for start, line in enumerate(lines):
        if key.match(line):
            end = start + 1
            while end < len(lines) and (not lines[end].strip() or lines[end][0] in " \t"):
                end += 1
            while end > start + 1 and not lines[end - 1].strip():
                end -= 1
            return start, end
    return None


def _dump_yaml(data: dict[str, Any]) -> str:
    """Block-style yaml of rl-zoo entries, keys in order, Python source (``"dict(...)"``) double-quoted as rl-zoo writes it."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
        return dumper.represent_scalar("tag:yaml.org,2002:str", value, style='"' if "(" in value else None)

    Dumper.add_representer(str, represent_str)
    return yaml.dump(data, Dumper=Dumper, sort_keys=False, default_flow_style=False)


def write_zoo_config(entry: dict[str, dict[str, Any]], path: str | Path, comment: str | None = None) -> Path:
    """
    Merge entries into an rl-zoo yaml file (created if missing): an env id the file has gets its
    block replaced, a new one is appended; the file's other entries, its comments and anchors stay.
    Where a replaced block is one other entries build on (a yaml anchor), the file is written anew
    from its parsed entries instead (every entry as it read, the comments lost), with a warning.

    :param entry: ``{env_id: entry}``, e.g. from :func:`best_trial_config`
    :param path: the yaml file (e.g. ``zoo_configs/hdcq.yml``)
    :param comment: a line written as a comment at the top of each entry written
    :return: the path written
    :raises ValueError: if the file is not an rl-zoo config (a mapping of env ids to entries)
    """
    import yaml

    path = Path(path)
    text = path.read_text() if path.exists() else ""
    try:
        old = yaml.safe_load(text) or {}
    except yaml.YAMLError as error:
        raise ValueError(f"{path} is not valid yaml") from error
    if not isinstance(old, dict):
        raise ValueError(f"{path} is not an rl-zoo config (a mapping of env ids to entries)")
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines[-1] += "\n"
    for env_id, body in entry.items():
        block = _dump_yaml({env_id: body}).splitlines(keepends=True)
        if comment:
            block[1:1] = [f"  # {line}\n" for line in comment.splitlines()]
        span = _entry_span(lines, env_id) if env_id in old else None
        if span is not None:
            lines[span[0] : span[1]] = block
        else:
            lines += (["\n"] if lines and lines[-1].strip() else []) + block
    merged = {**old, **entry}
    new_text = "".join(lines)
    try:
        kept = (yaml.safe_load(new_text) or {}) == merged
    except yaml.YAMLError:  # e.g. an alias to an anchor of a replaced block
        kept = False
    if not kept:
        warnings.warn(
            f"{path}: an entry written was one that others build on (or the file is not block-style yaml); "
            "writing the file anew from its entries, without its comments",
            stacklevel=2,
        )
        new_text = _dump_yaml(merged)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    partial.write_text(new_text)
    os.replace(partial, path)
    return path


def best_main(argv: list[str]) -> None:
    """``python -m sb3_hdc.zoo best --storage URL --study-name NAME --env ENV [--out FILE.yml]``."""
    parser = argparse.ArgumentParser(
        prog="python -m sb3_hdc.zoo best",
        description="Print the best trial of an HDCQ sweep as a zoo_configs entry (and merge it into a yaml file with --out).",
    )
    parser.add_argument("--storage", required=True, help="the sweep's --storage (postgresql://..., sqlite:///..., FILE.log)")
    parser.add_argument("--study-name", required=True, help="the sweep's --study-name")
    parser.add_argument("--env", required=True, help="the sweep's env id, the entry's key")
    parser.add_argument("--out", help="rl-zoo yaml to merge the entry into (e.g. zoo_configs/hdcq.yml)")
    parser.add_argument("-n", "--n-timesteps", type=int, help="the entry's n_timesteps (default: the base entry's)")
    parser.add_argument(
        "-conf", "--conf-file", help="the rl-zoo yaml the sweep ran on (default: zoo_configs/hdcq.yml, the wrapper's)"
    )
    args = parser.parse_args(argv)
    try:
        entry = best_trial_config(args.storage, args.study_name, args.env, args.n_timesteps, args.conf_file)
        best = best_of(load_study(args.storage, args.study_name))
    except (ValueError, FileNotFoundError, ImportError) as error:
        raise SystemExit(f"error: {error}") from error
    comment = f"best trial ({best.number}, value {best.value:g}) of optuna study {args.study_name!r}"
    print(f"# {comment}\n{_dump_yaml(entry)}", end="")
    if args.out:
        write_zoo_config(entry, args.out, comment=comment)
        print(f"Wrote {args.env}'s entry to {args.out}", file=sys.stderr)


def register(search_space: str = "all", sample_kappa: bool = False) -> None:
    """
    Add the HDC algorithms (and HDCQ's hyperparameter sampler) to rl-zoo3's tables.

    :param search_space: what HDCQ's sampler draws (:func:`sample_hdcq_params`): ``"all"`` (default)
        or ``"q-function"``
    :param sample_kappa: the sampler also draws ``kappa`` (default False)
    :raises ValueError: for another ``search_space``
    """
    if search_space not in SEARCH_SPACES:
        raise ValueError(f"--search-space must be one of {list(SEARCH_SPACES)}, not {search_space!r}")
    try:
        import rl_zoo3
    except ImportError as error:  # pragma: no cover - depends on the optional extra
        raise ImportError('rl-zoo3 is not installed: pip install "sb3-hdc[zoo]"') from error
    rl_zoo3.ALGOS.update(OUR_ALGORITHMS)
    import rl_zoo3.utils

    rl_zoo3.utils.ALGOS.update(OUR_ALGORITHMS)
    try:
        import rl_zoo3.hyperparams_opt as hyperparams_opt
    except ImportError:  # pragma: no cover - optuna missing: only -optimize needs it
        return
    hyperparams_opt.HYPERPARAMS_SAMPLER["hdcq"] = functools.partial(
        _sample_hdcq_params_of_worker, search_space=search_space, sample_kappa=sample_kappa
    )
    hyperparams_opt.HYPERPARAMS_CONVERTER["hdcq"] = convert_hdcq_params


def _option(arguments: list[str], *names: str) -> str | None:
    """The value of an option given as ``--name value`` or ``--name=value`` (None if absent)."""
    for i, argument in enumerate(arguments):
        for name in names:
            if argument == name and i + 1 < len(arguments):
                return arguments[i + 1]
            if argument.startswith(f"{name}="):
                return argument.split("=", 1)[1]
    return None


def _scans_env(arguments: list[str]) -> bool:
    """Whether the ``--env`` of rl-zoo3 ``arguments`` observes a stack of scans (a 2-D ``Box``, pivots' encoding)."""
    import gymnasium as gym

    try:
        env = gym.make(_option(arguments, "--env") or "CartPole-v1")
    except gym.error.Error:  # an env of another --gym-packages: rl-zoo3 imports those (and names a wrong id)
        return False
    try:
        space = env.observation_space
        return isinstance(space, gym.spaces.Box) and len(space.shape) == 2
    finally:
        env.close()


def _without_option(arguments: list[str], name: str) -> tuple[list[str], str | None]:
    """``arguments`` without the option ``name`` (``--name value`` or ``--name=value``), and its value (None if absent)."""
    value = _option(arguments, name)
    kept: list[str] = []
    skip = False
    for argument in arguments:
        if skip:
            skip = False
        elif argument == name:
            skip = True
        elif not argument.startswith(f"{name}="):
            kept.append(argument)
    return kept, value


def _without_flag(arguments: list[str], name: str) -> tuple[list[str], bool]:
    """``arguments`` without the flag ``name``, and whether it was there."""
    return [argument for argument in arguments if argument != name], name in arguments


def _with_storage_driver(arguments: list[str]) -> list[str]:
    """rl-zoo3 arguments with the ``--storage`` value (if any) as :func:`storage_url` gives it."""
    arguments = list(arguments)
    for i, argument in enumerate(arguments):
        if argument == "--storage" and i + 1 < len(arguments):
            arguments[i + 1] = storage_url(arguments[i + 1])
        elif argument.startswith("--storage="):
            arguments[i] = "--storage=" + storage_url(argument.split("=", 1)[1])
    return arguments


def _with_defaults(command: str, arguments: list[str]) -> list[str]:
    """
    rl-zoo3 arguments plus, unless given: ``-conf zoo_configs/ALGO.yml`` for ``train`` when the
    algorithm is ours or our file has an entry for the env (otherwise rl-zoo's own configs), and
    ``--gym-packages sb3_hdc.envs``.
    """
    from sb3_hdc.configs import OUR_ALGORITHMS, algorithm_config, read_entries

    arguments = list(arguments)
    given = {a.split("=", 1)[0] for a in arguments}
    if command == "train" and not {"-conf", "--conf-file"} & given:
        algo = _option(arguments, "--algo") or "ppo"
        env_id = _option(arguments, "--env") or "CartPole-v1"
        config = algorithm_config(algo)
        if config.exists() and (algo in OUR_ALGORITHMS or env_id in read_entries(config)):
            arguments += ["-conf", str(config)]
    if "--gym-packages" not in given:
        arguments += ["--gym-packages", "sb3_hdc.envs"]
    return arguments


def main(argv: list[str] | None = None) -> None:
    """``python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments]``, or ``best ...`` (:func:`best_main`)."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in ("train", "enjoy", "best"):
        raise SystemExit(
            "usage: python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments, e.g. --algo hdcq --env CartPole-v1]\n"
            "       python -m sb3_hdc.zoo best --storage URL --study-name NAME --env ENV [--out FILE.yml]"
        )
    if argv[0] == "best":
        best_main(argv[1:])
        return
    try:
        arguments = _with_storage_driver(argv[1:])
    except ImportError as error:
        raise SystemExit(f"error: {error}") from error
    arguments, search_space = _without_option(arguments, "--search-space")
    arguments, enqueue = _without_flag(arguments, "--enqueue-entry")
    storage, study_name = _option(arguments, "--storage"), _option(arguments, "--study-name")
    optimize = argv[0] == "train" and bool({"-optimize", "--optimize-hyperparameters"} & set(arguments))
    if enqueue and not (optimize and storage and study_name):
        raise SystemExit("error: --enqueue-entry needs train -optimize with --storage and --study-name (the study it starts)")
    if optimize and storage is not None:
        create_tables(storage)
    search_space = "all" if search_space is None else search_space
    try:
        sample_kappa = search_space == "q-function" and _scans_env(arguments)
        register(search_space, sample_kappa=sample_kappa)
    except ValueError as error:
        raise SystemExit(f"error: {error}") from error
    arguments = _with_defaults(argv[0], arguments)
    if enqueue:
        env_id = _option(arguments, "--env") or "CartPole-v1"
        try:
            params = enqueue_entry(
                storage, study_name, env_id, _option(arguments, "-conf", "--conf-file"), search_space, sample_kappa
            )
        except ValueError as error:
            raise SystemExit(f"error: --enqueue-entry: {error}") from error
        print(f"The study {study_name!r} starts from {env_id}'s entry: {params}", file=sys.stderr)
    sys.argv = [f"rl_zoo3 {argv[0]}", *arguments]
    if argv[0] == "train":
        import rl_zoo3.train

        rl_zoo3.train.train()
    else:
        import rl_zoo3.enjoy

        rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
