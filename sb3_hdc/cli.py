"""
The ``sb3-hdc`` command: the everyday jobs.

.. code-block:: bash

    sb3-hdc train hdcq LidarNav2-v0 --timesteps 20000      # HDCQ or DQN with the zoo config
    sb3-hdc imitate LidarAvoid-v0 --episodes 20             # expert demos -> HDC-IL and BC
    sb3-hdc evaluate runs/train/hdcq_LidarNav2-v0.zip --gif nav2.gif
    sb3-hdc compare LidarEnv                                # HDCQ vs DQN, one tensorboard folder, PNG, table
    sb3-hdc bench latency                                   # a script of benchmarks/ (``list``: all of them)
    sb3-hdc export runs/train/hdcq_LidarEnv.zip policy.hdc  # a controller file for the robot (numpy only)
    sb3-hdc drive policy.hdc --replay scans.csv             # replay a recorded scan log through the controller
    sb3-hdc drive policy.hdc --lidar /dev/ttyUSB0 --command motors:drive   # on the robot (numpy + rplidar)

``python -m sb3_hdc.zoo`` is rl-zoo3's own command line with HDCQ registered.
"""

import argparse
import runpy
import sys
from pathlib import Path
from typing import Any

import numpy as np


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(","))
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"seeds must be comma-separated integers, got {text!r}") from error


def _train(args: argparse.Namespace) -> None:
    from sb3_hdc.configs import VARIANTS, load_hyperparameters, make_model

    variants = {name.lower(): name for name in VARIANTS}  # the one table of algorithm names
    if args.algo not in variants:
        raise SystemExit(f"sb3-hdc train: unknown algorithm {args.algo!r}; choose from {', '.join(variants)}")
    variant = variants[args.algo]
    n_timesteps, _, _ = load_hyperparameters(VARIANTS[variant][0], args.env)
    timesteps = args.timesteps or n_timesteps or 20_000
    path = Path(args.save_path or f"runs/train/{args.algo}_{args.env}")
    tensorboard_log = args.tensorboard_log or str(path.parent / "tb")  # beside the saved model
    model = make_model(variant, args.env, seed=args.seed, tensorboard_log=tensorboard_log, verbose=args.verbose)
    model.learn(timesteps, tb_log_name=variant, progress_bar=not args.no_progress_bar)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    print(f"trained {variant} on {args.env} for {timesteps:,} steps; saved to {path.with_suffix('.zip')}")


def _imitate(args: argparse.Namespace) -> None:
    from envs import demonstrations
    from sb3_hdc import evaluation
    from sb3_hdc.imitation import BehaviorCloning, HDCImitation, majority_action, scores_on_test_episodes

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = demonstrations.record(args.env, args.episodes, seed=args.seed)
    demo_path = demonstrations.save(out / f"demos_{args.env}.npz", data)
    print(f"recorded {args.episodes} expert episodes ({len(data['actions'])} samples) -> {demo_path}")
    # test episodes and closed-loop episodes from seeds of their own: neither training nor model selection saw them
    test = demonstrations.record(args.env, args.test_episodes, seed=args.seed + 100_000)
    print(f"recorded {args.test_episodes} test episodes ({len(test['actions'])} samples)")
    negative = evaluation.task_facts(args.env).stop_action
    learners = {
        "HDC-IL": HDCImitation(args.env, seed=args.seed, negative_action=negative, stop_margin=args.stop_margin),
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


def load_model(path: str, device: str = "auto") -> Any:
    """Load a model saved by HDCQ, DQN, HDCImitation or a BC policy, telling them apart by the file's content."""
    import zipfile

    from stable_baselines3.common.save_util import load_from_zip_file

    from sb3_hdc.hdcq import HDCQ
    from sb3_hdc.imitation import HDCImitation
    from sb3_hdc.imitation.baselines import BCPolicy

    if not Path(path).exists() and Path(f"{path}.zip").exists():
        path = f"{path}.zip"
    if not Path(path).exists():
        raise FileNotFoundError(f"No model file {path}")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a model file (not a zip archive)")
    with zipfile.ZipFile(path) as archive:
        is_sb3_archive = "data" in archive.namelist()
    if not is_sb3_archive:  # SB3's BasePolicy.save (the BC policy) writes a torch file
        return BCPolicy.load(path, device=device)
    data, _, _ = load_from_zip_file(path, device=device, load_data=True)
    if data is None:
        raise ValueError(f"{path} holds no model data")
    if "hard_negative_mining" in data:
        return HDCImitation.load(path, device=device)
    from stable_baselines3 import DQN
    from stable_baselines3.dqn.policies import DQNPolicy

    from sb3_hdc.hdcq import HDCPolicy

    policy_class = data.get("policy_class")
    if isinstance(policy_class, type) and issubclass(policy_class, HDCPolicy):
        return HDCQ.load(path, device=device)
    if isinstance(policy_class, type) and issubclass(policy_class, DQNPolicy):
        return DQN.load(path, device=device)
    name = getattr(policy_class, "__name__", policy_class)
    raise ValueError(f"{path} is not a model sb3-hdc can evaluate (HDCQ, DQN, HDCImitation, BC); its policy is {name!r}")


def _evaluate(args: argparse.Namespace) -> None:
    import gymnasium as gym
    from stable_baselines3 import DQN
    from stable_baselines3.common.monitor import Monitor

    from sb3_hdc.configs import add_observation_wrappers
    from sb3_hdc.evaluation import FrameRecorder, task_facts
    from sb3_hdc.experiment import episode_scores

    model = load_model(args.model)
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
        if scored_env.observation_space != model.observation_space:
            raise SystemExit(
                f"{args.model} expects observations {model.observation_space}; {env_id} gives "
                f"{env.observation_space} (and {scored_env.observation_space} through dqn.yml's wrappers)"
            )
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
            raise SystemExit(f"Video needs gymnasium's save_video: {error}") from error
        try:
            save_video(
                frames, str(Path(args.video).parent), name_prefix=Path(args.video).stem, fps=env.metadata.get("render_fps", 8)
            )
        except Exception as error:  # moviepy is an optional gymnasium dependency
            raise SystemExit(f"Could not write {args.video} ({error}); pip install moviepy, or use --gif") from error
        print(f"video of {len(frames)} frames -> {Path(args.video).parent}/{Path(args.video).stem}*.mp4")


def _env_id_of(path: str) -> str:
    import gymnasium as gym

    import envs  # noqa: F401  (the robot world's env ids)

    for part in reversed(Path(path).stem.split("_")):
        try:
            gym.spec(part)
            return part
        except gym.error.Error:
            continue
    raise SystemExit(f"Cannot tell the env from {path}; pass --env")


def _compare(args: argparse.Namespace) -> None:
    from sb3_hdc.experiment import compare

    variants = tuple(args.variants.split(","))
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
    )
    print((Path(args.out) / f"compare_{args.env}.md").read_text())
    print(f"plot: {Path(args.out) / f'compare_{args.env}.png'}")
    print(f"tensorboard: tensorboard --logdir {Path(args.log_dir) / args.env}")


