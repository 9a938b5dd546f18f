"""
Hyperparameter sweeps on several machines: rl-zoo3 workers sharing one optuna study on a PostgreSQL
server (started here, in a temporary folder), and the study's best trial written back as a
``zoo_configs`` entry that rl-zoo3 and :func:`sb3_hdc.configs.load_hyperparameters` read.
"""

import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

pytest.importorskip("rl_zoo3")
optuna = pytest.importorskip("optuna")

REPOSITORY = Path(__file__).resolve().parent.parent
ZOO_CONFIG = REPOSITORY / "zoo_configs" / "hdcq.yml"
SERVER_USERS = ("postgres", "nobody")  # who runs the server when the tests run as root (initdb refuses root)


def _free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (now)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _as_server_user() -> dict[str, Any]:
    """
    ``subprocess`` arguments that run PostgreSQL's tools as an unprivileged user: none when the tests
    are not root, else one of ``SERVER_USERS`` (skips if none exists).
    """
    if os.geteuid() != 0:
        return {}
    for name in SERVER_USERS:
        try:
            user = pwd.getpwnam(name)
        except KeyError:
            continue
        return {"user": user.pw_uid, "group": user.pw_gid, "extra_groups": []}
    pytest.skip(f"the tests run as root, which initdb refuses, and none of the users {SERVER_USERS} exists to run PostgreSQL")


@pytest.fixture
def postgres_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """
    A PostgreSQL server of its own (trust authentication, on 127.0.0.1 only, no unix socket) with an
    empty database ``optuna``; stopped (``pg_ctl stop -m immediate``) and removed afterwards.

    :return: the database's SQLAlchemy URL, as ``--storage`` takes it
    """
    initdb, pg_ctl = shutil.which("initdb"), shutil.which("pg_ctl")
    if initdb is None or pg_ctl is None:
        pytest.skip("PostgreSQL's initdb and pg_ctl are not installed (not on PATH)")
    try:
        import psycopg2
    except ImportError:
        pytest.skip("psycopg2 is not installed (pip install psycopg2-binary): optuna cannot reach PostgreSQL without it")
    as_user = _as_server_user()
    if as_user:
        # pytest's folders are root's alone (0700): the server gets a temporary folder it owns
        folder = Path(tempfile.mkdtemp(prefix="sb3-hdc-postgres-"))
        os.chown(folder, as_user["user"], as_user["group"])
    else:
        folder = tmp_path_factory.mktemp("postgres")
    data, log = folder / "data", folder / "server.log"
    tools = {"cwd": folder, "capture_output": True, "text": True, "timeout": 60, **as_user}
    try:
        made = subprocess.run(
            [initdb, "-D", str(data), "-U", "sb3hdc", "--auth=trust", "-E", "UTF8", "--no-sync", "--no-instructions"], **tools
        )
        assert made.returncode == 0, f"initdb failed:\n{made.stdout}{made.stderr}"
        try:
            for _ in range(3):  # another process may take the free port before the server does
                port = _free_port()
                options = f"-c listen_addresses=127.0.0.1 -p {port} -c unix_socket_directories='' -c fsync=off"
                started = subprocess.run(
                    [pg_ctl, "-D", str(data), "-l", str(log), "-w", "-t", "30", "-o", options, "start"], **tools
                )
                if started.returncode == 0:
                    break
            else:
                server_log = log.read_text() if log.exists() else ""
                pytest.fail(f"pg_ctl could not start PostgreSQL:\n{started.stdout}{started.stderr}\n{server_log}")
            connection = psycopg2.connect(host="127.0.0.1", port=port, user="sb3hdc", dbname="postgres")
            connection.autocommit = True
            with connection.cursor() as cursor:
                cursor.execute("CREATE DATABASE optuna")
            connection.close()
            yield f"postgresql://sb3hdc@127.0.0.1:{port}/optuna"
        finally:  # whatever happened above: no server is left running
            subprocess.run([pg_ctl, "-D", str(data), "stop", "-m", "immediate"], **tools)
    finally:
        if as_user:
            shutil.rmtree(folder, ignore_errors=True)


