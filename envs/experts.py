"""
Scripted experts for the tasks, acting from the true state of the env (not from the LiDAR), but
like a human driver: each decision reaches the wheels after a reaction delay, and now and then the
driver hesitates (stops for a step) or picks a neighbouring direction. All of it is seeded.

``make_expert(env)`` picks the expert of an env's task; ``expert.reset()`` at every episode start,
then ``action = expert.act()`` before every ``env.step``.

History: the AVO expert (:class:`AvoidExpert`) used to score 'stop' among its choices inside the
trigger distance; since its scores are capped, 'stop' won every tie and it stood still whenever the
obstacle's predicted course passed by, a decision only the obstacle's velocity told. On its
demonstrations no learner that sees the LiDAR beat predicting 'stop' everywhere (and even an MLP on
the true positions, without velocities, did not): ``benchmarks/expert_predictability.py``. It now
always moves inside the trigger (``first_scored = 1``), so 'stop' means what one scan shows, "the
obstacle is farther than the trigger"; the old expert is ``first_scored = STOP``.
"""

import math
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np

from sb3_hdc.envs.avoid import OBSTACLE_RADIUS, LidarAvoidEnv
from sb3_hdc.envs.grid_nav import MOVES, GridNavEnv
from sb3_hdc.envs.nav1 import LidarNav1Env
from sb3_hdc.envs.nav2 import LidarNav2Env
from sb3_hdc.envs.robot import N_ACTIONS, STOP, action_direction
from sb3_hdc.envs.track import LidarTrackEnv
from sb3_hdc.envs.world import OBSTACLE_FILTER, LidarWorldEnv


def action_towards(direction: np.ndarray, heading: float = 0.0) -> int:
    """The move (1-8) whose direction is closest to a world-frame vector (stop for a zero vector)."""
    if not np.any(direction):
        return STOP
    angle = math.atan2(direction[1], direction[0]) - heading
    return int(round(angle / (math.pi / 4))) % 8 + 1


class Expert:
    """
    Human-like execution of a task policy (:meth:`decide`).

    :param env: the env to drive (wrappers are looked through)
    :param reaction_delay: control steps between a decision and its action (about 0.12 s each)
    :param hesitation: probability of a spontaneous stop at a step
    :param noise: probability of picking a neighbouring direction (45 degrees off)
    :param seed: seed of the expert's own random generator
    """

    def __init__(
        self, env: gym.Env, reaction_delay: int = 1, hesitation: float = 0.02, noise: float = 0.05, seed: int | None = None
    ):
        self.env = env.unwrapped
        self.reaction_delay, self.hesitation, self.noise = reaction_delay, hesitation, noise
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self) -> None:
        """Forget pending decisions (call at every episode start)."""
        self._pending: deque[int] = deque([STOP] * self.reaction_delay)

    def decide(self) -> int:
        """The task policy's action for the current true state."""
        raise NotImplementedError

    def _perturb(self, action: int) -> int:
        if action != STOP and self.rng.random() < self.noise:
            return (action - 1 + self.rng.choice((-1, 1))) % 8 + 1
        if self.rng.random() < self.hesitation:
            return STOP
        return action

    def act(self) -> int:
        """The action to take now: the decision of ``reaction_delay`` steps ago, perturbed."""
        self._pending.append(self._perturb(self.decide()))
        return self._pending.popleft()


class _LidarExpert(Expert):
    env: LidarWorldEnv

    def _best_move(self, score: Any, candidates: range = range(N_ACTIONS)) -> int:
        """The action with the highest ``score(predicted position, action)``."""
        position, speed = self.env.robot.position, self.env.robot.speed
        scores = [score(position + speed * self.horizon * self._world_direction(a), a) for a in candidates]
        return list(candidates)[int(np.argmax(scores))]

    def _world_direction(self, action: int) -> np.ndarray:
        """Unit vector of an action in the world frame: the robot-frame direction turned by the robot's heading."""
        direction = action_direction(action)
        heading = self.env.robot.heading
        if heading == 0.0:  # the usual case, exactly as before headings could be set
            return direction
        cos, sin = math.cos(heading), math.sin(heading)
        return np.array([cos * direction[0] - sin * direction[1], sin * direction[0] + cos * direction[1]])

    def _wall_margin(self, point: np.ndarray) -> float:
        return float(min(point[0], self.env.width - point[0], point[1], self.env.height - point[1]))

    horizon = 1.0  # s of look-ahead when scoring moves


