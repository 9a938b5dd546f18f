"""
The ``sb3-hdc`` command: the everyday jobs.

.. code-block:: bash

    sb3-hdc train hdcq LidarNav2-v0 --timesteps 20000      # HDCQ or DQN with the zoo config
    sb3-hdc imitate LidarAvoid-v0 --episodes 20             # expert demos -> HDC-IL and BC
    sb3-hdc record LidarAvoid-v0 --rosbag drive.bag         # an expert's drive as a ROS bag (/scan, /cmd_vel)
    sb3-hdc imitate-log drive.bag --compare --out policy.hdc   # a robot's log -> HDC-IL -> a controller file
    sb3-hdc evaluate runs/train/hdcq_LidarNav2-v0.zip --gif nav2.gif
    sb3-hdc compare LidarEnv                                # HDCQ vs DQN, one tensorboard folder, PNG, table
    sb3-hdc export runs/train/hdcq_LidarEnv.zip policy.hdc  # a controller file for the robot (numpy only)
    sb3-hdc drive policy.hdc --replay scans.csv             # replay a recorded scan log through the controller
    sb3-hdc drive policy.hdc --lidar /dev/ttyUSB0 --command motors:drive   # on the robot (numpy + rplidar)

``python -m sb3_hdc.zoo`` is rl-zoo3's own command line with HDCQ registered. The research scripts of
``benchmarks/`` are no part of the package: run them from a checkout, as ``python -m benchmarks.NAME``.

Exit status 2, with one line on stderr, means the command was asked for something it cannot do
(an option's value, a missing or wrong file, an unknown env id); a traceback means a bug.
"""

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sb3_hdc.checks import check_int, check_real
from sb3_hdc.deploy.lidar_adapters import FILLS

MAX_SEED = 2**32 - 1  # numpy's legacy seeding (SB3's set_random_seed) takes seeds in [0, 2**32 - 1]
OUR_PACKAGES = ("sb3_hdc",)  # a ValueError raised in these is one of our checks, with a message for the user
FILE_ERRORS = (FileNotFoundError, FileExistsError, IsADirectoryError, NotADirectoryError, PermissionError)


TRUSTED_HELP = "also load a file with pickled objects (runs code from it): only for a file you trust, e.g. a plain SB3 save"


class CommandLineError(Exception):
    """A command was asked for something it cannot do: ``main`` prints the message as one line, exit status 2."""


class UsageExit(SystemExit):
    """
    How :func:`main` ends on a user error: the message has gone to stderr and the exit status is 2
    (argparse's convention). The message stays the exception's text, for callers of ``main`` in Python.

    :param message: the line printed, ``sb3-hdc COMMAND: what is wrong``
    """

    def __init__(self, message: str) -> None:
        super().__init__(2)
        self.message = message

    def __str__(self) -> str:
        return self.message


def _checked(check: Callable[..., Any], parse: Callable[[str], Any], **bounds: Any) -> Callable[[str], Any]:
    """
    An argparse type: the text parsed, then refused by a check of :mod:`sb3_hdc.checks` unless it is
    accepted, with the check's message (what is accepted, what was given) after argparse's ``argument --OPTION:``.

    :param check: ``check_int`` or ``check_real``
    :param parse: ``int`` or ``float``; text it cannot read goes to the check as it is, which refuses it
    :param bounds: the check's bounds
    """

    def convert(text: str) -> Any:
        try:
            value = parse(text)
        except ValueError:
            value = text
        try:
            return check("", value, **bounds)
        except ValueError as error:  # InvalidTypeError too
            # the check's message less its name (argparse names the option) and the type of text typed (str)
            raise argparse.ArgumentTypeError(str(error).strip().removesuffix(" (str)")) from error

    return convert


# argparse types: counts, budgets, episodes (>= 1); quality thresholds (>= 0); seeds; finite numbers
_positive_int = _checked(check_int, int, minimum=1)
_non_negative_int = _checked(check_int, int, minimum=0)
_seed = _checked(check_int, int, minimum=0, maximum=MAX_SEED, accepted=f"an integer in [0, {MAX_SEED}]")
_finite_float = _checked(check_real, float)
_non_negative_float = _checked(check_real, float, low=0)
_positive_float = _checked(check_real, float, low=0, low_open=True)
_fraction = _checked(check_real, float, low=0, high=1, low_open=True, high_open=True)


