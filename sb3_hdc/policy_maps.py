"""
Policy maps (the paper's Figure 6): the greedy action at each point of a LiDAR task's arena, and a
matplotlib drawing of it.
"""

from typing import Any

import gymnasium as gym
import numpy as np


def policy_map(model: Any, env_id: str, seed: int = 0, resolution: float = 0.25) -> dict[str, np.ndarray]:
    """
    The greedy action at each point of a grid over a LiDAR task's arena (the paper's Figure 6):
    the robot is placed there (``reset(options={"robot_pose": ...})``, same seed: same layout) and
    the model acts on the resulting observation.

    :param model: anything with SB3's ``predict``
    :param env_id: a LiDAR task
    :param seed: the layout's seed
    :param resolution: grid spacing (m)
    :return: ``xs``, ``ys`` (grid coordinates), ``actions`` (``(len(ys), len(xs))``, -1 where the
        robot does not fit) and ``obstacles`` (outlines of the static obstacles, for drawing)
    """
    env = gym.make(env_id)
    env.reset(seed=seed)
    world = env.unwrapped
    if not hasattr(world, "is_free"):
        raise ValueError(f"{env_id} is not a LiDAR world task; policy maps need robot_pose placement")
    xs = np.arange(resolution / 2, world.width, resolution)
    ys = np.arange(resolution / 2, world.height, resolution)
    actions = np.full((len(ys), len(xs)), -1, dtype=np.int64)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if world.is_free((x, y)):
                obs, _ = env.reset(seed=seed, options={"robot_pose": (float(x), float(y))})
                actions[i, j] = int(model.predict(obs, deterministic=True)[0])
    return {"xs": xs, "ys": ys, "actions": actions, "obstacles": world.obstacle_outlines()}


def plot_policy_map(grid: dict[str, np.ndarray], axis: Any, title: str, stop_action: int | None = None) -> None:
    """
    Arrows in each action's direction (robot frame, heading +x; actions ``1..8`` 45 degrees apart),
    dots for the stop action, grey where blocked.

    :param stop_action: the task's stop action (``task_facts(env_id).stop_action``; None: the LiDAR robot's)
    """
    from sb3_hdc.envs.kinematics import STOP

    stop_action = STOP if stop_action is None else stop_action
    xs, ys, actions = np.asarray(grid["xs"]), np.asarray(grid["ys"]), np.asarray(grid["actions"])
    for outline in grid.get("obstacles", []):
        outline = np.asarray(outline)
        axis.plot(outline[:, 0], outline[:, 1], color="0.3", lw=1)
    gx, gy = np.meshgrid(xs, ys)
    blocked = actions < 0
    axis.scatter(gx[blocked], gy[blocked], marker="s", s=12, color="0.75")
    stop = actions == stop_action
    axis.scatter(gx[stop], gy[stop], marker="o", s=6, color="tab:red")
    moving = (actions >= 0) & ~stop
    angle = np.deg2rad((actions[moving] - 1) * 45.0)
    step = 0.8 * (xs[1] - xs[0] if len(xs) > 1 else 1.0)
    axis.quiver(
        gx[moving], gy[moving], np.cos(angle) * step, np.sin(angle) * step, angles="xy", scale_units="xy", scale=1, width=0.004
    )
    axis.set_aspect("equal")
    axis.set_xlim(0, xs[-1] + xs[0])
    axis.set_ylim(0, ys[-1] + ys[0])
    axis.set_title(title, fontsize=9)
