"""
The one crossing from torch tensors to numpy arrays.

A tensor on a GPU cannot become a numpy array where it lies: ``np.asarray(tensor)`` raises for it
(and for one that requires grad). Every place that hands a tensor to numpy goes through
:func:`to_numpy`, which detaches it and moves it to the CPU first. It takes numpy arrays and Python
values too, and it imports numpy only (a tensor is recognised by its ``detach`` method), so the
robot's runtime uses it without torch.
"""

from typing import Any

import numpy as np


def to_numpy(value: Any, dtype: Any = None, copy: bool = False) -> np.ndarray:
    """
    ``value`` as a numpy array: a torch tensor is detached and moved to the CPU first.

    :param value: a torch tensor (on any device), a numpy array, or anything ``np.asarray`` takes
    :param dtype: the array's dtype (default: the value's own)
    :param copy: always return a new array (default: share memory with a CPU tensor or array where possible)
    :return: the array
    """
    if hasattr(value, "detach") and hasattr(value, "cpu"):
        value = value.detach().cpu().numpy()
    return np.array(value, dtype=dtype, copy=True) if copy else np.asarray(value, dtype=dtype)
