"""
Validation of the envs' constructor arguments, reset options, actions and call order.

Each bad input must fail with a clear error (the argument or option named, the value given and what
is accepted): ``TypeError`` for a wrong type, ``ValueError`` for a wrong value, ``RuntimeError`` for
a call out of order. Valid inputs behave as before (seeded trajectories: tests/test_envs.py).
"""

import math
import re

import gymnasium as gym
import numpy as np
import pytest

from sb3_hdc import envs
from sb3_hdc.envs.avoid import LidarAvoidEnv
from sb3_hdc.envs.grid_nav import GridNavEnv
from sb3_hdc.envs.nav1 import LidarNav1Env
from sb3_hdc.envs.nav2 import LidarNav2Env
from sb3_hdc.envs.track import LidarTrackEnv

TASKS = ["avoid", "track", "nav1", "nav2"]
TASK_CLASSES = {"avoid": LidarAvoidEnv, "track": LidarTrackEnv, "nav1": LidarNav1Env, "nav2": LidarNav2Env}
SMALL = {"n_beams": 16, "history": 2}  # cheap scans: these tests check rules, not the sensor
NAN, INF = float("nan"), float("inf")


def lidar_env(task: str, **kwargs):
    """The task's env itself (no wrappers), with cheap scans unless the test says otherwise."""
    return TASK_CLASSES[task](**{**SMALL, **kwargs})


def check_message(error: pytest.ExceptionInfo, name: str, value: object) -> None:
    """The message names the argument, shows the value given and says what is accepted."""
    message = str(error.value)
    assert name in message and repr(value) in message and "must be" in message, message


# --- constructor arguments -----------------------------------------------------------------------

WORLD_CASES = [
    ("speed", NAN, ValueError),
    ("speed", INF, ValueError),
    ("speed", 0.0, ValueError),
    ("speed", -0.35, ValueError),
    ("speed", "fast", TypeError),
    ("speed", True, TypeError),
    ("speed", None, TypeError),
    ("history", 0, ValueError),
    ("history", -3, ValueError),
    ("history", 1.5, TypeError),
    ("history", 7.0, TypeError),
    ("history", True, TypeError),
    ("n_beams", 0, ValueError),
    ("n_beams", 16.0, TypeError),
    ("n_beams", "720", TypeError),
    ("noise", "yes", TypeError),
    ("noise", 1, TypeError),
    ("noise", None, TypeError),
    ("dropout", -0.1, ValueError),
    ("dropout", 1.5, ValueError),
    ("dropout", NAN, ValueError),
    ("dropout", "0.1", TypeError),
    ("max_range", 0.1, ValueError),  # not above the LiDAR's 0.15 m minimum
    ("max_range", INF, ValueError),
    ("max_range", "12", TypeError),
    ("lidar_caster", "opengl", ValueError),
    ("lidar_caster", None, ValueError),
    ("lidar_caster", 0, TypeError),
    ("render_mode", "rgb", ValueError),
    ("render_mode", 1, TypeError),
]


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize(("name", "value", "error"), WORLD_CASES)
def test_world_arguments_are_validated(task, name, value, error):
    with pytest.raises(error) as raised:
        lidar_env(task, **{name: value})
    check_message(raised, name, value)
    with pytest.raises(error, match=name):  # the user-facing LidarEnv, too
        envs.make_lidar_env(task=task, **{**SMALL, name: value})


TASK_CASES = [
    ("avoid", "n_obstacles", 0, ValueError),
    ("avoid", "n_obstacles", 1.5, TypeError),
    ("avoid", "n_obstacles", True, TypeError),
    ("avoid", "obstacle_speed", NAN, ValueError),
    ("avoid", "obstacle_speed", 0.0, ValueError),
    ("avoid", "obstacle_speed", -0.25, ValueError),
    ("avoid", "safe_distance", -0.1, ValueError),
    ("avoid", "safe_distance", NAN, ValueError),
    ("avoid", "safe_distance", "0.5", TypeError),
    ("track", "n_people", 0, ValueError),
    ("track", "n_people", 2.0, TypeError),
    ("track", "walk_speed", NAN, ValueError),
    ("track", "walk_speed", -1.0, ValueError),
    ("track", "near", 0.0, ValueError),
    ("track", "near", -0.35, ValueError),
    ("track", "near", 2.0, ValueError),  # not below far (2.0)
    ("track", "far", 0.35, ValueError),  # not above near (0.35)
    ("track", "far", INF, ValueError),
    ("track", "arena", 2.0, ValueError),
    ("track", "arena", NAN, ValueError),
    ("track", "arena", "7", TypeError),
    ("nav2", "n_boxes", -1, ValueError),
    ("nav2", "n_boxes", 2.5, TypeError),
    ("nav2", "n_posts", -1, ValueError),
    ("nav2", "n_posts", None, TypeError),
    ("nav2", "layout_seed", -1, ValueError),
    ("nav2", "layout_seed", True, TypeError),
    ("nav2", "layout_seed", 1.5, TypeError),
]