def test_two_workers_share_a_postgres_study_and_its_best_trial_becomes_a_zoo_entry(postgres_url, tmp_path, monkeypatch):
    from sb3_hdc import HDCQ
    from sb3_hdc.configs import load_hyperparameters
    from sb3_hdc.zoo import convert_hdcq_params, storage_url
    from sb3_hdc.zoo import main as zoo

    monkeypatch.chdir(tmp_path)  # what a command leaves at its default place lands here, not in the checkout
    monkeypatch.setattr(sys, "argv", list(sys.argv))  # the in-process rl-zoo3 run below sets sys.argv
    study_name, trials_per_worker = "hdcq-cartpole", 2
    # as on many machines: the same command, its own seed and log folder, the storage URL shared
    command = [sys.executable, "-m", "sb3_hdc.zoo", "train", "--algo", "hdcq", "--env", "CartPole-v1", "-optimize"]
    command += ["--storage", postgres_url, "--study-name", study_name, "--n-trials", str(trials_per_worker)]
    command += ["-n", "300", "--n-evaluations", "1", "--eval-episodes", "1", "--n-startup-trials", "1", "--n-jobs", "1"]
    command += ["--sampler", "random", "--pruner", "none", "--no-optim-plots", "--num-threads", "1"]
    environment = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    start = time.monotonic()
    workers, outputs = [], []
    for seed in (1, 2):
        outputs.append((tmp_path / f"worker{seed}.out").open("w"))
        worker_command = [*command, "--seed", str(seed), "-f", str(tmp_path / f"worker{seed}")]
        workers.append(
            subprocess.Popen(worker_command, cwd=tmp_path, env=environment, stdout=outputs[-1], stderr=subprocess.STDOUT)
        )
    try:
        for worker in workers:
            worker.wait(timeout=240)
    finally:
        for worker, output in zip(workers, outputs):
            if worker.poll() is None:
                worker.kill()
            output.close()
    logs = "\n".join(f"--- worker {seed}:\n{(tmp_path / f'worker{seed}.out').read_text()[-3000:]}" for seed in (1, 2))
    assert [worker.returncode for worker in workers] == [0, 0], logs
    sweep_seconds = time.monotonic() - start

    # the study holds both workers' trials, each tagged with the worker (host:pid) that ran it
    # (optuna itself needs the URL's driver named where SQLAlchemy's default one, psycopg 3 from 2.1 on, is missing)
    study = optuna.load_study(storage=storage_url(postgres_url), study_name=study_name)
    finished = [
        trial for trial in study.trials if trial.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    ]
    per_worker = Counter(int(trial.user_attrs["worker"].rsplit(":", 1)[1]) for trial in finished)
    assert per_worker == {worker.pid: trials_per_worker for worker in workers}, (per_worker, logs)
    assert study.best_trial.state == optuna.trial.TrialState.COMPLETE
    for seed in (1, 2):  # rl-zoo3's report of each worker, in its own log folder
        assert list((tmp_path / f"worker{seed}" / "hdcq").glob("report_CartPole-v1_*.csv"))

    # the best trial, merged into a copy of zoo_configs/hdcq.yml: the other entries and the comments stay
    configs = tmp_path / "configs"
    configs.mkdir()
    shutil.copy(ZOO_CONFIG, configs / "hdcq.yml")
    before = yaml.safe_load(ZOO_CONFIG.read_text())
    zoo(
        ["best", "--storage", postgres_url, "--study-name", study_name, "--env", "CartPole-v1", "-n", "200"]
        + ["--out", str(configs / "hdcq.yml")]
    )
    written_text = (configs / "hdcq.yml").read_text()
    written = yaml.safe_load(written_text)
    assert {key: value for key, value in written.items() if key != "CartPole-v1"} == {
        key: value for key, value in before.items() if key != "CartPole-v1"
    }
    assert ZOO_CONFIG.read_text().splitlines()[0] in written_text  # the file's comments are kept
    best = study.best_trial
    assert f"best trial ({best.number}," in written_text

    # ... an entry sb3-hdc reads (the trial's hyperparameters) and trains from, and rl-zoo3 too
    monkeypatch.setenv("SB3_HDC_CONFIGS", str(configs))
    n_timesteps, policy, kwargs = load_hyperparameters("hdcq", "CartPole-v1")
    expected = convert_hdcq_params(best.params)
    assert n_timesteps == 200 and policy == "HDCPolicy"
    assert {key: kwargs[key] for key in expected} == expected
    model = HDCQ(policy, "CartPole-v1", seed=0, **kwargs).learn(150)
    assert model.policy.encoder.dim == best.params["dim"] and model.num_timesteps >= 150
    zoo(
        ["train", "--algo", "hdcq", "--env", "CartPole-v1", "-conf", str(configs / "hdcq.yml")]
        + ["-f", str(tmp_path / "zoo"), "--seed", "0"]
    )
    trained = HDCQ.load(tmp_path / "zoo" / "hdcq" / "CartPole-v1_1" / "CartPole-v1.zip")
    assert trained.num_timesteps >= 200 and trained.policy.encoder.dim == best.params["dim"]
    print(f"two workers' sweep: {sweep_seconds:.1f} s")


