"""The command line: rl-zoo3 wrapper (train, enjoy, optimize), and the sb3-hdc subcommands."""

import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.monitor import Monitor

from sb3_hdc import HDCQ
from sb3_hdc.cli import load_model, main
from sb3_hdc.experiment import compare, run_jobs

pytest.importorskip("rl_zoo3")


@pytest.fixture(autouse=True)
def _work_in_tmp_path(tmp_path, monkeypatch):
    """Run every command in the test's own folder, so that an output left at its default (runs/...,
    logs/...) lands there, never in the checkout."""
    monkeypatch.chdir(tmp_path)


def test_zoo_trains_from_our_config_and_enjoy_loads_it(tmp_path):
    from sb3_hdc.zoo import main as zoo

    # no -conf: the wrapper points rl-zoo at zoo_configs/hdcq.yml
    zoo(["train", "--algo", "hdcq", "--env", "CartPole-v1", "-n", "300", "-f", str(tmp_path), "--seed", "0"])
    saved = tmp_path / "hdcq" / "CartPole-v1_1" / "CartPole-v1.zip"
    model = HDCQ.load(saved)
    assert model.policy.encoder.dim == 2048 and model.lr_schedule(1.0) == 0.2
    zoo(["enjoy", "--algo", "hdcq", "--env", "CartPole-v1", "-f", str(tmp_path), "-n", "50", "--no-render", "--deterministic"])


def test_hdcq_sampler_gives_constructor_arguments():
    optuna = pytest.importorskip("optuna")
    from sb3_hdc.zoo import sample_hdcq_params

    trial = optuna.trial.FixedTrial(
        {
            "learning_rate": 0.3,
            "dim": 2048,
            "bandwidth": 1.5,
            "one_minus_gamma": 0.01,
            "batch_size_pow": 6,
            "train_freq": 4,
            "target_update_interval": 200,
            "exploration_fraction": 0.2,
            "exploration_final_eps": 0.05,
            "alpha": 0.5,
            "average_per_action": True,
            "huber_delta": 1.0,
            "n_steps": 3,
        }
    )
    kwargs = sample_hdcq_params(trial, 2, 1, {})
    assert kwargs["gamma"] == pytest.approx(0.99) and kwargs["batch_size"] == 64 and kwargs["gradient_steps"] == 4
    model = HDCQ("HDCPolicy", "CartPole-v1", **kwargs)
    assert model.policy.encoder.dim == 2048 and model.replay_buffer.alpha == 0.5 and model.average_per_action
    assert model.replay_buffer.n_steps == 3 and model.huber_delta == 1.0


def test_q_function_search_space_keeps_the_entrys_schedule():
    optuna = pytest.importorskip("optuna")
    from sb3_hdc.zoo import sample_hdcq_params

    trial = optuna.trial.FixedTrial(
        {
            "learning_rate": 2.0,
            "dim": 4096,
            "bandwidth": 0.5,
            "kappa": 5,
            "alpha": 0.3,
            "average_per_action": False,
            "huber_delta": None,
        }
    )
    kwargs = sample_hdcq_params(trial, 9, 1, {}, search_space="q-function", sample_kappa=True)
    assert kwargs["policy_kwargs"] == {"dim": 4096, "kappa": 5, "encoder_kwargs": {"bandwidth": 0.5}}
    # nothing of DQN's schedule: the config entry's stays
    assert not {"gamma", "batch_size", "train_freq", "gradient_steps", "target_update_interval", "n_steps"} & set(kwargs)
    assert kwargs["learning_rate"] == 2.0 and kwargs["replay_buffer_kwargs"] == {"alpha": 0.3}
    with pytest.raises(ValueError, match="search_space must be one of \\['all', 'q-function'\\]"):
        sample_hdcq_params(trial, 9, 1, {}, search_space="schedule")


