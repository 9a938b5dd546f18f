"""
The scan-feature encoders (``sb3_hdc/encoders/scan_features.py`` and their twins): the nearest return
(features, kernel, checks, learners, numpy twin and controller file) and the free corridors.
"""

import csv
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from benchmarks.nav2_ceiling import ReactiveNav, rule_demonstrations
from sb3_hdc import (
    HDCQ,
    CorridorEncoder,
    HDCImitation,
    NearestReturnEncoder,
    evaluation,
    make_encoder,
)
from sb3_hdc.deploy import HDCController, NumpyNearestReturnEncoder, NumpyStreamingActor, export
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.robot import LENGTH, WIDTH
from sb3_hdc.hypervectors import cosine_similarity
from tests.lidar_stub import StubLidarEnv, assert_stub_rollout_decides_alike


def scan_with_return(beam: int, distance: float, n_beams: int = 720, background: float = 5.0) -> np.ndarray:
    scan = np.full(n_beams, background, dtype=np.float32)
    scan[beam] = distance
    return scan


def test_features_are_range_and_bearing_of_the_closest_beam():
    encoder = NearestReturnEncoder(8, dim=64, range_scale=2.0, max_range=10.0)
    scans = th.tensor([[5, 5, 1, 5, 5, 5, 5, 5], [5, 5, 5, 5, 5, 5, 3, 3], [10, 10, 10, 10, 10, 10, 10, 10.0]])
    z = encoder.nearest_returns(scans)
    expected = [[0.5, 0.0, 1.0], [1.5, 0.0, -1.0], [5.0, 1.0, 0.0]]  # beam 2 at 90 deg; tie -> lower beam 6; none -> beam 0
    assert np.allclose(z.numpy(), expected, atol=1e-6)


def test_similarity_falls_with_bearing_and_range_and_wraps_around():
    th.manual_seed(0)
    encoder = NearestReturnEncoder(720, dim=10_000, bandwidth=3.0, max_range=12.0)
    scans = [scan_with_return(b, d) for b, d in [(10, 1.0), (12, 1.0), (100, 1.0), (10, 1.1), (10, 2.5), (0, 1.0), (719, 1.0)]]
    h = encoder.encode_frames(th.tensor(np.stack(scans)))
    similarity = [float(cosine_similarity(h[0], h[i])) for i in range(len(scans))]
    assert similarity[1] > 0.9 and similarity[3] > 0.8  # 1 degree, 10 cm apart: nearly the same
    assert abs(similarity[2]) < 0.1 and abs(similarity[4]) < 0.1  # 45 degrees or 1.5 m apart: unrelated
    assert float(cosine_similarity(h[5], h[6])) > 0.9  # beams 0 and F-1 are neighbours
    # the walls do not count: the same nearest return before another background gives the same hypervector
    other = encoder.encode_frames(th.tensor(scan_with_return(10, 1.0, background=9.0)[None]))
    assert th.equal(other[0], h[0])


def test_bandwidth_and_range_scale_set_the_kernel_width():
    th.manual_seed(0)
    scans = th.tensor(np.stack([scan_with_return(10, 1.0), scan_with_return(10, 1.3)]))
    similarities = []
    for bandwidth, range_scale in [(1.0, 1.0), (3.0, 1.0), (3.0, 0.25)]:
        h = NearestReturnEncoder(720, dim=10_000, bandwidth=bandwidth, range_scale=range_scale, max_range=12.0)
        h = h.encode_frames(scans)
        similarities.append(float(cosine_similarity(h[0], h[1])))
    assert similarities[0] > similarities[1] > similarities[2]


def test_auto_keeps_circular_and_the_name_or_class_picks_nearest():
    space = spaces.Box(0.0, 12.0, (3, 720), np.float32)
    assert type(make_encoder(space, dim=64)).__name__ == "CircularEncoder"
    encoder = make_encoder(space, "nearest", dim=64, history=2, bandwidth=2.0)
    assert isinstance(encoder, NearestReturnEncoder)
    assert (encoder.history, encoder.n_features, encoder.max_range, encoder.bandwidth) == (2, 720, 12.0, 2.0)
    assert isinstance(make_encoder(space, NearestReturnEncoder, dim=64), NearestReturnEncoder)


