import gymnasium as gym
import pytest

import sb3_hdc  # noqa: F401  (registers the package's envs)
from tests.lidar_stub import StubLidarEnv

STUB_ID = "LidarEnv"

# Until the robot world lands, "LidarEnv" is the LiDAR-shaped stand-in of the tests.
if STUB_ID not in gym.registry:
    gym.register(STUB_ID, entry_point="tests.lidar_stub:StubLidarEnv", max_episode_steps=50)


@pytest.fixture
def lidar_env() -> StubLidarEnv:
    return gym.wrappers.TimeLimit(StubLidarEnv(), max_episode_steps=50)  # type: ignore[return-value]
