import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sb3_hdc.compiled import available as compiled_loops_available
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.avoid import LidarAvoidEnv
from sb3_hdc.envs.experts import action_towards, make_expert
from sb3_hdc.envs.lidar import Lidar
from sb3_hdc.envs.nav2 import LidarNav2Env
from sb3_hdc.envs.robot import LENGTH, WIDTH, action_direction, forward_kinematics, inverse_kinematics
from sb3_hdc.envs.world import CONTROL_DT, OBSTACLE_FILTER

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

LIDAR_IDS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0"]
ALL_IDS = [*LIDAR_IDS, "LidarNav2Fixed-v0", "GridNav-v0", "LidarEnv"]


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_env_checkers_pass(env_id):
    gym_check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(env_id), warn=True)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_seeded_resets_and_steps_are_reproducible(env_id):
    def rollout(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        for action in np.random.default_rng(0).integers(0, env.action_space.n, 25):
            obs, reward, terminated, truncated, _ = env.step(int(action))
            trace.append(obs)
            if terminated or truncated:
                trace.append(env.reset()[0])
        return np.stack(trace)

    a, b, c = rollout(3), rollout(3), rollout(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_lidar_env_selects_the_task_and_history():
    assert isinstance(gym.make("LidarEnv").unwrapped, LidarAvoidEnv)
    env = gym.make("LidarEnv", task="nav2", history=1)
    assert isinstance(env.unwrapped, LidarNav2Env) and env.observation_space.shape == (1, 720)
    assert env.reset(seed=0)[0].shape == (1, 720)
    with pytest.raises(ValueError, match="Unknown LiDAR task 'fly'.*'avoid'"):
        gym.make("LidarEnv", task="fly")


def test_mecanum_kinematics_round_trip_and_moves():
    for action in range(1, 9):
        vx, vy = 0.35 * action_direction(action)
        assert np.allclose(forward_kinematics(inverse_kinematics(vx, vy))[:2], (vx, vy))
    assert action_direction(3) == pytest.approx([0, 1])  # left
    assert action_towards(np.array([1.0, 1.0])) == 2
    with pytest.raises(ValueError, match=r"\[0, 8\]"):
        action_direction(9)


def test_robot_accelerates_with_a_ramp_and_keeps_its_heading():
    env = gym.make("LidarNav1-v0", noise=False, dropout=0.0)
    env.reset(seed=0)
    robot = env.unwrapped.robot
    env.step(3)  # left
    first = np.hypot(*robot.velocity)
    for _ in range(5):
        env.step(3)
    assert 0 < first < 0.3 and np.hypot(*robot.velocity) == pytest.approx(0.35, abs=1e-3)
    assert robot.velocity[0] == pytest.approx(0, abs=1e-6) and robot.body.angle == 0.0


@pytest.mark.parametrize(("pose", "action", "axis", "limit"), [((5.5, 1.0), 1, 0, 6.0), ((0.5, 4.5), 3, 1, 5.0)])
def test_no_tunnelling_into_walls_at_full_speed(pose, action, axis, limit):
    env = gym.make("LidarNav1-v0", speed=0.8, noise=False, dropout=0.0)
    env.reset(seed=0, options={"robot_pose": pose})
    collisions = 0
    for _ in range(60):
        _, reward, terminated, _, info = env.step(action)
        collisions += info["collision"]
        if terminated:
            break
    half = (LENGTH if axis == 0 else WIDTH) / 2
    assert collisions >= 1 and reward == -1.0
    # the wall's inner face is at limit - 0.02; penetration stays under 1 cm
    assert env.unwrapped.robot.position[axis] + half < limit - 0.02 + 0.01


def test_no_tunnelling_over_long_random_rollouts():
    env = gym.make("LidarNav2-v0", speed=0.8, noise=False, dropout=0.0).unwrapped
    env._score = lambda collided: (0.0, False, {})  # drive on through collisions (a terminated episode refuses steps)
    rng = np.random.default_rng(0)
    for episode in range(3):
        env.reset(seed=episode)
        for _ in range(300):
            env.step(int(rng.integers(1, 9)))
            x, y = env.robot.position
            assert LENGTH / 2 - 0.02 < x < env.width - LENGTH / 2 + 0.02
            assert WIDTH / 2 - 0.02 < y < env.height - WIDTH / 2 + 0.02
            # the robot centre never gets inside an obstacle
            assert env.clearance() > min(LENGTH, WIDTH) / 2 - 0.02


@pytest.mark.parametrize("env_id", LIDAR_IDS)
def test_lidar_matches_pymunk_segment_queries(env_id):
    env = gym.make(env_id, noise=False, dropout=0.0).unwrapped
    env.reset(seed=7)
    for step in range(6):
        env.step(step % 9)
        position, lidar = env.robot.position, env.lidar
        exact = lidar.true_ranges(tuple(position), env.robot.heading, *lidar.scene(env.obstacle_shapes()))
        for i, angle in enumerate(lidar.angles):
            end = position + 20 * np.array([np.cos(angle), np.sin(angle)])
            hit = env.space.segment_query_first(tuple(position), tuple(end), 0, OBSTACLE_FILTER)
            expected = np.inf if hit is None else hit.alpha * 20
            assert exact[i] == pytest.approx(expected, abs=1e-6), (i, exact[i], expected)


needs_numba = pytest.mark.skipif(not compiled_loops_available(), reason="the compiled cast needs numba (extra fast)")


@needs_numba
def test_compiled_lidar_cast_gives_the_numpy_cast_s_bits():
    compiled, numpy_cast = Lidar(compiled=True), Lidar(compiled=False)
    rng, hits = np.random.default_rng(0), 0
    for scene in range(400):
        n_segments, n_circles = rng.integers(0, 25), rng.integers(0, 8)
        segments = rng.uniform(-8, 8, (n_segments, 2, 2))
        radii = np.where(rng.random(n_segments) < 0.5, 0.0, rng.uniform(0, 0.3, n_segments))  # thin and thick walls
        circles = np.c_[rng.uniform(-8, 8, (n_circles, 2)), rng.uniform(0.05, 1.0, n_circles)]
        origin = tuple(rng.uniform(-1, 1, 2))
        if scene % 5 == 0 and n_segments:  # a wall through the sensor, and a post around it
            segments[0, 0] = origin
        if scene % 7 == 0 and n_circles:
            circles[0] = (*origin, 0.5)
        heading = float(rng.uniform(-7, 7))
        fast = compiled.true_ranges(origin, heading, segments, radii, circles)
        reference = numpy_cast.true_ranges(origin, heading, segments, radii, circles)
        np.testing.assert_array_equal(fast.view(np.int64), reference.view(np.int64))  # bit for bit, inf included
        hits += np.isfinite(reference).sum()
    assert hits > 400 * 720 / 2  # most beams hit something: the scenes test the casts


@needs_numba
@pytest.mark.parametrize("env_id", [*LIDAR_IDS, "LidarNav2Fixed-v0"])
def test_envs_with_the_compiled_cast_run_as_with_the_numpy_cast(env_id):
    runs = []
    for compiled in (True, False):
        env = gym.make(env_id)
        env.unwrapped.lidar.compiled = compiled
        observations = [env.reset(seed=3)[0]]
        for action in np.random.default_rng(1).integers(0, 9, 150):
            observation, reward, terminated, truncated, info = env.step(int(action))
            observations.append(observation)
            if terminated or truncated:
                observations.append(env.reset()[0])
        runs.append(np.array(observations))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_lidar_compiled_option_is_checked():
    assert Lidar(compiled=False).compiled is False
    assert Lidar().compiled is compiled_loops_available()  # the default: compiled where numba is installed
    with pytest.raises(TypeError, match="compiled must be None, True or False"):
        Lidar(compiled="yes")


def test_lidar_noise_dropout_and_limits():
    lidar = Lidar(n_beams=8, max_range=5.0, dropout=0.5)
    env = gym.make("LidarNav1-v0").unwrapped
    env.reset(seed=0)
    shapes = env.obstacle_shapes()
    clean = lidar.scan((3.0, 0.3), 0.0, shapes)
    noisy = lidar.scan((3.0, 0.3), 0.0, shapes, np.random.default_rng(0))
    assert clean.dtype == np.float32 and np.all((clean >= 0.15) & (clean <= 5.0))
    assert np.sum(noisy == 5.0) > np.sum(clean == 5.0)  # dropouts read as max range
    assert clean[6] == pytest.approx(0.28, abs=1e-3)  # beam 6 points down (270 deg) to the wall face at y=0.02
    with pytest.raises(ValueError):
        Lidar(min_range=2.0, max_range=1.0)


def test_impossible_robot_pose_is_a_clear_error():
    env = gym.make("LidarNav1-v0")
    with pytest.raises(ValueError, match="not a free place"):
        env.reset(seed=0, options={"robot_pose": (3.0, 2.5)})  # inside the central boxes
    with pytest.raises(ValueError, match="not a free place"):
        env.reset(seed=0, options={"robot_pose": (-1.0, 2.5)})
    with pytest.raises(ValueError, match="robot_pose must be"):
        env.reset(seed=0, options={"robot_pose": (1.0,)})
    obs, info = env.reset(seed=0, options={"robot_pose": (0.8, 2.5)})
    assert info["robot_pose"][:2] == pytest.approx((0.8, 2.5))


def test_avoid_violation_ends_with_a_single_minus_one():
    env = gym.make("LidarAvoid-v0", noise=False)
    env.reset(seed=0, options={"robot_pose": (3.0, 3.0)})
    obstacle = env.unwrapped.obstacles[0]
    obstacle.position, obstacle.velocity = (4.0, 3.0), (0.0, 0.0)
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated) == (0.0, False) and info["obstacle_distance"] == pytest.approx(0.75, abs=0.01)
    obstacle.position = (3.6, 3.0)
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["violation"]) == (-1.0, True, True)


