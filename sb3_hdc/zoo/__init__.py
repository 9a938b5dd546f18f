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

Everything after ``train`` / ``enjoy`` that is not the wrapper's own goes to rl-zoo3's command line
as it was given. What the wrapper adds unless given: ``-conf zoo_configs/ALGO.yml`` (our configs, for
``train``) and ``--gym-packages sb3_hdc.envs`` (the robot world). ``-optimize`` samples HDCQ's
hyperparameters with :func:`sample_hdcq_params` (``--search-space q-function``, the wrapper's own
option: only those of HDCQ's Q-function, keeping the entry's schedule) and notes on each trial which
worker ran it (the user attribute ``"worker"``, ``host:pid``); ``--enqueue-entry`` (ours too) makes
the config entry itself the study's first trial (:func:`enqueue_entry`), so that a sweep starts from
it. ``--storage`` is what rl-zoo3 takes: an SQLAlchemy URL for optuna's RDB storage
(``postgresql://...``, which needs ``psycopg2``; ``sqlite:///file.db``), or a path ending in ``.log``
for optuna's journal file. ``best`` is ours: :func:`best_trial_config` and :func:`write_zoo_config`.
A refusal of the wrapper's (an option, a study it cannot read) exits with status 2, as ``sb3-hdc``'s.

Its parts: :mod:`sb3_hdc.zoo.sampler` (HDCQ's sampler and converter, registered in rl-zoo3's tables),
:mod:`sb3_hdc.zoo.storage` (optuna's storage and studies), :mod:`sb3_hdc.zoo.entries` (zoo_configs
entries from and into sweeps, written into yaml files) and :mod:`sb3_hdc.zoo.command` (the command).
"""

from sb3_hdc.zoo.command import main
from sb3_hdc.zoo.entries import best_of, best_trial_config, enqueue_entry, entries_yaml, write_zoo_config
from sb3_hdc.zoo.sampler import (
    BANDWIDTH_RANGE,
    HDCQ_PARAM_NAMES,
    SAME_NAMED_PARAMS,
    SEARCH_SPACES,
    convert_hdcq_params,
    entry_params,
    register,
    sample_hdcq_params,
    sampler_distributions,
    worker_name,
)
from sb3_hdc.zoo.storage import create_tables, load_study, open_storage, storage_url

__all__ = [
    "BANDWIDTH_RANGE",
    "HDCQ_PARAM_NAMES",
    "SAME_NAMED_PARAMS",
    "SEARCH_SPACES",
    "best_of",
    "best_trial_config",
    "convert_hdcq_params",
    "create_tables",
    "enqueue_entry",
    "entries_yaml",
    "entry_params",
    "load_study",
    "main",
    "open_storage",
    "register",
    "sample_hdcq_params",
    "sampler_distributions",
    "storage_url",
    "worker_name",
    "write_zoo_config",
]
