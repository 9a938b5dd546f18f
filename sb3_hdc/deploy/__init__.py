"""
The robot's runtime: a trained HDC policy acting on one LiDAR scan at a time, in numpy only.

Importing this package imports numpy and nothing else of the training stack (no torch,
stable-baselines3, gymnasium or pymunk), so it runs where only numpy is installed.
"""

from sb3_hdc.deploy.controller import HDCController, export
from sb3_hdc.deploy.runtime import (
    NumpyCircularEncoder,
    NumpyNearestAndCircularEncoder,
    NumpyNearestReturnEncoder,
    NumpyStreamingActor,
)

__all__ = [
    "HDCController",
    "NumpyCircularEncoder",
    "NumpyNearestAndCircularEncoder",
    "NumpyNearestReturnEncoder",
    "NumpyStreamingActor",
    "export",
]
