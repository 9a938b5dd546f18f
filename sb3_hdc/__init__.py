"""sb3-hdc: brain-inspired Hyperdimensional Computing (ReactHD) for Stable-Baselines3."""

import envs as _envs  # registers the package's gymnasium environments
from sb3_hdc.buffers import HDCReplayBuffer, HDCReplayBufferSamples, PrioritizedHDCReplayBuffer
from sb3_hdc.encoders import (
    CircularEncoder,
    DiscreteEncoder,
    HDEncoder,
    LevelEncoder,
    RFFEncoder,
    TemporalWindow,
    make_encoder,
)
from sb3_hdc.hdcq import HDCQ, HDCPolicy, StreamingActor
from sb3_hdc.imitation import BehaviorCloning, HDCImitation, SinglePassHDC

__version__ = "0.1.0"

__all__ = [
    "HDCQ",
    "BehaviorCloning",
    "CircularEncoder",
    "DiscreteEncoder",
    "HDCImitation",
    "HDCPolicy",
    "HDCReplayBuffer",
    "HDCReplayBufferSamples",
    "HDEncoder",
    "LevelEncoder",
    "PrioritizedHDCReplayBuffer",
    "RFFEncoder",
    "SinglePassHDC",
    "StreamingActor",
    "TemporalWindow",
    "make_encoder",
]
del _envs
