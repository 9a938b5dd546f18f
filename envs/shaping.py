"""
Potential-based progress shaping for the checkpoint tasks (NAV1, NAV2): a training aid, not a task.

The navigation rewards are sparse (a reward at each checkpoint, the first one about 40 steps of
straight driving from the start), and with 4 cm per step an epsilon-greedy random walk rarely gets
there: on our step budgets neither HDCQ nor DQN saw enough checkpoint rewards to learn. The
wrapper adds the shaping term of Ng, Harada and Russell (1999)::

    r'_t = r_t + gamma * Phi(s_(t+1)) - Phi(s_t)
    Phi(s) = -coef * (|robot - c_k| + |c_(k+1) - c_k| + ... + |c_last - c_(last-1)|)

with ``k`` the next checkpoint in state ``s``: ``-Phi / coef`` is the distance still to go along
the checkpoints. ``Phi`` is a function of the state (position and ``k``), so passing a checkpoint
does not make it jump (by at most twice the checkpoint radius), and the discounted sum of the added
terms over an episode telescopes to ``gamma^T Phi(s_T) - Phi(s_0)``.

Ng et al. also set ``Phi = 0`` in terminal states, which makes the optimal policies exactly those
of the task. We keep ``Phi`` there: with ``Phi = 0`` a collision far from the goal pays
``coef * distance to go`` at once, and in a probe on NAV2 HDCQ learned to crash. So an episode
that ends by a collision also pays for the distance it left, which the task does not ask; the
learner is otherwise told, every step, whether it got closer.

The task's own reward stays in ``info["task_reward"]``. Put
:class:`~stable_baselines3.common.monitor.Monitor` inside this wrapper (as SB3's ``make_vec_env``,
rl-zoo's ``env_wrapper`` and :func:`sb3_hdc.experiment.make_training_env` do) and the logged episode
returns remain the task's. ``sb3-hdc`` and the report evaluate on the unwrapped env; rl-zoo's own
evaluation and ``enjoy`` wrap their env too, so their returns are shaped.

Used from the zoo configs (``env_wrapper`` of the navigation entries of both ``hdcq.yml`` and
``dqn.yml``, so HDCQ and DQN learn from the same reward).
"""

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from envs.world import LidarWorldEnv


class ProgressShaping(gym.Wrapper):
    """
    :param env: a checkpoint task (``LidarNav1-v0``, ``LidarNav2-v0``, ``LidarNav2Fixed-v0``: an env
        whose ``unwrapped`` has ``checkpoints``, ``next_checkpoint`` and ``robot`` after reset)
    :param coef: reward per metre of progress along the checkpoints (default 5.0)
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
        self._to_go = np.zeros(1)  # per checkpoint: the path length from it to the last one

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        if not hasattr(self.env.unwrapped, "checkpoints"):
            raise ValueError(
                "ProgressShaping needs a checkpoint task (LidarNav1-v0, LidarNav2-v0, LidarNav2Fixed-v0); "
                f"{type(self.env.unwrapped).__name__} has no checkpoints"
            )
        checkpoints = np.asarray(self.env.unwrapped.checkpoints, dtype=np.float64)
        legs = np.hypot(*np.diff(checkpoints, axis=0).T)
        self._to_go = np.concatenate([np.cumsum(legs[::-1])[::-1], [0.0]])
        return observation, info

    def potential(self) -> float:
        """``Phi`` of the current state: ``-coef`` times the distance still to go along the checkpoints."""
        task = self.env.unwrapped
        k = min(task.next_checkpoint, len(task.checkpoints) - 1)
        distance = float(np.hypot(*(np.asarray(task.robot.position) - task.checkpoints[k])))
        return -self.coef * (distance + float(self._to_go[k]))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        before = self.potential()
        observation, reward, terminated, truncated, info = self.env.step(action)
        info["task_reward"] = reward
        return observation, float(reward) + self.gamma * self.potential() - before, terminated, truncated, info
