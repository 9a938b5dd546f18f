"""
Navigation 2 (NAV2, paper section V): from a start to a goal through a map scattered with objects.

Observation: ``Box(0, 12, (history, n_beams), float32)``, the last ``history`` LiDAR scans (m),
newest first; beam 0 straight ahead, counter-clockwise. The first scan is repeated at reset.

Actions: ``Discrete(9)``: 0 stop, ``k`` = move in direction ``(k - 1) * 45`` degrees (robot frame).

Reward: +0.5 for reaching each checkpoint in order (within 0.4 m), +1 at the goal (within 0.35 m),
-1 on hitting a wall or an object; 0 otherwise. The checkpoints are the turning points of the
shortest collision-free path (a 0.1 m grid, kept 0.3 m from objects), so they sit near the corners
of the objects the path goes around.

Termination: the goal reached (``info["success"]``) or a collision. Truncation: the step limit
(800 steps, as registered).

Scene: an 8 x 6 m walled arena with ``n_boxes`` boxes (0.3 to 1.0 m sides) and ``n_posts`` round
posts placed at random, away from the start (bottom-left) and the goal (top-right); a layout with no
path is drawn again. ``LidarNav2-v0`` draws a new layout every episode (from the episode's seed);
``LidarNav2Fixed-v0`` (``layout_seed=0``) drives the same map every episode, as the paper's robot
did in its one real room.

Version history: v0: initial version; ``layout_seed`` and ``LidarNav2Fixed-v0`` added (the default
behaviour of v0 is unchanged); later within v0: arguments, reset options and actions are validated,
``step`` before reset or after termination raises ``RuntimeError``, and ``robot_pose`` takes a heading
(the rules of :mod:`sb3_hdc.envs.world`; trajectories of valid inputs are unchanged).
"""

from typing import Any

import numpy as np

from sb3_hdc.checks import check_int
from sb3_hdc.envs.planning import astar, free_grid, turning_points
from sb3_hdc.envs.world import LidarWorldEnv

CHECKPOINT_RADIUS, GOAL_RADIUS = 0.4, 0.35
GRID_RESOLUTION, PATH_CLEARANCE = 0.1, 0.3


class LidarNav2Env(LidarWorldEnv):
    """
    :param n_boxes: boxes scattered in the map (an integer >= 0)
    :param n_posts: round posts scattered in the map (an integer >= 0)
    :param layout_seed: draw the map from this seed (an integer >= 0) at every reset (one fixed map);
        ``None`` (the default): a new map per episode, from the env's generator
    :param kwargs: :class:`~sb3_hdc.envs.world.LidarWorldEnv` arguments
    """

    width, height = 8.0, 6.0

    def __init__(self, n_boxes: int = 8, n_posts: int = 4, layout_seed: int | None = None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.n_boxes = check_int("n_boxes", n_boxes, minimum=0)
        self.n_posts = check_int("n_posts", n_posts, minimum=0)
        self.layout_seed = None if layout_seed is None else check_int("layout_seed (or None)", layout_seed, minimum=0)
        self._fixed_layout: tuple[int, np.ndarray] | None = None  # (draw that had a path, its path) of the fixed map

    def _build(self) -> tuple[float, float]:
        start, goal = np.array([0.6, 0.6]), np.array([self.width - 0.6, self.height - 0.6])
        if self._fixed_layout is not None:  # the fixed map again: rebuild that draw, its path is known
            draw, path = self._fixed_layout
            self._place_objects(self._layout_rng(draw), start, goal)
        else:
            for draw in range(50):
                self._place_objects(self.np_random if self.layout_seed is None else self._layout_rng(draw), start, goal)
                path = self._plan(start, goal)
                if path is not None:
                    break
            else:
                raise RuntimeError("Could not draw a NAV2 layout with a path in 50 tries")
            if self.layout_seed is not None:
                self._fixed_layout = (draw, path)
        self.goal, self.path = goal, path
        self.checkpoints = np.vstack([turning_points(path), goal[None]])
        self.next_checkpoint = 0
        return tuple(start)

    def _layout_rng(self, draw: int) -> np.random.Generator:
        """The generator of draw ``draw`` of the fixed map (each draw its own, so any draw can be rebuilt alone)."""
        return np.random.default_rng([self.layout_seed, draw])

    def _place_objects(self, rng: np.random.Generator, start: np.ndarray, goal: np.ndarray) -> None:
        """Walls, boxes and posts of one draw, away from the start and the goal."""
        if self.space.shapes:
            self._new_space()
        self.add_arena_walls()
        placed = 0
        while placed < self.n_boxes + self.n_posts:
            centre = rng.uniform((0.5, 0.5), (self.width - 0.5, self.height - 0.5))
            if min(np.hypot(*(centre - start)), np.hypot(*(centre - goal))) < 1.3:
                continue
            if placed < self.n_boxes:
                self.add_box(tuple(centre), tuple(rng.uniform(0.3, 1.0, size=2)), angle=rng.uniform(0, np.pi))
            else:
                self.add_post(tuple(centre), rng.uniform(0.15, 0.3))
            placed += 1

    def _plan(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        clearances = lambda points: self.clearances(points, near=PATH_CLEARANCE)  # noqa: E731
        grid = free_grid(clearances, self.width, self.height, GRID_RESOLUTION, PATH_CLEARANCE)
        cell = lambda p: (int(p[0] / GRID_RESOLUTION), int(p[1] / GRID_RESOLUTION))  # noqa: E731
        cells = astar(grid, cell(start), cell(goal))
        if cells is None:
            return None
        return (np.array(cells, dtype=np.float64) + 0.5) * GRID_RESOLUTION

    def _score(self, collided: bool) -> tuple[float, bool, dict[str, Any]]:
        if collided:
            return -1.0, True, {"success": False, "checkpoints_passed": self.next_checkpoint}
        reward, success = 0.0, False
        position = self.robot.position
        last = len(self.checkpoints) - 1
        if self.next_checkpoint < last and np.hypot(*(position - self.checkpoints[self.next_checkpoint])) < CHECKPOINT_RADIUS:
            reward, self.next_checkpoint = 0.5, self.next_checkpoint + 1
        if np.hypot(*(position - self.goal)) < GOAL_RADIUS:
            reward, success, self.next_checkpoint = reward + 1.0, True, last + 1
        return reward, success, {"success": success, "checkpoints_passed": self.next_checkpoint}

    def _markers(self) -> list:
        return [
            (tuple(point), (40, 160, 40) if i >= self.next_checkpoint else (180, 180, 180))
            for i, point in enumerate(self.checkpoints)
        ]