@pytest.mark.parametrize(
    ("build", "error", "words"),
    [
        (lambda: NearestReturnEncoder(72, 64, bandwidth=0.0), ValueError, ("bandwidth", "> 0")),
        (lambda: NearestReturnEncoder(72, 64, range_scale=float("nan")), ValueError, ("range_scale", "finite")),
        (lambda: NearestReturnEncoder(72, 64, max_range=-1.0), ValueError, ("max_range", "> 0")),
        (lambda: NearestReturnEncoder(72, 100), ValueError, ("multiple of 8",)),
        (lambda: make_encoder(spaces.Box(0, 3, (3, 72)), "nearest", dim=64, kappa=4), ValueError, ("kappa=4", "not used")),
        (lambda: make_encoder(spaces.Box(0, 3, (3, 72)), "nearest", dim=64, history=4), ValueError, ("history", "[1, 3]")),
        (lambda: make_encoder(spaces.Discrete(3), "nearest", dim=64), ValueError, ("Box", "(L, F)")),
    ],
)
def test_bad_arguments_are_refused_by_name(build, error, words):
    with pytest.raises(error) as caught:
        build()
    assert all(word in str(caught.value) for word in words), str(caught.value)


def test_bad_scans_are_refused_or_clipped_with_a_warning():
    encoder = NearestReturnEncoder(72, 64, history=2, max_range=3.0)
    with pytest.raises(ValueError, match="NaN or inf"):
        encoder(th.full((1, 2, 72), float("nan")))
    with pytest.raises(ValueError, match=r"NearestReturnEncoder expects scans of shape \(B, F=72\)"):
        encoder(th.ones(1, 2, 71))
    far = th.full((1, 72), 3.0)
    with pytest.warns(UserWarning, match="clipped"):
        clipped = encoder.encode_frames(th.full((1, 72), 50.0))
    assert th.equal(clipped, encoder.encode_frames(far))


def test_hdc_imitation_learns_the_closest_return_rule_that_the_circular_encoding_misses():
    # labels that hinge on one small object before a cluttered background: the side of the nearest return
    rng = np.random.default_rng(0)
    n, beams = 1200, 72
    scans = rng.uniform(2.0, 3.0, (n, 1, beams)).astype(np.float32)
    beam = rng.integers(0, beams, n)
    scans[np.arange(n), 0, beam] = rng.uniform(0.3, 1.0, n)
    labels = (beam >= beams // 2).astype(np.int64)  # 0: return on the left half, 1: on the right half
    space, actions = spaces.Box(0.0, 3.0, (1, beams), np.float32), spaces.Discrete(2)
    data = dict(observations=scans[:1000], actions=labels[:1000], episode_starts=np.arange(1000) % 100 == 0)
    accuracy = {}
    for encoder in ("nearest", "circular"):
        model = HDCImitation(
            observation_space=space, action_space=actions, negative_action=None, seed=0,
            policy_kwargs=dict(encoder=encoder, dim=2000),
        ).learn(data, epochs=5)  # fmt: skip
        accuracy[encoder] = float(np.mean(model.predict(scans[1000:])[0] == labels[1000:]))
    assert accuracy["nearest"] > 0.95 and accuracy["nearest"] > accuracy["circular"] + 0.15, accuracy


def test_numpy_twin_equals_the_torch_encoder():
    th.manual_seed(0)
    encoder = NearestReturnEncoder(72, dim=808, bandwidth=2.5, range_scale=0.7, max_range=3.0)
    twin = NumpyNearestReturnEncoder.from_encoder(encoder)
    scans = th.rand(50, 72) * 3.5 - 0.2  # some beyond max_range, some negative: both clip the same way
    scans[0] = 4.0  # no return anywhere: beam 0 at max_range in both
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        expected = encoder.encode_frames(scans).numpy() > 0
    got = np.stack([twin.encode(scan.numpy()) for scan in scans])
    assert (got != expected).mean() < 1e-3  # float rounding at sign(cos) = 0 only
    with pytest.raises(ValueError, match="72 ranges"):
        twin.check(np.ones(71))
    with pytest.raises(ValueError, match="NaN or inf"):
        twin.check(np.full(72, np.inf))


def test_numpy_actor_and_controller_file_decide_as_the_torch_model(tmp_path):
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=1000, encoder="nearest"), seed=3)
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(0))
    numpy_actor = NumpyStreamingActor.from_policy(model.policy)
    controller = HDCController.load(export(model, tmp_path / "near.hdc"))
    assert controller.header["encoder"] == "nearest" and controller.header["range_scale"] == 1.0
    assert_stub_rollout_decides_alike(model, numpy_actor, controller)