def benchmarks_dir() -> Path:
    """The ``benchmarks`` package of the checkout (the scripts are not part of the installed package): in the
    current folder, or next to this package in an editable checkout."""
    for candidate in (Path.cwd() / "benchmarks", Path(__file__).resolve().parent.parent / "benchmarks"):
        if (candidate / "__init__.py").exists() and (candidate / "common.py").exists():
            return candidate
    raise SystemExit("No benchmarks/ package found: run sb3-hdc bench from the sb3-hdc checkout")


def _bench(args: argparse.Namespace, rest: list[str]) -> None:
    folder = benchmarks_dir()
    scripts = sorted(p.stem for p in folder.glob("*.py") if p.stem not in ("__init__", "common"))
    if args.name == "list":
        for name in scripts:
            doc = (folder / f"{name}.py").read_text().split('"""')[1].strip().splitlines()[0]
            print(f"{name:17} {doc}")
        return
    if args.name not in scripts:
        raise SystemExit(f"No benchmark {args.name!r}; choose from {scripts} (or 'list')")
    # as `python -m benchmarks.NAME` from the checkout's root: the package imported from this checkout
    root = str(folder.parent)
    if sys.path[:1] != [root]:
        sys.path.insert(0, root)
    sys.argv = [str(folder / f"{args.name}.py"), *rest]
    runpy.run_module(f"benchmarks.{args.name}", run_name="__main__", alter_sys=True)


def _export(args: argparse.Namespace) -> None:
    from sb3_hdc.deploy import export

    model = load_model(args.model)
    path = export(model, args.out)
    print(f"exported {type(model).__name__} from {args.model} -> {path} ({path.stat().st_size:,} bytes)")


