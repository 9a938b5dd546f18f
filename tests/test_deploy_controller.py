import json

import numpy as np
import pytest
import torch as th

from sb3_hdc import HDCQ, HDCImitation
from sb3_hdc.deploy import HDCController, export
from sb3_hdc.deploy.controller import TIE_TOLERANCE
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.robot import ACTION_NAMES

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
        action = controller.act(obs[0])
        torch_scores = model.policy.q_values(model.policy.encode(th.as_tensor(obs)[None]))[0].numpy()
        assert np.allclose(controller.scores(), torch_scores, atol=1e-4)
        if action != expected:  # only a tie may differ: both picks within the tolerance of the best score
            tolerance = TIE_TOLERANCE * max(1.0, float(np.abs(torch_scores).max()))
            assert torch_scores.max() - torch_scores[action] <= tolerance, (action, expected, torch_scores)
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
    rff.policy.encoder.twin = None  # as a user's own encoder without a numpy twin
    with pytest.raises(ValueError, match="registered numpy twin"):
        export(rff, tmp_path / "rff.hdc")
    with pytest.raises(ValueError, match="needs an HDCQ or HDCImitation model; got object, which has no HDC encoder"):
        export(object(), tmp_path / "none.hdc")


def rewrite(path, out, header=None, **arrays):
    """A copy of a controller file with another header or arrays and a valid checksum (an exporter's bug, not damage)."""
    from sb3_hdc.deploy.controller import _write

    with np.load(path, allow_pickle=False) as data:
        contents = {name: data[name] for name in data.files}
    old_header = json.loads(contents.pop("header").tobytes())
    contents.pop("checksum")
    _write(out, {**old_header, **(header or {})}, {**contents, **arrays})
    return out


def test_files_for_another_version_or_beam_count_are_refused(tmp_path):
    path = export(small_model("LidarAvoid-v0"), tmp_path / "c.hdc")
    with pytest.raises(ValueError, match="version 2; this runtime reads 'sb3-hdc-controller' version 1"):
        HDCController.load(rewrite(path, tmp_path / "v2.hdc", header=dict(version=2)))
    with pytest.raises(ValueError, match="F=720 beams; this robot's scans have 360"):
        HDCController.load(path, n_features=360)
    assert HDCController.load(path, n_features=720).n_features == 720
    with pytest.raises(ValueError, match=r"'pivots' has shape \(72, 1000\); F=360"):
        HDCController.load(rewrite(path, tmp_path / "f360.hdc", header=dict(n_features=360)))
    bad = np.load(path)["action_hypervectors"].copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        HDCController.load(rewrite(path, tmp_path / "nan.hdc", action_hypervectors=bad))
    (tmp_path / "text.hdc").write_text("not a controller")
    with pytest.raises(ValueError, match="not a readable controller file"):
        HDCController.load(tmp_path / "text.hdc")


def test_exact_ties_go_to_the_lowest_index_in_both_runtimes(tmp_path):
    model = small_model("LidarTrack-v0")
    env = model.get_env().envs[0]
    obs, _ = env.reset(seed=0)
    encoding = model.policy.encode(th.as_tensor(obs)[None])[0]
    with th.no_grad():
        model.policy.action_hypervectors[:] = -encoding
        model.policy.action_hypervectors[[3, 6]] = encoding  # actions 3 and 6 tie for the best score
    controller = HDCController.load(export(model, tmp_path / "c.hdc"))
    controller.reset()
    assert controller.act(obs[0]) == 3 == int(model.predict(obs, deterministic=True)[0])
    assert controller.scores()[3] == controller.scores()[6]


def test_the_controller_always_returns_a_valid_action_or_refuses(tmp_path):
    controller = HDCController.load(export(small_model("LidarNav2-v0", "permuted"), tmp_path / "c.hdc"))
    rng = np.random.default_rng(0)
    controller.reset()
    for i in range(200):
        kind = i % 4
        scan = [
            rng.uniform(0, 12, 720),
            np.zeros(720),
            rng.uniform(0, 1e30, 720),  # far beyond the max range: read as nothing there
            np.where(rng.random(720) < 0.5, np.float32(1e-45), 12.0),  # denormals
        ][kind]
        action = controller.act(scan)
        assert isinstance(action, int) and 0 <= action < controller.n_actions
        assert np.isfinite(controller.scores()).all()
    for bad, message in [
        (np.full(720, np.inf), "NaN or inf"),
        (np.r_[np.ones(719), np.nan], "NaN or inf"),
        (np.r_[np.ones(719), -1e-3], "negative"),
        (np.ones(719), "720 ranges"),
        (np.ones(721), "720 ranges"),
        (np.ones((2, 720)), "720 ranges"),
    ]:
        with pytest.raises(ValueError, match=message):
            controller.act(bad)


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
    # 'stop' matches 3% of the test labels and the most frequent action 27%: beating the majority class by 30
    # points means the corrections taught actions that depend on the scan, not one frequent action
    majority = np.bincount(np.asarray(test["actions"]).reshape(-1)).max() / len(test["actions"])
    assert after > max(before, majority) + 0.3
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


