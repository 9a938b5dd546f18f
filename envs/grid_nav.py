"""
Grid navigation (RORB, from the older HDC robot work the paper compares against, its [13]).

A virtual robot moves one cell at a time on a 10 x 10 grid with 15 random obstacles per episode,
from a random start to a random goal (always reachable).

Observation: ``Box(float32, (7,))``: four obstacle flags (1 if the cell up, right, down, left is an
obstacle or off the grid), the goal direction ``dx / 9`` and ``dy / 9`` in ``[-1, 1]``, and the last
action (0-3, or 4 before the first move). With ``observation="multidiscrete"`` the same features are
categories, ``MultiDiscrete([2, 2, 2, 2, 19, 19, 5])``: the flags, the goal offset ``dx + 9`` and
``dy + 9`` in cells, and the last action.

Actions: ``Discrete(4)``: 0 up (+y), 1 right (+x), 2 down, 3 left.

Reward: +1 at the goal; -1 for moving into an obstacle or off the grid; 0 otherwise.

Termination: the goal reached (``info["success"]``) or a move into an obstacle. Truncation: after
100 steps (a failure), by the ``TimeLimit`` wrapper ``GridNav-v0`` is registered with.

Placement: ``reset(options={"robot_pose": (x, y)})`` starts the robot on cell ``(x, y)`` (integers
in ``0..size-1``; floats, even whole ones, and a third element are refused) of the layout the seed
draws. The pose is always kept: an obstacle on that cell moves to the cell the random start would
have taken (so the episode keeps ``n_obstacles`` obstacles), and a goal on it moves there likewise;
elsewhere the layout is the seed's. As without the option, a layout in which the robot cannot
reach the goal is drawn again.

Call order and inputs: the constructor validates its arguments (``TypeError`` for a wrong type,
``ValueError`` for a value out of range, naming the argument; the wrong-type error,
:class:`~sb3_hdc.checks.InvalidTypeError`, is a ``ValueError`` too); ``step`` takes an integer action in
``0..3`` (Python int, numpy integer, 0-d or one-element integer array; bools and floats, whole ones
like ``1.0`` included, are refused) and raises ``RuntimeError`` before ``reset`` and after the
env's own termination (call ``reset()``). The env does not see the ``TimeLimit``'s truncation, so
stepping on after ``truncated=True`` goes on (gymnasium leaves it undefined: do not rely on it).

Version history: v0: initial version; later within v0: arguments, reset options and actions are
validated, ``step`` before reset or after termination raises ``RuntimeError``, and a ``robot_pose``
on an obstacle or on the goal is kept (the obstacle or goal moves) instead of refused; trajectories
of valid inputs are unchanged; ``observation="multidiscrete"`` gives the features as categories.
"""

from collections import deque
from collections.abc import Mapping, Sequence
from numbers import Integral
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_hdc.checks import NO_EPISODE, TERMINATED, InvalidTypeError, check_choice, check_env_action, check_int, check_options

MOVES = np.array([(0, 1), (1, 0), (0, -1), (-1, 0)])
NO_ACTION = 4
OBSERVATIONS = ("box", "multidiscrete")  # the observation kwarg


