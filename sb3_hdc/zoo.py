"""
Run rl-zoo3 with the HDC algorithms registered (rl-zoo3 has no plugin mechanism).

.. code-block:: bash

    pip install "sb3-hdc[zoo]"
    python -m sb3_hdc.zoo train --algo hdcq --env LidarNav2-v0
    python -m sb3_hdc.zoo enjoy --algo hdcq --env LidarNav2-v0 -f logs/ --no-render
    # a hyperparameter sweep that several machines share through optuna's storage
    python -m sb3_hdc.zoo train --algo hdcq --env CartPole-v1 -optimize --n-trials 50 \
        --storage sqlite:///hdcq.db --study-name hdcq-cartpole

Everything after ``train`` / ``enjoy`` goes to rl-zoo3's own command line. What the wrapper adds
unless given: ``-conf zoo_configs/ALGO.yml`` (our configs, for ``train``) and
``--gym-packages envs`` (the robot world). ``-optimize`` samples HDCQ's hyperparameters with
:func:`sample_hdcq_params`.
"""

import sys
from typing import Any

from sb3_hdc.hdcq import HDCQ

ALGOS = {"hdcq": HDCQ}


def sample_hdcq_params(trial: Any, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """
    rl-zoo3's sampler for HDCQ (``-optimize``): the closed-form step and how it is averaged
    (``average_per_action``), the hypervector dimension and encoder bandwidth, the priority
    exponent, and DQN's schedule parameters.

    It samples a bandwidth, which the RFF and circular encoders take: use it on ``Box``
    observations (LiDAR tasks, classic control). rl-zoo3 replaces the config's ``policy_kwargs``
    with the sampled ones, so a trial runs with the default ``kappa`` and ``history``.

    :param trial: the optuna trial
    :return: HDCQ constructor arguments
    """
    params = {
        "learning_rate": trial.suggest_float("learning_rate", 0.01, 1.0, log=True),
        "dim": trial.suggest_categorical("dim", [2048, 4096, 10000]),
        "bandwidth": trial.suggest_float("bandwidth", 0.05, 5.0, log=True),
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.001, 0.05, log=True),
        "batch_size_pow": trial.suggest_int("batch_size_pow", 5, 8),
        "train_freq": trial.suggest_categorical("train_freq", [1, 4, 8, 16]),
        "target_update_interval": trial.suggest_int("target_update_interval", 50, 5000, log=True),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.0, 0.1),
        "alpha": trial.suggest_float("alpha", 0.0, 1.0),
        "average_per_action": trial.suggest_categorical("average_per_action", [False, True]),
    }
    return convert_hdcq_params(params)


def convert_hdcq_params(params: dict[str, Any]) -> dict[str, Any]:
    """The optuna parameters of :func:`sample_hdcq_params` as HDCQ constructor arguments."""
    hyperparameters = {
        key: params[key]
        for key in (
            "learning_rate",
            "train_freq",
            "target_update_interval",
            "exploration_fraction",
            "exploration_final_eps",
            "average_per_action",
        )
        if key in params
    }
    if "one_minus_gamma" in params:
        hyperparameters["gamma"] = 1 - params["one_minus_gamma"]
    if "batch_size_pow" in params:
        hyperparameters["batch_size"] = 2 ** params["batch_size_pow"]
    if "train_freq" in params:
        hyperparameters["gradient_steps"] = params["train_freq"]  # one update per step on average
    policy_kwargs: dict[str, Any] = {}
    if "dim" in params:
        policy_kwargs["dim"] = params["dim"]
    if "bandwidth" in params:
        policy_kwargs["encoder_kwargs"] = {"bandwidth": params["bandwidth"]}
    if policy_kwargs:
        hyperparameters["policy_kwargs"] = policy_kwargs
    if "alpha" in params:
        hyperparameters["replay_buffer_kwargs"] = {"alpha": params["alpha"]}
    return hyperparameters


def register() -> None:
    """Add the HDC algorithms (and HDCQ's hyperparameter sampler) to rl-zoo3's tables."""
    try:
        import rl_zoo3
    except ImportError as error:  # pragma: no cover - depends on the optional extra
        raise ImportError('rl-zoo3 is not installed: pip install "sb3-hdc[zoo]"') from error
    rl_zoo3.ALGOS.update(ALGOS)
    import rl_zoo3.utils

    rl_zoo3.utils.ALGOS.update(ALGOS)
    try:
        import rl_zoo3.hyperparams_opt as hyperparams_opt
    except ImportError:  # pragma: no cover - optuna missing: only -optimize needs it
        return
    hyperparams_opt.HYPERPARAMS_SAMPLER["hdcq"] = sample_hdcq_params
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


def _with_defaults(command: str, arguments: list[str]) -> list[str]:
    """
    rl-zoo3 arguments plus, unless given: ``-conf zoo_configs/ALGO.yml`` for ``train`` when the
    algorithm is ours or our file has an entry for the env (otherwise rl-zoo's own configs), and
    ``--gym-packages envs``.
    """
    import yaml

    from sb3_hdc.experiment import config_dir

    arguments = list(arguments)
    given = {a.split("=", 1)[0] for a in arguments}
    if command == "train" and not {"-conf", "--conf-file"} & given:
        algo = _option(arguments, "--algo") or "ppo"
        env_id = _option(arguments, "--env") or "CartPole-v1"
        config = config_dir() / f"{algo}.yml"
        if config.exists() and (algo in ALGOS or env_id in (yaml.safe_load(config.read_text()) or {})):
            arguments += ["-conf", str(config)]
    if "--gym-packages" not in given:
        arguments += ["--gym-packages", "envs"]
    return arguments


def main(argv: list[str] | None = None) -> None:
    """``python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments]``."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in ("train", "enjoy"):
        raise SystemExit("usage: python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments, e.g. --algo hdcq --env CartPole-v1]")
    register()
    sys.argv = [f"rl_zoo3 {argv[0]}", *_with_defaults(argv[0], argv[1:])]
    if argv[0] == "train":
        import rl_zoo3.train

        rl_zoo3.train.train()
    else:
        import rl_zoo3.enjoy

        rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