def imitation_with_margin(margin: float) -> tuple[HDCImitation, dict]:
    data = demonstrations.record("LidarTrack-v0", 2, seed=0)
    kwargs = dict(encoder="nearest", dim=1000, history=3)
    return HDCImitation("LidarTrack-v0", seed=0, stop_margin=margin, policy_kwargs=kwargs).learn(data, epochs=2), data


def test_an_imitation_policys_stop_margin_travels_to_the_robot_action_for_action(tmp_path):
    from sb3_hdc.deploy import NumpyStreamingActor

    model, data = imitation_with_margin(0.5)
    controller = HDCController.load(export(model, tmp_path / "il.hdc"))
    assert controller.header["stop_margin"] == 0.5 and controller.header["negative_action"] == 0
    numpy_actor, torch_actor = NumpyStreamingActor.from_policy(model.policy), model.policy.streaming_actor()
    observations = np.asarray(data["observations"])
    starts = np.asarray(data["episode_starts"])
    decided, argmax = [], []
    for t, obs in enumerate(observations):
        if starts[t]:  # an episode's first observation repeats its first scan, as the controller's window does
            controller.reset()
            actions = (numpy_actor.reset(obs), torch_actor.reset(obs), controller.act(obs[0]))
        else:
            actions = (numpy_actor.act(obs[0]), torch_actor.act(obs[0]), controller.act(obs[0]))
        decided.append((*actions, int(model.predict(obs)[0])))
        argmax.append(int(np.argmax(controller.scores())))
    scores = model.policy.q_values(model.policy.encode(th.as_tensor(observations)))
    best = scores.max(dim=1).values
    margin_test = (best - scores[:, 0]) - 0.5 * best.abs()  # how far each decision is from the margin's boundary
    clear = (margin_test.abs() > 1e-4 * best.abs().clamp(min=1)).numpy()
    assert all(len(set(d)) == 1 for d, c in zip(decided, clear, strict=True) if c)
    assert clear.mean() > 0.99
    stops, moves = [d[0] == 0 for d in decided], [a != 0 for a in argmax]
    assert any(s and m for s, m in zip(stops, moves, strict=True)), "the margin changed no decision: a weak test"


def test_files_without_a_decision_rule_act_by_argmax_and_bad_rules_are_refused(tmp_path):
    model, data = imitation_with_margin(0.5)
    arrays = dict(np.load(export(model, tmp_path / "il.hdc"), allow_pickle=False))
    header = json.loads(arrays.pop("header").tobytes())
    arrays.pop("checksum")
    old = HDCController({k: v for k, v in header.items() if k not in ("stop_margin", "negative_action")}, arrays)
    obs = np.asarray(data["observations"])
    for scan in obs[:40, 0]:
        assert old.act(scan) == int(np.argmax(old.scores()))
    for bad, words in (
        (dict(stop_margin=-0.1), "stop_margin must be a finite number >= 0"),
        (dict(stop_margin=float("nan")), "stop_margin must be a finite number >= 0"),
        (dict(stop_margin="0.5"), "stop_margin must be a finite number >= 0"),
        (dict(negative_action=9), r"negative_action must be None or an action index in \[0, 8\]"),
        (dict(negative_action=True), "negative_action must be None or an action index"),
    ):
        with pytest.raises(ValueError, match=words):
            HDCController({**header, **bad}, arrays)


def test_the_file_records_how_its_scans_were_filled(tmp_path):
    model = small_model("LidarAvoid-v0")
    assert HDCController.load(export(model, tmp_path / "plain.hdc")).scan_fill == "max_range"  # not recorded
    assert HDCController.load(export(model, tmp_path / "log.hdc", scan_fill="neighbours")).scan_fill == "neighbours"
    with pytest.raises(ValueError, match="scan_fill must be None or one of"):
        export(model, tmp_path / "bad.hdc", scan_fill="zeros")