def test_zoo_search_space_option_reaches_the_sampler_and_bad_ones_are_refused(tmp_path):
    pytest.importorskip("optuna")
    import optuna

    from sb3_hdc.zoo import main as zoo
    from sb3_hdc.zoo.command import _scans_env

    storage = str(tmp_path / "study.log")
    arguments = ["train", "--algo", "hdcq", "--env", "CartPole-v1", "-n", "200", "-f", str(tmp_path), "-optimize"]
    arguments += ["--n-trials", "1", "--n-evaluations", "1", "--eval-episodes", "1", "--n-startup-trials", "1"]
    arguments += ["--storage", storage, "--study-name", "hdcq-q", "--seed", "0", "--no-optim-plots"]
    zoo([*arguments, "--search-space", "q-function"])
    study = optuna.load_study(
        study_name="hdcq-q", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    )
    (trial,) = study.trials
    # CartPole's features are RFF-encoded, which takes no kappa
    assert "learning_rate" in trial.params and not {"kappa", "train_freq"} & set(trial.params)
    assert trial.user_attrs["search_space"] == "q-function"
    assert _scans_env("LidarNav2Fixed-v0") and not _scans_env("CartPole-v1")
    with pytest.raises(SystemExit, match="argument --search-space: invalid choice: 'everything'") as refusal:
        zoo([*arguments, "--search-space=everything"])
    assert refusal.value.code == 2


def test_zoo_optimize_shares_a_study_through_storage(tmp_path):
    pytest.importorskip("optuna")
    import optuna

    from sb3_hdc.zoo import main as zoo

    storage = str(tmp_path / "study.log")
    arguments = ["train", "--algo", "hdcq", "--env", "CartPole-v1", "-n", "200", "-f", str(tmp_path), "-optimize"]
    arguments += ["--n-trials", "1", "--n-evaluations", "1", "--eval-episodes", "1", "--n-startup-trials", "1"]
    arguments += ["--storage", storage, "--study-name", "hdcq-test", "--seed", "0", "--no-optim-plots"]
    zoo(arguments)
    study = optuna.load_study(
        study_name="hdcq-test", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    )
    assert len(study.trials) == 1 and "learning_rate" in study.trials[0].params


def test_enqueue_entry_makes_the_config_entry_the_first_trial_once(tmp_path):
    pytest.importorskip("optuna")
    import optuna

    from sb3_hdc.zoo import entry_params
    from sb3_hdc.zoo import main as zoo

    (tmp_path / "hdcq.yml").write_text(
        "CartPole-v1:\n  n_timesteps: 200\n  policy: HDCPolicy\n  learning_rate: 0.3\n  huber_delta: 1.0\n"
        '  policy_kwargs: "dict(dim=2048, encoder_kwargs=dict(bandwidth=2.0))"\n'
    )
    storage = str(tmp_path / "sweeps" / "study.log")  # its folder does not exist yet
    arguments = ["train", "--algo", "hdcq", "--env", "CartPole-v1", "-n", "200", "-f", str(tmp_path), "-optimize"]
    arguments += ["--n-trials", "1", "--n-evaluations", "1", "--eval-episodes", "1", "--n-startup-trials", "1"]
    arguments += ["--storage", storage, "--study-name", "from-entry", "--no-optim-plots", "-conf", str(tmp_path / "hdcq.yml")]
    arguments += ["--search-space", "q-function", "--enqueue-entry"]
    for seed in ("0", "1"):  # two workers, one after the other, both asked to enqueue the entry
        zoo([*arguments, "--seed", seed])
    study = optuna.load_study(
        study_name="from-entry", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    )
    first, second = study.trials
    assert {k: first.params[k] for k in ("learning_rate", "huber_delta", "dim", "bandwidth")} == {
        "learning_rate": 0.3,
        "huber_delta": 1.0,
        "dim": 2048,
        "bandwidth": 2.0,
    }
    assert first.user_attrs["enqueued"] == "the zoo_configs entry" and "enqueued" not in second.user_attrs
    assert set(first.params) == {"learning_rate", "huber_delta", "dim", "bandwidth", "alpha", "average_per_action"}
    # values the sampler could not draw are refused by name, before any trial runs
    with pytest.raises(ValueError, match="dim 3000 is not a value the sampler draws: it draws one of \\[2048, 4096, 10000\\]"):
        entry_params({"policy_kwargs": "dict(dim=3000)"}, "q-function")
    # MountainCar's finer kernels are inside the bandwidth range, beyond it is refused
    assert entry_params({"policy_kwargs": "dict(encoder_kwargs=dict(bandwidth=8.0))"}, "q-function") == {"bandwidth": 8.0}
    with pytest.raises(ValueError, match="bandwidth 40.0 .* a number in \\[0.05, 20.0\\]"):
        entry_params({"policy_kwargs": "dict(encoder_kwargs=dict(bandwidth=40.0))"}, "q-function")
    with pytest.raises(ValueError, match="learning_rate 5.0 .* a number in \\[0.01, 1.0\\]"):
        entry_params({"learning_rate": 5.0}, "all")
    with pytest.raises(ValueError, match="gradient_steps 1 differs from its train_freq 4"):
        entry_params({"train_freq": 4}, "all")
    with pytest.raises(ValueError, match="batch_size 48 is no power of 2"):
        entry_params({"batch_size": 48}, "all")
    # the schedule is the entry's in the q-function space: nothing of it is enqueued, nor checked
    assert entry_params({"gamma": 0.99, "batch_size": 48, "train_freq": 8}, "q-function") == {}
    assert entry_params({"batch_size": 64, "train_freq": 8, "gradient_steps": 8}, "all") == {
        "batch_size_pow": 6,
        "train_freq": 8,
    }
    with pytest.raises(SystemExit, match="--enqueue-entry needs train -optimize with --storage and --study-name"):
        zoo(["train", "--algo", "hdcq", "--env", "CartPole-v1", "--enqueue-entry"])