def _drive(args: argparse.Namespace) -> None:
    from sb3_hdc.deploy import HDCController
    from sb3_hdc.deploy.driver import drive, live_scans, load_command, replay_scans

    controller = HDCController.load(args.controller)
    command = load_command(args.motor_command) if args.motor_command else None
    adapter = dict(yaw_offset_deg=args.yaw_offset, clockwise=not args.counter_clockwise, min_quality=args.min_quality)
    source = replay_scans if args.replay else live_scans
    scans = source(args.replay or args.lidar, controller.n_features, controller.header["max_range"], **adapter)
    try:
        drive(controller, scans, command, out=None if args.quiet else sys.stdout, max_scans=args.max_scans)
    except KeyboardInterrupt:
        print("stopped (Ctrl-C)")
    except (RuntimeError, ValueError, FileNotFoundError) as error:
        raise SystemExit(f"sb3-hdc drive: {error}") from error


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-hdc", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser("train", help="train HDCQ or DQN on an env with the zoo config")
    train.add_argument("algo", help="hdcq, dqn, or a variant of sb3_hdc.configs.VARIANTS in lower case (hdcq-uniform, ...)")
    train.add_argument("env", help="env id, e.g. LidarNav2-v0 or CartPole-v1")
    train.add_argument("--timesteps", type=int, default=None, help="default: the config's n_timesteps (else 20000)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--save-path", default=None, help="default: runs/train/ALGO_ENV.zip")
    train.add_argument("--tensorboard-log", default=None, help="default: a tb folder beside the saved model")
    train.add_argument("--verbose", type=int, default=0)
    train.add_argument("--no-progress-bar", action="store_true")

    imitate = commands.add_parser("imitate", help="record expert demonstrations, train HDC-IL and BC, score both")
    imitate.add_argument("env", help="a task with a scripted expert, e.g. LidarAvoid-v0")
    imitate.add_argument("--episodes", type=int, default=20)
    imitate.add_argument("--epochs", type=int, default=20)
    imitate.add_argument("--stop-margin", type=float, default=0.0, help="HDC-IL's stop-when-unsure margin (0: argmax)")
    imitate.add_argument("--test-episodes", type=int, default=5, help="expert episodes recorded for testing only")
    imitate.add_argument("--eval-episodes", type=int, default=10, help="closed-loop episodes")
    imitate.add_argument("--seed", type=int, default=0)
    imitate.add_argument("--out", default="runs/imitate")

    evaluate = commands.add_parser("evaluate", help="score a saved model; optionally record a GIF or video")
    evaluate.add_argument("model", help="a .zip saved by HDCQ, DQN or HDCImitation, or a BC policy file")
    evaluate.add_argument("--env", default=None, help="env id (default: read from the file name, e.g. hdcq_LidarNav2-v0.zip)")
    evaluate.add_argument("--episodes", type=int, default=5)
    evaluate.add_argument("--seed", type=int, default=0)
    evaluate.add_argument("--gif", default=None, help="write the first episode as a GIF (rgb_array frames)")
    evaluate.add_argument("--video", default=None, help="write the first episode as an mp4 (needs moviepy)")

    comp = commands.add_parser("compare", help="HDCQ and DQN on one env, seeds and budget: tensorboard, PNG, table")
    comp.add_argument("env", nargs="?", default="LidarEnv")
    comp.add_argument("--timesteps", type=int, default=20_000)
    comp.add_argument(
        "--seeds", type=_seeds, default=(100,), help="comma-separated, e.g. 100,101,102 (0 and 1 were tuning seeds)"
    )
    comp.add_argument("--variants", default="HDCQ,DQN", help="comma-separated, of sb3_hdc.configs.VARIANTS (HDCQ, DQN, ...)")
    comp.add_argument("--eval-freq", type=int, default=4000)
    comp.add_argument("--eval-episodes", type=int, default=10, help="deterministic episodes per evaluation")
    comp.add_argument("--log-dir", default="runs/compare", help="tensorboard folder (runs go to LOG_DIR/ENV)")
    comp.add_argument("--out", default="runs/compare", help="where compare_ENV.png and .md go")
    comp.add_argument("--no-progress-bar", action="store_true")

    exp = commands.add_parser("export", help="write a trained HDCQ or HDCImitation as a controller file (numpy only)")
    exp.add_argument("model", help="a .zip saved by HDCQ or HDCImitation (circular encoder)")
    exp.add_argument("out", help="the controller file to write, e.g. policy.hdc")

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
    drive.add_argument("--yaw-offset", type=float, default=0.0, help="sensor's 0 degrees, counter-clockwise from forward")
    drive.add_argument("--counter-clockwise", action="store_true", help="the sensor's angles grow counter-clockwise")
    drive.add_argument("--min-quality", type=int, default=0, help="drop rplidar points of lower quality")
    drive.add_argument("--max-scans", type=int, default=None, help="stop after this many scans")
    drive.add_argument("--quiet", action="store_true", help="no line per scan and no summary")

    bench = commands.add_parser(
        "bench", help="run a script of benchmarks/ as python -m benchmarks.NAME (e.g. latency, report); 'list' shows them"
    )
    bench.add_argument("name")
    return parser


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if rest and args.command != "bench":
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    if args.command == "bench":
        _bench(args, rest)
        return
    commands = {"train": _train, "imitate": _imitate, "evaluate": _evaluate, "compare": _compare}
    commands.update(export=_export, drive=_drive)
    commands[args.command](args)


if __name__ == "__main__":
    main()
