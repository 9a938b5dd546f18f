"""
The command ``python -m sb3_hdc.zoo {train,enjoy,best}``. ``train`` and ``enjoy`` take the
wrapper's own options and pass every other argument through to rl-zoo3 as given (argparse's
``parse_known_args``), the wrapper's defaults after them; the one value changed is a bare
``postgresql://`` ``--storage``, given the PostgreSQL driver that is installed. ``best`` is the wrapper's alone.
"""

import argparse
import sys
from typing import NoReturn

from sb3_hdc.cli import UsageExit
from sb3_hdc.zoo.entries import best_of, best_trial_config, enqueue_entry, entries_yaml, write_zoo_config
from sb3_hdc.zoo.sampler import SEARCH_SPACES, register
from sb3_hdc.zoo.storage import create_tables, load_study, storage_url

PROG = "python -m sb3_hdc.zoo"
HELP = ("-h", "--help")


class _Parser(argparse.ArgumentParser):
    """
    argparse, ending a refusal as ``sb3-hdc`` does (exit status 2, the usage and the error on stderr),
    the text kept in the exception for callers of :func:`main` in Python.
    """

    def error(self, message: str) -> NoReturn:
        text = f"{self.format_usage()}{self.prog}: error: {message}"
        print(text, file=sys.stderr)
        raise UsageExit(text)


def _refuse(prog: str, message: str) -> NoReturn:
    """End a command that cannot do what it was asked (no usage error): one line on stderr, exit status 2."""
    line = f"{prog}: error: {' '.join(message.split())}"
    print(line, file=sys.stderr)
    raise UsageExit(line)


def build_parser() -> argparse.ArgumentParser:
    """
    The wrapper's parser: its subcommands and its own options. Each subcommand's parser is the
    default ``subparser`` of the namespace it gives, for the errors and help of that subcommand.
    """
    parser = _Parser(
        prog=PROG,
        description="rl-zoo3's command line with the HDC algorithms registered (rl-zoo3 has no plugin mechanism).",
        epilog="Everything after train / enjoy that is not the wrapper's goes to rl-zoo3 (train -h shows both).",
        allow_abbrev=False,
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="{train,enjoy,best}")
    rl_zoo_note = (
        "rl-zoo3's arguments (e.g. --algo hdcq --env CartPole-v1) pass through; unless given, the wrapper adds "
        "-conf zoo_configs/ALGO.yml (train, for our algorithms and the envs our files list) and --gym-packages sb3_hdc.envs"
    )
    # add_help=False: -h reaches rl-zoo3 too, whose help follows the wrapper's
    train = commands.add_parser(
        "train",
        help="rl-zoo3's train",
        description=rl_zoo_note,
        usage="%(prog)s [--search-space {all,q-function}] [--enqueue-entry] [rl-zoo3 train arguments ...]",
        add_help=False,
        allow_abbrev=False,
    )
    train.add_argument(
        "--search-space",
        choices=SEARCH_SPACES,
        default="all",
        help="what -optimize samples: all (default) or q-function (only HDCQ's Q-function, keeping the entry's schedule)",
    )
    train.add_argument(
        "--enqueue-entry",
        action="store_true",
        help="with -optimize, --storage and --study-name: the config entry itself is the study's first trial",
    )
    train.set_defaults(subparser=train)
    enjoy = commands.add_parser(
        "enjoy",
        help="rl-zoo3's enjoy",
        description=rl_zoo_note,
        usage="%(prog)s [rl-zoo3 enjoy arguments ...]",
        add_help=False,
        allow_abbrev=False,
    )
    enjoy.set_defaults(subparser=enjoy, search_space="all", enqueue_entry=False)

    best = commands.add_parser(
        "best",
        help="the best trial of an HDCQ sweep as a zoo_configs entry",
        description="Print the best trial of an HDCQ sweep as a zoo_configs entry (and merge it into a yaml file with --out).",
        allow_abbrev=False,
    )
    best.add_argument("--storage", required=True, help="the sweep's --storage (postgresql://..., sqlite:///..., FILE.log)")
    best.add_argument("--study-name", required=True, help="the sweep's --study-name")
    best.add_argument("--env", required=True, help="the sweep's env id, the entry's key")
    best.add_argument("--out", help="rl-zoo yaml to merge the entry into (e.g. zoo_configs/hdcq.yml)")
    best.add_argument("-n", "--n-timesteps", type=int, help="the entry's n_timesteps (default: the base entry's)")
    best.add_argument(
        "-conf", "--conf-file", help="the rl-zoo yaml the sweep ran on (default: zoo_configs/hdcq.yml, the wrapper's)"
    )
    best.set_defaults(subparser=best)
    return parser


def _rl_zoo_options(command: str, arguments: list[str]) -> argparse.Namespace:
    """
    The rl-zoo3 options the wrapper reads (it passes them on as they are): ``algo``, ``env``
    (rl-zoo3's defaults where not given), ``conf_file``, ``gym_packages``, ``storage``, ``study_name``
    (None where not given) and ``optimize``.
    """
    peek = _Parser(prog=f"{PROG} {command}", add_help=False, allow_abbrev=False)
    peek.add_argument("--algo", default="ppo")
    peek.add_argument("--env", default="CartPole-v1")
    peek.add_argument("-conf", "--conf-file")
    peek.add_argument("--gym-packages", nargs="+")
    peek.add_argument("--storage")
    peek.add_argument("--study-name")
    peek.add_argument("-optimize", "--optimize-hyperparameters", dest="optimize", action="store_true")
    return peek.parse_known_args(arguments)[0]


