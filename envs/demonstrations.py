"""
Expert demonstrations: roll a scripted expert out and write a dataset, and load one back with checks.

A dataset is an ``.npz`` file with:

- ``observations``: ``(N, *obs_shape)`` float32, what the policy saw before each action
- ``actions``: ``(N,)`` int64, the expert's actions
- ``episode_starts``: ``(N,)`` bool, True at the first step of each episode
- ``rewards``: ``(N,)`` float32
- ``env_id``, ``env_kwargs`` (JSON), ``seed``, ``format_version``

.. code-block:: bash

    python -m sb3_hdc.envs.demonstrations --env LidarAvoid-v0 --episodes 10 --seed 0 --out demos/avo.npz
"""

import argparse
import json
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

FORMAT_VERSION = 1
REQUIRED = ("observations", "actions", "episode_starts", "rewards", "env_id", "env_kwargs", "seed", "format_version")


def record(
    env_id: str,
    n_episodes: int,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    expert_kwargs: dict[str, Any] | None = None,
    progress_bar: bool = False,
    annotate: Callable[[gym.Env], dict[str, float]] | None = None,
    make_policy: Callable[[gym.Env], Any] | None = None,
) -> dict[str, Any]:
    """
    Roll the task's expert out for ``n_episodes`` seeded episodes (episode ``i`` uses ``seed + i``).

    :param make_policy: instead of the task's scripted expert, build a demonstrator on the recording env
        (anything with SB3's ``predict``, acting on the observation); ``expert_kwargs`` then do not apply
    :param annotate: called with the env before each action (what the robot saw the observation in),
        e.g. to read the true state; its values are returned per step as ``annotations[key]``
    :return: the dataset as a dict of arrays (see the module docstring), plus ``episode_returns``
        and ``episode_successes`` (and ``annotations`` with ``annotate``)
    """
    from sb3_hdc.envs.experts import make_expert  # the experts need the simulator (pymunk): imported when recording

    env_kwargs = dict(env_kwargs or {})
    env = gym.make(env_id, **env_kwargs)
    demonstrator = None if make_policy is None else make_policy(env)
    observations, actions, starts, rewards, returns, successes = [], [], [], [], [], []
    annotations: list[dict[str, float]] = []
    for episode in tqdm(range(n_episodes), desc=f"{env_id} demonstrations", disable=not progress_bar):
        obs, _ = env.reset(seed=seed + episode)
        if make_policy is None:
            expert = make_expert(env, seed=seed + episode, **(expert_kwargs or {}))
        total, first = 0.0, True
        while True:
            if annotate is not None:
                annotations.append(annotate(env))
            action = expert.act() if make_policy is None else int(demonstrator.predict(obs)[0])
            observations.append(obs)
            actions.append(action)
            starts.append(first)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            total, first = total + reward, False
            if terminated or truncated:
                successes.append(bool(info.get("success", truncated and not terminated)))
                returns.append(total)
                break
    env.close()
    dataset = {
        "observations": np.asarray(observations, dtype=np.float32),
        "actions": np.asarray(actions, dtype=np.int64),
        "episode_starts": np.asarray(starts, dtype=bool),
        "rewards": np.asarray(rewards, dtype=np.float32),
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "seed": seed,
        "format_version": FORMAT_VERSION,
        "episode_returns": np.asarray(returns, dtype=np.float64),
        "episode_successes": np.asarray(successes, dtype=bool),
    }
    if annotate is not None:
        dataset["annotations"] = {key: np.asarray([a[key] for a in annotations]) for key in annotations[0]}
    return dataset


