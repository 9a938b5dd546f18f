"""
Object tracking (TRA, paper section V): several people walk around; the robot follows the closest
one, keeping it within a distance band.

Observation: ``Box(0, 12, (history, n_beams), float32)``, the last ``history`` LiDAR scans (m),
newest first; beam 0 straight ahead, counter-clockwise. The first scan is repeated at reset.

Actions: ``Discrete(9)``: 0 stop, ``k`` = move in direction ``(k - 1) * 45`` degrees (robot frame).

Reward: 0 per step; a single -1 when the closest person is lost (farther than ``far`` = 2.0 m,
robot centre to the person's surface) or approached too closely (nearer than ``near`` = 0.35 m),
or the robot hits anything.

Termination: that failure. Truncation: the step limit (300 steps, as registered).
Score: steps tracked.

Scene: a walled square arena, ``arena`` m a side (7 m), and ``n_people`` people (discs of radius 0.2 m) walking at
``walk_speed`` (0.25 m/s) between random waypoints, pausing now and then; the robot starts about
1 m from one of them.

Version history: v0: initial version; later within v0: arguments, reset options and actions are
validated, ``step`` before reset or after termination raises ``RuntimeError``, and ``robot_pose``
takes a heading (the rules of :mod:`sb3_hdc.envs.world`; trajectories of valid inputs are unchanged); the
``arena`` argument (default 7 m, as before).
"""

from typing import Any

import numpy as np

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.envs.world import LidarWorldEnv

PERSON_RADIUS = 0.2


class LidarTrackEnv(LidarWorldEnv):
    """
    :param n_people: people walking around (an integer >= 1)
    :param walk_speed: their speed (m/s, finite and > 0)
    :param near: closest allowed distance to the closest person (m, finite, > 0 and < ``far``)
    :param far: farthest allowed distance before the person counts as lost (m, finite and > ``near``)
    :param arena: the side of the square walled arena (m, finite and >= 3); people walk between
        waypoints at least 1 m from its walls
    :param kwargs: :class:`~sb3_hdc.envs.world.LidarWorldEnv` arguments
    """

    metadata = {**LidarWorldEnv.metadata, "score": "steps survived"}  # the paper scores AVO and TRA by survival

    def __init__(
        self,
        n_people: int = 3,
        walk_speed: float = 0.25,
        near: float = 0.35,
        far: float = 2.0,
        arena: float = 7.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.n_people = check_int("n_people", n_people, minimum=1)
        self.walk_speed = check_real("walk_speed", walk_speed, low=0.0, low_open=True)
        self.near = check_real("near", near, low=0.0, low_open=True)
        self.far = check_real("far", far, low=0.0, low_open=True)
        self.width = self.height = check_real("arena", arena, low=3.0)
        if not self.near < self.far:
            raise ValueError(f"near must be below far (0 < near < far, in m), got near={near!r} and far={far!r}")

    def _waypoint(self) -> np.ndarray:
        return self.np_random.uniform(1.0, self.width - 1.0, size=2)

    def _build(self) -> tuple[float, float]:
        self.add_arena_walls()
        rng = self.np_random
        self.people, self.waypoints, self.pauses = [], [], np.zeros(self.n_people)
        for _ in range(self.n_people):
            self.people.append(self.add_mover(tuple(self._waypoint()), PERSON_RADIUS))
            self.waypoints.append(self._waypoint())
        leader = np.array(self.people[0].position)
        for _ in range(100):
            angle = rng.uniform(0, 2 * np.pi)
            start = leader + 1.0 * np.array([np.cos(angle), np.sin(angle)])
            if self.is_free(tuple(start), margin=0.1) and self._closest(start)[1] == 0:
                return tuple(start)
        return tuple(leader + (1.0, 0.0))

    def _closest(self, point: np.ndarray) -> tuple[float, int]:
        distances = [float(np.hypot(*(np.array(p.position) - point))) - PERSON_RADIUS for p in self.people]
        index = int(np.argmin(distances))
        return distances[index], index

    def _move_bodies(self, dt: float) -> None:
        rng = self.np_random
        for i, person in enumerate(self.people):
            if self.pauses[i] > 0:
                self.pauses[i] -= dt
                person.velocity = (0.0, 0.0)
                continue
            to_goal = self.waypoints[i] - np.array(person.position)
            distance = float(np.hypot(*to_goal))
            if distance < 0.1:
                self.waypoints[i] = self._waypoint()
                if rng.random() < 0.3:
                    self.pauses[i] = rng.uniform(0.5, 2.0)
                continue
            person.velocity = tuple(self.walk_speed * to_goal / distance)

    def target_distance(self) -> float:
        """Distance from the robot centre to the closest person's surface (m)."""
        return self._closest(self.robot.position)[0]

    def _score(self, collided: bool) -> tuple[float, bool, dict[str, Any]]:
        distance, index = self._closest(self.robot.position)
        lost = distance > self.far
        too_close = distance < self.near
        failed = collided or lost or too_close
        info = {"target_distance": distance, "target": index, "lost": lost, "too_close": too_close}
        return (-1.0 if failed else 0.0), failed, info
