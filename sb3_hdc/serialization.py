"""
Saving and loading without running code from the file.

SB3 writes a model as a zip of a JSON ``data`` entry and torch state dicts, but pickles (cloudpickle)
every attribute JSON cannot hold (spaces, schedules, classes, arrays), and unpickling a crafted file
runs whatever it says. Here every attribute sb3-hdc's models hold is written in a safe, tagged JSON
form and rebuilt from it, the state dicts are read with ``torch.load(weights_only=True)``, and a file
that still holds a pickled entry (one saved by plain SB3, or by a model with a custom class or
callable) is refused unless the caller passes ``trusted=True``. The zip layout stays SB3's.

The tagged forms (``{"__ndarray__": ...}``, ``{"__space__": ...}``, ...) rebuild only numpy arrays,
gymnasium ``Box``/``Discrete``/``MultiDiscrete`` spaces, SB3's schedules and ``TrainFreq``, deques, tuples, and classes
that a module registered as safe (:func:`register_safe_class`), by name. Nothing else is ever imported or called
while loading.

Writes are atomic: a temporary file beside the target, then a rename, so a crash during a save
leaves the previous file whole.
"""

import base64
import io
import json
import os
import pathlib
import tempfile
import zipfile
import zlib
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

FORMAT = "sb3-hdc-safe-1"  # written to the zip's "sb3_hdc_format" entry
PICKLED = ":serialized:"  # SB3's marker of a cloudpickled attribute


class UnsafeFileError(ValueError):
    """A file holds pickled objects, which would run code when loaded."""


#: name a file records -> class, and class -> the name written for it (its public path)
_SAFE_CLASSES: dict[str, type] = {}
_SAFE_NAMES: dict[type, str] = {}


def register_safe_class(cls: type, name: str | None = None) -> type:
    """
    Let files name ``cls``: saving writes ``name`` for it, loading resolves ``name`` to it. Each module
    registers its own classes when it is imported (this module knows no algorithm), so a file can name
    only classes of modules that are loaded, and nothing is ever imported because a file names it.

    :param cls: the class
    :param name: the name files record (default ``module.qualname``; a class that moved registers the
        public path it is imported by, so that files stay the same)
    :return: ``cls`` (usable as a class decorator)
    """
    name = f"{cls.__module__}.{cls.__qualname__}" if name is None else name
    known = _SAFE_CLASSES.get(name)
    if known is not None and known is not cls:
        raise ValueError(f"{name!r} already names the safe class {known!r}; a file name must mean one class")
    _SAFE_CLASSES[name] = cls
    _SAFE_NAMES.setdefault(cls, name)
    return cls


def _register_library_classes() -> None:
    """The torch and SB3 classes a file may name: the baselines' policies, layers, activations and optimizers."""
    import torch.nn as nn
    from stable_baselines3.common import buffers as sb3_buffers
    from stable_baselines3.common import torch_layers
    from stable_baselines3.dqn import policies as dqn_policies

    for cls in (
        dqn_policies.DQNPolicy,
        dqn_policies.CnnPolicy,
        dqn_policies.MultiInputPolicy,
        sb3_buffers.ReplayBuffer,
        torch_layers.FlattenExtractor,
        torch_layers.NatureCNN,
        nn.ReLU,
        nn.Tanh,
        nn.ELU,
        nn.LeakyReLU,
        nn.GELU,
        nn.SiLU,
        nn.Sigmoid,
        th.optim.Adam,
        th.optim.AdamW,
        th.optim.SGD,
        th.optim.RMSprop,
    ):
        register_safe_class(cls)


_LIBRARY_CLASSES_REGISTERED = False


def safe_classes() -> dict[str, type]:
    """The classes a file may name, by the name it records: torch's and SB3's, and those our modules registered."""
    global _LIBRARY_CLASSES_REGISTERED
    if not _LIBRARY_CLASSES_REGISTERED:
        _register_library_classes()
        _LIBRARY_CLASSES_REGISTERED = True
    return dict(_SAFE_CLASSES)


def _safe_name(cls: type) -> str | None:
    """The name a file records for ``cls``, if it is a safe class."""
    safe_classes()
    return _SAFE_NAMES.get(cls)


class _Unsafe(Exception):
    """A value with no safe form (it will be pickled, and the file will need ``trusted=True``)."""


