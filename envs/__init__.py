"""
Gymnasium environments of sb3-hdc: the paper's mecanum robot with a 720-beam LiDAR in a pymunk
world, its five tasks, and scripted experts. The folder ``envs/`` of the repository installs as
``sb3_hdc.envs``, so it never shadows a user's own ``envs`` package. The ids are registered on
``import sb3_hdc`` (or ``import sb3_hdc.envs``), by entry-point strings: pymunk and the tasks are
imported when an env is made:

=====================  ===============================================================================  ==========
id                     task                                                                             step limit
=====================  ===============================================================================  ==========
``LidarAvoid-v0``      AVO: keep 0.5 m from approaching obstacles                                       300
``LidarTrack-v0``      TRA: follow the closest walking person                                           300
``LidarNav1-v0``       NAV1: drive a loop around central boxes                                          600
``LidarNav2-v0``       NAV2: start to goal, a new map each episode                                      800
``LidarNav2Fixed-v0``  NAV2 on one fixed map (``layout_seed=0``)                                        800
``GridNav-v0``         RORB: 10 x 10 grid, 15 obstacles, 4 moves                                        100
``LidarEnv``           any LiDAR task: ``task="avoid"`` (default), ``"track"``, ``"nav1"``, ``"nav2"``
=====================  ===============================================================================  ==========

:func:`register_envs` is the registration hook (gymnasium 1.x has no plugin entry points).
"""

from typing import Any

import gymnasium as gym

from sb3_hdc.checks import InvalidTypeError

#: LiDAR task name -> (entry point, step limit)
LIDAR_TASKS: dict[str, tuple[str, int]] = {
    "avoid": ("sb3_hdc.envs.avoid:LidarAvoidEnv", 300),
    "track": ("sb3_hdc.envs.track:LidarTrackEnv", 300),
    "nav1": ("sb3_hdc.envs.nav1:LidarNav1Env", 600),
    "nav2": ("sb3_hdc.envs.nav2:LidarNav2Env", 800),
}

# id -> keyword arguments of gymnasium.register (entry_point, max_episode_steps, kwargs)
ENV_SPECS: dict[str, dict[str, Any]] = {
    "LidarAvoid-v0": {"entry_point": LIDAR_TASKS["avoid"][0], "max_episode_steps": LIDAR_TASKS["avoid"][1]},
    "LidarTrack-v0": {"entry_point": LIDAR_TASKS["track"][0], "max_episode_steps": LIDAR_TASKS["track"][1]},
    "LidarNav1-v0": {"entry_point": LIDAR_TASKS["nav1"][0], "max_episode_steps": LIDAR_TASKS["nav1"][1]},
    "LidarNav2-v0": {"entry_point": LIDAR_TASKS["nav2"][0], "max_episode_steps": LIDAR_TASKS["nav2"][1]},
    "LidarNav2Fixed-v0": {
        "entry_point": LIDAR_TASKS["nav2"][0],
        "max_episode_steps": LIDAR_TASKS["nav2"][1],
        "kwargs": {"layout_seed": 0},
    },
    "GridNav-v0": {"entry_point": "sb3_hdc.envs.grid_nav:GridNavEnv", "max_episode_steps": 100},
    "LidarEnv": {"entry_point": "sb3_hdc.envs:make_lidar_env"},
}


def make_lidar_env(task: str = "avoid", **kwargs: Any) -> gym.Env:
    """
    The user-facing ``LidarEnv``: one of the LiDAR tasks, with its step limit.

    :param task: ``"avoid"`` (default), ``"track"``, ``"nav1"`` or ``"nav2"``
    :param kwargs: the task's keyword arguments (``history``, ``n_beams``, ``noise``, ...), validated by the
        task's constructor (see :mod:`sb3_hdc.envs.world` for the rules all tasks share)
    """
    if not isinstance(task, str):
        raise InvalidTypeError(
            f"task must be one of {', '.join(map(repr, LIDAR_TASKS))}, got {task!r} ({type(task).__name__})"
        )
    if task not in LIDAR_TASKS:
        raise ValueError(f"Unknown LiDAR task {task!r}; accepted: {', '.join(map(repr, LIDAR_TASKS))}")
    entry_point, max_steps = LIDAR_TASKS[task]
    module, name = entry_point.split(":")
    env_class = getattr(__import__(module, fromlist=[name]), name)
    return gym.wrappers.TimeLimit(env_class(**kwargs), max_episode_steps=max_steps)


def register_envs() -> list[str]:
    """Register the package's environments with gymnasium (idempotent); return their ids."""
    for env_id, spec in ENV_SPECS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, **spec)
    return list(ENV_SPECS)


register_envs()