def test_controller_file_of_the_nearest_encoder_refuses_damage(tmp_path):
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256, encoder="nearest"), seed=0)
    path = export(model, tmp_path / "near.hdc")
    arrays = dict(np.load(path, allow_pickle=False))
    header = __import__("json").loads(arrays.pop("header").tobytes())
    arrays.pop("checksum")
    with pytest.raises(ValueError, match=r"'projection_matrix' has shape \(2, 256\).*need \(3, 256\)"):
        HDCController(header, {**arrays, "projection_matrix": arrays["projection_matrix"][:2]})
    with pytest.raises(ValueError, match="lacks.*range_scale"):
        HDCController({k: v for k, v in header.items() if k != "range_scale"}, arrays)
    with pytest.raises(ValueError, match="encoder is 'spiral'"):
        HDCController({**header, "encoder": "spiral"}, arrays)


def test_save_and_load_restore_the_encoder_exactly(tmp_path):
    env = gym.make("LidarTrack-v0")
    data = demonstrations.record("LidarTrack-v0", 1, seed=0)
    kwargs = dict(encoder="nearest", dim=1000, history=2, encoder_kwargs=dict(range_scale=0.5))
    model = HDCImitation(env, seed=0, policy_kwargs=kwargs).learn(data, epochs=2)
    model.save(tmp_path / "il.zip")
    loaded = HDCImitation.load(tmp_path / "il.zip")
    assert isinstance(loaded.policy.encoder, NearestReturnEncoder) and loaded.policy.encoder.range_scale == 0.5
    obs = np.asarray(data["observations"][:50])
    assert th.equal(loaded.policy.encode(th.as_tensor(obs)), model.policy.encode(th.as_tensor(obs)))
    assert np.array_equal(loaded.predict(obs)[0], model.predict(obs)[0])


def test_the_imitation_benchmark_holds_each_hdc_configuration_to_bcs_targets():
    from benchmarks import imitation_quality as bench

    for method in (bench.NEAREST_RETURN, bench.NEAREST_RETURN_MARGIN):
        assert method in bench.methods_for("LidarTrack-v0") and method in bench.HDC_CONFIGURATIONS
        assert method not in bench.methods_for("GridNav-v0")

    def rows(accuracy: float, closed_loop: float) -> list[dict]:
        return [
            dict(accuracy=accuracy + d, negative_aware_accuracy=accuracy + d, closed_loop_score=closed_loop + d, **TIMES)
            for d in (0.0, 0.01, -0.01)
        ]

    TIMES = dict(train_seconds=1.0, seconds_to_final_validation_accuracy=1.0)
    task = {m: rows(0.5, 100.0) for m in bench.methods_for("LidarTrack-v0")}
    task.update({bench.NEAREST_RETURN: rows(0.7, 200.0), "majority class": rows(0.6, 90.0), "always stop": rows(0.6, 90.0)})
    task["random"] = rows(0.1, 50.0)
    checks = "\n".join(bench.checks({"LidarTrack-v0": task}, ["LidarTrack-v0"]))
    assert f"{bench.NEAREST_RETURN} - BC plain accuracy = +20.0 points" in checks
    assert (
        f"{bench.NEAREST_RETURN} - BC closed-loop score = +100.00 [+100.00, +100.00] over seeds "
        "(target >= BC's, 0 for the whole interval: met)" in checks
    )
    assert f"{bench.NEAREST_RETURN} plain accuracy vs majority class: **ahead**" in checks
    assert f"{bench.NEAREST_RETURN_MARGIN} - BC negative-aware accuracy = +0.0 points" in checks
    assert f"{bench.NEAREST_RETURN_MARGIN} plain accuracy vs majority class: **behind**" in checks
    assert (
        "HDC-IL - BC closed-loop score = +0.00 [+0.00, +0.00] over seeds (target >= BC's, 0 for the whole interval: met)"
        in checks
    )
    assert "HDC-IL one setting per task closed loop / always stop = 1.11x [1.11x, 1.11x] over seeds" in checks


