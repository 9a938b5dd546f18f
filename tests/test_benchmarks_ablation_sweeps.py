"""A tiny smoke run of benchmarks.ablation_sweeps: every part, tiny settings, files only under tmp_path."""

import json

import numpy as np
import pytest

from benchmarks import ablation_sweeps as sweeps
from benchmarks import common
from sb3_hdc.envs import demonstrations

TINY = dict(epochs=2, dim=256)


def test_annotated_recording_is_the_demonstrations_and_sectors_split_it() -> None:
    annotated = sweeps.record_annotated(1, seed=7)
    plain = demonstrations.record("LidarAvoid-v0", 1, seed=7)
    assert np.array_equal(annotated["observations"], plain["observations"])
    assert np.array_equal(annotated["actions"], plain["actions"])
    assert annotated["bearing"].min() >= 0 and annotated["bearing"].max() < 360
    assert np.all(annotated["distance"] > 0)
    assert sweeps.trained_sector(np.array([0.0, 44.9, 45.0, 90.0, 359.0]), 45).tolist() == [True, True, False, True, False]
    kept = sweeps.select(annotated, sweeps.trained_sector(annotated["bearing"], 180))
    assert kept["episode_starts"][0] and len(kept["actions"]) == len(kept["bearing"]) == len(kept["observations"])


def test_first_episodes_is_a_shorter_recording() -> None:
    three = demonstrations.record("LidarAvoid-v0", 3, seed=11)
    two = demonstrations.record("LidarAvoid-v0", 2, seed=11)
    cut = sweeps.first_episodes(three, 2)
    assert np.array_equal(cut["actions"], two["actions"]) and cut["episode_starts"].sum() == 2


def test_smoke_run_of_every_part(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    tiny_sweeps = sweeps.reduced_sweeps(2)  # two points a sweep, without the (long-episode) NAV1 lines
    few = {"LidarAvoid-v0": 2, "LidarTrack-v0": 2}
    result = sweeps.run_sweeps([0, 1], sweep_defs=tiny_sweeps, train_episodes=few, test_episodes={t: 1 for t in few}, **TINY)
    assert {r["sweep"] for r in result["runs"]} == set(sweeps.SWEEPS)
    assert all(0 <= r["accuracy"] <= 1 for r in result["runs"])
    table = sweeps.sweep_table(result, tiny_sweeps)
    assert "kappa=1 (no circular)" in table and "TRA mining minus TRA no mining" in table and "kappa=10 minus kappa=1" in table
    assert {r["selection"] for r in result["runs"]} == {"validation", "none"}

    held = sweeps.run_held_out([0], widths=(180,), episodes={"train": 2, "test": 1}, bc_kwargs={"max_epochs": 1}, **TINY)
    methods = {r["method"] for r in held["runs"]}
    assert methods == {*sweeps.HELD_OUT_METHODS, "majority class"}
    assert "kappa=10 minus kappa=1" in sweeps.held_out_table(held)

    similarity = sweeps.bearing_similarity(kappas=(1, 10), shifts=(0, 10), dim=256, n_encoders=1, n_bearings=2)
    assert similarity["similarity"]["1"][0] == pytest.approx(1.0)
    figure = tmp_path / "figure.png"
    sweeps.plot(result, held, similarity, figure, tiny_sweeps)
    assert figure.stat().st_size > 0


def test_main_writes_only_where_it_is_told(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(common, "RESULTS", tmp_path / "results")
    monkeypatch.setattr(sweeps, "RESULTS", tmp_path / "results")
    sweeps.main(["--seeds", "1", "--parts", "similarity", "--dim", "256", "--figure", str(tmp_path / "f.png")])
    saved = json.loads((tmp_path / "results" / "ablation_sweeps.json").read_text())
    assert saved["similarity"]["shifts"][0] == 0 and saved["sweeps"] is None and (tmp_path / "f.png").exists()
    with pytest.raises(SystemExit, match="another protocol"):  # --resume refuses a file made with other settings
        sweeps.main(["--seeds", "1", "--parts", "similarity", "--dim", "512", "--resume", "--figure", str(tmp_path / "f.png")])