def _seeds(text: str) -> tuple[int, ...]:
    """argparse type: distinct comma-separated seeds, e.g. ``100,101,102``."""
    try:
        seeds = tuple(_seed(s) for s in text.split(","))
    except argparse.ArgumentTypeError as error:
        raise argparse.ArgumentTypeError(f"must be comma-separated integers in [0, {MAX_SEED}], got {text!r}") from error
    if len(set(seeds)) < len(seeds):
        raise argparse.ArgumentTypeError(f"must be distinct (each seed is one run), got {text!r}")
    return seeds


def _train(args: argparse.Namespace) -> None:
    from sb3_hdc.configs import VARIANTS, load_hyperparameters, make_model
    from sb3_hdc.serialization import save_algorithm

    variants = {name.lower(): name for name in VARIANTS}  # the one table of algorithm names
    if args.algo not in variants:
        raise CommandLineError(f"Unknown algorithm {args.algo!r}; choose from {', '.join(variants)}")
    variant = variants[args.algo]
    n_timesteps, _, _ = load_hyperparameters(VARIANTS[variant][0], args.env)
    timesteps = args.timesteps if args.timesteps is not None else n_timesteps or 20_000
    path = Path(args.save_path or f"runs/train/{args.algo}_{args.env}")
    tensorboard_log = args.tensorboard_log or str(path.parent / "tb")  # beside the saved model
    model = make_model(variant, args.env, seed=args.seed, tensorboard_log=tensorboard_log, verbose=args.verbose)
    model.learn(timesteps, tb_log_name=variant, progress_bar=not args.no_progress_bar)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_algorithm(model, path)  # no pickle, DQN too (sb3_hdc.serialization)
    print(f"trained {variant} on {args.env} for {timesteps:,} steps; saved to {path.with_suffix('.zip')}")


def _imitate(args: argparse.Namespace) -> None:
    from sb3_hdc import evaluation
    from sb3_hdc.envs import demonstrations
    from sb3_hdc.imitation import BehaviorCloning, HDCImitation, majority_action, scores_on_test_episodes

    out = Path(args.out)
    data = demonstrations.record(args.env, args.episodes, seed=args.seed)  # refuses an env without an expert
    out.mkdir(parents=True, exist_ok=True)
    demo_path = demonstrations.save(out / f"demos_{args.env}.npz", data)
    print(f"recorded {args.episodes} expert episodes ({len(data['actions'])} samples) -> {demo_path}")
    # test episodes and closed-loop episodes from seeds of their own: neither training nor model selection saw them
    test = demonstrations.record(args.env, args.test_episodes, seed=args.seed + 100_000)
    print(f"recorded {args.test_episodes} test episodes ({len(test['actions'])} samples)")
    negative = evaluation.task_facts(args.env).stop_action
    learners = {
        "HDC-IL": HDCImitation(
            args.env,
            seed=args.seed,
            negative_action=negative,
            stop_margin=args.stop_margin,
            policy_kwargs=dict(encoder=args.encoder, history=args.history),
        ),
        "BC (3x512)": BehaviorCloning(args.env, seed=args.seed, negative_action=negative),
    }
    print(
        f"| {args.env} (test episodes) | negative-aware acc | accuracy | closed-loop score | train s |\n|---|---|---|---|---|"
    )
    for name, learner in learners.items():
        if isinstance(learner, HDCImitation):
            learner.learn(demo_path, epochs=args.epochs, progress_bar=True)
            learner.save(out / f"hdc_il_{args.env}.zip")
        else:
            learner.learn(demo_path, progress_bar=True)
            learner.policy.save(str(out / f"bc_{args.env}.zip"))
        scores = scores_on_test_episodes(learner, test, args.env, negative, args.eval_episodes, args.seed + 200_000)
        print(
            f"| {name} | {100 * scores['negative_aware_accuracy']:.1f} | {100 * scores['accuracy']:.1f} | "
            f"{scores['closed_loop_score']:.1f} | {learner.train_seconds:.1f} |",
            flush=True,
        )
    references = evaluation.reference_policies(args.env, args.seed, majority_action(data["actions"]))
    for name, policy in references.items():  # what guessing the majority, doing nothing, or chance scores
        scores = scores_on_test_episodes(policy, test, args.env, negative, args.eval_episodes, args.seed + 200_000)
        print(
            f"| {name} | {100 * scores['negative_aware_accuracy']:.1f} | {100 * scores['accuracy']:.1f} | "
            f"{scores['closed_loop_score']:.1f} | - |",
            flush=True,
        )
    print(f"models saved in {out}/ (HDC-IL: HDCImitation.load; BC: BCPolicy.load)")


