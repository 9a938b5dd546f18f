"""
Compiled loops (numba, the extra ``fast``), for the few places where the work is a loop over small items that numpy
can only express as a dozen array calls: the robot's single-scan decision (:mod:`sb3_hdc.deploy.kernels`) and the
simulator's LiDAR (:mod:`sb3_hdc.envs.lidar`). Each caller keeps its numpy path for when numba is missing, and its
tests compare the two. numba is imported at the first compilation, not with this module.
"""

import importlib.util
from collections.abc import Callable
from typing import Any

_compiled: dict[tuple[str, str, bool], Callable[..., Any]] = {}


def available() -> bool:
    """Whether numba is installed (the extra ``fast``), so that loops can be compiled."""
    return importlib.util.find_spec("numba") is not None


def compiled(function: Callable[..., Any], exact: bool = False) -> Callable[..., Any]:
    """
    ``function`` compiled with numba. The machine code is cached by numba beside the module's bytecode (its
    ``__pycache__``, or the user's cache folder where that is read-only), so a function is compiled once per
    machine and source version (one to a few seconds) and loaded in a fraction of a second by later processes.

    :param function: a function numba's nopython mode accepts
    :param exact: ``True``: IEEE arithmetic in the written order, so that a loop gives the very bits of the numpy
        expression it mirrors; ``False``: sums may be reassociated and products fused, so that they vectorise
        (their rounding changes, not their meaning). No flag assumes finite values in either case, so a
        function's own checks of its input stay.
    :return: the compiled function
    """
    key = (function.__module__, function.__qualname__, exact)
    if key not in _compiled:
        if not available():
            raise RuntimeError(f"compiling {function.__qualname__} needs numba: pip install sb3-hdc[fast]")
        import numba

        fastmath: bool | set[str] = False if exact else {"reassoc", "contract"}
        _compiled[key] = numba.njit(cache=True, nogil=True, boundscheck=False, fastmath=fastmath)(function)
    return _compiled[key]
