"""
A curriculum of map difficulty for drawn-map NAV2 (``LidarNav2-v0``): a training aid, not a task.

On a new map every episode, the robot must learn to avoid objects it has never seen while it
also learns where the goal lies, and at the report's budget (20k steps) neither HDCQ nor DQN got
past the first objects. The wrapper starts training in a sparser arena and adds objects as the
learner gains experience: at each reset the map is drawn with

    n_boxes(t) = round(level(t) * n_boxes),   n_posts(t) = round(level(t) * n_posts),
    level(t) = min(1, start + (1 - start) * t / ramp_steps)

objects, ``t`` the env steps this wrapper has passed on so far and ``n_boxes``, ``n_posts`` the
task's own counts (8 and 4 as registered). From ``ramp_steps`` on, every map is the task's own.
The goal, start, rewards and step limit never change, and neither do the LiDAR, the robot or the
actions: only how cluttered the early maps are.

It counts steps, not episodes or returns, so the schedule is the same for every learner whatever it
does (a success-gated curriculum would give a learner that does well harder maps sooner, and the
comparison would no longer be on the same maps). It counts its own steps: each env of a vectorised
env follows its own schedule (our configs train on one env).

Used from the zoo configs (``env_wrapper`` of ``LidarNav2-v0`` in both ``hdcq.yml`` and
``dqn.yml``, so HDCQ and DQN train on the same sequence of map difficulty). Evaluations are on the
task's own maps: :func:`sb3_hdc.configs.make_eval_env` keeps observation wrappers only, and this is
not one.
"""

import math
from typing import Any

import gymnasium as gym

from sb3_hdc.envs.nav2 import LidarNav2Env


class MapCurriculum(gym.Wrapper):
    """
    :param env: drawn-map NAV2 (``LidarNav2-v0``: an env whose ``unwrapped`` is a
        :class:`~sb3_hdc.envs.nav2.LidarNav2Env` with ``layout_seed=None``)
    :param ramp_steps: env steps over which the maps go from ``start`` to the task's clutter (an
        integer >= 1; default 10,000)
    :param start: the first maps' share of the task's objects (in [0, 1]; default 0.0, an empty arena)
    """

    def __init__(self, env: gym.Env, ramp_steps: int = 10_000, start: float = 0.0) -> None:
        super().__init__(env)
        task = env.unwrapped
        if not isinstance(task, LidarNav2Env):
            raise ValueError(f"MapCurriculum needs drawn-map NAV2 (LidarNav2-v0), got {type(task).__name__}")
        if task.layout_seed is not None:
            raise ValueError(
                f"MapCurriculum varies the drawn maps, but this NAV2 drives one fixed map (layout_seed="
                f"{task.layout_seed}, e.g. LidarNav2Fixed-v0): use LidarNav2-v0"
            )
        if isinstance(ramp_steps, bool) or not isinstance(ramp_steps, int) or ramp_steps < 1:
            raise ValueError(f"ramp_steps must be an integer >= 1, got {ramp_steps!r}")
        if not (isinstance(start, int | float) and math.isfinite(start) and 0 <= start <= 1):
            raise ValueError(f"start must be a number in [0, 1], got {start!r}")
        self.ramp_steps, self.start = ramp_steps, float(start)
        self.full = (task.n_boxes, task.n_posts)  # the task's own clutter
        self.steps_taken = 0

    def level(self) -> float:
        """The share of the task's objects in the next map drawn (1.0: the task's own maps)."""
        return min(1.0, self.start + (1.0 - self.start) * self.steps_taken / self.ramp_steps)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        task, level = self.env.unwrapped, self.level()
        task.n_boxes, task.n_posts = (round(level * count) for count in self.full)
        observation, info = self.env.reset(**kwargs)
        info["curriculum_level"] = level
        return observation, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        self.steps_taken += 1
        return self.env.step(action)