def _record(args: argparse.Namespace) -> None:
    from sb3_hdc.envs import demonstrations

    data = demonstrations.record(args.env, args.episodes, seed=args.seed)  # refuses an env without an expert
    if args.out:
        print(f"demonstrations -> {demonstrations.save(args.out, data)}")
    if args.rosbag:
        if Path(args.rosbag).exists():
            raise CommandLineError(f"{args.rosbag} exists; a bag is never overwritten")
        print(f"ROS bag (/scan, /cmd_vel) -> {demonstrations.save_rosbag(args.rosbag, data)}")
    print(f"recorded {args.episodes} expert episodes of {args.env} ({len(data['actions'])} steps)")


def read_log(path: str, args: argparse.Namespace) -> dict[str, Any]:
    """A robot log as demonstrations: a ROS bag (``.bag``, ``.db3``, ``.mcap`` or a ROS 2 bag folder) or a CARMEN log."""
    from sb3_hdc.imitation import from_carmen, from_rosbag

    shape = dict(history=args.history, n_beams=args.n_beams, max_range=args.max_range, fill=args.fill)
    thresholds = dict(stop_speed=args.stop_speed, turn_rate=args.turn_rate)
    kind = args.format
    if kind == "auto":
        kind = "rosbag" if Path(path).is_dir() or Path(path).suffix in (".bag", ".db3", ".mcap") else "carmen"
    if kind == "rosbag":
        odom = args.odom_topic
        command = None if odom and args.command_topic == "/cmd_vel" else args.command_topic
        drive = args.drive or "mecanum"
        return from_rosbag(path, args.scan_topic, command, odom, drive, **shape, **thresholds)
    return from_carmen(path, **shape, drive=args.drive or "differential", **thresholds)


def _imitate_log(args: argparse.Namespace) -> None:
    from gymnasium import spaces

    from sb3_hdc.deploy import export
    from sb3_hdc.envs.kinematics import ACTION_NAMES
    from sb3_hdc.imitation import BehaviorCloning, HDCImitation, accuracy, majority_action

    data = read_log(args.log, args)
    counts = np.bincount(data["actions"], minlength=len(ACTION_NAMES))
    print(
        f"read {len(data['actions'])} labelled scans from {args.log}: "
        + ", ".join(f"{name} {count}" for name, count in zip(ACTION_NAMES, counts) if count)
    )
    # chronological split: the model learns from the first part and is scored on the last, as a robot meets its future
    n = len(data["actions"])
    cut = int(round(n * (1 - args.test_fraction)))
    if cut < 2 or n - cut < 1:
        raise CommandLineError(f"{args.log} has {n} labelled scans: too few to hold out {args.test_fraction:.0%} of them")
    part = {key: data[key] for key in ("observations", "actions", "episode_starts")}
    train = {key: value[:cut] for key, value in part.items()}
    test = {key: value[cut:].copy() for key, value in part.items()}
    test["episode_starts"][0] = True
    space = spaces.Box(0.0, args.max_range, data["observations"].shape[1:], np.float32)
    encoding = {"encoder_kwargs": {"bandwidth": args.bandwidth}}
    learners: dict[str, Any] = {
        "HDC-IL": HDCImitation(
            observation_space=space, action_space=spaces.Discrete(len(ACTION_NAMES)), policy_kwargs=encoding, seed=args.seed
        )
    }
    if args.compare:
        learners["BC (3x512)"] = BehaviorCloning(
            observation_space=space, action_space=spaces.Discrete(len(ACTION_NAMES)), seed=args.seed
        )
    majority = majority_action(train["actions"])
    print(f"| held-out last {args.test_fraction:.0%} ({n - cut} scans) | accuracy | fit s |\n|---|---|---|")
    for name, learner in learners.items():
        learner.learn(train, **({"epochs": args.epochs} if isinstance(learner, HDCImitation) else {}))
        predicted = learner.predict(test["observations"], deterministic=True)[0]
        print(f"| {name} | {accuracy(test['actions'], predicted):.3f} | {learner.train_seconds:.1f} |", flush=True)
    print(f"| majority class ({ACTION_NAMES[majority]}) | {float(np.mean(test['actions'] == majority)):.3f} | - |")
    written = export(learners["HDC-IL"], args.out, scan_fill=args.fill)
    print(f"controller (HDC-IL, trained on the first {1 - args.test_fraction:.0%}) -> {written}")