def test_compare_writes_both_tensorboard_runs_a_png_and_a_table(tmp_path, capsys):
    main(
        ["compare", "CartPole-v1", "--timesteps", "300", "--eval-freq", "150", "--eval-episodes", "1"]
        + ["--log-dir", str(tmp_path / "tb"), "--out", str(tmp_path / "out"), "--no-progress-bar"]
    )
    runs = sorted(p.name for p in (tmp_path / "tb" / "CartPole-v1").iterdir())
    assert runs == ["DQN_1", "HDCQ_1"]
    for run in runs:
        assert list((tmp_path / "tb" / "CartPole-v1" / run).glob("events.out.tfevents.*"))
    assert (tmp_path / "out" / "compare_CartPole-v1.png").stat().st_size > 0
    table = (tmp_path / "out" / "compare_CartPole-v1.md").read_text()
    assert "| HDCQ |" in table and "| DQN |" in table
    assert "| random |" in table and "[95% CI]" in table  # CartPole has no do-nothing action: random is the reference
    assert "compare_CartPole-v1.png" in capsys.readouterr().out


def test_compare_in_parallel_gives_the_runs_of_one_after_another(tmp_path):
    # each run on one thread either way: a seed's run must not depend on how many train at a time
    common = dict(timesteps=1500, seeds=(0, 1), variants=("HDCQ",), eval_freq=750, eval_episodes=1, progress_bar=False)
    alone = compare("CartPole-v1", **common, log_dir=tmp_path / "a", out_dir=tmp_path / "a", n_jobs=1)
    together = compare("CartPole-v1", **common, log_dir=tmp_path / "b", out_dir=tmp_path / "b", n_jobs=2)
    assert [r["seed"] for r in together["HDCQ"]] == [0, 1]
    assert [r["scores"] for r in together["HDCQ"]] == [r["scores"] for r in alone["HDCQ"]]
    assert [r["updates_total"] for r in together["HDCQ"]] == [r["updates_total"] for r in alone["HDCQ"]] != [0, 0]
    assert sorted(p.name for p in (tmp_path / "b" / "CartPole-v1").iterdir()) == ["HDCQ_seed0_1", "HDCQ_seed1_1"]
    with pytest.raises(ValueError, match="n_jobs"):
        compare("CartPole-v1", **common, log_dir=tmp_path / "c", out_dir=tmp_path / "c", n_jobs=0)


def sleep_then_echo(job: dict) -> dict:
    """A job for run_jobs' workers: sleeps ``job["seconds"]`` on one thread, as run_job trains (module level, so a
    spawned worker can import it)."""
    th.set_num_threads(1)
    time.sleep(job["seconds"])
    return {"seconds": job["seconds"], "pid": os.getpid()}