def _hdcq_trial(study: Any, value: float, reported: dict[int, float] | None = None, **params: Any) -> None:
    """Add a finished trial with HDCQ's sampler's parameters (those given) and evaluations (``reported``) to a study."""
    distributions = {
        "learning_rate": optuna.distributions.FloatDistribution(0.01, 1.0, log=True),
        "dim": optuna.distributions.CategoricalDistribution([2048, 4096, 10000]),
        "bandwidth": optuna.distributions.FloatDistribution(0.05, 5.0, log=True),
        "alpha": optuna.distributions.FloatDistribution(0.0, 1.0),
        "gae_lambda": optuna.distributions.FloatDistribution(0.8, 1.0),  # PPO's, not HDCQ's
    }
    study.add_trial(
        optuna.trial.create_trial(
            params=params,
            distributions={key: distributions[key] for key in params},
            value=value,
            intermediate_values=reported or {},
        )
    )


def test_best_trial_config_reads_journal_studies_and_refuses_unusable_ones(tmp_path, capsys):
    from sb3_hdc.zoo import HDCQ_PARAM_NAMES, best_trial_config, load_study, sample_hdcq_params
    from sb3_hdc.zoo import main as zoo

    # the parameter names the check below relies on are those the sampler draws
    drawn = set()
    for space in ("all", "q-function"):
        trial = optuna.create_study().ask()
        sample_hdcq_params(trial, 2, 1, {}, search_space=space, sample_kappa=True)
        drawn |= set(trial.params)
    assert drawn == HDCQ_PARAM_NAMES

    journal = str(tmp_path / "sweep.log")
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(journal))
    study = optuna.create_study(storage=storage, study_name="sweep", direction="maximize")
    with pytest.raises(ValueError, match=r"No study 'other' in .*sweep.log; its studies are \['sweep'\]"):
        load_study(journal, "other")
    with pytest.raises(FileNotFoundError, match="No optuna journal file"):
        load_study(str(tmp_path / "missing.log"), "sweep")
    assert not (tmp_path / "missing.log").exists()
    with pytest.raises(FileNotFoundError, match="No sqlite database"):
        load_study(f"sqlite:///{tmp_path / 'missing.db'}", "sweep")
    with pytest.raises(ValueError, match="no finished trial"):
        best_trial_config(journal, "sweep", "CartPole-v1")
    with pytest.raises(SystemExit, match="error: .*no finished trial"):
        zoo(["best", "--storage", journal, "--study-name", "sweep", "--env", "CartPole-v1"])

    _hdcq_trial(study, 10.0, learning_rate=0.3, dim=4096, bandwidth=1.5, alpha=0.25)
    _hdcq_trial(study, 30.0, learning_rate=0.1, dim=2048, bandwidth=0.5, alpha=0.5)
    _hdcq_trial(study, 20.0, learning_rate=0.2, dim=10000, bandwidth=3.0, alpha=0.75)
    # the base is the entry the trials ran on (Acrobot's of zoo_configs/hdcq.yml), the sampled values in place
    entry = best_trial_config(journal, "sweep", "Acrobot-v1")["Acrobot-v1"]
    base = yaml.safe_load(ZOO_CONFIG.read_text())["Acrobot-v1"]
    assert list(entry)[:2] == ["n_timesteps", "policy"] and entry["n_timesteps"] == int(base["n_timesteps"])
    assert entry["learning_rate"] == 0.1 and entry["buffer_size"] == base["buffer_size"]
    assert entry["policy_kwargs"] == "dict(dim=2048, encoder_kwargs=dict(bandwidth=0.5))"
    assert entry["replay_buffer_kwargs"] == {"alpha": 0.5}
    # a custom base config, and an env it lacks: the budget must be given
    (tmp_path / "base.yml").write_text("Pendulum-v1:\n  n_timesteps: 1000\n")
    with pytest.raises(ValueError, match="no n_timesteps"):
        best_trial_config(journal, "sweep", "CartPole-v1", base_config=tmp_path / "base.yml")
    assert best_trial_config(journal, "sweep", "CartPole-v1", 500, tmp_path / "base.yml")["CartPole-v1"]["n_timesteps"] == 500

    zoo(["best", "--storage", journal, "--study-name", "sweep", "--env", "CartPole-v1"])
    printed = capsys.readouterr().out
    assert printed.startswith("# best trial (1, value 30)") and yaml.safe_load(printed) == best_trial_config(
        journal, "sweep", "CartPole-v1"
    )
    assert 'policy_kwargs: "dict(dim=2048, encoder_kwargs=dict(bandwidth=0.5))"' in printed  # as hdcq.yml writes it

    # trials tied at the best value (a task's ceiling): the one whose evaluations got there soonest
    tied = optuna.create_study(storage=storage, study_name="tied", direction="maximize")
    _hdcq_trial(tied, 5.0, {1000: 0.0, 2000: 5.0}, learning_rate=0.3)
    _hdcq_trial(tied, 5.0, {1000: 4.0, 2000: 5.0}, learning_rate=0.2)
    _hdcq_trial(tied, 4.0, {1000: 4.5, 2000: 4.0}, learning_rate=0.1)
    assert best_trial_config(journal, "tied", "CartPole-v1")["CartPole-v1"]["learning_rate"] == 0.2
    zoo(["best", "--storage", journal, "--study-name", "tied", "--env", "CartPole-v1"])
    assert capsys.readouterr().out.startswith("# best trial (1, value 5)")

    minimizing = optuna.create_study(storage=storage, study_name="minimizing")
    _hdcq_trial(minimizing, 1.0, learning_rate=0.3)
    with pytest.raises(ValueError, match="rl-zoo3 maximizes"):
        best_trial_config(journal, "minimizing", "CartPole-v1")
    ppo = optuna.create_study(storage=storage, study_name="ppo", direction="maximize")
    _hdcq_trial(ppo, 1.0, learning_rate=0.3, gae_lambda=0.95)
    with pytest.raises(ValueError, match=r"\['gae_lambda'\] that HDCQ's sampler does not draw"):
        best_trial_config(journal, "ppo", "CartPole-v1")