def load_model(path: str, device: str = "auto", trusted: bool = False) -> Any:
    """
    Load a model saved by HDCQ, DQN, HDCImitation or a BC policy, telling them apart by the file's
    content, which is read without unpickling anything (:mod:`sb3_hdc.serialization`): a file with
    pickled objects is refused unless ``trusted``.
    """
    import zipfile

    from sb3_hdc import serialization

    if not Path(path).exists() and Path(f"{path}.zip").exists():
        path = f"{path}.zip"
    if not Path(path).exists():
        raise FileNotFoundError(f"No model file {path}")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a model file (not a zip archive)")
    with zipfile.ZipFile(path) as archive:
        is_sb3_archive = "data" in archive.namelist()
    if not is_sb3_archive:  # a policy file of SB3's BasePolicy.save (a torch pickle): BCPolicy.load refuses it untrusted
        from sb3_hdc.imitation.baselines import BCPolicy

        return BCPolicy.load(path, device=device, trusted=trusted)
    raw = serialization.read_data_json(path)
    if raw.get("bc_policy") is True:
        from sb3_hdc.imitation.baselines import BCPolicy

        return BCPolicy.load(path, device=device, trusted=trusted)
    if "hard_negative_mining" in raw:
        from sb3_hdc.imitation import HDCImitation

        return HDCImitation.load(path, device=device, trusted=trusted)
    policy = raw.get("policy_class")
    name = policy.get("__class__", "") if isinstance(policy, dict) else ""
    if not name and not trusted:
        pickled = serialization.pickled_entries(raw)
        raise serialization.UnsafeFileError(
            f"{path} names its policy in a pickle ({', '.join(pickled)} are pickled), which would run code when "
            "loaded; pass --trusted (trusted=True) only for a file you trust"
        )
    from stable_baselines3 import DQN
    from stable_baselines3.dqn.policies import DQNPolicy

    from sb3_hdc.hdcq import HDCQ, HDCPolicy

    policy_class = serialization.safe_classes().get(name) if name else None
    if policy_class is None and trusted:  # a plain SB3 file: its policy class is pickled
        policy_class = serialization.read_zip(path, device=device, trusted=True)[0].get("policy_class")
    if isinstance(policy_class, type) and issubclass(policy_class, HDCPolicy):
        return HDCQ.load(path, device=device, trusted=trusted)
    if isinstance(policy_class, type) and issubclass(policy_class, DQNPolicy):
        return serialization.load_algorithm(DQN, path, device=device, trusted=trusted)
    shown = getattr(policy_class, "__name__", name or policy_class)
    raise ValueError(f"{path} is not a model sb3-hdc can evaluate (HDCQ, DQN, HDCImitation, BC); its policy is {shown!r}")