def test_run_jobs_hands_each_run_over_as_it_finishes_and_returns_them_in_order():
    # the report keeps each run the moment it is done: one finished behind a slower earlier job must not wait for it
    jobs = [{"seconds": 5.0}, {"seconds": 0.1}, {"seconds": 0.1}]
    finished: list[int] = []
    runs = run_jobs(jobs, 2, progress_bar=False, work=sleep_then_echo, on_finished=lambda i, run: finished.append(i))
    assert [run["seconds"] for run in runs] == [5.0, 0.1, 0.1] and finished[-1] == 0 and sorted(finished) == [0, 1, 2]
    assert os.getpid() not in {run["pid"] for run in runs}
    threads = th.get_num_threads()
    mine = 3 if threads != 3 else 2
    th.set_num_threads(mine)
    try:
        alone = run_jobs([{"seconds": 0.0}], 1, progress_bar=False, work=sleep_then_echo)
        assert alone[0]["pid"] == os.getpid() and th.get_num_threads() == mine  # this process's threads given back
    finally:
        th.set_num_threads(threads)


WORKER_OF_A_KILLED_PARENT = """
import os, time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from sb3_hdc.experiment import end_with_parent

pool = ProcessPoolExecutor(1, mp_context=get_context("spawn"), initializer=end_with_parent, initargs=(os.getpid(),))
print(pool.submit(os.getpid).result(), flush=True)
pool.submit(time.sleep, 120)
time.sleep(120)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_the_workers_of_a_killed_parent_end_with_it():
    parent = subprocess.Popen([sys.executable, "-c", WORKER_OF_A_KILLED_PARENT], stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    parent.kill()
    parent.wait()

    def running(pid: int) -> bool:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError):
            return False
        return state != "Z"  # a zombie has ended (nobody may reap it in a container)

    deadline = time.monotonic() + 20
    while running(worker) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not running(worker)


def test_train_then_evaluate_with_a_gif(tmp_path, capsys):
    path = tmp_path / "hdcq_GridNav-v0"
    tensorboard = tmp_path / "tb"
    main(
        ["train", "hdcq", "GridNav-v0", "--timesteps", "300", "--save-path", str(path), "--no-progress-bar"]
        + ["--tensorboard-log", str(tensorboard)]
    )
    assert isinstance(load_model(str(path)), HDCQ)
    assert [run.name for run in tensorboard.iterdir()] == ["HDCQ_1"]
    gif = tmp_path / "grid.gif"
    main(["evaluate", str(path) + ".zip", "--episodes", "2", "--seed", "3", "--gif", str(gif)])  # env from the file name
    out = capsys.readouterr().out
    assert "GridNav-v0: mean return" in out and gif.stat().st_size > 0
    # the GIF is the first episode played (seed 3): its reset frame and one frame per step
    from sb3_hdc.evaluation import run_episodes

    first = run_episodes(load_model(str(path)), gym.make("GridNav-v0"), 1, seed=3)["lengths"][0]
    assert f"GIF of {first + 1} frames" in out


def test_imitate_records_trains_and_saves_both_learners(tmp_path, capsys):
    options = ["--episodes", "2", "--epochs", "2", "--eval-episodes", "1", "--encoder", "nearest", "--history", "3"]
    main(["imitate", "LidarAvoid-v0", *options, "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "| HDC-IL |" in out and "| BC (3x512) |" in out
    il, bc = load_model(str(tmp_path / "hdc_il_LidarAvoid-v0.zip")), load_model(str(tmp_path / "bc_LidarAvoid-v0.zip"))
    assert type(il.policy.encoder).__name__ == "NearestReturnEncoder" and il.policy.encoder.history == 3
    obs = np.load(tmp_path / "demos_LidarAvoid-v0.npz")["observations"][:5]
    assert il.predict(obs)[0].shape == (5,) and bc.predict(obs)[0].shape == (5,)


def test_bad_input_is_refused_clearly(tmp_path):
    with pytest.raises(SystemExit):
        main(["compare", "CartPole-v1", "--seeds", "a,b"])
    with pytest.raises(FileNotFoundError, match="No model file"):
        load_model(str(tmp_path / "missing.zip"))
    with pytest.raises(SystemExit, match="Unknown variant"):  # exit status 2, the message on stderr
        main(["compare", "CartPole-v1", "--variants", "PPO", "--timesteps", "10", "--out", str(tmp_path)])


def test_zoo_defaults_respect_what_the_user_gave():
    from sb3_hdc.zoo.command import _with_defaults

    ours = _with_defaults("train", ["--algo", "hdcq", "--env", "CartPole-v1"])
    assert (
        ours[-4] == "-conf" and ours[-3].endswith("zoo_configs/hdcq.yml") and ours[-2:] == ["--gym-packages", "sb3_hdc.envs"]
    )
    # DQN on an env our dqn.yml does not list: rl-zoo's own configs
    assert "-conf" not in _with_defaults("train", ["--algo=dqn", "--env=LunarLander-v3"])
    assert "-conf" in _with_defaults("train", ["--algo=dqn", "--env=LidarNav2-v0"])
    given = _with_defaults("train", ["--algo", "hdcq", "--conf-file=mine.yml", "--gym-packages=mypkg"])
    assert given == ["--algo", "hdcq", "--conf-file=mine.yml", "--gym-packages=mypkg"]


def test_encoder_arguments_an_encoder_does_not_take_are_refused():
    from gymnasium import spaces

    from sb3_hdc import make_encoder

    with pytest.raises(ValueError, match="DiscreteEncoder does not take \\['bandwidth'\\]"):
        make_encoder(spaces.Discrete(5), dim=64, bandwidth=2.0)


def test_navigation_configs_train_through_progress_shaping():
    from sb3_hdc.configs import load_env_wrappers, make_model
    from sb3_hdc.envs.shaping import ProgressShaping

    assert load_env_wrappers("hdcq", "LidarAvoid-v0") == []
    for variant in ("HDCQ", "DQN"):
        model = make_model(variant, "LidarNav1-v0", seed=0, learning_starts=10, buffer_size=100)
        env = model.get_env().envs[0]
        assert isinstance(env, ProgressShaping) and env.gamma == model.gamma
        inner = env.env
        while not isinstance(inner, Monitor):  # DQN's: ScaleRanges between them
            assert isinstance(inner, gym.ObservationWrapper)
            inner = inner.env  # Monitor inside: logged returns are the task's
    with pytest.raises(ValueError, match="learner's discount"):
        make_model("HDCQ", "LidarNav1-v0", gamma=0.9)  # the config's shaping discounts with 0.99


@pytest.mark.parametrize("variant", ["HDCQ", "DQN"])
def test_training_without_reward_wrappers_keeps_the_observation_wrappers(variant):
    from sb3_hdc.configs import make_eval_env
    from sb3_hdc.envs.shaping import ProgressShaping
    from sb3_hdc.experiment import train_and_evaluate

    overrides = dict(learning_starts=10, buffer_size=100)
    shaped = train_and_evaluate(variant, "LidarNav1-v0", 40, eval_freq=40, eval_episodes=1, **overrides)
    sparse = train_and_evaluate(variant, "LidarNav1-v0", 40, eval_freq=40, eval_episodes=1, reward_wrappers=False, **overrides)
    assert isinstance(shaped["model"].get_env().envs[0], ProgressShaping) and shaped["reward_wrappers"]
    env, scored = sparse["model"].get_env().envs[0], make_eval_env(variant.lower(), "LidarNav1-v0")
    assert not sparse["reward_wrappers"] and [type(e) for e in _chain(env)] == [type(e) for e in _chain(scored)]
    assert not any(isinstance(e, ProgressShaping) for e in _chain(env))


def _chain(env):
    """An env and the envs it wraps, outermost first."""
    chain = [env]
    while hasattr(chain[-1], "env"):
        chain.append(chain[-1].env)
    return chain


def test_unimportable_env_wrapper_is_refused_by_name(tmp_path, monkeypatch):
    from sb3_hdc.configs import load_env_wrappers, make_model
    from sb3_hdc.envs.shaping import ProgressShaping

    (tmp_path / "hdcq.yml").write_text("LidarNav1-v0:\n  env_wrapper: sb3_hdc.envs.shaping.NoSuchWrapper\n")
    monkeypatch.setenv("SB3_HDC_CONFIGS", str(tmp_path))
    with pytest.raises(ValueError, match="NoSuchWrapper"):
        load_env_wrappers("hdcq", "LidarNav1-v0")
    # a wrapper without a gamma of its own discounts as the algorithm does
    (tmp_path / "hdcq.yml").write_text("LidarNav1-v0:\n  gamma: 0.95\n  env_wrapper: sb3_hdc.envs.shaping.ProgressShaping\n")
    env = make_model("HDCQ", "LidarNav1-v0", learning_starts=10, buffer_size=100, policy_kwargs=dict(dim=256)).get_env()
    assert isinstance(env.envs[0], ProgressShaping) and env.envs[0].gamma == 0.95


def test_rl_zoo_linear_schedule_strings_are_read_as_rl_zoo_reads_them(tmp_path, monkeypatch):
    from sb3_hdc.configs import load_hyperparameters, make_model

    (tmp_path / "hdcq.yml").write_text("CartPole-v1:\n  learning_rate: lin_0.3\n")
    monkeypatch.setenv("SB3_HDC_CONFIGS", str(tmp_path))
    schedule = load_hyperparameters("hdcq", "CartPole-v1")[2]["learning_rate"]
    assert [schedule(p) for p in (1.0, 0.5, 0.0)] == pytest.approx([0.3, 0.15, 0.0])
    model = make_model("HDCQ", "CartPole-v1", seed=0, buffer_size=100, learning_rate="lin_0.1")
    assert model.lr_schedule(0.25) == pytest.approx(0.025)
    model.save(tmp_path / "model.zip")  # the schedule pickles with the model
    assert type(model).load(tmp_path / "model.zip").lr_schedule(0.25) == pytest.approx(0.025)
    with pytest.raises(ValueError, match="'lin_<initial value>'"):
        make_model("HDCQ", "CartPole-v1", learning_rate="exp_0.1")
    (tmp_path / "hdcq.yml").write_text("CartPole-v1:\n  learning_rate: lin_fast\n")
    with pytest.raises(ValueError, match="hdcq.yml's CartPole-v1 entry: learning_rate 'lin_fast'"):
        load_hyperparameters("hdcq", "CartPole-v1")


def test_zoo_trains_navigation_through_the_configs_env_wrapper(tmp_path):
    from sb3_hdc.zoo import main as zoo

    zoo(["train", "--algo", "hdcq", "--env", "LidarNav1-v0", "-n", "60", "-f", str(tmp_path), "--seed", "0"])
    run = tmp_path / "hdcq" / "LidarNav1-v0_1"
    assert (run / "LidarNav1-v0.zip").exists()
    assert "sb3_hdc.envs.shaping.ProgressShaping" in (run / "LidarNav1-v0" / "config.yml").read_text()


def test_uniform_variant_drops_the_entrys_priority_settings_only():
    from sb3_hdc.buffers import HDCReplayBuffer
    from sb3_hdc.configs import load_hyperparameters, make_model

    assert load_hyperparameters("hdcq", "LidarNav2Fixed-v0")[2]["replay_buffer_kwargs"]["alpha"] > 0.9  # the swept entry's
    uniform = make_model("HDCQ-uniform", "LidarNav2Fixed-v0", seed=0, buffer_size=100, learning_starts=10)
    assert type(uniform.replay_buffer) is HDCReplayBuffer
    assert make_model("HDCQ", "LidarNav2Fixed-v0", seed=0, buffer_size=100).replay_buffer.alpha > 0.9
    with pytest.raises(TypeError, match="alpha"):  # given by the caller, it is not dropped
        make_model("HDCQ-uniform", "LidarNav2Fixed-v0", buffer_size=100, replay_buffer_kwargs={"alpha": 0.5})


def test_dense_variant_merges_its_encoder_option_into_the_config():
    from sb3_hdc.configs import load_hyperparameters, make_model

    _, _, config = load_hyperparameters("hdcq", "LidarTrack-v0")
    model = make_model("HDCQ-dense", "LidarTrack-v0", seed=0, buffer_size=100)
    encoder = model.policy.encoder
    assert encoder.pivot_structure == "dense"
    configured = config.get("policy_kwargs", {}).get("encoder_kwargs", {})
    assert all(getattr(encoder, key) == value for key, value in configured.items())  # the config's own settings stay
    assert make_model("HDCQ", "LidarTrack-v0", seed=0, buffer_size=100).policy.encoder.pivot_structure == "permuted"