def test_the_nearest_return_stop_margin_row_trains_the_nearest_encoder_acting_by_its_margin():
    from benchmarks import imitation_quality as bench

    data = demonstrations.record("LidarTrack-v0", 1, seed=0)
    plain, _, _ = bench.train_method(bench.NEAREST_RETURN, "LidarTrack-v0", data, seed=0, epochs=1)
    margin, _, _ = bench.train_method(bench.NEAREST_RETURN_MARGIN, "LidarTrack-v0", data, seed=0, epochs=1)
    assert isinstance(margin.policy.encoder, NearestReturnEncoder) and margin.policy.encoder.history == 3
    # the margin changes how the model acts, not what it learned: the same hypervectors, and where the two
    # disagree on unseen scans the margin row stops
    assert th.equal(plain.policy.action_hypervectors, margin.policy.action_hypervectors)
    test = demonstrations.record("LidarTrack-v0", 1, seed=5)["observations"]
    plain_actions, margin_actions = (m.predict(test, deterministic=True)[0] for m in (plain, margin))
    differ = plain_actions != margin_actions
    assert differ.any() and set(margin_actions[differ].tolist()) == {margin.negative_action}
    assert bench.train_method("HDC-IL stop margin 0.3", "LidarTrack-v0", data, seed=0, epochs=1)[0].stop_margin == 0.3


def test_the_tuning_script_scores_its_grid_on_tuning_seeds_only():
    from benchmarks import nearest_return_tuning as tuning

    with pytest.raises(ValueError, match="sealed for the final report"):
        tuning.run(["LidarTrack-v0"], [100], [1], [3.0])
    result = tuning.run(["LidarTrack-v0"], [0], [1, 2], [3.0], epochs=1, closed_loop=1, episodes=1, test_episodes=1)
    names = {tuning.CIRCULAR, "L=1, bandwidth=3", "L=2, bandwidth=3"}
    assert set(result["runs"]["LidarTrack-v0"]["0"]) == names == set(result["mean"])
    grid = [n for n in names if n != tuning.CIRCULAR]
    assert result["best"] == max(grid, key=lambda n: result["mean"][n]["accuracy_gain"])
    assert all(row["closed_loop_ratio"] > 0 for row in result["mean"].values())