def encode(value: Any) -> Any:
    """
    A JSON-able, tagged form of ``value``.

    :raises _Unsafe: for values with no safe form (custom classes, arbitrary callables, ...)
    """
    from stable_baselines3.common.type_aliases import TrainFreq
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            raise _Unsafe(value)
        array = np.ascontiguousarray(value)
        return {
            "__ndarray__": base64.b64encode(array.tobytes()).decode(),
            "dtype": array.dtype.str,
            "shape": list(array.shape),
        }
    if isinstance(value, spaces.Box):
        return {"__space__": "Box", "low": encode(value.low), "high": encode(value.high), "dtype": np.dtype(value.dtype).str}
    if isinstance(value, spaces.Discrete):
        return {"__space__": "Discrete", "n": int(value.n), "start": int(value.start)}
    if isinstance(value, spaces.MultiDiscrete):
        nvec, start = encode(value.nvec), encode(value.start)
        return {"__space__": "MultiDiscrete", "nvec": nvec, "start": start, "dtype": value.dtype.str}
    if isinstance(value, TrainFreq):
        return {"__train_freq__": [int(value.frequency), value.unit.value]}
    if isinstance(value, FloatSchedule):
        return {"__schedule__": "FloatSchedule", "value_schedule": encode(value.value_schedule)}
    if isinstance(value, LinearSchedule):
        return {"__schedule__": "LinearSchedule", "start": value.start, "end": value.end, "end_fraction": value.end_fraction}
    if isinstance(value, ConstantSchedule):
        return {"__schedule__": "ConstantSchedule", "val": value.val}
    if isinstance(value, deque):
        return {"__deque__": [encode(item) for item in value], "maxlen": value.maxlen}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(item) for item in value]}
    if isinstance(value, list):
        return [encode(item) for item in value]
    if isinstance(value, dict):
        if not all(isinstance(key, str) for key in value) or any(key.startswith("__") or key == PICKLED for key in value):
            raise _Unsafe(value)
        return {key: encode(item) for key, item in value.items()}
    if isinstance(value, th.device):
        return {"__device__": str(value)}
    if isinstance(value, type) and _safe_name(value) is not None:
        return {"__class__": _safe_name(value)}
    raise _Unsafe(value)


def decode(value: Any, where: str = "") -> Any:
    """Rebuild a value written by :func:`encode`; tags name only the forms listed in the module docstring."""
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

    if isinstance(value, list):
        return [decode(item, where) for item in value]
    if not isinstance(value, dict):
        return value
    if "__ndarray__" in value:
        data = base64.b64decode(value["__ndarray__"])
        dtype = np.dtype(value["dtype"])
        if dtype.hasobject:
            raise ValueError(f"{where}: an object array cannot be loaded safely")
        return np.frombuffer(data, dtype=dtype).reshape(value["shape"]).copy()
    if "__space__" in value:
        if value["__space__"] == "Box":
            return spaces.Box(decode(value["low"]), decode(value["high"]), dtype=np.dtype(value["dtype"]))
        if value["__space__"] == "Discrete":
            return spaces.Discrete(int(value["n"]), start=int(value["start"]))
        if value["__space__"] == "MultiDiscrete":
            return spaces.MultiDiscrete(decode(value["nvec"]), dtype=np.dtype(value["dtype"]), start=decode(value["start"]))
        raise ValueError(f"{where}: unknown space {value['__space__']!r}")
    if "__train_freq__" in value:
        frequency, unit = value["__train_freq__"]
        return TrainFreq(int(frequency), TrainFrequencyUnit(unit))
    if "__schedule__" in value:
        kind = value["__schedule__"]
        if kind == "FloatSchedule":
            return FloatSchedule(decode(value["value_schedule"], where))
        if kind == "LinearSchedule":
            return LinearSchedule(float(value["start"]), float(value["end"]), float(value["end_fraction"]))
        if kind == "ConstantSchedule":
            return ConstantSchedule(float(value["val"]))
        raise ValueError(f"{where}: unknown schedule {kind!r}")
    if "__deque__" in value:
        return deque((decode(item, where) for item in value["__deque__"]), maxlen=value["maxlen"])
    if "__tuple__" in value:
        return tuple(decode(item, where) for item in value["__tuple__"])
    if "__device__" in value:
        return th.device(value["__device__"])
    if "__class__" in value:
        name = value["__class__"]
        if name not in safe_classes():
            raise UnsafeFileError(f"{where} names the class {name!r}, which sb3-hdc does not rebuild from a file")
        return safe_classes()[name]
    return {key: decode(item, where) for key, item in value.items()}


# --- zip files ------------------------------------------------------------------------------------