def test_track_fails_when_the_person_is_lost_or_too_close():
    env = gym.make("LidarTrack-v0", noise=False)
    env.reset(seed=0, options={"robot_pose": (3.5, 3.5)})
    people = env.unwrapped.people
    for person, position in zip(people, [(4.5, 3.5), (6.5, 6.5), (0.5, 6.5)]):
        person.position, person.velocity = position, (0.0, 0.0)
    env.unwrapped.pauses[:] = 100.0
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["target"]) == (0.0, False, 0)
    people[0].position = (6.2, 3.5)  # 2.5 m away: lost
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["lost"]) == (-1.0, True, True)
    env.reset(seed=0, options={"robot_pose": (3.5, 3.5)})
    env.unwrapped.pauses[:] = 100.0
    env.unwrapped.people[0].position = (3.9, 3.5)  # 0.2 m from its surface: too close
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["too_close"]) == (-1.0, True, True)


def test_nav1_checkpoints_in_order_and_collision():
    env = gym.make("LidarNav1-v0", noise=False)
    env.reset(seed=0)
    first = tuple(env.unwrapped.checkpoints[0])
    second = tuple(env.unwrapped.checkpoints[1])
    env.reset(seed=0, options={"robot_pose": second})  # out of order: nothing
    assert env.step(0)[1] == 0.0
    env.reset(seed=0, options={"robot_pose": first})
    _, reward, terminated, _, info = env.step(0)
    assert (reward, terminated, info["checkpoints_passed"]) == (1.0, False, 1)


