"""
The robot's runtime: a trained HDC policy acting on one LiDAR scan (one frame) at a time, in numpy only.

Importing this package imports numpy and nothing else of the training stack (no torch,
stable-baselines3, gymnasium or pymunk), so it runs where only numpy is installed. Every encoder
kind has its numpy twin (:mod:`sb3_hdc.encoders.registry`), so every model exports.
"""

from sb3_hdc.deploy.controller import HDCController, export
from sb3_hdc.deploy.lidar_adapters import from_laserscan, from_rplidar
from sb3_hdc.deploy.runtime import (
    NumpyCircularEncoder,
    NumpyCorridorEncoder,
    NumpyDiscreteEncoder,
    NumpyLevelEncoder,
    NumpyMultiDiscreteEncoder,
    NumpyNearestAndCircularEncoder,
    NumpyNearestReturnEncoder,
    NumpyRFFEncoder,
    NumpyStreamingActor,
)

__all__ = [
    "HDCController",
    "NumpyCircularEncoder",
    "NumpyCorridorEncoder",
    "NumpyDiscreteEncoder",
    "NumpyLevelEncoder",
    "NumpyMultiDiscreteEncoder",
    "NumpyNearestAndCircularEncoder",
    "NumpyNearestReturnEncoder",
    "NumpyRFFEncoder",
    "NumpyStreamingActor",
    "export",
    "from_laserscan",
    "from_rplidar",
]
