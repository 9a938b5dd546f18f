"""
The Wheeltec mini mecanum robot as a pymunk body.

Footprint 0.27 x 0.22 m (long side along the robot's +x, its forward direction). Nine actions:
0 = stop, ``k = 1..8`` = drive in direction ``(k - 1) * 45`` degrees in the robot frame
(1 forward, 3 left, 5 backward, 7 right), at ``speed`` m/s. A move goes through mecanum wheel
kinematics: the commanded body velocity gives four wheel speeds, which are limited in speed
(``max_wheel_speed``) and ramp toward their command at most ``max_wheel_acceleration`` rad/s^2;
the forward kinematics of the ramped wheel speeds give the body velocity. The actions have no
turn, so the heading stays fixed (the body's moment is infinite and its angular velocity held at 0):
the robot keeps the heading it was placed with (default 0, facing the world's +x axis; the worlds
take one from ``reset(options={"robot_pose": (x, y, heading)})``), and the moves turn with it.

The velocity is set inside the body's ``velocity_func``, so pymunk's contact solver sees it and
the robot cannot sink into or tunnel through walls (with ``collision_slop`` in metres, set by the
world).
"""

import math

import numpy as np
import pymunk

from sb3_hdc.checks import check_real
from sb3_hdc.envs.kinematics import (  # noqa: F401  (re-exported: the robot's facts, as before)
    ACTION_NAMES,
    HALF_TRACK,
    HALF_WHEELBASE,
    LENGTH,
    N_ACTIONS,
    STOP,
    WHEEL_RADIUS,
    WIDTH,
    action_direction,
    forward_kinematics,
    inverse_kinematics,
)

ROBOT_CATEGORY = 0b1
OBSTACLE_CATEGORY = 0b10
ROBOT_COLLISION_TYPE, OBSTACLE_COLLISION_TYPE = 1, 2


class MecanumRobot:
    """
    :param space: the pymunk space to add the robot to
    :param position: initial position (m)
    :param heading: fixed heading (rad, finite; counter-clockwise from the world's +x axis)
    :param speed: driving speed of the 8 moves (m/s, finite and > 0)
    :param max_wheel_speed: wheel speed limit (rad/s, > 0; default: 0.8 m/s of the remote's top speed)
    :param max_wheel_acceleration: wheel acceleration limit (rad/s^2, > 0)
    """

    def __init__(
        self,
        space: pymunk.Space,
        position: tuple[float, float],
        heading: float = 0.0,
        speed: float = 0.35,
        max_wheel_speed: float = 0.8 / WHEEL_RADIUS,
        max_wheel_acceleration: float = 2.0 / WHEEL_RADIUS,
    ) -> None:
        self.speed = check_real("speed", speed, low=0.0, low_open=True)
        self.max_wheel_speed = check_real("max_wheel_speed", max_wheel_speed, low=0.0, low_open=True)
        self.max_wheel_acceleration = check_real("max_wheel_acceleration", max_wheel_acceleration, low=0.0, low_open=True)
        self.heading = check_real("heading", heading)
        # wheel speeds and their command, as plain floats: the ramp runs at every physics substep
        self.wheels = [0.0] * 4
        self.command = [0.0] * 4
        self._world_velocity: tuple[float, float] | None = None  # of the wheels' speeds, while they hold
        self.body = pymunk.Body(mass=1.5, moment=float("inf"))
        self.body.position = position
        self.body.angle = heading
        self.body.velocity_func = self._velocity_func
        self.shape = pymunk.Poly.create_box(self.body, (LENGTH, WIDTH))
        self.shape.friction = 0.0
        self.shape.collision_type = ROBOT_COLLISION_TYPE
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=OBSTACLE_CATEGORY)
        space.add(self.body, self.shape)

    @property
    def position(self) -> np.ndarray:
        return np.array(self.body.position)

    @property
    def velocity(self) -> np.ndarray:
        return np.array(self.body.velocity)

    def act(self, action: int) -> None:
        """Set the wheel command for an action (applied over the next physics steps)."""
        vx, vy = self.speed * action_direction(action)
        command = inverse_kinematics(vx, vy)
        peak = np.abs(command).max()
        if peak > self.max_wheel_speed:  # scale down, keeping the direction
            command *= self.max_wheel_speed / peak
        self.command = command.tolist()

    def _velocity_func(self, body: pymunk.Body, gravity: tuple[float, float], damping: float, dt: float) -> None:
        if self.wheels != self.command or self._world_velocity is None:
            step = self.max_wheel_acceleration * dt
            self.wheels = [wheel + min(max(command - wheel, -step), step) for wheel, command in zip(self.wheels, self.command)]
            vx, vy, _ = forward_kinematics(self.wheels)
            cos, sin = math.cos(self.heading), math.sin(self.heading)
            self._world_velocity = (vx * cos - vy * sin, vx * sin + vy * cos)
        # once the wheels have reached their command the velocity holds, but contacts change the body's, so it is
        # set again at every substep
        body.velocity = self._world_velocity
        body.angular_velocity = 0.0