class GridNavEnv(gym.Env):
    """
    :param size: grid side (cells, an integer >= 2)
    :param n_obstacles: obstacles per episode (an integer from 0 to ``size * size - 2``: room for a start and a goal)
    :param render_mode: ``"rgb_array"`` or None
    :param observation: ``"box"`` (default: the flags, the goal direction scaled to ``[-1, 1]`` and the
        last action as floats) or ``"multidiscrete"`` (the same seven features as categories)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4, "score": "return", "stop_action": None}  # 4 moves, no stop

    def __init__(
        self, size: int = 10, n_obstacles: int = 15, render_mode: str | None = None, observation: str = "box"
    ) -> None:
        size = check_int("size", size, minimum=2)
        n_obstacles = check_int("n_obstacles", n_obstacles, minimum=0)
        if n_obstacles > size * size - 2:
            raise ValueError(
                f"n_obstacles must be at most size * size - 2 = {size * size - 2} (room for a start and a goal), "
                f"got {n_obstacles!r}: {n_obstacles} obstacles do not fit a {size} x {size} grid"
            )
        self.render_mode = check_choice("render_mode", render_mode, (*self.metadata["render_modes"], None))
        self.size, self.n_obstacles = size, n_obstacles
        self.observation = check_choice("observation", observation, OBSERVATIONS)
        if self.observation == "box":
            low = np.array([0, 0, 0, 0, -1, -1, 0], dtype=np.float32)
            high = np.array([1, 1, 1, 1, 1, 1, NO_ACTION], dtype=np.float32)
            self.observation_space: spaces.Space = spaces.Box(low, high, dtype=np.float32)
        else:  # the goal offset dx, dy in cells, shifted to 0..2 (size - 1)
            self.observation_space = spaces.MultiDiscrete([2, 2, 2, 2, 2 * size - 1, 2 * size - 1, NO_ACTION + 1])
        self.action_space = spaces.Discrete(4)
        self.obstacles: np.ndarray | None = None
        self._step_refusal: str | None = NO_EPISODE  # why step() must not run now; None while an episode runs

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
        flags = [int(self.blocked(self.position + move)) for move in MOVES]
        if self.observation == "multidiscrete":
            dx, dy = self.goal - self.position + (self.size - 1)
            return np.array([*flags, dx, dy, self.last_action], dtype=np.int64)
        dx, dy = (self.goal - self.position) / (self.size - 1)
        return np.array([*flags, dx, dy, self.last_action], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """
        Start an episode on a new layout.

        :param seed: seed of the env's generator (None: go on from its state)
        :param options: None, or a dict with ``"robot_pose"``: the start cell ``(x, y)`` (see the module docstring)
        :return: the observation and the info (``position``, ``goal``)
        """
        pose = self._cell(check_options(options, ("robot_pose",)).get("robot_pose"))
        super().reset(seed=seed)
        while True:
            cells = self.np_random.permutation(self.size * self.size)
            self.obstacles = np.zeros((self.size, self.size), dtype=bool)
            self.obstacles.flat[cells[: self.n_obstacles]] = True
            self.position = np.array(divmod(int(cells[self.n_obstacles]), self.size))
            self.goal = np.array(divmod(int(cells[self.n_obstacles + 1]), self.size))
            if pose is not None:
                spare = tuple(self.position)  # the random start's cell: free, not the goal, unused with a pose
                if self.obstacles[pose]:
                    self.obstacles[pose], self.obstacles[spare] = False, True
                elif pose == tuple(self.goal):
                    self.goal = np.array(spare)
                self.position = np.array(pose, dtype=np.int64)
            if self.shortest_path() is not None:
                break
        self.last_action, self.steps = NO_ACTION, 0
        self._step_refusal = None
        return self._observation(), {"position": tuple(self.position), "goal": tuple(self.goal)}

    def _cell(self, pose: Any) -> tuple[int, int] | None:
        """The ``robot_pose`` option as an ``(x, y)`` cell of Python ints (None: a random start), or a clear error."""
        if pose is None:
            return None
        accepted = f"robot_pose must be a cell (x, y) of integers in 0..{self.size - 1} (the grid has no heading)"
        if (
            isinstance(pose, (str, bytes, Mapping))
            or not isinstance(pose, (Sequence, np.ndarray))
            or (isinstance(pose, np.ndarray) and pose.ndim != 1)
        ):
            raise InvalidTypeError(f"{accepted}; got {pose!r} ({type(pose).__name__})")
        if len(pose) != 2:
            raise ValueError(f"{accepted}; got {pose!r}, of {len(pose)} elements")
        if any(isinstance(v, (bool, np.bool_)) or not isinstance(v, Integral) for v in pose):
            raise InvalidTypeError(f"{accepted}; got {pose!r}, which holds something other than integers")
        if not all(0 <= v < self.size for v in pose):
            raise ValueError(f"{accepted}; got {pose!r}, off the {self.size} x {self.size} grid")
        return int(pose[0]), int(pose[1])

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """
        Move one cell.

        :param action: an integer in ``0..3`` (see :func:`sb3_hdc.checks.check_env_action` for the forms accepted)
        :return: observation, reward, terminated, truncated (always False: the step limit is the
            ``TimeLimit`` wrapper's), info
        """
        if self._step_refusal is not None:
            raise RuntimeError(self._step_refusal)
        action = check_env_action(action, 4)
        self.steps += 1
        target = self.position + MOVES[action]
        self.last_action = action
        if self.blocked(target):
            self._step_refusal = TERMINATED
            info = {"position": tuple(self.position), "goal": tuple(self.goal), "success": False, "crashed": True}
            return self._observation(), -1.0, True, False, info
        self.position = target
        success = bool(np.array_equal(self.position, self.goal))
        if success:
            self._step_refusal = TERMINATED
        info = {"position": tuple(self.position), "goal": tuple(self.goal), "success": success, "crashed": False}
        return self._observation(), (1.0 if success else 0.0), success, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        if self.obstacles is None:
            raise RuntimeError("Call reset() before render(): there is no grid to draw yet")
        cell = 24
        image = np.full((self.size * cell, self.size * cell, 3), 250, dtype=np.uint8)
        for (x, y), colour in [((x, y), (60, 60, 60)) for x, y in zip(*np.nonzero(self.obstacles))] + [
            (tuple(self.goal), (40, 160, 40)),
            (tuple(self.position), (30, 90, 200)),
        ]:
            row = self.size - 1 - y
            image[row * cell + 2 : (row + 1) * cell - 2, x * cell + 2 : (x + 1) * cell - 2] = colour
        return image