@pytest.mark.parametrize(("task", "name", "value", "error"), TASK_CASES)
def test_task_arguments_are_validated(task, name, value, error):
    with pytest.raises(error) as raised:
        lidar_env(task, **{name: value})
    check_message(raised, name, value)


GRID_CASES = [
    ("size", 1, ValueError),
    ("size", 2.5, TypeError),
    ("size", "10", TypeError),
    ("n_obstacles", -1, ValueError),
    ("n_obstacles", 99, ValueError),  # 10 x 10 leaves room for 98 and a start and a goal
    ("n_obstacles", True, TypeError),
    ("n_obstacles", 15.0, TypeError),
    ("render_mode", "human", ValueError),
    ("render_mode", 0, TypeError),
]


@pytest.mark.parametrize(("name", "value", "error"), GRID_CASES)
def test_grid_arguments_are_validated(name, value, error):
    with pytest.raises(error) as raised:
        GridNavEnv(**{name: value})
    check_message(raised, name, value)


def test_unknown_task_is_a_clear_error():
    with pytest.raises(ValueError, match="Unknown LiDAR task 'fly'.*'avoid'"):
        envs.make_lidar_env(task="fly")
    with pytest.raises(TypeError, match=r"task must be .*got \['avoid'\]"):
        envs.make_lidar_env(task=["avoid"])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dropout": 0.0, "noise": False},
        {"dropout": 1, "noise": np.bool_(True)},
        {"history": np.int64(1), "n_beams": np.int32(8)},
        {"speed": 1, "lidar_caster": "pymunk", "render_mode": "rgb_array"},
        {"speed": np.float32(0.2), "render_mode": None},
    ],
)
def test_valid_edge_arguments_are_accepted(kwargs):
    env = LidarNav1Env(**{**SMALL, **kwargs})
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape
    assert np.isfinite(env.step(1)[4]["robot_pose"]).all()
    assert LidarAvoidEnv(n_obstacles=np.int64(2), obstacle_speed=1, safe_distance=0, **SMALL).safe_distance == 0.0
    assert LidarTrackEnv(n_people=1, near=0.1, far=np.float64(3.0), **SMALL).far == 3.0
    assert LidarNav2Env(n_boxes=0, n_posts=0, layout_seed=np.int64(3), **SMALL).n_boxes == 0
    assert GridNavEnv(size=np.int64(2), n_obstacles=2).n_obstacles == 2


# --- call order: step before reset, after termination, after a failed reset ---------------------

ALL_UNWRAPPED = [*(lambda task=task, **kwargs: lidar_env(task, **kwargs) for task in TASKS), GridNavEnv]


@pytest.mark.parametrize("make", ALL_UNWRAPPED, ids=[*TASKS, "grid"])
def test_step_before_reset_is_a_clear_error(make):
    env = make(render_mode="rgb_array")
    with pytest.raises(RuntimeError, match=r"reset\(\) before step\(\)"):
        env.step(0)
    with pytest.raises(RuntimeError, match=r"reset\(\) before render\(\)"):
        env.render()


def test_step_before_reset_of_the_lidar_env_is_a_clear_error():
    env = envs.make_lidar_env(task="nav1", **SMALL)  # TimeLimit(task): no gymnasium order enforcing in between
    with pytest.raises(RuntimeError, match=r"reset\(\) before step\(\)"):
        env.step(0)


@pytest.mark.parametrize("task", TASKS)
def test_step_after_termination_is_a_clear_error(task, monkeypatch):
    env = lidar_env(task)
    env.reset(seed=0)
    monkeypatch.setattr(env, "_score", lambda collided: (-1.0, True, {}))  # the task's own termination
    assert env.step(0)[2] is True
    for _ in range(2):  # and it stays refused, without paying -1 again
        with pytest.raises(RuntimeError, match=r"terminated.*call reset\(\)"):
            env.step(0)
    monkeypatch.undo()
    env.reset(seed=0)
    assert env.step(0)[2] is False  # a new episode steps again


