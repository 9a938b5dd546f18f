import base64
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3 import DQN

from sb3_hdc import HDCQ, HDCImitation, HDCReplayBuffer
from sb3_hdc.serialization import UnsafeFileError, load_algorithm, load_buffer, save_algorithm
from tests.lidar_stub import StubLidarEnv

SMALL = dict(dim=256)


class WritesMarker:
    """Unpickling this runs code: it writes a marker file (what a hostile file would do, harmlessly)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "code ran"))


def hostile_entry(marker: Path) -> dict:
    return {":serialized:": base64.b64encode(pickle.dumps(WritesMarker(marker))).decode()}


def with_data_entry(path: Path, out: Path, key: str, value: object) -> Path:
    """A copy of a model zip with one more (or a replaced) entry in its JSON data."""
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(out, "w") as target:
        for name in source.namelist():
            content = source.read(name)
            if name == "data":
                data = json.loads(content)
                data[key] = value
                content = json.dumps(data).encode()
            target.writestr(name, content)
    return out


def small_hdcq(**kwargs) -> HDCQ:
    return HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=SMALL, learning_starts=10, seed=0, **kwargs)


def test_a_crafted_model_file_is_refused_and_runs_no_code(tmp_path):
    model = small_hdcq()
    model.learn(30)
    model.save(tmp_path / "model.zip")
    marker = tmp_path / "marker"
    crafted = with_data_entry(tmp_path / "model.zip", tmp_path / "crafted.zip", "evil", hostile_entry(marker))
    with pytest.raises(UnsafeFileError, match="pickled objects \\(evil\\).*trusted=True"):
        HDCQ.load(crafted)
    from sb3_hdc.cli import load_model

    with pytest.raises(UnsafeFileError):
        load_model(str(crafted))
    assert not marker.exists()
    HDCQ.load(crafted, trusted=True)  # the explicit opt-in unpickles, and so runs the file's code
    assert marker.read_text() == "code ran"


def test_a_crafted_policy_class_or_replay_buffer_runs_no_code(tmp_path):
    model = small_hdcq()
    model.learn(30)
    model.save(tmp_path / "model.zip")
    marker = tmp_path / "marker"
    crafted = with_data_entry(tmp_path / "model.zip", tmp_path / "crafted.zip", "policy_class", hostile_entry(marker))
    from sb3_hdc.cli import load_model

    with pytest.raises(UnsafeFileError, match="pickle"):
        load_model(str(crafted))
    named = with_data_entry(tmp_path / "model.zip", tmp_path / "named.zip", "policy_class", {"__class__": "os.system"})
    with pytest.raises(UnsafeFileError, match="'os.system', which sb3-hdc does not rebuild"):
        HDCQ.load(named)
    (tmp_path / "buffer.pkl").write_bytes(pickle.dumps(WritesMarker(marker)))
    buffer_before = model.replay_buffer
    with pytest.raises(UnsafeFileError, match="not an sb3-hdc replay buffer file"):
        model.load_replay_buffer(tmp_path / "buffer.pkl")
    assert not marker.exists() and model.replay_buffer is buffer_before


def test_own_saves_load_without_the_opt_in_and_exactly(tmp_path):
    obs = np.stack([StubLidarEnv().reset(seed=s)[0] for s in range(5)])
    for buffer_class in (None, HDCReplayBuffer):
        model = small_hdcq(replay_buffer_class=buffer_class)
        model.learn(60)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # nothing of ours is pickled (that warns)
            model.save(tmp_path / "m.zip")
            model.save_replay_buffer(tmp_path / "m_buffer")
        with zipfile.ZipFile(tmp_path / "m.zip") as archive:
            assert ":serialized:" not in archive.read("data").decode()
        loaded = HDCQ.load(tmp_path / "m.zip", env=StubLidarEnv())
        for name, tensor in model.policy.state_dict().items():
            assert th.equal(tensor, loaded.policy.state_dict()[name]), name
        assert loaded.replay_buffer_class is type(model.replay_buffer) and loaded.train_freq == model.train_freq
        assert np.array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
        loaded.load_replay_buffer(tmp_path / "m_buffer.pkl")
        a, b = model.replay_buffer, loaded.replay_buffer
        assert b.size() == a.size() and np.array_equal(a.frames, b.frames) and np.array_equal(a.actions, b.actions)
        inds = np.arange(a.size())
        envs = np.zeros(a.size(), dtype=np.int64)
        assert all(th.equal(x, y) for x, y in zip(a.encodings(inds, envs), b.encodings(inds, envs)))
        loaded.learn(20, reset_num_timesteps=False)
    dqn = DQN("MlpPolicy", "CartPole-v1", seed=0, learning_starts=10)
    dqn.learn(50)
    save_algorithm(dqn, tmp_path / "dqn.zip")
    again = load_algorithm(DQN, tmp_path / "dqn.zip")
    assert all(th.equal(x, y) for x, y in zip(dqn.policy.state_dict().values(), again.policy.state_dict().values()))
    dqn.save(tmp_path / "plain_sb3.zip")  # SB3's own save pickles its spaces: it needs the opt-in
    with pytest.raises(UnsafeFileError):
        load_algorithm(DQN, tmp_path / "plain_sb3.zip")
    assert load_algorithm(DQN, tmp_path / "plain_sb3.zip", trusted=True).num_timesteps == dqn.num_timesteps


def test_a_custom_callable_is_pickled_with_a_warning_and_needs_the_opt_in(tmp_path):
    model = small_hdcq(learning_rate=lambda progress: 0.1 * progress)
    with pytest.warns(UserWarning, match="trusted=True"):
        model.save(tmp_path / "lambda.zip")
    with pytest.raises(UnsafeFileError, match="learning_rate"):
        HDCQ.load(tmp_path / "lambda.zip")
    assert HDCQ.load(tmp_path / "lambda.zip", trusted=True).lr_schedule(0.5) == pytest.approx(0.05)


def test_a_crash_during_save_leaves_the_previous_file_whole(tmp_path, monkeypatch):
    model = small_hdcq()
    model.save(tmp_path / "m.zip")
    before = (tmp_path / "m.zip").read_bytes()
    model.learn(30)

    def crash(*args, **kwargs):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(th, "save", crash)
    with pytest.raises(OSError, match="simulated"):
        model.save(tmp_path / "m.zip")
    monkeypatch.undo()
    assert (tmp_path / "m.zip").read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["m.zip"]
    assert HDCQ.load(tmp_path / "m.zip").num_timesteps == 0


@pytest.mark.parametrize("other", ["seed", "dim", "history", "env"])
def test_a_refused_replay_buffer_leaves_the_model_as_it_was(tmp_path, other):
    model = small_hdcq()
    model.learn(40)
    kwargs = {
        "seed": dict(seed=1),
        "dim": dict(policy_kwargs=dict(dim=512)),
        "history": dict(policy_kwargs=dict(dim=256, history=2)),
        "env": dict(env=StubLidarEnv(n_beams=48)),
    }[other]
    settings = dict(env=StubLidarEnv(), policy_kwargs=SMALL, learning_starts=10, seed=0)
    settings.update(kwargs)
    foreign = HDCQ("HDCPolicy", **settings)
    foreign.learn(40)
    foreign.save_replay_buffer(tmp_path / "foreign")
    buffer, size = model.replay_buffer, model.replay_buffer.size()
    with pytest.raises(ValueError, match="different encoder|another env"):
        model.load_replay_buffer(tmp_path / "foreign.pkl")
    assert model.replay_buffer is buffer and buffer.size() == size and buffer.encoder is model.policy.encoder
    model.learn(20, reset_num_timesteps=False)  # it still trains, on its own buffer
    assert model.replay_buffer.size() == size + 20


def test_broken_model_files_get_clear_errors(tmp_path):
    model = small_hdcq()
    model.learn(30)
    path = tmp_path / "m.zip"
    model.save(path)
    dqn = DQN("MlpPolicy", "CartPole-v1", seed=0)
    save_algorithm(dqn, tmp_path / "dqn.zip")
    with pytest.raises(ValueError, match="is a DQN model, not a HDCQ one"):
        HDCQ.load(tmp_path / "dqn.zip")
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(tmp_path / "no_policy.zip", "w") as target:
        for name in source.namelist():
            if name != "policy.pth":
                target.writestr(name, source.read(name))
    with pytest.raises(ValueError, match="no policy parameters"):
        HDCQ.load(tmp_path / "no_policy.zip")
    (tmp_path / "cut.zip").write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match="not a readable model file"):
        HDCQ.load(tmp_path / "cut.zip")
    model.policy.action_hypervectors[0, 0] = float("nan")
    model.save(tmp_path / "nan.zip")
    with pytest.raises(ValueError, match="action_hypervectors holds NaN or inf"):
        HDCQ.load(tmp_path / "nan.zip")
    with pytest.raises(FileNotFoundError, match="No model file"):
        HDCQ.load(tmp_path / "absent.zip")


RESUMABLE = """
import sys
from stable_baselines3.common.callbacks import CheckpointCallback
from sb3_hdc import HDCQ
from tests.lidar_stub import StubLidarEnv