def _with_suffix(path: str | pathlib.Path, suffix: str) -> pathlib.Path:
    """SB3's convention: a path without a suffix gets ``suffix``."""
    path = pathlib.Path(path)
    return path if path.suffix else path.with_suffix(suffix)


def atomic_write(path: str | pathlib.Path, write: Callable[[io.BufferedWriter], None]) -> pathlib.Path:
    """Write through ``write(file)`` to a temporary file beside ``path``, then rename it over ``path``."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as file:
            write(file)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    return path


def encode_data(data: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """
    The ``data`` entry: each attribute in its safe form, or, where it has none, pickled as SB3 does.

    :return: the JSON-able data and the names of the pickled attributes
    """
    import cloudpickle

    encoded, pickled = {}, []
    for key, value in data.items():
        try:
            encoded[key] = encode(value)
        except _Unsafe:
            encoded[key] = {PICKLED: base64.b64encode(cloudpickle.dumps(value)).decode(), "type": type(value).__name__}
            pickled.append(key)
    return encoded, pickled


def write_zip(
    path: str | pathlib.Path,
    data: dict[str, Any],
    params: dict[str, dict[str, th.Tensor]],
    pytorch_variables: dict[str, Any] | None = None,
) -> pathlib.Path:
    """
    Write a model zip in SB3's layout (``data``, ``NAME.pth``, ``pytorch_variables.pth``, version),
    atomically, with every attribute of ``data`` in its safe form where it has one.

    :return: the path written (``.zip`` added where it has no suffix)
    """
    import warnings

    import stable_baselines3

    encoded, pickled = encode_data(data)
    if pickled:
        warnings.warn(
            f"{sorted(pickled)} have no safe form and are pickled: loading this file will need trusted=True",
            stacklevel=3,
        )

    def write(file: Any) -> None:
        with zipfile.ZipFile(file, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("data", json.dumps(encoded, indent=1))
            for name, state in params.items():
                with archive.open(f"{name}.pth", "w", force_zip64=True) as entry:
                    th.save(state, entry)
            if pytorch_variables:
                with archive.open("pytorch_variables.pth", "w", force_zip64=True) as entry:
                    th.save(pytorch_variables, entry)
            archive.writestr("_stable_baselines3_version", stable_baselines3.__version__)
            archive.writestr("sb3_hdc_format", FORMAT)

    if hasattr(path, "write"):  # a file object, as SB3 accepts
        write(path)
        return path  # type: ignore[return-value]
    return atomic_write(_with_suffix(path, ".zip"), write)


def _source(path: str | pathlib.Path | io.IOBase, suffix: str, what: str) -> tuple[pathlib.Path | io.BytesIO, str]:
    """
    What to read a file from, and its name for messages: a path (``suffix`` added where the file has it and the
    path does not, as SB3 does), or the contents of an open file object, read from its position (SB3's ``load``
    takes both; the caller's file is left open).
    """
    if isinstance(path, io.BytesIO):  # read_zip's copy, handed on to read_data_json: used as it is
        return path, "the file object"
    if hasattr(path, "read"):
        return io.BytesIO(path.read()), str(getattr(path, "name", "the file object"))  # type: ignore[union-attr]
    path = pathlib.Path(path)
    if not path.exists() and _with_suffix(path, suffix).exists():
        path = _with_suffix(path, suffix)
    if not path.is_file():
        raise FileNotFoundError(f"No {what} file {path}")
    return path, str(path)


def read_data_json(path: str | pathlib.Path | io.IOBase) -> dict[str, Any]:
    """The raw (undecoded) JSON ``data`` of a model zip (a path or an open file), with clear errors for what is not one."""
    path, shown = _source(path, ".zip", "model")
    if isinstance(path, io.BytesIO):
        path.seek(0)
    try:
        with zipfile.ZipFile(path) as archive:
            if "data" not in archive.namelist():
                raise ValueError(f"{shown} is not a model file: it has no 'data' entry")
            raw = json.loads(archive.read("data").decode())
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{shown} is not a readable model file (truncated or not a model zip): {error}") from error
    if not isinstance(raw, dict):
        raise ValueError(f"{shown} is not a model file: its data is not a JSON object")
    return raw


def pickled_entries(raw: dict[str, Any]) -> list[str]:
    """The attributes of a raw ``data`` JSON that are pickled (and would run code when loaded)."""
    return sorted(key for key, value in raw.items() if isinstance(value, dict) and PICKLED in value)


def read_zip(
    path: str | pathlib.Path | io.IOBase,
    device: th.device | str = "auto",
    trusted: bool = False,
    custom_objects: dict[str, Any] | None = None,
) -> tuple[dict[str, Any], dict[str, dict[str, th.Tensor]], dict[str, Any] | None]:
    """
    Read a model zip safely: ``data`` decoded from its tagged forms, state dicts through
    ``torch.load(weights_only=True)``.

    :param trusted: also unpickle pickled attributes (runs code from the file: only for files you trust)
    :param custom_objects: attributes to use instead of the file's (as SB3's ``custom_objects``)
    :raises UnsafeFileError: for pickled attributes without ``trusted``
    :raises ValueError: for a file that is not a readable model zip
    """
    from stable_baselines3.common.utils import get_device

    path, shown = _source(path, ".zip", "model")
    raw = read_data_json(path)
    custom_objects = custom_objects or {}
    pickled = [key for key in pickled_entries(raw) if key not in custom_objects]
    if pickled and not trusted:
        raise UnsafeFileError(
            f"{shown} holds pickled objects ({', '.join(pickled)}), which would run code when loaded. "
            "sb3-hdc's own saves hold none; pass trusted=True (sb3-hdc: --trusted) only for a file you trust, "
            "e.g. one saved by plain stable-baselines3"
        )
    data: dict[str, Any] = {}
    for key, value in raw.items():
        if key in custom_objects:
            data[key] = custom_objects[key]
        elif key in pickled:
            import cloudpickle

            data[key] = cloudpickle.loads(base64.b64decode(value[PICKLED].encode()))
        else:
            data[key] = decode(value, f"{shown}: {key}")
    device = get_device(device)
    params: dict[str, dict[str, th.Tensor]] = {}
    pytorch_variables = None
    if isinstance(path, io.BytesIO):
        path.seek(0)
    try:
        with zipfile.ZipFile(path) as archive:
            for name in archive.namelist():
                if not name.endswith(".pth"):
                    continue
                with archive.open(name) as entry:
                    loaded = th.load(io.BytesIO(entry.read()), map_location=device, weights_only=True)
                if name == "pytorch_variables.pth":
                    pytorch_variables = loaded
                else:
                    params[name[: -len(".pth")]] = loaded
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, RuntimeError) as error:
        raise ValueError(f"{shown} is not a readable model file (truncated or damaged): {error}") from error
    return data, params, pytorch_variables


def check_finite(params: dict[str, dict[str, th.Tensor]], path: str | pathlib.Path) -> None:
    """Refuse saved tensors with NaN or inf (a model that would act on them is broken)."""
    for name, state in params.items():
        for key, tensor in state.items():
            if isinstance(tensor, th.Tensor) and tensor.is_floating_point() and not th.isfinite(tensor).all():
                raise ValueError(f"{path}: {name}.{key} holds NaN or inf; the saved model is broken")


# --- SB3 algorithms -------------------------------------------------------------------------------


def save_algorithm(
    model: Any, path: str | pathlib.Path, exclude: Iterable[str] | None = None, include: Iterable[str] | None = None
) -> pathlib.Path:
    """SB3's ``BaseAlgorithm.save``, written safely (:func:`write_zip`)."""
    from operator import attrgetter

    data = model.__dict__.copy()
    excluded = set(exclude or []).union(model._excluded_save_params())
    if include is not None:
        excluded = excluded.difference(include)
    state_dicts_names, torch_variable_names = model._get_torch_save_params()
    for torch_var in state_dicts_names + torch_variable_names:
        excluded.add(torch_var.split(".")[0])
    for name in excluded:
        data.pop(name, None)
    data["algorithm"] = type(model).__name__
    pytorch_variables = {name: attrgetter(name)(model) for name in torch_variable_names} if torch_variable_names else None
    return write_zip(path, data, model.get_parameters(), pytorch_variables)


