"""
Potential-based progress shaping for the checkpoint tasks (NAV1, NAV2): a training aid, not a task.

The navigation rewards are sparse (a reward at each checkpoint, the first one about 40 steps of
straight driving from the start), and with 4 cm per step an epsilon-greedy random walk rarely gets
there: on our step budgets neither HDCQ nor DQN saw enough checkpoint rewards to learn (see
``benchmarks/RESULTS.md``). The wrapper adds the shaping term of Ng, Harada and Russell (1999)::

    r'_t = r_t + gamma * Phi(s_(t+1)) - Phi(s_t),        Phi(s) = -coef * |robot(s) - c_t|

with ``c_t`` the checkpoint the robot is heading for when it acts (kept for the whole step, so
passing a checkpoint does not make ``Phi`` jump). Summed over an episode the added terms telescope
to ``gamma^T Phi(s_T) - Phi(s_0)``: the shaped return is the task's, less the start's distance, plus
a term for how close the last state is to its checkpoint. Ng et al. set ``Phi = 0`` at termination,
which makes the policies exactly invariant; we keep ``Phi`` there, because with ``Phi = 0`` a
collision far from the checkpoint pays ``coef * distance`` at once, and in a probe on NAV2 HDCQ
learned to crash. So ending an episode by a collision costs its distance too.

The task's own reward stays in ``info["task_reward"]``. Put :class:`~stable_baselines3.common.monitor.Monitor`
inside this wrapper (as SB3's ``make_vec_env`` and rl-zoo's ``env_wrapper`` do) and the logged
episode returns remain the task's; the experiments score on unwrapped envs.

Used from the zoo configs (``env_wrapper`` of the navigation entries (NAV1, NAV2, NAV2 fixed) of both
``hdcq.yml`` and ``dqn.yml``, so HDCQ and DQN learn from the same reward).
"""

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from envs.world import LidarWorldEnv


class ProgressShaping(gym.Wrapper):
    """
    :param env: a checkpoint task (an env whose ``unwrapped`` has ``checkpoints``, ``next_checkpoint``
        and ``robot``: ``LidarNav1-v0``, ``LidarNav2-v0``)
    :param coef: reward per metre of progress towards the next checkpoint (default 5.0)
    :param gamma: the learner's discount factor (default 0.99)
    """

    def __init__(self, env: gym.Env, coef: float = 5.0, gamma: float = 0.99) -> None:
        super().__init__(env)
        if not isinstance(env.unwrapped, LidarWorldEnv):
            raise ValueError(
                "ProgressShaping needs a checkpoint task (LidarNav1-v0, LidarNav2-v0, LidarNav2Fixed-v0), "
                f"got {type(env.unwrapped).__name__}"
            )
        if not (math.isfinite(coef) and coef >= 0):
            raise ValueError(f"coef must be finite and >= 0, got {coef}")
        if not 0 < gamma <= 1:
            raise ValueError(f"gamma must be in (0, 1], got {gamma}")
        self.coef, self.gamma = float(coef), float(gamma)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        if not hasattr(self.env.unwrapped, "checkpoints"):
            raise ValueError(
                f"ProgressShaping needs a checkpoint task (LidarNav1-v0, LidarNav2-v0, LidarNav2Fixed-v0); "
                f"{type(self.env.unwrapped).__name__} has no checkpoints"
            )
        return observation, info

    def potential(self, checkpoint: np.ndarray) -> float:
        """``Phi = -coef * distance`` from the robot to ``checkpoint``."""
        return -self.coef * float(np.hypot(*(np.asarray(self.env.unwrapped.robot.position) - checkpoint)))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        task = self.env.unwrapped
        checkpoint = np.array(task.checkpoints[min(task.next_checkpoint, len(task.checkpoints) - 1)])
        before = self.potential(checkpoint)
        observation, reward, terminated, truncated, info = self.env.step(action)
        after = self.potential(checkpoint)
        info["task_reward"] = reward
        return observation, float(reward) + self.gamma * after - before, terminated, truncated, info