def test_nav2_goal_reward_and_success():
    env = gym.make("LidarNav2-v0", noise=False)
    env.reset(seed=0)
    goal = env.unwrapped.goal
    env.reset(seed=0, options={"robot_pose": tuple(goal)})
    _, reward, terminated, _, info = env.step(0)
    assert terminated and info["success"] and reward >= 1.0
    assert len(env.unwrapped.checkpoints) >= 2


def test_grid_nav_rules():
    env = gym.make("GridNav-v0")
    obs, info = env.reset(seed=0)
    grid = env.unwrapped
    assert obs.shape == (7,) and obs[-1] == 4
    path = grid.shortest_path()
    for action in path[:-1]:
        obs, reward, terminated, _, _ = env.step(action)
        assert (reward, terminated) == (0.0, False)
    obs, reward, terminated, _, info = env.step(path[-1])
    assert (reward, terminated, info["success"]) == (1.0, True, True)
    obs, _ = env.reset(seed=1)
    blocked = [a for a in range(4) if obs[a] == 1.0]
    if blocked:
        _, reward, terminated, _, info = env.step(blocked[0])
        assert (reward, terminated, info["crashed"]) == (-1.0, True, True)


@pytest.mark.parametrize("env_id", LIDAR_IDS)
def test_render_rgb_array(env_id):
    pytest.importorskip("pygame")
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


