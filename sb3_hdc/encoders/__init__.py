"""
Hypervector encoders: observation -> encoded hypervector ``E``. One module per family holds the torch
encoder (training, batched, device-aware); beside it, ``<family>_numpy.py`` holds its numpy twin and file
schema (the robot's runtime). The one registry (:mod:`sb3_hdc.encoders.registry`) maps each kind name to
its twin, which names its torch class; shared geometry lives in :mod:`sb3_hdc.encoders.layout`.

Every encoder splits an observation into ``history`` *frames* (newest first), maps each frame to
a bipolar hypervector ``H`` (:meth:`HDEncoder.encode_frames`) and bundles the frames with
permutation (paper IV-A, last paragraph)::

    E_t = H^t + rho^1(H^(t-1)) + ... + rho^(L-1)(H^(t-L+1)),     rho = cyclic shift by one

``E`` is returned scaled by ``1 / sqrt(L * D)`` so that ``<E, E>`` is about 1 whatever ``D`` and
``L``: the learning rates of HDCQ and HDCImitation then do not depend on the dimension.

Encoders:

- :class:`CircularEncoder`: the paper's circular encoding of LiDAR scans (IV-A).
- :class:`NearestReturnEncoder`: LiDAR scans by the range and bearing of their nearest return
  (ours, for tasks that hinge on one object, such as following a person).
- :class:`NearestAndCircularEncoder`: both of the above side by side (ours: the nearest object plus
  the walls, for avoiding one obstacle in a walled room).
- :class:`CorridorEncoder`: LiDAR scans by the free corridor length in each move direction (ours, for
  navigating maps the learner never saw). It and :class:`NearestReturnEncoder` share
  :class:`ScanFeatureEncoder`: a few numbers per scan, as random Fourier features.
- :class:`RFFEncoder`: random Fourier features for any flat ``Box`` observation.
- :class:`DiscreteEncoder`: one random hypervector per value of a ``Discrete`` observation.
- :class:`LevelEncoder`: the encoding of the older HDC robot work the paper compares against
  (random value hypervector per quantised level, bound to a random position hypervector,
  bundled over features).

The frame hypervectors are what the HDC replay buffers store (bit-packed), and the buffers
rebuild ``E`` from them (:func:`sb3_hdc.hypervectors.twice_positive_counts`). :class:`TemporalWindow`
updates ``E`` incrementally when one new scan arrives (the robot's inference path).
"""

# PLACEHOLDER

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what type checkers see; at run time __getattr__ imports on first use (the twins need no torch)
    from sb3_hdc.encoders.base import HDEncoder, ScanEncoder, TemporalWindow
    from sb3_hdc.encoders.categorical import DiscreteEncoder, MultiDiscreteEncoder
    from sb3_hdc.encoders.categorical_numpy import NumpyDiscreteEncoder, NumpyMultiDiscreteEncoder
    from sb3_hdc.encoders.circular import CircularEncoder
    from sb3_hdc.encoders.circular_numpy import NumpyCircularEncoder
    from sb3_hdc.encoders.combined import NearestAndCircularEncoder
    from sb3_hdc.encoders.combined_numpy import NumpyNearestAndCircularEncoder
    from sb3_hdc.encoders.level import LevelEncoder
    from sb3_hdc.encoders.level_numpy import NumpyLevelEncoder
    from sb3_hdc.encoders.make import AUTO_BY_RANK, ENCODERS, check_observation_space, make_encoder
    from sb3_hdc.encoders.registry import REGISTRY, numpy_encoder, twin_class
    from sb3_hdc.encoders.rff import RFFEncoder
    from sb3_hdc.encoders.rff_numpy import NumpyRFFEncoder
    from sb3_hdc.encoders.scan_features import CorridorEncoder, NearestReturnEncoder, ScanFeatureEncoder
    from sb3_hdc.encoders.scan_features_numpy import NumpyCorridorEncoder, NumpyNearestReturnEncoder
    from sb3_hdc.encoders.twin import NumpyEncoder

#: torch names: their module imports torch; any of them loads every family (``make``), so all are registered as safe
_TORCH_HOMES = {
    "HDEncoder": "base",
    "ScanEncoder": "base",
    "TemporalWindow": "base",
    "CircularEncoder": "circular",
    "NearestReturnEncoder": "scan_features",
    "CorridorEncoder": "scan_features",
    "ScanFeatureEncoder": "scan_features",
    "NearestAndCircularEncoder": "combined",
    "RFFEncoder": "rff",
    "DiscreteEncoder": "categorical",
    "MultiDiscreteEncoder": "categorical",
    "LevelEncoder": "level",
    "AUTO_BY_RANK": "make",
    "ENCODERS": "make",
    "check_observation_space": "make",
    "make_encoder": "make",
}
#: numpy names: the twins, their base and the registry
_NUMPY_HOMES = {
    "NumpyEncoder": "twin",
    "NumpyCircularEncoder": "circular_numpy",
    "NumpyNearestReturnEncoder": "scan_features_numpy",
    "NumpyCorridorEncoder": "scan_features_numpy",
    "NumpyNearestAndCircularEncoder": "combined_numpy",
    "NumpyRFFEncoder": "rff_numpy",
    "NumpyDiscreteEncoder": "categorical_numpy",
    "NumpyMultiDiscreteEncoder": "categorical_numpy",
    "NumpyLevelEncoder": "level_numpy",
    "REGISTRY": "registry",
    "numpy_encoder": "registry",
    "twin_class": "registry",
}

__all__ = [
    "AUTO_BY_RANK",
    "CircularEncoder",
    "CorridorEncoder",
    "DiscreteEncoder",
    "ENCODERS",
    "HDEncoder",
    "LevelEncoder",
    "MultiDiscreteEncoder",
    "NearestAndCircularEncoder",
    "NearestReturnEncoder",
    "NumpyCircularEncoder",
    "NumpyCorridorEncoder",
    "NumpyDiscreteEncoder",
    "NumpyEncoder",
    "NumpyLevelEncoder",
    "NumpyMultiDiscreteEncoder",
    "NumpyNearestAndCircularEncoder",
    "NumpyNearestReturnEncoder",
    "NumpyRFFEncoder",
    "REGISTRY",
    "RFFEncoder",
    "ScanEncoder",
    "ScanFeatureEncoder",
    "TemporalWindow",
    "check_observation_space",
    "make_encoder",
    "numpy_encoder",
    "twin_class",
]


def __getattr__(name: str) -> Any:
    if name in _TORCH_HOMES:
        importlib.import_module(f"{__name__}.make")
        home = _TORCH_HOMES[name]
    elif name in _NUMPY_HOMES:
        home = _NUMPY_HOMES[name]
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
