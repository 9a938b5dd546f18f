"""
Navigation 1 (NAV1, paper section V): drive a loop around a set of centrally placed boxes.

Observation: ``Box(0, 12, (history, n_beams), float32)``, the last ``history`` LiDAR scans (m),
newest first; beam 0 straight ahead, counter-clockwise. The first scan is repeated at reset.

Actions: ``Discrete(9)``: 0 stop, ``k`` = move in direction ``(k - 1) * 45`` degrees (robot frame).

Reward: +1 for reaching each corner checkpoint in order (within 0.45 m; counter-clockwise: bottom-left,
bottom-right, top-right, top-left), +1 more for closing the lap back at the start; -1 on hitting a
wall or a box. 0 otherwise.

Termination: the lap closed (``info["success"]``) or a collision. Truncation: the step limit
(600 steps, as registered).

Scene: a 6 x 5 m walled arena; three boxes (sizes jittered per episode) form a block of about
2.6 x 1.4 m in the middle, leaving corridors of about 1.7 m; the robot starts in the left corridor.

Version history: v0: initial version; later within v0: arguments, reset options and actions are
validated, ``step`` before reset or after termination raises ``RuntimeError``, and ``robot_pose``
takes a heading (the rules of :mod:`sb3_hdc.envs.world`; trajectories of valid inputs are unchanged).
"""

from typing import Any

import numpy as np

from sb3_hdc.envs.world import LidarWorldEnv

CHECKPOINT_RADIUS = 0.45


class LidarNav1Env(LidarWorldEnv):
    """:param kwargs: :class:`~sb3_hdc.envs.world.LidarWorldEnv` arguments"""

    width, height = 6.0, 5.0

    def _build(self) -> tuple[float, float]:
        self.add_arena_walls()
        rng = self.np_random
        cx, cy = self.width / 2, self.height / 2
        block_w, block_h = 2.6 + rng.uniform(-0.2, 0.2), 1.4 + rng.uniform(-0.15, 0.15)
        third = block_w / 3
        for i in range(3):
            jitter = rng.uniform(-0.05, 0.05, size=2)
            self.add_box((cx - block_w / 2 + third * (i + 0.5) + jitter[0], cy + jitter[1]), (third - 0.02, block_h))
        left, right = (cx - block_w / 2) / 2, self.width - (cx - block_w / 2) / 2
        bottom, top = (cy - block_h / 2) / 2, self.height - (cy - block_h / 2) / 2
        start = (left + rng.uniform(-0.1, 0.1), cy + rng.uniform(-0.2, 0.2))
        self.checkpoints = np.array([(left, bottom), (right, bottom), (right, top), (left, top), start])
        self.next_checkpoint = 0
        return start

    def _score(self, collided: bool) -> tuple[float, bool, dict[str, Any]]:
        reward, success = 0.0, False
        if collided:
            return -1.0, True, {"success": False, "checkpoints_passed": self.next_checkpoint}
        target = self.checkpoints[self.next_checkpoint]
        if np.hypot(*(self.robot.position - target)) < CHECKPOINT_RADIUS:
            reward = 1.0
            self.next_checkpoint += 1
            success = self.next_checkpoint == len(self.checkpoints)
        return reward, success, {"success": success, "checkpoints_passed": self.next_checkpoint}

    def _markers(self) -> list:
        return [
            (tuple(point), (40, 160, 40) if i >= self.next_checkpoint else (180, 180, 180))
            for i, point in enumerate(self.checkpoints)
        ]