@pytest.mark.parametrize(("env_id", "seeds"), [(i, range(3)) for i in [*LIDAR_IDS, "GridNav-v0"]])
def test_experts_succeed(env_id, seeds):
    env = gym.make(env_id)
    for seed in seeds:
        env.reset(seed=seed)
        expert = make_expert(env, seed=seed)
        while True:
            _, _, terminated, truncated, info = env.step(expert.act())
            if terminated or truncated:
                break
        success = info["success"] if "success" in info else truncated and not terminated
        assert success, (env_id, seed)


def test_avoid_expert_mostly_stops():
    data = demonstrations.record("LidarAvoid-v0", n_episodes=2, seed=0)
    counts = np.bincount(data["actions"], minlength=9)
    assert counts[0] > 3 * counts[1:].max()


def test_demonstration_round_trip_and_errors(tmp_path):
    data = demonstrations.record("GridNav-v0", n_episodes=3, seed=5)
    path = demonstrations.save(tmp_path / "demo.npz", data)
    loaded = demonstrations.load(path, env=gym.make("GridNav-v0"))
    assert np.array_equal(loaded["observations"], data["observations"])
    assert np.array_equal(loaded["actions"], data["actions"])
    assert loaded["episode_starts"].sum() == 3 and loaded["env_id"] == "GridNav-v0" and loaded["seed"] == 5

    with pytest.raises(ValueError, match="does not exist"):
        demonstrations.load(tmp_path / "missing.npz")
    (tmp_path / "corrupt.npz").write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="not a readable demonstration file"):
        demonstrations.load(tmp_path / "corrupt.npz")
    np.savez(tmp_path / "partial.npz", observations=data["observations"])
    with pytest.raises(ValueError, match="lacks actions"):
        demonstrations.load(tmp_path / "partial.npz")
    bad = dict(data, actions=data["actions"][:-1])
    with pytest.raises(ValueError, match="actions have shape"):
        demonstrations.load(demonstrations.save(tmp_path / "short.npz", bad))
    with pytest.raises(ValueError, match="the model expects"):
        demonstrations.load(path, env=gym.make("LidarAvoid-v0"))
    wide = dict(data, actions=np.full_like(data["actions"], 7))
    with pytest.raises(ValueError, match="accepts 0..3"):
        demonstrations.load(demonstrations.save(tmp_path / "wide.npz", wide), env=gym.make("GridNav-v0"))
    late = dict(data, episode_starts=np.roll(data["episode_starts"], 1))  # the first step not marked
    with pytest.raises(ValueError, match="first step marked True"):
        demonstrations.load(demonstrations.save(tmp_path / "late.npz", late))