def test_step_after_a_real_termination_is_a_clear_error():
    env = gym.make("LidarAvoid-v0", noise=False, n_beams=16)
    env.reset(seed=0, options={"robot_pose": (3.0, 3.0)})
    obstacle = env.unwrapped.obstacles[0]
    obstacle.position, obstacle.velocity = (3.6, 3.0), (0.0, 0.0)
    assert env.step(0)[1:3] == (-1.0, True)
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):  # through gymnasium's wrappers
        env.step(0)

    grid = gym.make("GridNav-v0")
    grid.reset(seed=0, options={"robot_pose": (0, 0)})
    assert grid.step(2)[1:3] == (-1.0, True)  # down, off the grid
    with pytest.raises(RuntimeError, match=r"terminated.*call reset\(\)"):
        grid.step(1)


def test_truncation_is_the_wrappers_and_does_not_refuse_steps():
    """TimeLimit truncates; the env does not know, so stepping on after truncated=True still works."""
    env = gym.make("GridNav-v0", max_episode_steps=1)
    env.reset(seed=0)
    path = env.unwrapped.shortest_path()
    assert len(path) > 2
    assert env.step(path[0])[2:4] == (False, True)
    env.step(env.unwrapped.shortest_path()[0])  # no error: gymnasium leaves this undefined, the env allows it


def test_step_after_a_failed_reset_is_a_clear_error():
    env = lidar_env("nav1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a free place"):
        env.reset(seed=0, options={"robot_pose": (3.0, 2.5)})  # inside the central boxes
    with pytest.raises(RuntimeError, match=r"reset\(\) before step\(\)"):
        env.step(0)
    env.reset(seed=0)
    env.step(0)


# --- reset options -------------------------------------------------------------------------------

BAD_POSES = [
    ("ab", TypeError),
    (b"ab", TypeError),
    (5, TypeError),
    ((1, 2, "c"), TypeError),
    ((True, 2.5), TypeError),
    ({"x": 1, "y": 2}, TypeError),
    (np.array([[0.8, 2.5]]), TypeError),
    (np.array(0.8), TypeError),
    ((1.0,), ValueError),
    ((0.8, 2.5, 0.0, 1.0), ValueError),
    ((NAN, 2.5), ValueError),
    ((0.8, INF), ValueError),
    ((0.8, 2.5, NAN), ValueError),
]


@pytest.mark.parametrize(("pose", "error"), BAD_POSES, ids=[repr(p) for p, _ in BAD_POSES])
def test_bad_robot_pose_is_a_clear_error(pose, error):
    env = lidar_env("nav1")
    with pytest.raises(error, match=r"robot_pose must be \(x, y\) or \(x, y, heading\)") as raised:
        env.reset(seed=0, options={"robot_pose": pose})
    assert "metres" in str(raised.value) and "6.0 x 5.0 m arena" in str(raised.value)


def test_robot_pose_outside_the_arena_or_on_an_obstacle_is_a_clear_error():
    env = lidar_env("nav1")
    for pose in [(-1.0, 2.5), (0.8, 7.0), (3.0, 2.5)]:
        with pytest.raises(ValueError, match=r"not a free place.*6.0 x 5.0 m arena"):
            env.reset(seed=0, options={"robot_pose": pose})


@pytest.mark.parametrize(
    ("options", "error", "fragment"),
    [
        ([("robot_pose", (0.8, 2.5))], TypeError, r"options must be a dict.*got \[\("),
        ("robot_pose", TypeError, "options must be a dict"),
        ({"robot_psoe": (0.8, 2.5)}, ValueError, r"unknown option 'robot_psoe'.*'robot_pose'"),
    ],
)
@pytest.mark.parametrize("make", [lambda: lidar_env("nav1"), GridNavEnv], ids=["nav1", "grid"])
def test_bad_options_are_a_clear_error(make, options, error, fragment):
    with pytest.raises(error, match=fragment):
        make().reset(seed=0, options=options)


def test_empty_and_none_options_are_the_default_placement():
    env = lidar_env("nav1", noise=False, dropout=0.0)
    default = env.reset(seed=0)
    for options in ({}, {"robot_pose": None}, None):
        obs, info = env.reset(seed=0, options=options)
        assert np.array_equal(obs, default[0]) and info == default[1]