def _evaluate(args: argparse.Namespace) -> None:
    import gymnasium as gym
    from stable_baselines3 import DQN
    from stable_baselines3.common.monitor import Monitor

    from sb3_hdc.configs import add_observation_wrappers
    from sb3_hdc.evaluation import FrameRecorder, task_facts
    from sb3_hdc.experiment import episode_scores

    model = _load(args.model, trusted=args.trusted)
    env_id = args.env or _env_id_of(args.model)
    recording = args.gif or args.video
    env = gym.make(env_id, render_mode="rgb_array") if recording else gym.make(env_id)
    frames: list[np.ndarray] = []
    if recording:
        env = FrameRecorder(env, frames)
    scored_env: gym.Env = Monitor(env)
    if isinstance(model, DQN) and scored_env.observation_space != model.observation_space:
        # a DQN trained through its config's observation wrappers (ranges scaled to [0, 1]) is scored on what it saw
        scored_env = add_observation_wrappers("dqn", env_id, scored_env)
    _check_spaces(model, scored_env, args.model, env_id, env.observation_space)
    scores = episode_scores(model, env_id, args.episodes, args.seed, scored_env)
    what = task_facts(env).score
    print(f"{env_id}: mean {what} {scores.mean():.2f} ± {scores.std():.2f} over {args.episodes} episodes ({scores.tolist()})")
    if args.gif:
        from PIL import Image

        images = [Image.fromarray(frame) for frame in frames]
        fps = env.metadata.get("render_fps", 8)
        images[0].save(args.gif, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        print(f"GIF of {len(frames)} frames -> {args.gif}")
    if args.video:
        try:
            from gymnasium.utils.save_video import save_video
        except ImportError as error:  # pragma: no cover
            raise CommandLineError(f"Video needs gymnasium's save_video: {error}") from error
        try:
            save_video(
                frames, str(Path(args.video).parent), name_prefix=Path(args.video).stem, fps=env.metadata.get("render_fps", 8)
            )
        except Exception as error:  # moviepy is an optional gymnasium dependency
            raise CommandLineError(f"Could not write {args.video} ({error}); pip install moviepy, or use --gif") from error
        print(f"video of {len(frames)} frames -> {Path(args.video).parent}/{Path(args.video).stem}*.mp4")


def _env_id_of(path: str) -> str:
    import gymnasium as gym

    for part in reversed(Path(path).stem.split("_")):
        try:
            gym.spec(part)
            return part
        except gym.error.Error:
            continue
    raise CommandLineError(
        f"Cannot tell the env from the file name {Path(path).name} (sb3-hdc train saves ALGO_ENV.zip, "
        "e.g. hdcq_LidarNav2-v0.zip); pass --env"
    )


def _raising_module(error: BaseException) -> str:
    """The module the error was raised in: that of the innermost frame of its traceback ("" without one)."""
    frame = error.__traceback__
    if frame is None:
        return ""
    while frame.tb_next is not None:
        frame = frame.tb_next
    return frame.tb_frame.f_globals.get("__name__", "")


def _raised_in(error: BaseException, packages: tuple[str, ...]) -> bool:
    """Whether the error was raised in a module of one of these packages."""
    return _raising_module(error).partition(".")[0] in packages


def _load(path: str, **load_kwargs: Any) -> Any:
    """
    :func:`load_model`, with a file it cannot read as a model refused as a user error: its
    ``ValueError`` (the file's content), or the error of torch's file reader (a zip that is no torch file).

    :param load_kwargs: passed to ``load_model``
    """
    try:
        return load_model(path, **load_kwargs)
    except (ValueError, RuntimeError) as error:
        if isinstance(error, RuntimeError) and not _raised_in(error, ("torch",)):
            raise
        message = " ".join(str(error).split())
        if path not in message:
            message = f"{path} is not a model sb3-hdc can load ({message})"
        raise CommandLineError(message) from error


def _check_spaces(model: Any, env: Any, model_path: str, env_id: str, raw_observation_space: Any) -> None:
    """
    Refuse to score a model on an env whose spaces are not the model's, naming both.

    :param env: the env the model would be scored on (for a DQN, through its config's observation wrappers)
    :param raw_observation_space: the env's own observation space, shown too where the wrappers changed it
    """
    if env.observation_space == model.observation_space and env.action_space == model.action_space:
        return
    seen = env.observation_space
    observations = str(seen) if seen == raw_observation_space else f"{raw_observation_space} ({seen} through the wrappers)"
    raise CommandLineError(
        f"The model {model_path} and the env {env_id} do not match: the model takes observations "
        f"{model.observation_space} and actions {model.action_space}; {env_id} gives observations {observations} "
        f"and takes actions {env.action_space}. Pass the env the model was trained on with --env"
    )


def _compare(args: argparse.Namespace) -> None:
    import gymnasium as gym

    from sb3_hdc.configs import VARIANTS
    from sb3_hdc.experiment import compare

    variants = tuple(name.strip() for name in args.variants.split(","))
    # refused before any training, not once the variants before them have trained
    unknown = [name for name in variants if name not in VARIANTS]
    if unknown:
        raise CommandLineError(
            f"Unknown variant {', '.join(map(repr, unknown))} in --variants {args.variants!r}; choose from {sorted(VARIANTS)}"
        )
    if len(set(variants)) < len(variants):
        raise CommandLineError(f"--variants {args.variants!r} names a variant twice (each trains once per seed)")
    gym.spec(args.env)  # an unknown env id, too
    compare(
        args.env,
        args.timesteps,
        args.seeds,
        variants,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        log_dir=args.log_dir,
        out_dir=args.out,
        progress_bar=not args.no_progress_bar,
        n_jobs=args.n_jobs,
    )
    print((Path(args.out) / f"compare_{args.env}.md").read_text())
    print(f"plot: {Path(args.out) / f'compare_{args.env}.png'}")
    print(f"tensorboard: tensorboard --logdir {Path(args.log_dir) / args.env}")


def _export(args: argparse.Namespace) -> None:
    from sb3_hdc.deploy import export

    model = _load(args.model, trusted=args.trusted)
    path = export(model, args.out)
    print(f"exported {type(model).__name__} from {args.model} -> {path} ({path.stat().st_size:,} bytes)")


def _drive(args: argparse.Namespace) -> None:
    from sb3_hdc.deploy import HDCController
    from sb3_hdc.deploy.driver import drive, live_scans, load_command, replay_scans

    controller = HDCController.load(args.controller)
    command = load_command(args.motor_command) if args.motor_command else None
    adapter = dict(yaw_offset_deg=args.yaw_offset, clockwise=not args.counter_clockwise, min_quality=args.min_quality)
    adapter["fill"] = args.fill or controller.scan_fill  # fill the robot's scans as the ones it learned from
    source = replay_scans if args.replay else live_scans
    scans = source(args.replay or args.lidar, controller.n_features, controller.header["max_range"], **adapter)
    try:
        drive(controller, scans, command, out=None if args.quiet else sys.stdout, max_scans=args.max_scans)
    except KeyboardInterrupt:
        print("stopped (Ctrl-C)")
    except RuntimeError as error:  # the driver's (no rplidar module, no sensor on the port); not the motor command's
        if not _raised_in(error, OUR_PACKAGES):
            raise
        raise CommandLineError(str(error)) from error


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-hdc", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser("train", help="train HDCQ or DQN on an env with the zoo config")
    train.add_argument("algo", help="hdcq, dqn, or a variant of sb3_hdc.configs.VARIANTS in lower case (hdcq-uniform, ...)")
    train.add_argument("env", help="env id, e.g. LidarNav2-v0 or CartPole-v1")
    train.add_argument("--timesteps", type=_positive_int, default=None, help="default: the config's n_timesteps (else 20000)")
    train.add_argument("--seed", type=_seed, default=0)
    train.add_argument("--save-path", default=None, help="default: runs/train/ALGO_ENV.zip")
    train.add_argument("--tensorboard-log", default=None, help="default: a tb folder beside the saved model")
    train.add_argument("--verbose", type=int, choices=(0, 1, 2), default=0, help="SB3's verbose: 0 none, 1 info, 2 debug")
    train.add_argument("--no-progress-bar", action="store_true")

    imitate = commands.add_parser("imitate", help="record expert demonstrations, train HDC-IL and BC, score both")
    imitate.add_argument("env", help="a task with a scripted expert, e.g. LidarAvoid-v0")
    imitate.add_argument("--episodes", type=_positive_int, default=20, help="expert episodes recorded for training")
    imitate.add_argument("--epochs", type=_positive_int, default=20, help="HDC-IL's retraining epochs")
    imitate.add_argument(
        "--stop-margin", type=_non_negative_float, default=0.0, help="HDC-IL's stop-when-unsure margin, >= 0 (0: argmax)"
    )
    imitate.add_argument(
        "--encoder",
        default="auto",
        help="HDC-IL's encoder: auto (circular for LiDAR scans), circular, nearest (scans by their nearest return), "
        "nearest+circular (both side by side), corridors (the free corridor in each move direction), ...",
    )
    imitate.add_argument(
        "--history", type=_positive_int, default=None, help="scans L bundled per decision (default: all the env stacks)"
    )
    imitate.add_argument("--test-episodes", type=_positive_int, default=5, help="expert episodes recorded for testing only")
    imitate.add_argument("--eval-episodes", type=_positive_int, default=10, help="closed-loop episodes")
    imitate.add_argument("--seed", type=_seed, default=0)
    imitate.add_argument("--out", default="runs/imitate")

    record = commands.add_parser("record", help="record a task's scripted expert: demonstrations and/or a ROS bag")
    record.add_argument("env", help="a task with a scripted expert, e.g. LidarAvoid-v0")
    record.add_argument("--episodes", type=_positive_int, default=10)
    record.add_argument("--seed", type=_seed, default=0, help="episode i is played from seed SEED + i")
    record.add_argument("--out", default=None, help="write the demonstrations .npz here")
    record.add_argument("--rosbag", default=None, help="write the drive as a ROS bag: a .bag (ROS 1) or a folder (ROS 2)")

    log = commands.add_parser("imitate-log", help="a robot's log (ROS bag or CARMEN) -> HDC-IL -> a controller file")
    log.add_argument("log", help="a ROS 1 .bag, a ROS 2 bag (.db3, .mcap or its folder) or a CARMEN log")
    log.add_argument("--out", required=True, help="the controller file to write, e.g. policy.hdc")
    log.add_argument("--compare", action="store_true", help="also train BC (3x512) and print its held-out accuracy")
    log.add_argument("--format", choices=("auto", "rosbag", "carmen"), default="auto", help="default: by the file's suffix")
    log.add_argument("--scan-topic", default="/scan")
    log.add_argument("--command-topic", default="/cmd_vel", help="Twist or TwistStamped commands (the labels)")
    log.add_argument("--odom-topic", default=None, help="label by the odometry motion to the next scan instead")
    log.add_argument("--drive", choices=("mecanum", "differential"), default=None, help="velocity -> action table")
    log.add_argument("--stop-speed", type=_non_negative_float, default=0.05, help="m/s below which a command is stop")
    log.add_argument("--turn-rate", type=_non_negative_float, default=0.2, help="rad/s from which a command turns")
    log.add_argument("--history", type=_positive_int, default=7, help="scans stacked per observation")
    log.add_argument("--n-beams", type=_positive_int, default=720, help="beams of the model's scan circle")
    log.add_argument("--max-range", type=_positive_float, default=12.0, help="m; farther readings read as this")
    log.add_argument("--epochs", type=_positive_int, default=20, help="HDC-IL's retraining epochs")
    log.add_argument(
        "--bandwidth",
        type=_positive_float,
        default=0.2,
        help="the circular encoding's inverse kernel width (lower: smoother; docs/reproducing-the-paper.md)",
    )
    log.add_argument("--fill", choices=FILLS, default="neighbours", help="dropped readings (recorded in the file)")
    log.add_argument("--test-fraction", type=_fraction, default=0.2, help="the log's last share, held out")
    log.add_argument("--seed", type=_seed, default=0)

    evaluate = commands.add_parser("evaluate", help="score a saved model; optionally record a GIF or video")
    evaluate.add_argument("model", help="a .zip saved by HDCQ, DQN or HDCImitation, or a BC policy file")
    evaluate.add_argument("--trusted", action="store_true", help=TRUSTED_HELP)
    evaluate.add_argument("--env", default=None, help="env id (default: read from the file name, e.g. hdcq_LidarNav2-v0.zip)")
    evaluate.add_argument("--episodes", type=_positive_int, default=5)
    evaluate.add_argument("--seed", type=_seed, default=0, help="episode i is played from seed SEED + i")
    evaluate.add_argument("--gif", default=None, help="write the first episode as a GIF (rgb_array frames)")
    evaluate.add_argument("--video", default=None, help="write the first episode as an mp4 (needs moviepy)")

    comp = commands.add_parser("compare", help="HDCQ and DQN on one env, seeds and budget: tensorboard, PNG, table")
    comp.add_argument("env", nargs="?", default="LidarEnv")
    comp.add_argument("--timesteps", type=_positive_int, default=20_000)
    comp.add_argument(
        "--seeds", type=_seeds, default=(0,), help="comma-separated, e.g. 0,1,2 (from 100 on: the final report's, sealed)"
    )
    comp.add_argument("--variants", default="HDCQ,DQN", help="comma-separated, of sb3_hdc.configs.VARIANTS (HDCQ, DQN, ...)")
    comp.add_argument("--eval-freq", type=_positive_int, default=4000, help="steps between evaluations")
    comp.add_argument("--eval-episodes", type=_positive_int, default=10, help="deterministic episodes per evaluation")
    comp.add_argument("--log-dir", default="runs/compare", help="tensorboard folder (runs go to LOG_DIR/ENV)")
    comp.add_argument("--out", default="runs/compare", help="where compare_ENV.png and .md go")
    comp.add_argument(
        "--n-jobs", type=_positive_int, default=1, help="runs trained at a time, one thread each (e.g. 2 on 2 cores)"
    )
    comp.add_argument("--no-progress-bar", action="store_true")

    exp = commands.add_parser("export", help="write a trained HDCQ or HDCImitation as a controller file (numpy only)")
    exp.add_argument("model", help="a .zip saved by HDCQ or HDCImitation (any built-in encoder)")
    exp.add_argument("out", help="the controller file to write, e.g. policy.hdc")
    exp.add_argument("--trusted", action="store_true", help=TRUSTED_HELP)

    drive = commands.add_parser("drive", help="run a controller file on a recorded scan log or a live RPLidar")
    drive.add_argument("controller", help="a file written by sb3-hdc export")
    source = drive.add_mutually_exclusive_group(required=True)
    source.add_argument("--replay", help="a .npz with 'ranges' (T, F) or a CSV: scan,quality,angle,distance")
    source.add_argument("--lidar", metavar="PORT", help='a live RPLidar, e.g. /dev/ttyUSB0 (pip install "sb3-hdc[robot]")')
    drive.add_argument(
        "--command",
        dest="motor_command",
        metavar="MODULE:FUNCTION",
        help="your motor command, called as FUNCTION(action, name)",
    )
    drive.add_argument(
        "--yaw-offset", type=_finite_float, default=0.0, help="sensor's 0 degrees, counter-clockwise from forward"
    )
    drive.add_argument("--counter-clockwise", action="store_true", help="the sensor's angles grow counter-clockwise")
    drive.add_argument("--min-quality", type=_non_negative_int, default=0, help="drop rplidar points of lower quality")
    drive.add_argument("--max-scans", type=_positive_int, default=None, help="stop after this many scans")
    drive.add_argument("--fill", choices=FILLS, default=None, help="beams without a return (default: the file's)")
    drive.add_argument("--quiet", action="store_true", help="no line per scan and no summary")

    return parser


def _user_error_types() -> tuple[type[Exception], ...]:
    """
    The exception types that may be user errors (see :func:`_is_user_error`); gymnasium's only where
    the command imported gymnasium (``sb3-hdc drive`` runs with numpy alone).
    """
    types: tuple[type[Exception], ...] = (CommandLineError, ValueError, *FILE_ERRORS)
    gym_error = sys.modules.get("gymnasium.error")
    return types if gym_error is None else (*types, gym_error.Error)


def _is_user_error(error: Exception) -> bool:
    """
    Whether an error is the user's, told in one line, rather than a bug, told with its traceback:
    :class:`CommandLineError`; a missing or unreadable file; a ``ValueError`` of our own checks
    (raised in ``sb3_hdc``, its envs included: a ``ValueError`` from inside numpy, torch or SB3 is a bug);
    gymnasium's refusal of an env id (raised by its registry), a missing optional dependency or an
    unsupported render mode.
    """
    if isinstance(error, (CommandLineError, *FILE_ERRORS)):
        return True
    if isinstance(error, ValueError):
        return _raised_in(error, OUR_PACKAGES)
    gym_error = sys.modules.get("gymnasium.error")
    if gym_error is not None and isinstance(error, gym_error.Error):
        if isinstance(error, (gym_error.DependencyNotInstalled, gym_error.UnsupportedMode)):
            return True
        return _raising_module(error) == "gymnasium.envs.registration"
    return False


def main(argv: list[str] | None = None) -> None:
    """
    Run the command line.

    :param argv: the arguments (default: ``sys.argv[1:]``)
    :raises UsageExit: (exit status 2) on a user error, after printing ``sb3-hdc COMMAND: what is wrong``
        to stderr; argparse's own refusals exit 2 too. Other errors keep their traceback.
    """
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    commands = {"train": _train, "imitate": _imitate, "evaluate": _evaluate, "compare": _compare}
    commands.update(export=_export, drive=_drive, record=_record)
    commands["imitate-log"] = _imitate_log
    try:
        commands[args.command](args)
    except _user_error_types() as error:  # evaluated only once something is raised: gymnasium is imported by then
        if not _is_user_error(error):
            raise
        message = " ".join(str(error).split()) or type(error).__name__
        line = f"{parser.prog} {args.command}: {message}"
        print(line, file=sys.stderr)
        raise UsageExit(line) from error


if __name__ == "__main__":
    main()
