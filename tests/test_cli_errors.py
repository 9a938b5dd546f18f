"""
The ``sb3-hdc`` command refuses what it cannot do: exit status 2 and one line on stderr naming the
problem, no traceback; a bug keeps its traceback. (The valid runs are in tests/test_cli.py.)
"""

import shutil
import sys
import zipfile

import numpy as np
import pytest

from sb3_hdc import cli
from sb3_hdc.cli import main


@pytest.fixture(autouse=True)
def _work_in_tmp_path(tmp_path, monkeypatch):
    """Run every command in the test's own folder: whatever a refused command would write lands there."""
    monkeypatch.chdir(tmp_path)


def refused(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    """Run the command, which must exit with status 2 and one line on stderr; return that line."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sb3-hdc {argv[0]}: "), err
    assert str(exit_info.value) == lines[0]  # the message stays in the exception, for callers of main()
    return lines[0]


def refused_by_argparse(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    """Run the command, which argparse must refuse (status 2, usage and one error line); return the error line."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "Traceback" not in err
    assert err.startswith("usage: sb3-hdc ")
    return err.strip().splitlines()[-1]


@pytest.fixture(scope="module")
def cartpole_model(tmp_path_factory):
    """An untrained HDCQ of CartPole-v1 at D = 256, saved as hdcq_CartPole-v1.zip."""
    from sb3_hdc import HDCQ

    path = tmp_path_factory.mktemp("models") / "hdcq_CartPole-v1.zip"
    model = HDCQ("HDCPolicy", "CartPole-v1", policy_kwargs=dict(dim=256), seed=0)
    model.save(path)
    return path, model


@pytest.fixture(scope="module")
def controller_and_log(tmp_path_factory):
    """A controller file of LidarAvoid-v0 and a log of two of its scans."""
    from sb3_hdc.deploy import export
    from tests.test_deploy_controller import small_model

    folder = tmp_path_factory.mktemp("drive")
    model = small_model("LidarAvoid-v0")
    obs, _ = model.get_env().envs[0].reset(seed=0)
    np.savez(folder / "log.npz", ranges=np.stack([obs[0], obs[0]]))
    return export(model, folder / "c.hdc"), folder / "log.npz", model


# each numeric option: (the command, the option, a refused value, what the error says is accepted)
REFUSED_VALUES = [
    (["train", "hdcq", "CartPole-v1"], "--timesteps", "0", "an integer >= 1"),
    (["train", "hdcq", "CartPole-v1"], "--timesteps", "-5", "an integer >= 1"),
    (["train", "hdcq", "CartPole-v1"], "--timesteps", "1e4", "an integer >= 1"),
    (["train", "hdcq", "CartPole-v1"], "--seed", "-1", "an integer in [0, 4294967295]"),
    (["train", "hdcq", "CartPole-v1"], "--seed", "4294967296", "an integer in [0, 4294967295]"),
    (["train", "hdcq", "CartPole-v1"], "--verbose", "3", "choose from 0, 1, 2"),
    (["imitate", "LidarAvoid-v0"], "--episodes", "0", "an integer >= 1"),
    (["imitate", "LidarAvoid-v0"], "--epochs", "0", "an integer >= 1"),
    (["imitate", "LidarAvoid-v0"], "--stop-margin", "-0.1", "a finite number >= 0"),
    (["imitate", "LidarAvoid-v0"], "--stop-margin", "nan", "a finite number >= 0"),
    (["imitate", "LidarAvoid-v0"], "--test-episodes", "0", "an integer >= 1"),
    (["imitate", "LidarAvoid-v0"], "--history", "0", "an integer >= 1"),
    (["imitate", "LidarAvoid-v0"], "--eval-episodes", "-1", "an integer >= 1"),
    (["imitate", "LidarAvoid-v0"], "--seed", "x", "an integer in [0, 4294967295]"),
    (["evaluate", "model.zip"], "--episodes", "0", "an integer >= 1"),
    (["evaluate", "model.zip"], "--seed", "-3", "an integer in [0, 4294967295]"),
    (["compare", "CartPole-v1"], "--timesteps", "-100", "an integer >= 1"),
    (["compare", "CartPole-v1"], "--eval-freq", "0", "an integer >= 1"),
    (["compare", "CartPole-v1"], "--eval-episodes", "0", "an integer >= 1"),
    (["compare", "CartPole-v1"], "--seeds", "a,b", "comma-separated integers in [0, 4294967295]"),
    (["compare", "CartPole-v1"], "--seeds", "100,,101", "comma-separated integers in [0, 4294967295]"),
    (["compare", "CartPole-v1"], "--seeds", "-1", "comma-separated integers in [0, 4294967295]"),
    (["compare", "CartPole-v1"], "--seeds", "100,100", "distinct"),
    (["drive", "c.hdc", "--replay", "log.npz"], "--max-scans", "0", "an integer >= 1"),
    (["drive", "c.hdc", "--replay", "log.npz"], "--min-quality", "-1", "an integer >= 0"),
    (["drive", "c.hdc", "--replay", "log.npz"], "--yaw-offset", "inf", "a finite number"),
]


@pytest.mark.parametrize("command, option, value, accepted", REFUSED_VALUES)
def test_numeric_options_refuse_values_out_of_range(command, option, value, accepted, capsys, tmp_path):
    line = refused_by_argparse(capsys, [*command, option, value])
    assert line.startswith(f"sb3-hdc {command[0]}: error: argument {option}: ")
    assert accepted in line and value in line
    assert list(tmp_path.iterdir()) == []  # refused before anything ran: nothing trained, recorded or saved


def test_the_option_checks_accept_their_bounds():
    parser = cli.build_parser()
    args = parser.parse_args(["train", "hdcq", "CartPole-v1", "--timesteps", "1", "--seed", "0", "--verbose", "2"])
    assert (args.timesteps, args.seed, args.verbose) == (1, 0, 2)
    args = parser.parse_args(["imitate", "LidarAvoid-v0", "--stop-margin", "0", "--seed", str(2**32 - 1)])
    assert (args.stop_margin, args.seed) == (0.0, 2**32 - 1)
    args = parser.parse_args(["compare", "--seeds", "0,7", "--eval-freq", "1", "--eval-episodes", "1"])
    assert (args.seeds, args.eval_freq, args.eval_episodes) == ((0, 7), 1, 1)
    args = parser.parse_args(["drive", "c.hdc", "--replay", "x.npz", "--min-quality", "0", "--max-scans", "1"])
    assert (args.min_quality, args.max_scans, args.yaw_offset) == (0, 1, 0.0)
    assert parser.parse_args(["train", "hdcq", "CartPole-v1"]).timesteps is None  # the config's budget


def test_train_refuses_an_unknown_algorithm_or_env_and_saves_nothing(capsys, tmp_path):
    line = refused(capsys, ["train", "ppo", "CartPole-v1", "--timesteps", "10"])
    assert "Unknown algorithm 'ppo'" in line and "hdcq" in line and "dqn" in line
    line = refused(capsys, ["train", "hdcq", "NoSuchEnv-v0", "--timesteps", "10", "--no-progress-bar"])
    assert "NoSuchEnv" in line
    assert not (tmp_path / "runs").exists()


def test_evaluate_refuses_missing_and_non_model_files(capsys, tmp_path):
    assert "No model file missing.zip" in refused(capsys, ["evaluate", "missing.zip", "--env", "CartPole-v1"])
    (tmp_path / "notes.zip").write_text("not a model")
    assert "notes.zip is not a model file" in refused(capsys, ["evaluate", "notes.zip", "--env", "CartPole-v1"])
    with zipfile.ZipFile(tmp_path / "broken.zip", "w") as archive:
        archive.writestr("data", "{ not json")
    assert "broken.zip" in refused(capsys, ["evaluate", "broken.zip", "--env", "CartPole-v1"])
    with zipfile.ZipFile(tmp_path / "stray.zip", "w") as archive:  # a zip, but no model's
        archive.writestr("notes.txt", "hello")
    assert "stray.zip" in refused(capsys, ["evaluate", "stray.zip", "--env", "CartPole-v1"])


def test_evaluate_refuses_an_env_it_cannot_read_from_the_file_name_or_find(cartpole_model, capsys, tmp_path):
    path, _ = cartpole_model
    shutil.copy(path, tmp_path / "model.zip")
    line = refused(capsys, ["evaluate", "model.zip"])
    assert "Cannot tell the env from the file name model.zip" in line and "--env" in line
    assert "NoSuchEnv" in refused(capsys, ["evaluate", str(path), "--env", "NoSuchEnv-v0"])


def test_evaluate_names_both_spaces_when_model_and_env_do_not_match(cartpole_model, capsys, monkeypatch):
    import gymnasium as gym

    import sb3_hdc.experiment

    path, model = cartpole_model
    monkeypatch.setattr(sb3_hdc.experiment, "episode_scores", lambda *args, **kwargs: pytest.fail("an episode ran"))
    line = refused(capsys, ["evaluate", str(path), "--env", "LidarAvoid-v0", "--episodes", "1"])
    env = gym.make("LidarAvoid-v0")
    assert "do not match" in line and str(path) in line and "LidarAvoid-v0" in line
    spaces = (model.observation_space, model.action_space, env.observation_space, env.action_space)
    assert all(" ".join(str(space).split()) in line for space in spaces)


def test_imitate_refuses_an_env_without_an_expert_before_writing(capsys, tmp_path):
    line = refused(capsys, ["imitate", "CartPole-v1", "--episodes", "1", "--out", str(tmp_path / "out")])
    assert "No expert for CartPoleEnv" in line
    assert not (tmp_path / "out").exists()


def test_compare_refuses_unknown_variants_and_envs_before_training(capsys, tmp_path):
    common = ["--timesteps", "10", "--log-dir", str(tmp_path / "tb"), "--out", str(tmp_path / "out")]
    line = refused(capsys, ["compare", "CartPole-v1", "--variants", "HDCQ,PPO", *common])
    assert "Unknown variant 'PPO'" in line and "'DQN'" in line
    assert "twice" in refused(capsys, ["compare", "CartPole-v1", "--variants", "HDCQ,HDCQ", *common])
    assert "NoSuchEnv" in refused(capsys, ["compare", "NoSuchEnv-v0", *common])
    assert "Malformed environment ID" in refused(capsys, ["compare", "not an id", *common])
    assert not (tmp_path / "tb").exists() and not (tmp_path / "out").exists()


def test_export_refuses_a_missing_file_and_a_model_it_cannot_export(capsys, tmp_path):
    from stable_baselines3 import DQN

    from sb3_hdc.serialization import save_algorithm

    assert "No model file missing.zip" in refused(capsys, ["export", "missing.zip", "c.hdc"])
    # every encoder has a numpy twin to export (sb3_hdc.encoders' registry): a model without an HDC encoder has none
    dqn = DQN("MlpPolicy", "CartPole-v1", buffer_size=100, policy_kwargs=dict(net_arch=[8]), seed=0)
    path = save_algorithm(dqn, tmp_path / "dqn_CartPole-v1.zip")
    assert "no HDC encoder" in refused(capsys, ["export", str(path), "c.hdc"])
    assert not (tmp_path / "c.hdc").exists()


def test_drive_refusals_exit_2_with_one_line(controller_and_log, capsys, monkeypatch, tmp_path):
    controller, log, _ = controller_and_log
    assert "missing.hdc" in refused(capsys, ["drive", "missing.hdc", "--replay", str(log)])
    assert "No scan log" in refused(capsys, ["drive", str(controller), "--replay", "absent.npz"])
    assert "MODULE:FUNCTION" in refused(capsys, ["drive", str(controller), "--replay", str(log), "--command", "motors"])
    monkeypatch.setitem(sys.modules, "rplidar", None)
    assert 'pip install "sb3-hdc[robot]"' in refused(capsys, ["drive", str(controller), "--lidar", "/dev/ttyUSB0"])


def test_the_command_runs_no_research_script(capsys):
    """The benchmarks/ scripts are the lab's, run from a checkout (python -m benchmarks.NAME): no sb3-hdc bench."""
    assert "invalid choice: 'bench'" in refused_by_argparse(capsys, ["bench", "latency"])
    assert "unrecognized arguments: --extra" in refused_by_argparse(capsys, ["train", "hdcq", "CartPole-v1", "--extra"])


def test_bugs_keep_their_traceback(monkeypatch, controller_and_log, tmp_path):
    """Errors that are no user's: a ValueError raised inside a library, a gymnasium misuse, a TypeError,
    a RuntimeError of the user's own motor command."""
    import gymnasium as gym

    monkeypatch.setattr(cli, "_evaluate", lambda args: np.linspace(0, 1, -1))  # numpy's ValueError
    with pytest.raises(ValueError, match="must be non-negative"):
        main(["evaluate", "model.zip"])
    monkeypatch.setattr(cli, "_evaluate", lambda args: gym.make("CartPole-v1").step(0))  # step before reset
    with pytest.raises(gym.error.ResetNeeded):
        main(["evaluate", "model.zip"])
    monkeypatch.setattr(cli, "_train", lambda args: int(None))
    with pytest.raises(TypeError):
        main(["train", "hdcq", "CartPole-v1"])
    controller, log, _ = controller_and_log
    (tmp_path / "motors.py").write_text("def drive(action, name):\n    raise RuntimeError('motor driver crashed')\n")
    with pytest.raises(RuntimeError, match="motor driver crashed"):
        main(["drive", str(controller), "--replay", str(log), "--command", f"{tmp_path / 'motors.py'}:drive", "--quiet"])


def test_drive_refusal_keeps_the_cli_importable_with_numpy_alone(controller_and_log, capsys, monkeypatch):
    """The error handling of main needs no gymnasium: a drive refusal where gymnasium cannot be imported."""
    controller, _, _ = controller_and_log
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    monkeypatch.delitem(sys.modules, "gymnasium.error", raising=False)
    assert "No scan log" in refused(capsys, ["drive", str(controller), "--replay", "absent.npz"])