def test_the_stop_margin_choice_is_the_smallest_margin_meeting_bcs_targets_as_the_benchmark_judges(monkeypatch):
    from benchmarks import nearest_return_tuning as tuning

    with pytest.raises(ValueError, match="sealed for the final report"):
        tuning.run_margins(["LidarTrack-v0"], [100], [0.1])
    with pytest.raises(ValueError, match="finite numbers >= 0"):
        tuning.run_margins(["LidarTrack-v0"], [0], [-0.1])

    def row(na: float, acc: float, closed: float) -> dict[str, float]:
        return dict(negative_aware_accuracy=na, accuracy=acc, closed_loop_score=closed)

    bc = row(0.95, 0.60, 100.0)
    by_seed = {  # 0.1 misses negative-aware on seed 1; 0.3 meets each seed's closed loop but not their mean;
        # 0.5 is below BC's closed loop on seed 0 but above it in the mean, and meets the accuracies on every seed
        0: {"stop margin 0.1": row(0.94, 0.7, 150), "stop margin 0.3": row(0.96, 0.7, 90), "stop margin 0.5": row(1, 0.6, 99)},
        1: {
            "stop margin 0.1": row(0.92, 0.7, 150),
            "stop margin 0.3": row(0.94, 0.6, 105),
            "stop margin 0.5": row(1, 0.6, 110),
        },
    }
    references = {"majority class": row(1.0, 0.55, 80.0), "always stop": row(1.0, 0.55, 80.0)}
    monkeypatch.setattr(tuning, "margin_task_seed", lambda job: {tuning.BC: bc, **references, **by_seed[job["seed"]]})
    result = tuning.run_margins(["LidarTrack-v0"], [0, 1], [0.5, 0.1, 0.3])
    assert list(result["worst"]) == ["stop margin 0.1", "stop margin 0.3", "stop margin 0.5"]
    assert result["worst"]["stop margin 0.1"]["negative_aware_slack"] == pytest.approx(-1.0)
    assert result["worst"]["stop margin 0.3"]["closed_loop_slack"] == pytest.approx(-2.5)
    assert result["worst"]["stop margin 0.5"]["closed_loop_slack"] == pytest.approx(4.5)
    assert result["best"] == "stop margin 0.5"
    beside = result["doing_nothing"]["stop margin 0.5"]["LidarTrack-v0"]
    assert beside["accuracy_over_majority"] == pytest.approx(5.0)
    assert beside["closed_loop_over_always_stop"] == pytest.approx(104.5 / 80)
    by_seed[1]["stop margin 0.5"] = row(1, 0.57, 110)  # plain accuracy 3 points below BC on one seed
    assert tuning.run_margins(["LidarTrack-v0"], [0, 1], [0.1, 0.3, 0.5])["best"] is None


def test_the_stop_margin_stage_scores_bc_and_each_margin_on_the_benchmarks_episodes(tmp_path):
    from benchmarks import nearest_return_tuning as tuning

    result = tuning.run_margins(["LidarTrack-v0"], [0], [0.0, 0.5], epochs=1, closed_loop=1, episodes=1, test_episodes=1)
    rows = result["runs"]["LidarTrack-v0"]["0"]
    assert set(rows) == {tuning.BC, *tuning.DO_NOTHING, "stop margin 0", "stop margin 0.5"}
    assert rows["always stop"]["negative_aware_accuracy"] == 1.0
    # stopping more can only keep or raise negative-aware accuracy on the same model's scores
    assert rows["stop margin 0.5"]["negative_aware_accuracy"] >= rows["stop margin 0"]["negative_aware_accuracy"]
    assert set(result["slacks"]["stop margin 0"]["LidarTrack-v0"]) == set(tuning.SLACKS)
    tuning.plot_margins(result["runs"], [0.0, 0.5], result["best"], tmp_path / "margins.png")
    assert (tmp_path / "margins.png").stat().st_size > 10_000


