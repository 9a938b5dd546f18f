"""
Obstacle avoidance (AVO, paper section V): moving obstacles keep approaching the robot, which must
stay at least ``safe_distance`` (0.5 m) away from them.

Observation: ``Box(0, 12, (history, n_beams), float32)``, the last ``history`` LiDAR scans (m),
newest first; beam 0 straight ahead, counter-clockwise. The first scan is repeated at reset.

Actions: ``Discrete(9)``: 0 stop, ``k`` = move in direction ``(k - 1) * 45`` degrees (robot frame).

Reward: 0 per step; a single -1 when an obstacle comes closer than ``safe_distance`` (robot centre
to obstacle surface) or the robot hits anything.

Termination: that violation. Truncation: the step limit (300 steps, about 35 s, as registered).
Score: steps survived.

Scene: a 6 x 6 m walled arena, ``n_obstacles`` discs of radius 0.25 m starting at least 2.5 m away.
Each obstacle moves straight at ``obstacle_speed`` (0.25 m/s, slower than the robot), aimed at the
robot's position with up to 20 degrees of error: at the start and again each time it reaches a wall.

Version history: v0: initial version; later within v0: arguments, reset options and actions are
validated, ``step`` before reset or after termination raises ``RuntimeError``, and ``robot_pose``
takes a heading (the rules of :mod:`sb3_hdc.envs.world`; trajectories of valid inputs are unchanged).
"""

from typing import Any

import numpy as np

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.envs.world import LidarWorldEnv

OBSTACLE_RADIUS = 0.25


class LidarAvoidEnv(LidarWorldEnv):
    """
    :param n_obstacles: moving obstacles (an integer >= 1)
    :param obstacle_speed: their speed (m/s, finite and > 0)
    :param safe_distance: closest allowed distance from the robot centre to an obstacle surface (m, finite and >= 0;
        0: only collisions count)
    :param kwargs: :class:`~sb3_hdc.envs.world.LidarWorldEnv` arguments (``history``, ``n_beams``, ``noise``, ...)
    """

    metadata = {**LidarWorldEnv.metadata, "score": "steps survived"}  # the paper scores AVO and TRA by survival

    width = height = 6.0

    def __init__(self, n_obstacles: int = 1, obstacle_speed: float = 0.25, safe_distance: float = 0.5, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.n_obstacles = check_int("n_obstacles", n_obstacles, minimum=1)
        self.obstacle_speed = check_real("obstacle_speed", obstacle_speed, low=0.0, low_open=True)
        self.safe_distance = check_real("safe_distance", safe_distance, low=0.0)

    def _build(self) -> tuple[float, float]:
        self.add_arena_walls()
        rng = self.np_random
        start = tuple(rng.uniform(2.0, 4.0, size=2))
        self.obstacles = []
        while len(self.obstacles) < self.n_obstacles:
            position = rng.uniform(0.5, self.width - 0.5, size=2)
            if np.hypot(*(position - start)) >= 2.5:
                self.obstacles.append(self.add_mover(tuple(position), OBSTACLE_RADIUS))
        return start

    def _aim(self, body) -> None:
        """Head for the robot's current position, with up to 20 degrees of error."""
        to_robot = self.robot.position - np.array(body.position)
        angle = np.arctan2(to_robot[1], to_robot[0]) + self.np_random.uniform(-1, 1) * np.radians(20)
        body.velocity = tuple(self.obstacle_speed * np.array([np.cos(angle), np.sin(angle)]))

    def _after_reset(self) -> None:
        for body in self.obstacles:
            self._aim(body)

    def _move_bodies(self, dt: float) -> None:
        margin = OBSTACLE_RADIUS + 0.05
        for body in self.obstacles:
            x, y = body.position
            vx, vy = body.velocity
            if (
                (x < margin and vx < 0)
                or (x > self.width - margin and vx > 0)
                or (y < margin and vy < 0)
                or (y > self.height - margin and vy > 0)
            ):
                self._aim(body)  # after each wall, the obstacle comes at the robot again
                vx, vy = body.velocity
                # never aim back into the wall just hit
                vx = abs(vx) if x < margin else -abs(vx) if x > self.width - margin else vx
                vy = abs(vy) if y < margin else -abs(vy) if y > self.height - margin else vy
                body.velocity = (vx, vy)

    def obstacle_distance(self) -> float:
        """Distance from the robot centre to the nearest obstacle surface (m)."""
        robot = self.robot.position
        return min(float(np.hypot(*(np.array(b.position) - robot))) - OBSTACLE_RADIUS for b in self.obstacles)

    def _score(self, collided: bool) -> tuple[float, bool, dict[str, Any]]:
        distance = self.obstacle_distance()
        violated = collided or distance < self.safe_distance
        return (-1.0 if violated else 0.0), violated, {"obstacle_distance": distance, "violation": violated}