def _scans_env(env_id: str) -> bool:
    """Whether the env observes a stack of scans (a 2-D ``Box``, pivots' encoding)."""
    import gymnasium as gym

    try:
        env = gym.make(env_id)
    except gym.error.Error:  # an env of another --gym-packages: rl-zoo3 imports those (and names a wrong id)
        return False
    try:
        space = env.observation_space
        return isinstance(space, gym.spaces.Box) and len(space.shape) == 2
    finally:
        env.close()


def _with_storage_driver(arguments: list[str]) -> list[str]:
    """rl-zoo3 arguments with the ``--storage`` value (if any) as :func:`~sb3_hdc.zoo.storage.storage_url` gives it."""
    arguments = list(arguments)
    for i, argument in enumerate(arguments):
        if argument == "--storage" and i + 1 < len(arguments):
            arguments[i + 1] = storage_url(arguments[i + 1])
        elif argument.startswith("--storage="):
            arguments[i] = "--storage=" + storage_url(argument.split("=", 1)[1])
    return arguments


def _with_defaults(command: str, arguments: list[str]) -> list[str]:
    """
    rl-zoo3 arguments plus, unless given: ``-conf zoo_configs/ALGO.yml`` for ``train`` when the
    algorithm is ours or our file has an entry for the env (otherwise rl-zoo's own configs), and
    ``--gym-packages sb3_hdc.envs``.
    """
    from sb3_hdc.configs import OUR_ALGORITHMS, algorithm_config, read_entries

    given = _rl_zoo_options(command, arguments)
    arguments = list(arguments)
    if command == "train" and given.conf_file is None:
        config = algorithm_config(given.algo)
        if config.exists() and (given.algo in OUR_ALGORITHMS or given.env in read_entries(config)):
            arguments += ["-conf", str(config)]
    if given.gym_packages is None:
        arguments += ["--gym-packages", "sb3_hdc.envs"]
    return arguments


def _run_rl_zoo(command: str, arguments: list[str]) -> None:
    """rl-zoo3's ``train`` or ``enjoy`` on these arguments (it reads ``sys.argv``)."""
    sys.argv = [f"rl_zoo3 {command}", *arguments]
    if command == "train":
        import rl_zoo3.train

        rl_zoo3.train.train()
    else:
        import rl_zoo3.enjoy

        rl_zoo3.enjoy.enjoy()


def _rl_zoo_command(args: argparse.Namespace, arguments: list[str]) -> None:
    """``train`` or ``enjoy``: the wrapper's options applied, then rl-zoo3 on ``arguments`` (the rest)."""
    subparser = args.subparser
    if set(HELP) & set(arguments):  # the wrapper's options, then rl-zoo3's (which exits)
        subparser.print_help()
        print(f"\nrl-zoo3's {args.command} arguments:\n")
        register()
        _run_rl_zoo(args.command, _with_defaults(args.command, arguments))
        return
    try:
        arguments = _with_storage_driver(arguments)
    except ImportError as error:
        _refuse(subparser.prog, str(error))
    given = _rl_zoo_options(args.command, arguments)
    optimize = args.command == "train" and given.optimize
    if args.enqueue_entry and not (optimize and given.storage and given.study_name):
        subparser.error("--enqueue-entry needs train -optimize with --storage and --study-name (the study it starts)")
    if optimize and given.storage is not None:
        create_tables(given.storage)
    sample_kappa = args.search_space == "q-function" and _scans_env(given.env)
    register(args.search_space, sample_kappa=sample_kappa)
    arguments = _with_defaults(args.command, arguments)
    if args.enqueue_entry:
        conf_file = _rl_zoo_options(args.command, arguments).conf_file
        try:
            params = enqueue_entry(given.storage, given.study_name, given.env, conf_file, args.search_space, sample_kappa)
        except ValueError as error:
            _refuse(subparser.prog, f"--enqueue-entry: {error}")
        print(f"The study {given.study_name!r} starts from {given.env}'s entry: {params}", file=sys.stderr)
    _run_rl_zoo(args.command, arguments)


def _best(args: argparse.Namespace) -> None:
    """``best``: the study's best trial printed as a zoo_configs entry, and merged into ``--out``."""
    try:
        entry = best_trial_config(args.storage, args.study_name, args.env, args.n_timesteps, args.conf_file)
        best = best_of(load_study(args.storage, args.study_name))
    except (ValueError, FileNotFoundError, ImportError) as error:
        _refuse(args.subparser.prog, str(error))
    comment = f"best trial ({best.number}, value {best.value:g}) of optuna study {args.study_name!r}"
    print(f"# {comment}\n{entries_yaml(entry)}", end="")
    if args.out:
        write_zoo_config(entry, args.out, comment=comment)
        print(f"Wrote {args.env}'s entry to {args.out}", file=sys.stderr)


def main(argv: list[str] | None = None) -> None:
    """
    ``python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments]``, or ``best ...``.

    :param argv: the arguments (default: ``sys.argv[1:]``)
    :raises SystemExit: (exit status 2) for arguments the wrapper refuses or a study it cannot read,
        with the message on stderr and kept in the exception; rl-zoo3's own refusals exit as rl-zoo3 has them
    """
    argv = sys.argv[1:] if argv is None else argv
    args, rest = build_parser().parse_known_args(argv)
    if args.command == "best":
        if rest:
            args.subparser.error(f"unrecognized arguments: {' '.join(rest)}")
        _best(args)
    else:
        _rl_zoo_command(args, rest)