def test_the_per_task_row_trains_each_tasks_setting_and_is_held_to_the_do_nothing_targets():
    from benchmarks import imitation_quality as bench
    from sb3_hdc import NearestAndCircularEncoder

    assert all(bench.PER_TASK in bench.methods_for(t) for t in ("LidarAvoid-v0", "LidarTrack-v0"))
    assert bench.PER_TASK not in bench.methods_for("LidarNav1-v0") and bench.PER_TASK not in bench.methods_for("GridNav-v0")
    for task, encoder_class in (("LidarAvoid-v0", NearestAndCircularEncoder), ("LidarTrack-v0", NearestReturnEncoder)):
        data = demonstrations.record(task, 1, seed=0)
        model, _, _ = bench.train_method(bench.PER_TASK, task, data, seed=0, epochs=1)
        assert type(model.policy.encoder) is encoder_class and model.stop_margin == bench.PER_TASK_SETTINGS[task][1] > 0

    def rows(accuracy: float, closed_loop: float) -> list[dict]:
        return [dict(accuracy=accuracy + d, closed_loop_score=closed_loop * (1 + d)) for d in (0.0, 0.01, -0.01)]

    results = {
        "LidarAvoid-v0": {
            bench.PER_TASK: rows(0.60, 150.0),  # +10 points, 1.5x: met
            "BC (3x512)": rows(0.52, 105.0),  # +2 points, 1.05x: missed
            "majority class": rows(0.50, 100.0),
            "always stop": rows(0.50, 100.0),
        }
    }
    lines = "\n".join(bench.do_nothing_targets(results, "LidarAvoid-v0", [bench.PER_TASK, "BC (3x512)"]))
    assert f"{bench.PER_TASK} plain accuracy - majority class = +10.0" in lines
    assert "(target >= +5.0 for the whole interval: met)" in lines and "(target >= 1.30x for the whole interval: met)" in lines
    assert "BC (3x512) plain accuracy - majority class = +2.0" in lines and lines.count("MISSED") == 2
    assert f"{bench.PER_TASK} closed loop / always stop = 1.50x" in lines

    # in the benchmark's checks: on AVO and TRA only (NAV's always-stop scores 0 and its returns can be negative)
    def full(accuracy: float, closed_loop: float) -> list[dict]:
        times = dict(train_seconds=1.0, seconds_to_final_validation_accuracy=1.0)
        return [dict(r, negative_aware_accuracy=r["accuracy"], **times) for r in rows(accuracy, closed_loop)]

    nav = {m: full(0.5, 0.0) for m in bench.methods_for("LidarNav1-v0")}
    nav.update({"majority class": full(0.3, 0.0), "always stop": full(0.02, 0.0), "random": full(0.1, -0.5)})
    avo = {m: full(0.5, 120.0) for m in bench.methods_for("LidarAvoid-v0")}
    avo.update({bench.PER_TASK: full(0.6, 150.0), "majority class": full(0.5, 100.0), "always stop": full(0.5, 100.0)})
    avo["random"] = full(0.1, 50.0)
    checks = "\n".join(bench.checks({"LidarAvoid-v0": avo, "LidarNav1-v0": nav}, ["LidarAvoid-v0", "LidarNav1-v0"]))
    assert f"LidarAvoid-v0: {bench.PER_TASK} closed loop / always stop = 1.50x" in checks
    assert "LidarNav1-v0: BC (3x512) closed loop / always stop" not in checks
    with pytest.raises(ValueError, match="must be > 0 for a ratio"):
        bench.do_nothing_targets({"LidarNav1-v0": nav}, "LidarNav1-v0", ["BC (3x512)"])


def test_the_per_task_choice_takes_each_tasks_smallest_margin_and_the_setting_furthest_ahead_of_doing_nothing(
    monkeypatch, tmp_path
):
    from benchmarks import nearest_return_tuning as tuning

    def row(na: float, acc: float, closed: float) -> dict[str, float]:
        return dict(negative_aware_accuracy=na, accuracy=acc, closed_loop_score=closed)

    bc, references = row(0.9, 0.6, 100.0), {"majority class": row(1.0, 0.5, 80.0), "always stop": row(1.0, 0.5, 80.0)}
    by_setting = {  # task -> margin rows of each setting (one seed)
        "a": {
            "LidarAvoid-v0": {"stop margin 0.1": row(0.85, 0.70, 150), "stop margin 0.2": row(0.90, 0.66, 120)},
            "LidarTrack-v0": {"stop margin 0.1": row(0.95, 0.60, 110), "stop margin 0.2": row(0.97, 0.59, 100)},
        },
        "b": {
            "LidarAvoid-v0": {"stop margin 0.1": row(0.89, 0.68, 140), "stop margin 0.2": row(0.95, 0.60, 100)},
            "LidarTrack-v0": {"stop margin 0.1": row(0.80, 0.70, 150), "stop margin 0.2": row(0.85, 0.65, 130)},
        },
    }
    results = {}
    for name, tasks in by_setting.items():
        monkeypatch.setattr(tuning, "margin_task_seed", lambda job, t=tasks: {tuning.BC: bc, **references, **t[job["task"]]})
        results[name] = tuning.run_margins(["LidarAvoid-v0", "LidarTrack-v0"], [0], [0.1, 0.2])
    assert results["a"]["best_per_task"] == {"LidarAvoid-v0": "stop margin 0.2", "LidarTrack-v0": "stop margin 0.1"}
    assert results["b"]["best_per_task"] == {"LidarAvoid-v0": "stop margin 0.1", "LidarTrack-v0": None}
    assert results["a"]["best"] == "stop margin 0.2" and results["b"]["best"] is None
    chosen = tuning.choose_per_task(results)
    # AVO: a at 0.2 (+16 points) against b at 0.1 (+18 points): b; TRA: only a meets BC's targets
    assert (chosen["LidarAvoid-v0"]["policy"], chosen["LidarAvoid-v0"]["margin"]) == ("b", "stop margin 0.1")
    assert (chosen["LidarTrack-v0"]["policy"], chosen["LidarTrack-v0"]["margin"]) == ("a", "stop margin 0.1")
    assert chosen["LidarAvoid-v0"]["doing_nothing"]["accuracy_over_majority"] == pytest.approx(18.0)
    tuning.plot_front(results, tmp_path / "front.png")
    assert (tmp_path / "front.png").stat().st_size > 10_000
    tuning.write_margins_csv(results, chosen, tmp_path / "margins.csv")
    with open(tmp_path / "margins.csv", newline="") as file:
        table = list(csv.DictReader(file))
    assert len(table) == 2 * 2 * 2  # settings x margins x tasks
    assert {(r["setting"], r["stop_margin"], r["task"]) for r in table if r["chosen"] == "1"} == {
        ("b", "0.1", "LidarAvoid-v0"),
        ("a", "0.1", "LidarTrack-v0"),
    }
    line = next(r for r in table if (r["setting"], r["stop_margin"], r["task"]) == ("b", "0.1", "LidarAvoid-v0"))
    assert float(line["accuracy_over_majority"]) == pytest.approx(18.0)