def test_heading_is_honoured():
    env = lidar_env("nav1", noise=False, dropout=0.0, n_beams=72, history=1)  # 5 degrees per beam
    ahead, info = env.reset(seed=0, options={"robot_pose": (0.8, 2.5)})
    assert info["robot_pose"] == pytest.approx((0.8, 2.5, 0.0))
    turned, info = env.reset(seed=0, options={"robot_pose": (0.8, 2.5, math.pi / 2)})
    assert info["robot_pose"] == pytest.approx((0.8, 2.5, math.pi / 2)) and env.robot.body.angle == math.pi / 2
    assert not np.array_equal(turned, ahead)
    # facing +y, beam i looks where beam i + 18 (90 degrees on) looked facing +x
    assert turned[0] == pytest.approx(np.roll(ahead[0], -18), abs=1e-4)
    # forward (action 1) now drives along +y, and the heading stays
    for _ in range(6):
        _, _, terminated, _, info = env.step(1)
        assert not terminated
    x, y, heading = info["robot_pose"]
    assert x == pytest.approx(0.8, abs=1e-6) and y > 2.5 + 0.1 and heading == math.pi / 2
    # numpy numbers and arrays are poses too
    _, info = env.reset(seed=0, options={"robot_pose": np.array([0.8, 2.5, -math.pi / 4])})
    assert info["robot_pose"] == pytest.approx((0.8, 2.5, -math.pi / 4))


def test_free_place_check_turns_the_footprint_with_the_heading():
    env = lidar_env("nav1")
    pose = (0.133, 2.5)  # 0.135 m is half the robot's length, 0.11 m half its width; the wall face is at 0.02
    with pytest.raises(ValueError, match="not a free place"):
        env.reset(seed=0, options={"robot_pose": pose})
    _, info = env.reset(seed=0, options={"robot_pose": (*pose, math.pi / 2)})  # turned, it fits
    assert info["robot_pose"][2] == math.pi / 2 and not env.is_free(pose) and env.is_free(pose, heading=math.pi / 2)


@pytest.mark.parametrize("task", ["avoid", "track"])
def test_experts_drive_in_the_robot_frame_of_a_turned_robot(task):
    from sb3_hdc.envs.experts import _LidarExpert, make_expert

    env = lidar_env(task)
    env.reset(seed=0, options={"robot_pose": (3.0, 3.0, math.pi / 2)})
    expert = make_expert(env, seed=0)
    assert isinstance(expert, _LidarExpert)
    assert expert._world_direction(1) == pytest.approx([0.0, 1.0])  # forward is +y when facing +y
    assert expert._world_direction(3) == pytest.approx([-1.0, 0.0])  # left is -x


# --- GridNav placement ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [1, 12, 18, 20, 22, 23])
def test_grid_pose_on_an_obstacle_keeps_the_pose_and_moves_the_obstacle(seed):
    env = GridNavEnv()
    obs, info = env.reset(seed=seed, options={"robot_pose": (5, 5)})
    assert info["position"] == (5, 5) and not env.obstacles[5, 5]
    assert env.obstacles.sum() == env.n_obstacles and info["goal"] != (5, 5)
    assert env.shortest_path() is not None
    assert obs[-1] == 4 and obs[:4].tolist() == [float(env.blocked(np.array((5, 5)) + m)) for m in envs.grid_nav.MOVES]


def test_grid_pose_on_a_free_cell_keeps_the_layout():
    env = GridNavEnv()
    env.reset(seed=0)
    obstacles, goal, start = env.obstacles.copy(), tuple(env.goal), tuple(env.position)
    free = next(
        (x, y)
        for x in range(10)
        for y in range(10)
        if not obstacles[x, y] and (x, y) not in (goal, start) and env.shortest_path(start=(x, y)) is not None
    )
    _, info = env.reset(seed=0, options={"robot_pose": free})
    assert info["position"] == free and info["goal"] == goal and np.array_equal(env.obstacles, obstacles)
    # on the goal: the goal moves to the cell the robot would have started from
    _, info = env.reset(seed=0, options={"robot_pose": goal})
    assert info["position"] == goal and info["goal"] == start and np.array_equal(env.obstacles, obstacles)


@pytest.mark.parametrize(
    ("pose", "error"),
    [
        ((2.7, 3.2), TypeError),
        (np.array(5), TypeError),
        (np.array([[5, 5]]), TypeError),
        ((2.0, 3.0), TypeError),
        ((True, 3), TypeError),
        ("ab", TypeError),
        (5, TypeError),
        ((1, 2, "c"), ValueError),
        ((1, 2, 0), ValueError),
        ((1,), ValueError),
        ((10, 0), ValueError),
        ((0, -1), ValueError),
    ],
)
def test_bad_grid_pose_is_a_clear_error(pose, error):
    with pytest.raises(error, match=r"robot_pose must be a cell \(x, y\) of integers in 0\.\.9") as raised:
        GridNavEnv().reset(seed=0, options={"robot_pose": pose})
    assert repr(pose) in str(raised.value)