def load_algorithm(
    cls: Any,
    path: str | pathlib.Path,
    env: Any = None,
    device: th.device | str = "auto",
    custom_objects: dict[str, Any] | None = None,
    force_reset: bool = True,
    trusted: bool = False,
    **kwargs: Any,
) -> Any:
    """
    SB3's ``BaseAlgorithm.load`` on :func:`read_zip`: a file for another algorithm, one without
    parameters or with NaN in them is refused by name.
    """
    from stable_baselines3.common.utils import check_for_correct_spaces

    data, params, pytorch_variables = read_zip(path, device=device, trusted=trusted, custom_objects=custom_objects)
    saved_algorithm = data.pop("algorithm", None)
    policy_class = data.get("policy_class")
    accepted = tuple(cls.policy_aliases.values())
    if not (isinstance(policy_class, type) and issubclass(policy_class, accepted)):
        kind = saved_algorithm or getattr(policy_class, "__name__", repr(policy_class)).replace("Policy", "")
        raise ValueError(f"{path} is a {kind} model, not a {cls.__name__} one: load it with {kind}.load")
    if "policy" not in params:
        raise ValueError(f"{path} has no policy parameters (policy.pth): it is not a whole {cls.__name__} model")
    check_finite(params, path)
    for key in ("observation_space", "action_space"):
        if key not in data:
            raise ValueError(f"{path} lacks {key}; it cannot be checked against an env")
    if "policy_kwargs" in kwargs and kwargs["policy_kwargs"] != data.get("policy_kwargs"):
        raise ValueError(
            f"The specified policy kwargs do not equal the stored policy kwargs. Stored: {data.get('policy_kwargs')}, "
            f"specified: {kwargs['policy_kwargs']}"
        )
    if env is not None:
        env = cls._wrap_env(env, data.get("verbose", 0))
        check_for_correct_spaces(env, data["observation_space"], data["action_space"])
        if force_reset:
            data["_last_obs"] = None
        data["n_envs"] = env.num_envs
    model = cls(policy=data["policy_class"], env=env, device=device, _init_setup_model=False)
    model.__dict__.update(data)
    model.__dict__.update(kwargs)
    model._setup_model()
    model.set_parameters(params, exact_match=True, device=device)
    if pytorch_variables is not None:
        from stable_baselines3.common.save_util import recursive_setattr

        for name, value in pytorch_variables.items():
            if value is not None:
                recursive_setattr(model, f"{name}.data", value.data)
    if model.use_sde:
        model.policy.reset_noise()
    return model


