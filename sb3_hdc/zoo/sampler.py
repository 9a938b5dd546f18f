"""
HDCQ's hyperparameter sampler for rl-zoo3's ``-optimize``, its converter back from optuna's
parameters, and :func:`register`, which adds both (and the HDC algorithms) to rl-zoo3's tables.
The inverse of the converter, :func:`entry_params`, gives the parameters of a zoo_configs entry, so
that a sweep can start from the entry (``--enqueue-entry``).
"""

import functools
import os
import socket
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