model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256), learning_starts=10, seed=0)
checkpoints = CheckpointCallback(save_freq=100, save_path=sys.argv[1], save_replay_buffer=True)
model.learn(1_000_000, callback=checkpoints)
"""


def test_training_killed_and_resumed_from_checkpoints_keeps_its_transitions(tmp_path):
    """
    SIGKILL during learn, then resume from CheckpointCallback's last complete pair (model and
    replay buffer): the model and every transition stored by then are those of the checkpoint, and
    learning goes on from there. Not bit-identical to an uninterrupted run: the steps after the
    checkpoint, the transition of the checkpoint's own step (SB3 calls callbacks before storing it),
    the env's episode in progress and the random generators' states are not in the files.
    """
    process = subprocess.Popen(
        [sys.executable, "-c", RESUMABLE, str(tmp_path)], cwd=Path(__file__).resolve().parent.parent, env=dict(os.environ)
    )
    try:
        deadline = time.time() + 90
        while time.time() < deadline and len(list(tmp_path.glob("rl_model_replay_buffer_*_steps.pkl"))) < 3:
            time.sleep(0.2)
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == -signal.SIGKILL
    steps = sorted(int(p.name.split("_")[-2]) for p in tmp_path.glob("rl_model_replay_buffer_*_steps.pkl"))
    assert len(steps) >= 3
    # atomic writes: a save the kill interrupted leaves at most its hidden temporary file, never a half-written
    # checkpoint under its real name
    assert all(p.name.startswith(".") for p in tmp_path.glob("*.tmp"))
    for buffer_file in tmp_path.glob("rl_model_replay_buffer_*_steps.pkl"):
        load_buffer(buffer_file)
    step = max(s for s in steps if (tmp_path / f"rl_model_{s}_steps.zip").exists())
    model = HDCQ.load(tmp_path / f"rl_model_{step}_steps.zip", env=StubLidarEnv())
    model.load_replay_buffer(tmp_path / f"rl_model_replay_buffer_{step}_steps.pkl")
    # SB3 runs the callbacks of step N before it stores step N's transition: the checkpoint holds N - 1
    assert model.num_timesteps == step and model.replay_buffer.size() == step - 1
    before = model.policy.action_hypervectors.clone()
    model.learn(100, reset_num_timesteps=False)
    assert model.num_timesteps == step + 100 and model.replay_buffer.size() == step - 1 + 100
    assert not th.equal(before, model.policy.action_hypervectors)


def test_imitation_models_and_bc_policies_save_safely_and_refuse_crafted_files(tmp_path):
    from sb3_hdc.envs import demonstrations
    from sb3_hdc.imitation import BehaviorCloning
    from sb3_hdc.imitation.baselines import BCPolicy

    data = demonstrations.record("GridNav-v0", 2, seed=0)
    model = HDCImitation("GridNav-v0", seed=0, policy_kwargs=dict(dim=256)).learn(data, epochs=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.save(tmp_path / "il.zip")
    loaded = HDCImitation.load(tmp_path / "il.zip")
    assert th.equal(model.policy.action_hypervectors, loaded.policy.action_hypervectors)
    assert loaded.epoch_log == model.epoch_log
    marker = tmp_path / "marker"
    crafted = with_data_entry(tmp_path / "il.zip", tmp_path / "crafted.zip", "observation_space", hostile_entry(marker))
    with pytest.raises(UnsafeFileError):
        HDCImitation.load(crafted)
    bc = BehaviorCloning("GridNav-v0", seed=0, net_arch=(16,), max_epochs=1).learn(data)
    bc.policy.save(tmp_path / "bc.zip")
    again = BCPolicy.load(tmp_path / "bc.zip")
    assert all(th.equal(x, y) for x, y in zip(bc.policy.state_dict().values(), again.state_dict().values()))
    from stable_baselines3.common.policies import BasePolicy

    BasePolicy.save(bc.policy, str(tmp_path / "sb3_policy.zip"))  # SB3's format: torch.save of pickled spaces
    with pytest.raises(UnsafeFileError, match="BasePolicy.save"):
        BCPolicy.load(tmp_path / "sb3_policy.zip")
    from sb3_hdc.cli import load_model

    assert isinstance(load_model(str(tmp_path / "bc.zip")), BCPolicy)
    assert isinstance(load_model(str(tmp_path / "il.zip")), HDCImitation)
    assert not marker.exists()


def test_sb3_hdc_evaluate_refuses_a_crafted_file_in_one_line(tmp_path, capsys):
    from sb3_hdc.cli import main

    model = small_hdcq()
    model.save(tmp_path / "hdcq_x.zip")
    marker = tmp_path / "marker"
    crafted = with_data_entry(tmp_path / "hdcq_x.zip", tmp_path / "hdcq_LidarAvoid-v0.zip", "evil", hostile_entry(marker))
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", str(crafted), "--episodes", "1"])
    assert exit_info.value.code == 2 and "pickled objects (evil)" in capsys.readouterr().err
    assert not marker.exists()
