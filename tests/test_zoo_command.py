"""
``python -m sb3_hdc.zoo``'s command line: the wrapper's own options are read by argparse, rl-zoo3's
pass through as they were given, and a refusal exits with status 2, its message on stderr and in the
exception. rl-zoo3 itself does not run here (its runs are in tests/test_cli.py).
"""

import importlib.util

import pytest

from sb3_hdc.zoo import command
from sb3_hdc.zoo import main as zoo

pytest.importorskip("rl_zoo3")


@pytest.fixture
def handed_to_rl_zoo(monkeypatch, tmp_path):
    """What each command hands to rl-zoo3: a list of ``(command, arguments)``; rl-zoo3 does not run."""
    monkeypatch.chdir(tmp_path)
    runs: list[tuple[str, list[str]]] = []
    monkeypatch.setattr(command, "_run_rl_zoo", lambda name, arguments: runs.append((name, arguments)))
    return runs


def refused(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    """Run the wrapper, which must refuse with status 2 and the message on stderr and in the exception."""
    with pytest.raises(SystemExit) as exit_info:
        zoo(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "Traceback" not in err
    assert str(exit_info.value) == err.strip()
    return err.strip()


def test_rl_zoo_arguments_pass_through_as_given(handed_to_rl_zoo):
    given = ["--algo=hdcq", "--hyperparams", "learning_rate:0.1", "batch_size:64", "-n", "-5", "-P", "--seed", "3"]
    zoo(["train", *given[:2], "--search-space", "q-function", *given[2:]])  # the wrapper's option among rl-zoo3's
    ((name, arguments),) = handed_to_rl_zoo
    assert name == "train" and arguments[: len(given)] == given
    if importlib.util.find_spec("optuna") is not None:  # the wrapper's option reached the sampler registered
        import rl_zoo3.hyperparams_opt

        assert rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER["hdcq"].keywords["search_space"] == "q-function"
    # the wrapper's defaults come after: our config for our algorithm, the robot world's package
    assert arguments[len(given)] == "-conf" and arguments[len(given) + 1].endswith("hdcq.yml")
    assert arguments[len(given) + 2 :] == ["--gym-packages", "sb3_hdc.envs"]
    # enjoy takes none of the wrapper's options: an option of train's goes to rl-zoo3, which refuses it
    zoo(["enjoy", "--algo", "hdcq", "--search-space", "all", "--no-render"])
    assert handed_to_rl_zoo[1] == (
        "enjoy",
        ["--algo", "hdcq", "--search-space", "all", "--no-render", "--gym-packages", "sb3_hdc.envs"],
    )


def test_options_the_user_gave_are_not_added_again(handed_to_rl_zoo):
    zoo(["train", "--algo", "hdcq", "-conf", "mine.yml", "--gym-packages", "mypkg", "otherpkg"])
    assert handed_to_rl_zoo[-1] == ("train", ["--algo", "hdcq", "-conf", "mine.yml", "--gym-packages", "mypkg", "otherpkg"])
    zoo(["train", "--algo", "ppo", "--env", "Pendulum-v1"])  # not ours, and no entry of ours: rl-zoo's own configs
    assert handed_to_rl_zoo[-1] == ("train", ["--algo", "ppo", "--env", "Pendulum-v1", "--gym-packages", "sb3_hdc.envs"])


def test_the_wrappers_refusals_exit_2_with_the_message(capsys, handed_to_rl_zoo):
    line = refused(capsys, ["fly"])
    assert line.startswith("usage: python -m sb3_hdc.zoo") and "invalid choice: 'fly'" in line
    assert "the following arguments are required" in refused(capsys, [])
    line = refused(capsys, ["train", "--search-space", "schedule"])
    assert line.startswith("usage: python -m sb3_hdc.zoo train") and "invalid choice: 'schedule'" in line
    line = refused(capsys, ["train", "--algo", "hdcq", "-optimize", "--enqueue-entry"])
    assert "--enqueue-entry needs train -optimize with --storage and --study-name" in line
    assert "the following arguments are required: --study-name, --env" in refused(capsys, ["best", "--storage", "x.log"])
    line = refused(capsys, ["best", "--storage", "x.log", "--study-name", "s", "--env", "CartPole-v1", "--seed", "0"])
    assert "unrecognized arguments: --seed 0" in line
    # a study it cannot read: one line, no usage
    line = refused(capsys, ["best", "--storage", "missing.log", "--study-name", "s", "--env", "CartPole-v1"])
    assert line == "python -m sb3_hdc.zoo best: error: No optuna journal file missing.log"
    assert handed_to_rl_zoo == []  # nothing reached rl-zoo3


def test_help_shows_the_wrappers_options_then_rl_zoos(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        zoo(["train", "--help"])
    out = capsys.readouterr().out
    assert exit_info.value.code == 0
    assert out.index("--search-space") < out.index("--enqueue-entry") < out.index("rl-zoo3's train arguments")
    assert out.index("rl-zoo3's train arguments") < out.index("--optimize-hyperparameters")
    assert "hdcq" in out.split("rl-zoo3's train arguments")[1]  # rl-zoo3's --algo choices, ours registered
    assert list(tmp_path.iterdir()) == []
