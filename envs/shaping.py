"""
Progress shaping for the checkpoint tasks (NAV1, NAV2): a training aid, not a task.

The navigation rewards are sparse (a reward at each checkpoint, the first one about 40 steps of
straight driving from the start), and with 4 cm per step an epsilon-greedy random walk rarely gets
there: on our step budgets neither HDCQ nor DQN saw enough checkpoint rewards to learn. The
wrapper adds, at every step, the progress made towards the checkpoint ``c_k`` the robot is heading
for when it acts, as a potential difference (Ng, Harada and Russell, 1999)::

    r'_t = r_t + gamma * Phi_k(s_(t+1)) - Phi_k(s_t),        Phi_k(s) = -coef * |robot(s) - c_k|

``k`` is read before the step and kept for it. Within a leg the added terms telescope. When a
checkpoint is passed the next step measures from the next one, so the potential is re-based: that
amounts to a bonus of about ``coef`` times the next leg's length at each pass, in the spirit of the
paper's rewards "when passing each corner of major objects to help navigation". It is therefore a
progress reward, not an exactly policy-invariant potential: the shaped return of an episode is the
task's plus the progress made on each leg it started. It cannot be farmed (checkpoints are passed
in order, once each) and it keeps the potential at termination, so a collision pays for the
distance it left.

``towards="goal"`` measures progress towards the goal instead, in a straight line (NAV2 only): a fixed
potential ``Phi(s) = -coef * |robot(s) - goal|``, so exactly Ng et al.'s shaping, with no re-basing.
On drawn maps the checkpoints (the turning points of the env's shortest path) are not in the LiDAR
observation, while the goal sits up-right of the start in every map and the walls place the robot:
a rule that sees obstacles only through the scan and aims at 45 degrees throughout reaches the goal
on 42% of the learners' drawn-map evaluation episodes, return 1.13 (``benchmarks/nav2_ceiling.py``).
Checkpoint progress then rewards a direction the learner cannot see; goal progress rewards what that
rule does. It did not carry over to learning: in a 20k-step probe of HDCQ's drawn-map entry (tuning
seeds 1 and 2, ``benchmarks/sweep.py``) it gave a final return of 0.33 (0.15 and 0.50; always stop
scores about 0.1), no clear gain over checkpoint progress (0.23 on the report's seeds), so the configs
keep the default.

Two alternatives lost in 20k-step HDCQ probes on NAV1 and the fixed NAV2 map: a true potential
(``-coef`` times the distance still to go along all checkpoints; coef 1 and 5) drove faster but
crashed after the second checkpoint (task return 0 on NAV2 against 0.5-1.0 with this one), and
``Phi = 0`` at termination paid ``coef * distance`` for an early crash, which HDCQ learned to seek.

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

from sb3_hdc.envs.world import LidarWorldEnv


class ProgressShaping(gym.Wrapper):
    """
    :param env: a checkpoint task (``LidarNav1-v0``, ``LidarNav2-v0``, ``LidarNav2Fixed-v0``: an env
        whose ``unwrapped`` has ``checkpoints``, ``next_checkpoint`` and ``robot`` after reset)
    :param coef: reward per metre of progress towards the next checkpoint (default 5.0)
    :param gamma: the learner's discount factor (default 0.99)
    :param towards: ``"checkpoint"`` (the default): progress towards the next checkpoint, re-based at
        each pass; ``"goal"``: progress towards the task's goal in a straight line (a task with a
        ``goal``: ``LidarNav2-v0``, ``LidarNav2Fixed-v0``)
    """

    TOWARDS = ("checkpoint", "goal")

    def __init__(self, env: gym.Env, coef: float = 5.0, gamma: float = 0.99, towards: str = "checkpoint") -> None:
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
        if towards not in self.TOWARDS:
            raise ValueError(f"towards must be one of {self.TOWARDS}, got {towards!r}")
        self.coef, self.gamma, self.towards = float(coef), float(gamma), towards

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        if not hasattr(self.env.unwrapped, "checkpoints"):
            raise ValueError(
                "ProgressShaping needs a checkpoint task (LidarNav1-v0, LidarNav2-v0, LidarNav2Fixed-v0); "
                f"{type(self.env.unwrapped).__name__} has no checkpoints"
            )
        if self.towards == "goal" and getattr(self.env.unwrapped, "goal", None) is None:
            raise ValueError(
                "ProgressShaping(towards='goal') needs a task with a goal (LidarNav2-v0, LidarNav2Fixed-v0); "
                f"{type(self.env.unwrapped).__name__} has none (use towards='checkpoint')"
            )
        return observation, info

    def heading_for(self) -> int:
        """Index ``k`` of the checkpoint the robot is heading for (the last one once all are passed)."""
        task = self.env.unwrapped
        return min(task.next_checkpoint, len(task.checkpoints) - 1)

    def potential(self, k: int) -> float:
        """``Phi_k``: ``-coef`` times the distance from the robot to checkpoint ``k`` (to the goal, whatever
        ``k``, with ``towards="goal"``)."""
        task = self.env.unwrapped
        target = task.goal if self.towards == "goal" else task.checkpoints[k]
        return -self.coef * float(np.hypot(*(np.asarray(task.robot.position) - target)))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        k = self.heading_for()
        before = self.potential(k)
        observation, reward, terminated, truncated, info = self.env.step(action)
        info["task_reward"] = reward
        return observation, float(reward) + self.gamma * self.potential(k) - before, terminated, truncated, info
