"""
zoo_configs entries and the sweeps run on them: the entry a sweep starts from as its first trial
(:func:`enqueue_entry`), a sweep's best trial as an entry (:func:`best_of`, :func:`best_trial_config`),
and entries merged into an rl-zoo yaml file (:func:`write_zoo_config`).
"""

import ast
import os
import re
import warnings
from pathlib import Path
from typing import Any

from sb3_hdc.zoo.sampler import HDCQ_PARAM_NAMES, convert_hdcq_params, entry_params
from sb3_hdc.zoo.storage import load_study, storage_url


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


def entries_yaml(data: dict[str, Any]) -> str:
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
        block = entries_yaml({env_id: body}).splitlines(keepends=True)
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
        new_text = entries_yaml(merged)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    partial.write_text(new_text)
    os.replace(partial, path)
    return path