# --- replay buffers -------------------------------------------------------------------------------


def save_buffer(buffer: Any, path: str | pathlib.Path | io.IOBase) -> pathlib.Path | io.IOBase:
    """
    Write an HDC replay buffer as an ``.npz`` (read with ``allow_pickle=False``): its arrays, and a
    JSON entry of everything else in its safe form. The name keeps SB3's ``.pkl`` convention, so
    that ``CheckpointCallback``'s files load back.
    """
    from sb3_hdc.sum_tree import SumTree

    state = buffer.__getstate__()  # flushes pending surprises, drops the encoder and the caches
    arrays: dict[str, np.ndarray] = {}
    buffer_class = type(buffer)
    name = _safe_name(buffer_class) or f"{buffer_class.__module__}.{buffer_class.__qualname__}"
    meta: dict[str, Any] = {"__class__": name, "format": FORMAT}
    for key, value in state.items():
        if isinstance(value, np.ndarray):
            arrays[f"array.{key}"] = value
        elif isinstance(value, SumTree):
            arrays[f"sum_tree.{key}"] = value.nodes
            meta[key] = {"__sum_tree__": value.capacity}
        else:
            try:
                meta[key] = encode(value)
            except _Unsafe as error:
                raise ValueError(f"The replay buffer's {key} ({type(value).__name__}) has no safe form") from error
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    if hasattr(path, "write"):  # an open file (SB3's save_replay_buffer takes one): written in place, left open
        np.savez(path, **arrays)
        return path  # type: ignore[return-value]
    return atomic_write(_with_suffix(path, ".pkl"), lambda file: np.savez(file, **arrays))


def load_buffer(path: str | pathlib.Path | io.IOBase, trusted: bool = False) -> Any:
    """
    Read a replay buffer written by :func:`save_buffer`. A pickle (SB3's own format) is refused
    unless ``trusted``, since unpickling runs code from the file.

    :raises UnsafeFileError: for a pickle without ``trusted``
    :raises ValueError: for a file that is not a replay buffer
    """
    from sb3_hdc.sum_tree import SumTree

    path, shown = _source(path, ".pkl", "replay buffer")
    if not zipfile.is_zipfile(path):
        if trusted:
            from stable_baselines3.common.save_util import load_from_pkl

            return load_from_pkl(path)
        raise UnsafeFileError(
            f"{shown} is not an sb3-hdc replay buffer file; if it is a pickle (SB3's format), loading it would run "
            "code from it: pass trusted=True only for a file you trust"
        )
    if isinstance(path, io.BytesIO):
        path.seek(0)
    try:
        with np.load(path, allow_pickle=False) as contents:
            entries = {name: contents[name] for name in contents.files}
        meta = json.loads(entries.pop("meta").tobytes())
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as error:
        raise ValueError(f"{shown} is not a readable replay buffer file (truncated or damaged): {error}") from error
    buffer_class = decode({"__class__": meta.pop("__class__", None)}, shown)
    meta.pop("format", None)
    state: dict[str, Any] = {}
    for key, value in meta.items():
        if isinstance(value, dict) and "__sum_tree__" in value:
            tree = SumTree(int(value["__sum_tree__"]))
            tree.nodes = entries.pop(f"sum_tree.{key}")
            state[key] = tree
        else:
            state[key] = decode(value, f"{shown}: {key}")
    for name, array in entries.items():
        state[name.removeprefix("array.")] = array
    buffer = buffer_class.__new__(buffer_class)
    buffer.__dict__.update(state)
    return buffer


