"""
sb3-hdc: brain-inspired Hyperdimensional Computing (ReactHD) for Stable-Baselines3.

The training names (``HDCQ``, ``HDCImitation``, the encoders, ...) are imported when first used, so
that ``import sb3_hdc.deploy`` on a robot needs numpy alone: no torch, stable-baselines3, gymnasium or
pymunk. Where gymnasium is installed, ``import sb3_hdc`` registers the robot world's env ids
(``LidarEnv``, ``LidarAvoid-v0``, ...; :mod:`sb3_hdc.envs`) by entry-point strings, which import
nothing of the simulator until an env is made.
"""

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what type checkers and editors see; at run time __getattr__ imports on first use
    from sb3_hdc.buffers import HDCReplayBuffer, HDCReplayBufferSamples, PrioritizedHDCReplayBuffer
    from sb3_hdc.encoders import (
        CircularEncoder,
        CorridorEncoder,
        DiscreteEncoder,
        HDEncoder,
        LevelEncoder,
        MultiDiscreteEncoder,
        NearestAndCircularEncoder,
        NearestReturnEncoder,
        RFFEncoder,
        TemporalWindow,
        make_encoder,
    )
    from sb3_hdc.hdcq import HDCQ, HDCPolicy, StreamingActor
    from sb3_hdc.imitation import BehaviorCloning, HDCImitation, SinglePassHDC

__version__ = "0.1.0"

try:  # the robot's runtime needs no env ids, and may have no gymnasium
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:
    pass
else:
    from sb3_hdc.envs import register_envs

    register_envs()

_HOMES = {
    "HDCReplayBuffer": "sb3_hdc.buffers",
    "HDCReplayBufferSamples": "sb3_hdc.buffers",
    "PrioritizedHDCReplayBuffer": "sb3_hdc.buffers",
    "CircularEncoder": "sb3_hdc.encoders",
    "CorridorEncoder": "sb3_hdc.encoders",
    "DiscreteEncoder": "sb3_hdc.encoders",
    "HDEncoder": "sb3_hdc.encoders",
    "LevelEncoder": "sb3_hdc.encoders",
    "MultiDiscreteEncoder": "sb3_hdc.encoders",
    "NearestAndCircularEncoder": "sb3_hdc.encoders",
    "NearestReturnEncoder": "sb3_hdc.encoders",
    "RFFEncoder": "sb3_hdc.encoders",
    "TemporalWindow": "sb3_hdc.encoders",
    "make_encoder": "sb3_hdc.encoders",
    "HDCQ": "sb3_hdc.hdcq",
    "HDCPolicy": "sb3_hdc.hdcq",
    "StreamingActor": "sb3_hdc.hdcq",
    "BehaviorCloning": "sb3_hdc.imitation",
    "HDCImitation": "sb3_hdc.imitation",
    "SinglePassHDC": "sb3_hdc.imitation",
}

__all__ = [
    "HDCQ",
    "BehaviorCloning",
    "CircularEncoder",
    "CorridorEncoder",
    "DiscreteEncoder",
    "HDCImitation",
    "HDCPolicy",
    "HDCReplayBuffer",
    "HDCReplayBufferSamples",
    "HDEncoder",
    "LevelEncoder",
    "MultiDiscreteEncoder",
    "NearestAndCircularEncoder",
    "NearestReturnEncoder",
    "PrioritizedHDCReplayBuffer",
    "RFFEncoder",
    "SinglePassHDC",
    "StreamingActor",
    "TemporalWindow",
    "make_encoder",
]


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'sb3_hdc' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOMES[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])
