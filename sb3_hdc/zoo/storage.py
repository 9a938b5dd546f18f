"""
The optuna storage of a sweep, named by rl-zoo3's ``--storage``: an SQLAlchemy URL of optuna's RDB
storage (``postgresql://...``, ``sqlite:///file.db``) or a path ending in ``.log`` for optuna's
journal file. Opening it with a PostgreSQL driver that is installed, creating optuna's tables where
several workers start at once, and loading a study, with the URL's password kept out of messages.
"""

import random
import re
import time
from pathlib import Path
from typing import Any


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
