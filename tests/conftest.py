import gymnasium as gym
import pytest

import sb3_hdc  # noqa: F401  (registers the package's envs)
from tests.lidar_stub import StubLidarEnv


@pytest.fixture
def lidar_env() -> StubLidarEnv:
    """A small LiDAR-shaped env (3 scans of 72 beams) for fast algorithm tests."""
    return gym.wrappers.TimeLimit(StubLidarEnv(), max_episode_steps=50)  # type: ignore[return-value]