def test_the_imitation_benchmark_records_tests_and_drives_each_task_with_its_env_arguments(monkeypatch):
    from benchmarks import imitation_quality as bench

    assert bench.env_kwargs_for("LidarTrack-v0") == {"n_people": 1} and bench.env_kwargs_for("LidarAvoid-v0") == {}
    driven = []

    def scores(model, test, task, negative, episodes, seed, env_kwargs=None):
        driven.append(env_kwargs)
        return dict(negative_aware_accuracy=1.0, accuracy=1.0, closed_loop_score=1.0)

    monkeypatch.setattr(bench, "methods_for", lambda task: ["HDC-IL"])
    stub = evaluation.reference_policies("LidarTrack-v0")["random"]  # a learner's place in the loop, at no training cost
    monkeypatch.setattr(bench, "train_method", lambda method, task, data, seed, epochs: (stub, 0.0, 0.0))
    monkeypatch.setattr(bench, "scores_on_test_episodes", scores)
    recorded = []
    real_record = bench.demonstrations.record

    def record(task, n, seed=0, env_kwargs=None):
        data = real_record(task, n, seed=seed, env_kwargs=env_kwargs)
        recorded.append(data["env_kwargs"])
        return data

    monkeypatch.setattr(bench.demonstrations, "record", record)
    job = dict(task="LidarTrack-v0", seed=0, epochs=1, episodes=1, test_episodes=1, closed_loop_episodes=1)
    rows = bench.run_task_seed(job)
    assert set(rows) == {"HDC-IL", "majority class", "always stop", "random"}
    assert recorded == [{"n_people": 1}] * 2  # training and test demonstrations
    assert driven == [{"n_people": 1}] * len(rows)  # every row's closed loop


# --- the free corridors --------------------------------------------------------------------------------


def one_post(bearing: float, distance: float, n_beams: int = 720, max_range: float = 12.0) -> np.ndarray:
    """A scan of free space but one return at ``bearing`` (rad) and ``distance`` (m)."""
    scan = np.full(n_beams, max_range, np.float32)
    scan[round(bearing / (2 * math.pi) * n_beams) % n_beams] = distance
    return scan


