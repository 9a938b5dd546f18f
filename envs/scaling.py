"""
Range scaling for learners that take raw inputs: the LiDAR observation divided by its upper bound.

The HDC encoders scale each beam by the observation space's bound (``max_range``, 12 m) before
encoding; SB3's ``MlpPolicy`` takes the observation as it is, so DQN saw ranges of 0-12 m where
HDCQ saw 0-1. ``dqn.yml``'s LiDAR entries put :class:`ScaleRanges` on DQN's env (training and
evaluation, ``sb3_hdc.experiment.make_eval_env``), so both learners see the same scale.
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class ScaleRanges(gym.ObservationWrapper):
    """
    Divide a ``Box`` observation by its finite upper bound, to ``[low / high, 1]`` (``[0, 1]`` for LiDAR ranges).

    :param env: an env with a ``Box`` observation space whose upper bound is finite and positive
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"ScaleRanges takes a Box observation space, got {space}")
        high = np.asarray(space.high, dtype=np.float64)
        if not (np.all(np.isfinite(high)) and np.all(high > 0)):
            raise ValueError("ScaleRanges needs a finite, positive upper bound on every observation element")
        self.scale = (1.0 / high).astype(np.float32)
        self.observation_space = spaces.Box(
            (space.low * self.scale).astype(np.float32), np.ones(space.shape, np.float32), space.shape, np.float32
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return (np.asarray(observation, dtype=np.float32) * self.scale).astype(np.float32, copy=False)