def test_files_and_arrays_get_the_same_demonstration_checks():
    """One home: a file (sb3_hdc.envs.demonstrations.load) and arrays (as_demonstrations) are checked alike."""
    from sb3_hdc.imitation import as_demonstrations

    env = gym.make("GridNav-v0")
    observations = np.stack([env.observation_space.sample() for _ in range(4)]).astype(np.float32)
    for actions, message in [(np.array([0, 1, 9, 2]), "accepts 0..3"), (np.array([0.5, 1, 2, 3]), "must be integers")]:
        for check in (
            lambda a: as_demonstrations((observations, a), env.observation_space, env.action_space),
            lambda a: demonstrations.check_demonstrations(observations, a, None, env.observation_space, env.action_space),
        ):
            with pytest.raises(ValueError, match=message):
                check(actions)
    nan = observations.copy()
    nan[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        as_demonstrations((nan, np.zeros(4, dtype=np.int64)), env.observation_space, env.action_space)
    data = as_demonstrations((observations, np.array([0.0, 1.0, 2.0, 3.0])), env.observation_space, env.action_space)
    assert data.actions.dtype == np.int64 and data.episode_starts.tolist() == [True, False, False, False]


def test_demonstration_command(tmp_path, capsys):
    demonstrations.main(["--env", "GridNav-v0", "--episodes", "2", "--out", str(tmp_path / "grid.npz")])
    assert "2 episodes" in capsys.readouterr().out
    assert demonstrations.load(tmp_path / "grid.npz")["episode_starts"].sum() == 2


def test_control_rate_is_the_lidar_scan_rate():
    assert 1 / CONTROL_DT == pytest.approx(8.5)
    # one step is one scan period: one new scan enters the stack, and a robot driving at full speed
    # (after the wheels' ramp-up) covers speed / 8.5 m
    env = gym.make("LidarAvoid-v0")
    stack, info = env.reset(seed=0)
    speed = env.unwrapped.robot.speed
    for _ in range(6):
        position = np.array(info["robot_pose"][:2])
        obs, _, terminated, _, info = env.step(1)
        assert not terminated and np.array_equal(obs[1:], stack[:-1]) and not np.array_equal(obs[0], stack[0])
        stack = obs
    assert np.hypot(*(np.array(info["robot_pose"][:2]) - position)) == pytest.approx(speed / 8.5, rel=1e-6)


def test_render_human_on_a_dummy_display():
    pygame = pytest.importorskip("pygame")
    human = gym.make("LidarAvoid-v0", render_mode="human")
    frames = gym.make("LidarAvoid-v0", render_mode="rgb_array")  # the same scene, drawn off-screen
    for env in (human, frames):
        env.reset(seed=0)
    assert human.render() is None  # human mode draws into the window and returns nothing
    window = pygame.display.get_surface()
    assert window is not None and window.get_size() == (480, 480)  # the 6 m arena at 80 pixels per metre

    def shown():
        return np.transpose(pygame.surfarray.array3d(window), (1, 0, 2))

    at_reset = shown()
    assert np.array_equal(at_reset, frames.render()) and len(np.unique(at_reset.reshape(-1, 3), axis=0)) > 3
    for env in (human, frames):
        env.step(1)  # in human mode the step draws the new frame by itself
    assert np.array_equal(shown(), frames.render()) and not np.array_equal(shown(), at_reset)
    human.close()
    assert not pygame.display.get_init()  # closing the env closes its window
    frames.close()


@pytest.mark.parametrize("env_id", ["LidarNav1-v0", "LidarNav2Fixed-v0"])
def test_progress_shaping_rewards_progress_towards_the_next_checkpoint(env_id):
    from sb3_hdc.envs.shaping import ProgressShaping

    gamma, coef = 0.9, 2.0
    shaped = ProgressShaping(gym.make(env_id), coef=coef, gamma=gamma)
    shaped.reset(seed=3)
    task = shaped.unwrapped
    expert = make_expert(shaped, seed=0)
    leg, leg_start, added, t0, checked_pass = 0, shaped.potential(0), 0.0, 0, False
    for t in range(150):
        k = shaped.heading_for()
        distance = np.hypot(*(np.asarray(task.robot.position) - task.checkpoints[k]))
        _, reward, terminated, truncated, info = shaped.step(expert.act())
        term = reward - info["task_reward"]
        # the added term is the discounted progress towards the checkpoint headed for before the step
        distance_after = np.hypot(*(np.asarray(task.robot.position) - task.checkpoints[k]))
        assert term == pytest.approx(coef * (distance - gamma * distance_after))
        added += gamma ** (t - t0) * term
        if shaped.heading_for() != leg:  # a leg ends: its terms telescoped
            assert added == pytest.approx(gamma ** (t + 1 - t0) * shaped.potential(leg) - leg_start)
            leg, added, t0, checked_pass = shaped.heading_for(), 0.0, t + 1, True
            leg_start = shaped.potential(leg)
        if terminated or truncated:
            break
    assert checked_pass, "the expert passed no checkpoint"
    assert task.next_checkpoint >= 1


def test_goal_progress_shaping_is_a_fixed_potential_of_the_distance_to_the_goal():
    from sb3_hdc.envs.shaping import ProgressShaping

    gamma, coef = 0.9, 2.0
    shaped = ProgressShaping(gym.make("LidarNav2-v0"), coef=coef, gamma=gamma, towards="goal")
    shaped.reset(seed=1)
    task, expert = shaped.unwrapped, make_expert(shaped, seed=0)
    total, start = 0.0, -coef * np.hypot(*(np.asarray(task.robot.position) - task.goal))
    for t in range(120):
        before = np.hypot(*(np.asarray(task.robot.position) - task.goal))
        _, reward, terminated, truncated, info = shaped.step(expert.act())
        after = np.hypot(*(np.asarray(task.robot.position) - task.goal))
        assert reward - info["task_reward"] == pytest.approx(coef * (before - gamma * after))
        total += gamma**t * (reward - info["task_reward"])
        if terminated or truncated:
            break
    # no re-basing at checkpoints: the added terms telescope over the whole episode
    assert task.next_checkpoint >= 1 and total == pytest.approx(gamma ** (t + 1) * -coef * after - start)
    with pytest.raises(ValueError, match="towards='goal'.*LidarNav1Env has none"):
        ProgressShaping(gym.make("LidarNav1-v0"), towards="goal").reset(seed=0)
    with pytest.raises(ValueError, match="towards must be one of"):
        ProgressShaping(gym.make("LidarNav2-v0"), towards="corner")


def test_progress_shaping_refuses_tasks_without_checkpoints_and_bad_arguments():
    from sb3_hdc.envs.shaping import ProgressShaping

    with pytest.raises(ValueError, match="checkpoint task"):
        ProgressShaping(gym.make("GridNav-v0"))
    with pytest.raises(ValueError, match="checkpoint task"):
        ProgressShaping(gym.make("LidarAvoid-v0")).reset(seed=0)
    with pytest.raises(ValueError, match="coef"):
        ProgressShaping(gym.make("LidarNav1-v0"), coef=float("nan"))
    with pytest.raises(ValueError, match="gamma"):
        ProgressShaping(gym.make("LidarNav1-v0"), gamma=0.0)


def test_map_curriculum_adds_objects_with_the_steps_taken_up_to_the_tasks_own():
    from sb3_hdc.envs.curriculum import MapCurriculum

    curriculum = MapCurriculum(gym.make("LidarNav2-v0"), ramp_steps=100, start=0.25)
    task = curriculum.unwrapped
    counts = []
    for episode in range(4):
        _, info = curriculum.reset(seed=episode)
        counts.append((task.n_boxes, task.n_posts, info["curriculum_level"]))
        assert len(task.obstacle_shapes()) == 4 + task.n_boxes + task.n_posts  # the arena's walls and the objects
        for _ in range(50):
            *_, terminated, truncated, _ = curriculum.step(0)  # standing still: only steps pass
    assert counts == [(2, 1, 0.25), (5, 2, 0.625), (8, 4, 1.0), (8, 4, 1.0)]  # 8 boxes, 4 posts as registered
    assert curriculum.steps_taken == 200


def test_map_curriculum_is_a_training_aid_of_drawn_map_nav2_only():
    from sb3_hdc.configs import make_eval_env, make_model
    from sb3_hdc.envs.curriculum import MapCurriculum

    for variant in ("HDCQ", "DQN"):  # both learners get it, and no evaluation does
        env = make_model(variant, "LidarNav2-v0", seed=0, learning_starts=10, buffer_size=100).get_env().envs[0]
        assert isinstance(env, MapCurriculum) and env.ramp_steps == 10_000 and env.level() == 0.0
        scored = make_eval_env(variant.lower(), "LidarNav2-v0")
        while isinstance(scored, gym.Wrapper):
            assert not isinstance(scored, MapCurriculum)
            scored = scored.env
    # leaving it out, to measure what it brings: the other wrappers stay
    env = make_model("HDCQ", "LidarNav2-v0", seed=0, without_wrappers=("MapCurriculum",)).get_env().envs[0]
    assert type(env).__name__ == "ProgressShaping"
    with pytest.raises(ValueError, match="without_wrappers \\['Curriculum'\\]: hdcq.yml's LidarNav2-v0 entry has"):
        make_model("HDCQ", "LidarNav2-v0", without_wrappers=("Curriculum",))
    with pytest.raises(ValueError, match="one fixed map \\(layout_seed=0, e.g. LidarNav2Fixed-v0\\)"):
        MapCurriculum(gym.make("LidarNav2Fixed-v0"))
    with pytest.raises(ValueError, match="needs drawn-map NAV2 \\(LidarNav2-v0\\), got LidarNav1Env"):
        MapCurriculum(gym.make("LidarNav1-v0"))
    for bad in ({"ramp_steps": 0}, {"ramp_steps": 1.5}, {"start": 1.5}, {"start": float("nan")}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            MapCurriculum(gym.make("LidarNav2-v0"), **bad)


def test_nav2_fixed_map_is_the_same_every_episode():
    fixed = gym.make("LidarNav2Fixed-v0")
    outlines = []
    for seed in (0, 1, 2):
        fixed.reset(seed=seed)
        outlines.append((fixed.unwrapped.checkpoints.copy(), len(fixed.unwrapped.space.shapes)))
    assert all(np.array_equal(outlines[0][0], c) and n == outlines[0][1] for c, n in outlines)
    drawn = gym.make("LidarNav2-v0")
    layouts = []
    for seed in (0, 1):
        drawn.reset(seed=seed)
        layouts.append(drawn.unwrapped.checkpoints.copy())
    assert not (layouts[0].shape == layouts[1].shape and np.array_equal(*layouts))  # v0: a new map per episode
    with pytest.raises(ValueError, match="layout_seed"):
        gym.make("LidarNav2-v0", layout_seed=-1)


def test_nav2_fixed_map_rebuilds_the_draw_its_path_belongs_to():

    env = LidarNav2Env(n_beams=16, layout_seed=12)  # seed 12: the first draw has no path, the second has
    env.reset(seed=0)
    first = env._fixed_layout
    assert first is not None and first[0] == 1
    checkpoints = env.checkpoints.copy()
    env.reset(seed=1)
    assert np.array_equal(env.checkpoints, checkpoints)
    replanned = env._plan(np.array([0.6, 0.6]), env.goal)  # the path is valid on the map actually rebuilt
    assert replanned is not None and np.array_equal(replanned, first[1])
    with pytest.raises(ValueError, match="layout_seed"):
        LidarNav2Env(layout_seed=True)


def test_vectorized_clearances_equal_pymunk_point_queries():
    env = gym.make("LidarNav2-v0").unwrapped
    env.reset(seed=5)
    points = np.random.default_rng(0).uniform((0, 0), (env.width, env.height), size=(300, 2))
    expected = np.array([env.clearance(p) for p in points])
    assert np.allclose(env.clearances(points), expected, atol=1e-9)
    assert (expected < 0).any()  # some points lie inside boxes: negative, as pymunk measures
    # at a threshold the caller names, the comparison decides exactly as pymunk's would
    threshold = float(expected[0])
    assert ((env.clearances(points, near=threshold) > threshold) == (expected > threshold)).all()


def test_a_shorter_lidar_range_reads_farther_returns_as_none_and_changes_nothing_else():
    exact = dict(n_people=1, noise=False, dropout=0.0, n_beams=90, history=2)
    full, short = gym.make("LidarTrack-v0", **exact), gym.make("LidarTrack-v0", max_range=2.5, **exact)
    assert short.observation_space.high.max() == 2.5
    (a, _), (b, _) = full.reset(seed=4), short.reset(seed=4)
    for action in [1, 3, 0, 5, 7, 2]:
        assert np.array_equal(b, np.minimum(a, np.float32(2.5))) and (b == 2.5).any() and (b < 2.5).any()
        a, *_, info_full = full.step(action)
        b, *_, info_short = short.step(action)
        assert info_full["target_distance"] == info_short["target_distance"]  # same world, same rules


def test_track_arena_side_sets_the_walls_and_the_people_s_waypoints():
    env = gym.make("LidarTrack-v0", arena=12.0, n_beams=90, history=1).unwrapped
    env.reset(seed=1)
    assert env.width == env.height == 12.0
    points = np.array([env._waypoint() for _ in range(200)])
    assert points.min() >= 1.0 and points.max() <= 11.0 and points.max() > 7.0  # beyond the default 7 m arena
    assert gym.make("LidarTrack-v0").unwrapped.width == 7.0
