"""
The mecanum robot's facts that need no simulator (numpy only): its size, its nine actions and their names, and
the wheel kinematics (the field notes' Wheeltec mini mecanum). :mod:`sb3_hdc.envs.robot` builds the pymunk body on
these; the controller file carries the action names to the robot, so exporting a model imports no pymunk.

Nine actions: 0 = stop, ``k = 1..8`` = drive in direction ``(k - 1) * 45`` degrees in the robot frame
(1 forward, 3 left, 5 backward, 7 right).
"""

import math

import numpy as np

WHEEL_RADIUS = 0.0375  # m (75 mm wheels)
HALF_TRACK = 0.093  # m
HALF_WHEELBASE = 0.085  # m
LENGTH, WIDTH = 0.27, 0.22  # m
N_ACTIONS = 9
ACTION_NAMES = (
    "stop",
    "forward",
    "forward-left",
    "left",
    "backward-left",
    "backward",
    "backward-right",
    "right",
    "forward-right",
)
STOP = ACTION_NAMES.index("stop")  # the action that does nothing: the reference policy 'always stop'


def action_direction(action: int) -> np.ndarray:
    """Unit vector of an action in the robot frame (zeros for stop)."""
    if not 0 <= int(action) < N_ACTIONS:
        raise ValueError(f"Action must be an integer in [0, {N_ACTIONS - 1}], got {action}")
    if action == 0:
        return np.zeros(2)
    angle = (int(action) - 1) * math.pi / 4
    return np.array([math.cos(angle), math.sin(angle)])


def inverse_kinematics(vx: float, vy: float, wz: float = 0.0) -> np.ndarray:
    """Wheel angular speeds (FL, FR, RL, RR) for a body velocity in the robot frame."""
    k = HALF_TRACK + HALF_WHEELBASE
    return np.array([vx - vy - k * wz, vx + vy + k * wz, vx + vy - k * wz, vx - vy + k * wz]) / WHEEL_RADIUS


def forward_kinematics(wheels: np.ndarray | list[float]) -> tuple[float, float, float]:
    """Body velocity (vx, vy, wz) in the robot frame from wheel speeds (FL, FR, RL, RR)."""
    fl, fr, rl, rr = wheels
    k = HALF_TRACK + HALF_WHEELBASE
    vx = WHEEL_RADIUS / 4 * (fl + fr + rl + rr)
    vy = WHEEL_RADIUS / 4 * (-fl + fr + rl - rr)
    wz = WHEEL_RADIUS / (4 * k) * (-fl + fr - rl + rr)
    return vx, vy, wz