def test_storage_urls_get_an_installed_driver_and_hide_their_password_in_messages():
    from sb3_hdc.zoo import storage_url
    from sb3_hdc.zoo.command import _with_storage_driver
    from sb3_hdc.zoo.storage import _shown

    assert _shown("postgresql://me:secret@db.lab:5432/optuna") == "postgresql://me:***@db.lab:5432/optuna"
    assert _shown("sweeps/hdcq.log") == "sweeps/hdcq.log"
    for storage in ("sweeps/hdcq.log", "sqlite:///hdcq.db", "postgresql+psycopg2://me@db.lab/optuna"):
        assert storage_url(storage) == storage
    pytest.importorskip("psycopg2")
    # a bare postgresql:// is psycopg 3 to SQLAlchemy >= 2.1: without it, psycopg2 (the zoo extra's) is named
    assert storage_url("postgresql://me@db.lab/optuna") in (
        "postgresql://me@db.lab/optuna",
        "postgresql+psycopg2://me@db.lab/optuna",
    )
    given = _with_storage_driver(["--storage=postgresql://me@db.lab/optuna", "--storage", "postgresql://me@db.lab/optuna"])
    assert given == [
        f"--storage={storage_url('postgresql://me@db.lab/optuna')}",
        "--storage",
        storage_url("postgresql://me@db.lab/optuna"),
    ]


def test_write_zoo_config_merges_an_entry_into_a_file(tmp_path):
    from sb3_hdc.zoo import write_zoo_config

    path = tmp_path / "hdcq.yml"
    shutil.copy(ZOO_CONFIG, path)
    before = yaml.safe_load(path.read_text())
    entry = {"n_timesteps": 1000, "policy": "HDCPolicy", "learning_rate": 0.5, "policy_kwargs": "dict(dim=2048)"}
    # an env the file has: its block replaced, twice (no comment piles up), the rest of the file as it was
    write_zoo_config({"CartPole-v1": entry}, path, comment="first")
    write_zoo_config({"CartPole-v1": entry}, path, comment="second")
    text = path.read_text()
    assert "# first" not in text and text.count("  # second\n") == 1
    original_lines = ZOO_CONFIG.read_text().splitlines()
    cartpole = original_lines.index("CartPole-v1:")
    assert text.splitlines()[:cartpole] == original_lines[:cartpole]  # the header comments
    assert "<<: *lidar" in text and "LidarEnv: &lidar" in text  # the anchors
    assert yaml.safe_load(text) == {**before, "CartPole-v1": entry}
    # a new env: appended
    write_zoo_config({"Pendulum-v1": entry}, path)
    assert yaml.safe_load(path.read_text()) == {**before, "CartPole-v1": entry, "Pendulum-v1": entry}
    # the entry that others build on (an anchor): the file written anew, every other entry as it read
    with pytest.warns(UserWarning, match="without its comments"):
        write_zoo_config({"LidarEnv": entry}, path)
    assert yaml.safe_load(path.read_text()) == {**before, "CartPole-v1": entry, "Pendulum-v1": entry, "LidarEnv": entry}
    # a new file, in a new folder
    assert yaml.safe_load(write_zoo_config({"CartPole-v1": entry}, tmp_path / "new" / "x.yml").read_text()) == {
        "CartPole-v1": entry
    }
    (tmp_path / "list.yml").write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="not an rl-zoo config"):
        write_zoo_config({"CartPole-v1": entry}, tmp_path / "list.yml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hdcq.yml", "list.yml", "new"]  # no temporary file left