def test_free_corridors_are_what_the_scan_only_rule_reads():
    env = gym.make("LidarNav2-v0")
    half_width = math.hypot(LENGTH, WIDTH) / 2 + 0.05  # the rule's corridor
    encoder = make_encoder(env.observation_space, "corridors", dim=256, history=1, half_width=half_width)
    assert isinstance(encoder, CorridorEncoder) and encoder.max_range == 12.0
    rule = ReactiveNav(env, goal_known=False)
    scans = np.asarray(rule_demonstrations("LidarNav2-v0", 1, seed=3)["observations"][:100])[:, 0]
    expected = [[min(rule.free_distance(s.astype(np.float64), k * math.pi / 4), 3.0) for k in range(8)] for s in scans]
    got = encoder.free_corridors(th.as_tensor(scans)).numpy()
    assert np.abs(got - np.array(expected)).mean() < 1e-3 and np.abs(got - np.array(expected)).max() < 0.05
    assert (got < 3.0).any() and (got == 3.0).any()  # blocked and free corridors both occur


def test_a_return_blocks_only_the_corridors_it_lies_in():
    encoder = CorridorEncoder(720, dim=256, max_range=12.0)
    free = encoder.free_corridors(th.as_tensor(one_post(math.pi / 2, 1.0))[None])[0]  # 1 m to the left
    assert free[2] == pytest.approx(1.0, abs=1e-4)  # direction 2: 90 degrees
    assert th.all(free[[0, 4, 6]] == 3.0)  # ahead, behind, right: free up to the cap
    # diagonals: the point is 0.71 m along and 0.71 m across them, outside the 0.224 m half-width
    assert th.all(free[[1, 3]] == 3.0)


def test_scans_with_the_same_free_moves_are_alike_whatever_else_they_show():
    encoder = CorridorEncoder(720, dim=4096, max_range=12.0)
    near_left = one_post(math.pi / 2, 1.0)
    other_wall = near_left.copy()
    other_wall[300:330] = 6.0  # a far return behind on the left: every corridor still reads the same up to 3 m
    moved = one_post(0.0, 1.0)  # the return ahead instead
    h, h_other, h_moved = (encoder.encode_frames(th.as_tensor(s)[None]) for s in (near_left, other_wall, moved))
    assert float(cosine_similarity(h, h_other)) > 0.99
    assert float(cosine_similarity(h, h_moved)) < 0.7


def test_bad_arguments_and_scans_are_refused_by_name():
    for kwargs, words in (
        (dict(n_directions=0), "n_directions"),
        (dict(half_width=0.0), "half_width"),
        (dict(cap=float("nan")), "cap"),
        (dict(bandwidth=-1.0), "bandwidth"),
    ):
        with pytest.raises(ValueError, match=words):
            CorridorEncoder(720, dim=256, **kwargs)
    encoder = CorridorEncoder(720, dim=256, max_range=12.0)
    with pytest.raises(ValueError, match="NaN"):
        encoder.encode_frames(th.full((1, 720), float("nan")))
    with pytest.raises(ValueError, match="kappa"):
        make_encoder(gym.make("LidarNav2-v0").observation_space, "corridors", dim=256, kappa=10)


def test_hdcq_trains_saves_reloads_and_exports_with_it(tmp_path):
    model = HDCQ(
        "HDCPolicy", "LidarNav2-v0", policy_kwargs=dict(encoder="corridors", dim=256, history=2), learning_starts=50, seed=0
    )
    model.learn(120)
    model.save(tmp_path / "hdcq.zip")
    loaded = HDCQ.load(tmp_path / "hdcq.zip")
    assert isinstance(loaded.policy.encoder, CorridorEncoder) and loaded.policy.encoder.history == 2
    obs = np.stack([gym.make("LidarNav2-v0").reset(seed=s)[0] for s in range(4)])
    assert th.equal(loaded.policy.encode(th.as_tensor(obs)), model.policy.encode(th.as_tensor(obs)))
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    controller = HDCController.load(export(model, tmp_path / "policy.hdc"))
    assert controller.header["encoder"] == "corridors" and controller.header["n_directions"] == 8
    stacked = obs[0]  # the controller's window starts from the newest scan repeated, as the envs' first observation
    start = np.repeat(stacked[:1], len(stacked), axis=0)
    action = controller.act(stacked[0])
    assert action == int(model.predict(start, deterministic=True)[0])
