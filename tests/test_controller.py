import numpy as np
import pytest
import torch as th

from envs import demonstrations
from envs.robot import ACTION_NAMES
from sb3_hdc import HDCQ, HDCImitation
from sb3_hdc.deploy import HDCController, export

TASKS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0"]


def small_model(env_id: str, structure: str = "dense") -> HDCQ:
    kwargs = dict(dim=1000, encoder_kwargs=dict(pivot_structure=structure))
    model = HDCQ("HDCPolicy", env_id, policy_kwargs=kwargs, seed=0)
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(1))
    return model


@pytest.mark.parametrize("env_id", TASKS)
def test_loaded_controller_acts_as_the_torch_model_on_sim_rollouts(env_id, tmp_path):
    model = small_model(env_id, "permuted" if env_id == "LidarNav1-v0" else "dense")
    controller = HDCController.load(export(model, tmp_path / "c.hdc"))
    env = model.get_env().envs[0]
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=3)
    controller.reset()
    for _ in range(60):
        expected = int(model.predict(obs, deterministic=True)[0])
        assert controller.act(obs[0]) == expected  # ties: lowest index in both
        torch_scores = model.policy.q_values(model.policy.encode(th.as_tensor(obs)[None]))[0]
        assert np.allclose(controller.scores(), torch_scores, atol=1e-4)
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(0, 9)))
        if terminated or truncated:
            obs, _ = env.reset()
            controller.reset()


def test_file_header_and_refusals(tmp_path):
    model = small_model("LidarAvoid-v0")
    path = export(model, tmp_path / "c.hdc")
    controller = HDCController.load(path)
    assert controller.header["n_features"] == 720 and controller.header["history"] == 7
    assert tuple(controller.header["action_names"]) == ACTION_NAMES
    data = path.read_bytes()
    (tmp_path / "cut.hdc").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a readable controller file"):
        HDCController.load(tmp_path / "cut.hdc")
    edited = dict(np.load(path, allow_pickle=False))
    edited["action_hypervectors"] = edited["action_hypervectors"] + 1
    np.savez(tmp_path / "edited.npz", **edited)
    with pytest.raises(ValueError, match="checksum"):
        HDCController.load(tmp_path / "edited.npz")
    with pytest.raises(ValueError, match="720 ranges"):
        controller.act(np.ones(360))
    with pytest.raises(ValueError, match="NaN or inf"):
        controller.act(np.full(720, np.nan))
    with pytest.raises(ValueError, match="negative"):
        controller.act(-np.ones(720))
    with pytest.raises(RuntimeError, match="act"):
        controller.correct(1)
    rff = HDCQ("HDCPolicy", "CartPole-v1", policy_kwargs=dict(dim=256))
    with pytest.raises(ValueError, match="circular encoder"):
        export(rff, tmp_path / "rff.hdc")


def test_corrections_from_the_expert_raise_accuracy_and_are_saved(tmp_path):
    task = "LidarNav1-v0"
    model = HDCImitation(task, seed=0, policy_kwargs=dict(dim=2000))  # untrained: every similarity 0, always 'stop'
    controller = HDCController.load(export(model, tmp_path / "c.hdc"))
    corrections, test = demonstrations.record(task, 2, seed=10), demonstrations.record(task, 1, seed=20)

    def run(data, correct: bool) -> float:
        hits = []
        for obs, label, start in zip(data["observations"], data["actions"], data["episode_starts"]):
            if start:
                controller.reset()
            hits.append(controller.act(obs[0]) == label)
            if correct:
                controller.correct(int(label))
        return float(np.mean(hits))

    before = run(test, correct=False)
    run(corrections, correct=True)
    after = run(test, correct=False)
    assert after > before + 0.2
    saved = HDCController.load(controller.save(tmp_path / "corrected.hdc"))
    assert np.array_equal(saved.action_hypervectors, controller.action_hypervectors)


def test_export_and_drive_commands_replay_npz_and_rplidar_csv_logs(tmp_path, capsys):
    from sb3_hdc.cli import main

    model = small_model("LidarAvoid-v0")
    model.save(tmp_path / "model.zip")
    main(["export", str(tmp_path / "model.zip"), str(tmp_path / "c.hdc")])
    env = model.get_env().envs[0]
    obs, _ = env.reset(seed=0)
    scans = [obs[0]] + [env.step(1)[0][0] for _ in range(4)]
    np.savez(tmp_path / "log.npz", ranges=np.stack(scans))
    main(["drive", str(tmp_path / "c.hdc"), "--replay", str(tmp_path / "log.npz")])
    out = capsys.readouterr().out
    controller = HDCController.load(tmp_path / "c.hdc")
    controller.reset()
    expected = [controller.act(scan) for scan in scans]
    assert [int(line.split("action ")[1].split()[0]) for line in out.splitlines() if line.startswith("scan")] == expected
    assert "5 scans" in out
    # the same scans as rplidar points: clockwise degrees, millimetres, one row per point
    rows = ["scan,quality,angle,distance"]
    for index, scan in enumerate(scans):
        rows += [f"{index},15,{(-i * 0.5) % 360},{r * 1000:.3f}" for i, r in enumerate(scan)]
    (tmp_path / "log.csv").write_text("\n".join(rows))
    main(["drive", str(tmp_path / "c.hdc"), "--replay", str(tmp_path / "log.csv")])
    assert "5 scans" in capsys.readouterr().out