def check_demonstrations(
    observations: Any,
    actions: Any,
    episode_starts: Any = None,
    observation_space: gym.Space | None = None,
    action_space: gym.Space | None = None,
    source: str = "The demonstrations",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    The one check of demonstration arrays, for files (:func:`load`) and for the learners
    (``sb3_hdc.imitation.as_demonstrations``) alike.

    :param observations: ``(N, *obs_shape)``, finite where floating
    :param actions: ``(N,)`` integers (whole-number floats are cast)
    :param episode_starts: ``(N,)`` booleans with the first True (None: one episode)
    :param observation_space: if given, the observations must have its shape
    :param action_space: if given (Discrete), the actions must be its actions
    :param source: what the arrays are, for the error messages (e.g. the file)
    :return: observations (float32 where floating), actions (int64), episode starts (bool)
    :raises ValueError: naming what does not fit
    """
    observations, actions = np.asarray(observations), np.asarray(actions)
    n = len(observations)
    if n == 0:
        raise ValueError(f"{source} hold no samples")
    if actions.shape != (n,):
        raise ValueError(f"{source}: actions have shape {actions.shape}, expected ({n},) like the {n} observations")
    if not np.issubdtype(actions.dtype, np.integer):
        if not (np.issubdtype(actions.dtype, np.number) and np.all(np.isfinite(actions)) and np.all(np.mod(actions, 1) == 0)):
            raise ValueError(f"{source}: actions must be integers, got {actions.dtype} values")
    actions = actions.astype(np.int64)
    if np.issubdtype(observations.dtype, np.floating):
        if not np.all(np.isfinite(observations)):
            raise ValueError(f"{source}: observations contain NaN or inf")
        observations = observations.astype(np.float32, copy=False)
    starts = np.zeros(n, dtype=bool) if episode_starts is None else np.asarray(episode_starts)
    if starts.shape != (n,):
        raise ValueError(f"{source}: episode_starts have shape {starts.shape}, expected ({n},)")
    if episode_starts is None:
        starts[0] = True
    elif starts.dtype != bool or not starts[0]:
        raise ValueError(f"{source}: episode_starts must be booleans with the first step marked True")
    if observation_space is not None and observations.shape[1:] != observation_space.shape:
        raise ValueError(
            f"{source}: observations have shape {observations.shape[1:]}, the model expects {observation_space.shape}"
        )
    if action_space is not None:
        n_actions = int(action_space.n)  # type: ignore[attr-defined]
        if actions.min() < 0 or actions.max() >= n_actions:
            raise ValueError(
                f"{source}: actions span [{actions.min()}, {actions.max()}]; the model accepts 0..{n_actions - 1}"
            )
    return observations, actions, starts


def save(path: str | Path, dataset: dict[str, Any]) -> Path:
    """Write a dataset (from :func:`record`) to ``path`` (``.npz``, compressed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {key: value for key, value in dataset.items() if isinstance(value, np.ndarray)}
    np.savez_compressed(
        path,
        **arrays,
        env_id=np.array(dataset["env_id"]),
        env_kwargs=np.array(json.dumps(dataset["env_kwargs"])),
        seed=np.array(dataset["seed"]),
        format_version=np.array(FORMAT_VERSION),
    )
    return path


def save_rosbag(
    path: str | Path,
    dataset: dict[str, Any],
    scan_topic: str = "/scan",
    command_topic: str = "/cmd_vel",
    speed: float | None = None,
    dt: float | None = None,
    max_range: float | None = None,
) -> Path:
    """
    Write a dataset of the LiDAR tasks as a ROS bag, as a robot's log would hold the same drive: each step's
    newest scan as a ``sensor_msgs/LaserScan`` on ``scan_topic`` and its action as a ``geometry_msgs/Twist``
    on ``command_topic`` (the mecanum move's body velocity, ``linear.x`` ahead and ``linear.y`` left; zero for
    stop), stamped alike, one step every ``dt`` seconds. A range at ``max_range`` (the simulated sensor's
    no-return) is written ``+inf``, as REP 117 has it. ``sb3_hdc.imitation.from_rosbag`` reads it back, each
    scan paired with the command in force at its stamp (written at the same stamp, so each its own action).

    A path ending in ``.bag`` is a ROS 1 bag; any other path a ROS 2 bag folder (sqlite3). Needs ``rosbags``
    (``pip install rosbags``, the ``ros`` extra).

    :param path: the bag to write (it must not exist)
    :param dataset: from :func:`record` on a LiDAR task (observations ``(N, L, F)``, newest scan first)
    :param scan_topic: topic of the scans (default ``"/scan"``)
    :param command_topic: topic of the velocity commands (default ``"/cmd_vel"``)
    :param speed: m/s of a move (default: the dataset's ``env_kwargs`` ``speed``, else the envs' 0.35)
    :param dt: seconds between steps (default: the envs' control period, 1 / 8.5 s)
    :param max_range: the sensor's range (default: the dataset's ``env_kwargs`` ``max_range``, else 12 m)
    :return: the path
    """
    from rosbags.typesys import Stores, get_typestore

    from sb3_hdc.envs.kinematics import action_direction
    from sb3_hdc.envs.world import CONTROL_DT

    observations = np.asarray(dataset["observations"], dtype=np.float32)
    actions = np.asarray(dataset["actions"], dtype=np.int64)
    if observations.ndim != 3 or len(actions) != len(observations):
        raise ValueError(
            f"save_rosbag needs a LiDAR dataset: observations (N, L, F) and N actions, got {observations.shape} "
            f"and {actions.shape}"
        )
    env_kwargs = dict(dataset.get("env_kwargs") or {})
    speed = float(env_kwargs.get("speed", 0.35) if speed is None else speed)
    dt = float(CONTROL_DT if dt is None else dt)
    max_range = float(env_kwargs.get("max_range", 12.0) if max_range is None else max_range)
    path = Path(path)
    ros1 = path.suffix == ".bag"
    typestore = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    types = typestore.types
    scan_type, twist_type = "sensor_msgs/msg/LaserScan", "geometry_msgs/msg/Twist"
    n_beams = observations.shape[2]
    if ros1:
        from rosbags.rosbag1 import Writer

        writer, serialize = Writer(path), typestore.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        writer, serialize = Writer(path, version=8), typestore.serialize_cdr
    vector, time = types["geometry_msgs/msg/Vector3"], types["builtin_interfaces/msg/Time"]
    start_ns = 1_700_000_000 * 10**9  # a plausible wall-clock start, so that stamps are positive and realistic
    with writer:
        scans = writer.add_connection(scan_topic, scan_type, typestore=typestore)
        commands = writer.add_connection(command_topic, twist_type, typestore=typestore)
        for step, (observation, action) in enumerate(zip(observations, actions)):
            stamp_ns = start_ns + round(step * dt * 1e9)
            stamp = time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
            header_fields = {"stamp": stamp, "frame_id": "laser"} | ({"seq": step} if ros1 else {})
            ranges = np.where(observation[0] >= max_range, np.inf, observation[0]).astype(np.float32)
            scan = types[scan_type](
                header=types["std_msgs/msg/Header"](**header_fields),
                angle_min=0.0,
                angle_max=float(2 * np.pi * (n_beams - 1) / n_beams),
                angle_increment=float(2 * np.pi / n_beams),
                time_increment=0.0,
                scan_time=dt,
                range_min=0.0,
                range_max=max_range,
                ranges=ranges,
                intensities=np.zeros(0, dtype=np.float32),
            )
            vx, vy = speed * action_direction(int(action))
            twist = types[twist_type](linear=vector(x=float(vx), y=float(vy), z=0.0), angular=vector(x=0.0, y=0.0, z=0.0))
            writer.write(scans, stamp_ns, serialize(scan, scan_type))
            writer.write(commands, stamp_ns, serialize(twist, twist_type))
    return path


def load(path: str | Path, env: gym.Env | None = None) -> dict[str, Any]:
    """
    Load and check a demonstration dataset.

    :param path: an ``.npz`` written by :func:`save`
    :param env: if given, the observations and actions must fit its spaces
    :raises ValueError: naming what is wrong with the file
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"Demonstration file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {key: data[key] for key in data.files}
    except (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError) as error:
        raise ValueError(f"{path} is not a readable demonstration file (.npz): {error}") from error
    missing = [key for key in REQUIRED if key not in contents]
    if missing:
        raise ValueError(f"{path} lacks {', '.join(missing)}; a demonstration file holds {', '.join(REQUIRED)}")
    if int(contents["format_version"]) != FORMAT_VERSION:
        raise ValueError(f"{path} has format version {int(contents['format_version'])}; this loader reads {FORMAT_VERSION}")
    n = len(contents["observations"])
    if contents["rewards"].shape != (n,):
        raise ValueError(f"{path}: rewards has shape {contents['rewards'].shape}, expected ({n},) like the {n} observations")
    observations, actions, starts = check_demonstrations(
        contents["observations"],
        contents["actions"],
        contents["episode_starts"],
        None if env is None else env.observation_space,
        None if env is None else env.action_space,
        source=str(path),
    )
    rewards = contents["rewards"]
    try:
        env_kwargs = json.loads(str(contents["env_kwargs"]))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: env_kwargs is not valid JSON: {error}") from error
    return {
        "observations": observations,
        "actions": actions,
        "episode_starts": starts,
        "rewards": rewards,
        "env_id": str(contents["env_id"]),
        "env_kwargs": env_kwargs,
        "seed": int(contents["seed"]),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Record expert demonstrations to an .npz file.")
    parser.add_argument("--env", required=True, help="env id, e.g. LidarAvoid-v0")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", default="{}", help="JSON, e.g. '{\"history\": 7}'")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    dataset = record(args.env, args.episodes, args.seed, json.loads(args.env_kwargs), progress_bar=True)
    path = save(args.out, dataset)
    counts = np.bincount(dataset["actions"])
    print(
        f"{len(dataset['actions'])} steps, {args.episodes} episodes, success {dataset['episode_successes'].mean():.0%}, "
        f"mean return {dataset['episode_returns'].mean():.2f}; action counts {counts.tolist()} -> {path}"
    )


if __name__ == "__main__":
    main()
