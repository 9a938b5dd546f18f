"""
Argument checks, in one home for the whole package: the algorithms, encoders, buffers, imitation,
the envs, the robot's runtime and the command line.

Every failure names the argument (or option), shows the value given and says what is accepted:
:class:`InvalidTypeError` when the type is wrong (a string for a speed, a float for a count, a bool
for a number), ``ValueError`` when the value is (NaN, out of range). :class:`InvalidTypeError` is a
``TypeError`` and a ``ValueError`` both, so code catching either catches it: SB3 raises ``ValueError``
for some wrong types (``train_freq="4"``), Python raises ``TypeError`` for others. Bools are refused
wherever a number is expected, though Python counts them as integers.

:func:`check_env_action` runs at every env ``step``, so it costs well under a microsecond for the
actions SB3 and gymnasium pass (Python ints and numpy integer scalars).

numpy is all this module imports, so the robot's runtime uses it too.
"""

import math
from collections.abc import Collection, Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np

#: what ``step`` raises before the first ``reset`` (or after a ``reset`` that failed)
NO_EPISODE = "Call reset() before step(): there is no episode to step (reset() was not called, or its last call failed)"
#: what ``step`` raises after the env's own termination
TERMINATED = "The episode has terminated (step() returned terminated=True); call reset() to start a new episode before step()"


class InvalidTypeError(TypeError, ValueError):
    """An argument, option or action of the wrong type: a ``TypeError``, and a ``ValueError`` for code catching those."""


def _given(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _number(value: float) -> str:
    """A bound as a person writes it: integers whole (``4294967295``, not ``4.29497e+09``), other numbers short."""
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def _bounds(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{_number(low)}, {_number(high)}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {_number(low)}"
    if high is not None:
        return f"{'<' if high_open else '<='} {_number(high)}"
    return ""


def check_int(name: str, value: Any, minimum: int | None = None, maximum: int | None = None, accepted: str = "") -> int:
    """
    An integer argument (Python or numpy integer, not a bool or a float: ``1e5`` is a float, pass
    ``100_000`` or ``int(1e5)``).

    :param name: the argument's name, for the message
    :param value: what was given
    :param minimum: smallest value accepted (None: no bound)
    :param maximum: largest value accepted (None: no bound)
    :param accepted: what is accepted, for the message (default from the bounds)
    :return: the value as a Python int
    """
    accepted = accepted or f"an integer {_bounds(minimum, maximum, False, False)}".rstrip()
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InvalidTypeError(f"{name} must be {accepted}, got {_given(value)}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be {accepted}, got {value!r}")
    return int(value)


def check_real(
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """
    A finite real argument (int, float or numpy number, not a bool).

    :param name: the argument's name, for the message
    :param value: what was given
    :param low: lower bound (None: none)
    :param high: upper bound (None: none)
    :param low_open: exclude ``low`` itself
    :param high_open: exclude ``high`` itself
    :return: the value as a Python float
    """
    accepted = f"a finite number {_bounds(low, high, low_open, high_open)}".rstrip()
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InvalidTypeError(f"{name} must be {accepted}, got {_given(value)}")
    number = float(value)
    if (
        not math.isfinite(number)
        or (low is not None and (number <= low if low_open else number < low))
        or (high is not None and (number >= high if high_open else number > high))
    ):
        raise ValueError(f"{name} must be {accepted}, got {value!r}")
    return number


def check_dim(dim: Any) -> int:
    """
    A hypervector dimension ``D``: a positive multiple of 8 (frames are stored bit-packed).

    :return: ``dim`` as a Python int
    """
    accepted = "a positive multiple of 8 (frames are stored bit-packed)"
    if check_int("dim", dim, accepted=accepted) <= 0 or dim % 8 != 0:
        raise ValueError(f"dim must be {accepted}, got {dim!r}")
    return int(dim)


def check_bool(name: str, value: Any) -> bool:
    """A flag: ``True`` or ``False`` (or a numpy bool), not ``1``, ``"yes"`` or None."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidTypeError(f"{name} must be a bool (True or False), got {_given(value)}")
    return bool(value)


def check_choice(name: str, value: Any, choices: Collection[str | None]) -> Any:
    """One of a few strings (``None`` where ``choices`` holds it)."""
    accepted = " or ".join(map(repr, choices))
    if value is not None and not isinstance(value, str):
        raise InvalidTypeError(f"{name} must be {accepted}, got {_given(value)}")
    if value not in choices:
        raise ValueError(f"{name} must be {accepted}, got {value!r}")
    return value


def check_options(options: Any, accepted: Collection[str]) -> Mapping[str, Any]:
    """
    ``reset``'s ``options``: None or a dict whose keys are all in ``accepted``.

    :return: the options (an empty dict for None)
    """
    names = ", ".join(map(repr, accepted))
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidTypeError(f"options must be a dict with the keys {names} (or None), got {_given(options)}")
    unknown = [key for key in options if key not in accepted]
    if unknown:
        raise ValueError(f"unknown option {unknown[0]!r} in options {dict(options)!r}; accepted: {names}")
    return options


def check_env_action(action: Any, n: int) -> int:
    """
    A ``Discrete(n)`` action: a Python int, a numpy integer scalar or a 0-d / one-element integer array
    (what SB3's ``DummyVecEnv`` passes) in ``0..n-1``. Bools and floats (whole ones like ``1.0`` too,
    as ``Discrete.contains`` has it) are refused.

    :return: the action as a Python int
    """
    if isinstance(action, (int, np.integer)) and not isinstance(action, bool):
        value = int(action)
    elif isinstance(action, np.ndarray) and action.dtype.kind in "iu" and action.size == 1 and action.ndim <= 1:
        value = int(action.item())
    else:
        raise InvalidTypeError(
            f"action must be an integer in 0..{n - 1} (a Python int, a numpy integer or a one-element integer array; "
            f"not a bool or a float, not even a whole one like 1.0), got {_given(action)}"
        )
    if 0 <= value < n:
        return value
    raise ValueError(f"action must be an integer in 0..{n - 1}, got {action!r}")
