"""
Thread use of the HDC learners.

HDC's operations are small (a few ``D``-long vectors, or a mini-batch of them), so torch's extra
intra-op threads mostly wait on each other, and on a machine with other work running they wait for
a free core: HDCQ on ``LidarEnv`` ran 3x slower at torch's default two threads beside one other
CPU-bound process than at one thread. HDCQ and HDCImitation therefore run their ``learn`` and
``predict`` with ``n_threads`` (default 1) threads and give the caller's setting back afterwards:
nothing in a user's global torch settings changes.
"""

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import wraps
from typing import Any, TypeVar

import torch as th

from sb3_hdc.checks import check_int

Method = TypeVar("Method", bound=Callable[..., Any])


def check_n_threads(n_threads: int | None) -> int | None:
    """``n_threads``: None or a positive integer (:func:`sb3_hdc.checks.check_int`), as a Python int."""
    if n_threads is None:
        return None
    return check_int("n_threads", n_threads, minimum=1, accepted="a positive integer or None (leave torch's setting alone)")


@contextmanager
def torch_threads(n_threads: int | None) -> Iterator[None]:
    """
    Run a block with torch's intra-op thread count set to ``n_threads``, then restore the caller's.

    :param n_threads: threads for the block; None leaves torch's setting as it is
    """
    previous = th.get_num_threads()
    if n_threads is None or n_threads == previous:
        yield
        return
    th.set_num_threads(n_threads)
    try:
        yield
    finally:
        th.set_num_threads(previous)


def with_own_threads(method: Method) -> Method:
    """Decorator: run a learner's method under :func:`torch_threads` of its ``n_threads`` attribute."""

    @wraps(method)
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
        with torch_threads(getattr(self, "n_threads", None)):
            return method(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]