class AvoidExpert(_LidarExpert):
    """
    AVO: stay stopped while obstacles are far; when one comes within ``trigger``, take the move
    that keeps the obstacle (on its current course) farthest over the next ``horizon`` seconds while
    leaving room to the walls: corners trap. Inside the trigger it always moves (see the module's
    history for why 'stop' is not among the choices there).
    """

    env: LidarAvoidEnv
    trigger = 1.5  # m: obstacle distance that makes the driver move
    horizon = 1.5
    first_scored = 1  # the lowest action scored within the trigger (1: the moves only; STOP: 'stop' too, as before)

    def decide(self) -> int:
        env = self.env
        if env.obstacle_distance() > self.trigger:
            return STOP
        position, speed = env.robot.position, env.robot.speed
        obstacles = [(np.array(b.position), np.array(b.velocity)) for b in env.obstacles]
        scores = []
        for action in range(self.first_scored, N_ACTIONS):
            velocity = speed * self._world_direction(action)
            closest = min(_closest_approach(position - o, velocity - v, self.horizon) for o, v in obstacles) - OBSTACLE_RADIUS
            room = self._wall_margin(position + velocity * self.horizon)
            scores.append(min(closest, 1.2) + self.room_weight * min(room, 1.2) + 4 * min(room - 0.45, 0.0))
        return self.first_scored + int(np.argmax(scores))

    room_weight = 0.6


def _closest_approach(offset: np.ndarray, velocity: np.ndarray, horizon: float) -> float:
    """Smallest ``|offset + velocity * t|`` for ``t`` in ``[0, horizon]``."""
    speed_sq = float(velocity @ velocity)
    t = 0.0 if speed_sq == 0 else float(np.clip(-(offset @ velocity) / speed_sq, 0.0, horizon))
    return float(np.hypot(*(offset + velocity * t)))


class TrackExpert(_LidarExpert):
    """TRA: keep the closest person about ``desired`` m away, standing still when in the comfort zone."""

    env: LidarTrackEnv
    desired, comfort = 1.0, 0.3
    horizon = 0.6

    def decide(self) -> int:
        env = self.env
        distance, index = env._closest(env.robot.position)
        if abs(distance - self.desired) < self.comfort:
            return STOP
        person = env.people[index]
        future = np.array(person.position) + np.array(person.velocity) * self.horizon

        def score(point: np.ndarray, action: int) -> float:
            gap = np.hypot(*(point - future)) - 0.2
            return -abs(gap - self.desired) + min(self._wall_margin(point) - 0.35, 0.0) * 4

        return self._best_move(score)


class _PathExpert(_LidarExpert):
    """Drive toward the next target point, pushed off obstacles that come too close."""

    def target(self) -> np.ndarray:
        raise NotImplementedError

    def decide(self) -> int:
        env = self.env
        direction = self.target() - env.robot.position
        # within 0.3 m of an obstacle surface, steer away from it
        nearest = env.space.point_query_nearest(tuple(env.robot.position), 0.3, OBSTACLE_FILTER)
        if nearest is not None:
            away = env.robot.position - np.array(nearest.point)
            direction = direction / max(np.linalg.norm(direction), 1e-9) + 1.5 * away / max(np.linalg.norm(away), 1e-9)
        return action_towards(direction, env.robot.heading)


class Nav1Expert(_PathExpert):
    """NAV1: head for the next corner checkpoint of the loop."""

    env: LidarNav1Env

    def target(self) -> np.ndarray:
        return self.env.checkpoints[min(self.env.next_checkpoint, len(self.env.checkpoints) - 1)]


class Nav2Expert(_PathExpert):
    """NAV2: follow the env's shortest path, aiming ``lookahead`` m ahead along it."""

    env: LidarNav2Env
    lookahead = 0.5

    def target(self) -> np.ndarray:
        path, position = self.env.path, self.env.robot.position
        distances = np.hypot(*(path - position).T)
        nearest = int(np.argmin(distances))
        ahead = np.nonzero(distances[nearest:] > self.lookahead)[0]
        return path[nearest + ahead[0]] if ahead.size else path[-1]


class GridNavExpert(Expert):
    """GridNav: a shortest path; the noise is a random safe move instead of the best one."""

    env: GridNavEnv

    def decide(self) -> int:
        return self.env.shortest_path()[0]

    def _perturb(self, action: int) -> int:
        if self.rng.random() < self.noise:
            safe = [a for a, move in enumerate(MOVES) if not self.env.blocked(self.env.position + move)]
            return int(self.rng.choice(safe)) if safe else action
        return action

    def act(self) -> int:
        # a grid move has no reaction delay: the state only changes when the robot moves
        return self._perturb(self.decide())


EXPERTS: dict[type, type[Expert]] = {
    LidarAvoidEnv: AvoidExpert,
    LidarTrackEnv: TrackExpert,
    LidarNav1Env: Nav1Expert,
    LidarNav2Env: Nav2Expert,
    GridNavEnv: GridNavExpert,
}


def make_expert(env: gym.Env, seed: int | None = None, **kwargs: Any) -> Expert:
    """The scripted expert of an env's task (see :data:`EXPERTS`)."""
    for env_class, expert_class in EXPERTS.items():
        if isinstance(env.unwrapped, env_class):
            return expert_class(env, seed=seed, **kwargs)
    raise ValueError(f"No expert for {type(env.unwrapped).__name__}; experts exist for {[c.__name__ for c in EXPERTS]}")