class SafeSaveLoad:
    """
    SB3's ``save``/``load``/``save_replay_buffer``/``load_replay_buffer`` for an ``OffPolicyAlgorithm``,
    without pickle (see the module docstring). Put it first among the bases:
    ``class HDCQ(SafeSaveLoad, OffPolicyAlgorithm)``.
    """

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """
        Save the model's attributes (in safe forms) and parameters to a zip file, atomically.

        :param path: where to save (``.zip`` added without a suffix)
        :param exclude: attributes to leave out, besides the default ones
        :param include: attributes to keep even if excluded by default
        """
        save_algorithm(self, path, exclude, include)  # type: ignore[arg-type]

    @classmethod
    def load(  # type: ignore[override]
        cls,
        path: str | pathlib.Path,
        env: Any = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        trusted: bool = False,
        **kwargs: Any,
    ) -> Any:
        """
        Load a model saved with :meth:`save` (SB3's arguments, plus ``trusted``).

        :param path: the zip file
        :param env: the env to run on (checked against the saved spaces)
        :param device: the device to load onto
        :param custom_objects: attributes to use instead of the file's
        :param print_system_info: ignored (sb3-hdc files carry the SB3 version only)
        :param force_reset: reset the env before training (SB3's default)
        :param trusted: also unpickle pickled attributes, which runs code from the file: only for files
            you trust (e.g. one saved by plain stable-baselines3)
        :param kwargs: attributes to change when loading
        """
        return load_algorithm(cls, path, env, device, custom_objects, force_reset, trusted, **kwargs)

    def save_replay_buffer(self, path: str | pathlib.Path) -> None:
        """
        Save the replay buffer without pickle (:func:`save_buffer`), atomically.

        :param path: the file (``.pkl`` added without a suffix, as SB3 does)
        """
        if self.replay_buffer is None:  # type: ignore[attr-defined]
            raise ValueError("The model has no replay buffer to save")
        save_buffer(self.replay_buffer, path)  # type: ignore[attr-defined]

    def load_replay_buffer(self, path: str | pathlib.Path, truncate_last_traj: bool = True, trusted: bool = False) -> None:
        """
        Load a replay buffer saved with :meth:`save_replay_buffer`. It must be this model's kind of
        buffer, for its spaces and envs, and filled with its encoder (same bases, dimension and
        history); otherwise the load is refused and the model keeps its own buffer, untouched.

        :param path: the file
        :param truncate_last_traj: SB3's argument for ``HerReplayBuffer``; unused
        :param trusted: accept a pickle (runs code from the file)
        """
        buffer = load_buffer(path, trusted=trusted)
        expected = self.replay_buffer_class  # type: ignore[attr-defined]
        if not isinstance(buffer, expected):
            raise ValueError(f"{path} holds a {type(buffer).__name__}; this model uses a {expected.__name__}")
        for name in ("observation_space", "action_space"):
            if getattr(buffer, name) != getattr(self, name):
                raise ValueError(
                    f"{path} holds transitions of another env: its {name} is {getattr(buffer, name)}, "
                    f"the model's is {getattr(self, name)}"
                )
        if buffer.n_envs != self.n_envs:  # type: ignore[attr-defined]
            raise ValueError(f"{path} holds transitions of {buffer.n_envs} envs; the model runs {self.n_envs}")  # type: ignore[attr-defined]
        buffer.device = self.device  # type: ignore[attr-defined]
        if hasattr(buffer, "attach"):  # raises, before anything of the model changes, for another encoder
            buffer.attach(self.policy.encoder, getattr(self, "_surprise", None))  # type: ignore[attr-defined]
        self.replay_buffer = buffer
