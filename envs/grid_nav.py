"""
Grid navigation (RORB, from the older HDC robot work the paper compares against, its [13]).

A virtual robot moves one cell at a time on a 10 x 10 grid with 15 random obstacles per episode,
from a random start to a random goal (always reachable).

Observation: ``Box(float32, (7,))``: four obstacle flags (1 if the cell up, right, down, left is an
obstacle or off the grid), the goal direction ``dx / 9`` and ``dy / 9`` in ``[-1, 1]``, and the last
action (0-3, or 4 before the first move).

Actions: ``Discrete(4)``: 0 up (+y), 1 right (+x), 2 down, 3 left.

Reward: +1 at the goal; -1 for moving into an obstacle or off the grid; 0 otherwise.

Termination: the goal reached (``info["success"]``) or a move into an obstacle. Truncation: after
100 steps (a failure).

Version history: v0: initial version.
"""

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

MOVES = np.array([(0, 1), (1, 0), (0, -1), (-1, 0)])
NO_ACTION = 4


class GridNavEnv(gym.Env):
    """
    :param size: grid side (cells)
    :param n_obstacles: obstacles per episode
    :param render_mode: ``"rgb_array"`` or None
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4, "score": "return", "stop_action": None}  # 4 moves, no stop

    def __init__(self, size: int = 10, n_obstacles: int = 15, render_mode: str | None = None) -> None:
        if n_obstacles > size * size - 2:
            raise ValueError(f"{n_obstacles} obstacles do not fit a {size} x {size} grid with a start and a goal")
        self.size, self.n_obstacles, self.render_mode = size, n_obstacles, render_mode
        low = np.array([0, 0, 0, 0, -1, -1, 0], dtype=np.float32)
        high = np.array([1, 1, 1, 1, 1, 1, NO_ACTION], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Discrete(4)

    def blocked(self, cell: np.ndarray) -> bool:
        x, y = cell
        return not (0 <= x < self.size and 0 <= y < self.size) or bool(self.obstacles[x, y])

    def shortest_path(self, start: np.ndarray | None = None) -> list[int] | None:
        """Actions of a shortest path from ``start`` (default: the robot) to the goal, or None."""
        start = tuple(self.position if start is None else start)
        previous: dict[tuple, tuple] = {start: (start, -1)}
        queue = deque([start])
        while queue:
            cell = queue.popleft()
            if cell == tuple(self.goal):
                actions = []
                while cell != start:
                    cell, action = previous[cell]
                    actions.append(action)
                return actions[::-1]
            for action, move in enumerate(MOVES):
                nxt = (cell[0] + move[0], cell[1] + move[1])
                if nxt not in previous and not self.blocked(np.array(nxt)):
                    previous[nxt] = (cell, action)
                    queue.append(nxt)
        return None

    def _observation(self) -> np.ndarray:
        flags = [float(self.blocked(self.position + move)) for move in MOVES]
        dx, dy = (self.goal - self.position) / (self.size - 1)
        return np.array([*flags, dx, dy, self.last_action], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        while True:
            cells = self.np_random.permutation(self.size * self.size)
            self.obstacles = np.zeros((self.size, self.size), dtype=bool)
            self.obstacles.flat[cells[: self.n_obstacles]] = True
            self.position = np.array(divmod(int(cells[self.n_obstacles]), self.size))
            self.goal = np.array(divmod(int(cells[self.n_obstacles + 1]), self.size))
            if options and options.get("robot_pose") is not None:
                pose = np.asarray(options["robot_pose"], dtype=np.int64)
                if pose.shape != (2,) or self.blocked(pose) or np.array_equal(pose, self.goal):
                    raise ValueError(
                        f"robot_pose {options['robot_pose']!r} must be a free cell (x, y) of the grid, not the goal"
                    )
                self.position = pose
            if self.shortest_path() is not None:
                break
        self.last_action, self.steps = NO_ACTION, 0
        return self._observation(), {"position": tuple(self.position), "goal": tuple(self.goal)}

    def step(self, action: int):
        if not self.action_space.contains(int(action)) or int(action) != action:
            raise ValueError(f"Action must be an integer in [0, 3], got {action!r}")
        self.steps += 1
        target = self.position + MOVES[int(action)]
        self.last_action = int(action)
        if self.blocked(target):
            info = {"position": tuple(self.position), "goal": tuple(self.goal), "success": False, "crashed": True}
            return self._observation(), -1.0, True, False, info
        self.position = target
        success = bool(np.array_equal(self.position, self.goal))
        info = {"position": tuple(self.position), "goal": tuple(self.goal), "success": success, "crashed": False}
        return self._observation(), (1.0 if success else 0.0), success, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        cell = 24
        image = np.full((self.size * cell, self.size * cell, 3), 250, dtype=np.uint8)
        for (x, y), colour in [((x, y), (60, 60, 60)) for x, y in zip(*np.nonzero(self.obstacles))] + [
            (tuple(self.goal), (40, 160, 40)),
            (tuple(self.position), (30, 90, 200)),
        ]:
            row = self.size - 1 - y
            image[row * cell + 2 : (row + 1) * cell - 2, x * cell + 2 : (x + 1) * cell - 2] = colour
        return image