def test_grid_pose_accepts_numpy_integers():
    env = GridNavEnv()
    assert env.reset(seed=1, options={"robot_pose": np.array([5, 5])})[1]["position"] == (5, 5)
    assert env.reset(seed=1, options={"robot_pose": (np.int32(5), 5)})[1]["position"] == (5, 5)


# --- actions -------------------------------------------------------------------------------------

BAD_ACTIONS = [
    (NAN, TypeError),
    (None, TypeError),
    (True, TypeError),
    (False, TypeError),
    (1.5, TypeError),
    (1.0, TypeError),  # whole floats are refused too: actions are integers, as Discrete.contains says
    (np.float64(1.0), TypeError),
    (np.array(1.0), TypeError),
    (np.bool_(True), TypeError),
    (np.array([1, 2]), TypeError),
    (np.array([[1]]), TypeError),
    ("1", TypeError),
    ([1], TypeError),
    (-1, ValueError),
    (np.int64(-1), ValueError),
]


ACTION_ENVS = [(lambda: lidar_env("avoid"), 9), (lambda: lidar_env("nav2"), 9), (GridNavEnv, 4)]


@pytest.mark.parametrize(("make", "n"), ACTION_ENVS, ids=["avoid", "nav2", "grid"])
@pytest.mark.parametrize(("action", "error"), BAD_ACTIONS, ids=[repr(a) for a, _ in BAD_ACTIONS])
def test_bad_action_is_a_clear_error(make, n, action, error):
    env = make()
    env.reset(seed=0)
    with pytest.raises(error, match=rf"action must be an integer in 0\.\.{n - 1}") as raised:
        env.step(action)
    assert repr(action) in str(raised.value)
    env.step(0)  # a refused action leaves the episode as it was: it steps on


@pytest.mark.parametrize(("make", "n"), ACTION_ENVS, ids=["avoid", "nav2", "grid"])
def test_out_of_range_action_is_a_clear_error(make, n):
    env = make()
    env.reset(seed=0)
    for action in (n, np.int64(n), np.array(n), np.array([n], dtype=np.uint8)):
        with pytest.raises(ValueError, match=rf"action must be an integer in 0\.\.{n - 1}, got {re.escape(repr(action))}"):
            env.step(action)


VALID_FORMS = [
    lambda a: a,
    np.int64,
    np.int32,
    np.uint8,
    lambda a: np.array(a),
    lambda a: np.array([a]),
    lambda a: np.array([a], dtype=np.int8),
]


@pytest.mark.parametrize("env_id", ["LidarAvoid-v0", "GridNav-v0"])
def test_integer_actions_of_every_form_give_the_same_trajectory(env_id):
    def rollout(form):
        env = gym.make(env_id, **({"n_beams": 16} if env_id != "GridNav-v0" else {}))
        observations = [env.reset(seed=3)[0]]
        for action in [1, 2, 3, 1]:
            obs, _, terminated, _, _ = env.step(form(action))
            observations.append(obs)
            if terminated:
                break
        return np.stack(observations)

    reference = rollout(int)
    for form in VALID_FORMS:
        assert np.array_equal(rollout(form), reference)


def test_sb3_actions_pass_through_a_dummy_vec_env():
    from stable_baselines3.common.env_util import make_vec_env

    for actions in (np.array([1, 2]), np.array([[1], [2]])):  # DQN's actions, and a (n_envs, 1) batch
        venv = make_vec_env("GridNav-v0", n_envs=2, seed=0)  # env i reset from seed i
        venv.reset()
        observations, _, dones, infos = venv.step(actions)
        for i, action in enumerate((1, 2)):
            env = gym.make("GridNav-v0")
            env.reset(seed=i)
            expected = env.step(action)[0]
            got = infos[i]["terminal_observation"] if dones[i] else observations[i]  # a done env is reset at once
            assert np.array_equal(got, expected)


def test_wrong_types_are_value_errors_too():
    """Code that caught the ValueError some wrong types raised before (layout_seed=True, action 1.5) still catches them."""
    from sb3_hdc.checks import InvalidTypeError

    assert issubclass(InvalidTypeError, TypeError) and issubclass(InvalidTypeError, ValueError)
    with pytest.raises(ValueError, match="layout_seed"):
        LidarNav2Env(layout_seed=True, **SMALL)
    env = GridNavEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"0\.\.3"):
        env.step(1.5)
