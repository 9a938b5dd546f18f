"""A smoke run of benchmarks/expert_predictability.py: tiny budget, output only under tmp_path."""

import json

import numpy as np
import pytest

from benchmarks import expert_predictability as bench
from sb3_hdc.envs import demonstrations
from sb3_hdc.envs.experts import AvoidExpert


def test_recording_matches_the_demonstrations_and_reads_the_noise_free_decisions():
    data = bench.record_with_state("LidarTrack-v0", 1, seed=3)
    reference = demonstrations.record("LidarTrack-v0", 1, seed=3)
    for key in ("observations", "actions", "episode_starts"):
        assert np.array_equal(data[key], reference[key]), key
    assert len(data["states"]) == len(data["snapshots"]) == len(data["actions"]) == data["lengths"].sum()
    stats = bench.label_statistics(data, {})
    assert 0 < stats["label_noise"] < 0.1 and 0 < stats["stop_share"] < 1
    # without delay, hesitation or noise the label is the decision on the current state
    clean = bench.record_with_state("LidarTrack-v0", 1, seed=3, expert_kwargs=bench.NOISE_FREE)
    assert np.array_equal(clean["actions"], clean["clean_now"]) and np.array_equal(clean["actions"], clean["clean_delayed"])
    assert bench.label_statistics(clean, bench.NOISE_FREE)["label_noise"] == 0.0


def test_avoid_expert_stops_only_where_one_scan_shows_it_and_the_old_one_did_not():
    distances = {}
    for name, kwargs in (("task", {}), ("stop-scoring", {"stop_scoring": True})):
        data = bench.record_with_state("LidarAvoid-v0", 2, seed=0, expert_kwargs=kwargs | bench.NOISE_FREE)
        distance = data["snapshots"][:, -1] - 0.25  # centre distance of the one obstacle, less its radius
        distances[name] = (distance, data["actions"] != 0)
    distance, moves = distances["task"]
    assert moves.any() and np.all(moves == (distance <= AvoidExpert.trigger))
    distance, moves = distances["stop-scoring"]
    inside = distance <= AvoidExpert.trigger
    assert not moves[~inside].any() and 0 < moves[inside].mean() < 1  # it also stood still inside the trigger
    with pytest.raises(ValueError, match="LidarAvoid-v0 only"):
        bench.record_with_state("LidarTrack-v0", 1, seed=0, expert_kwargs={"stop_scoring": True})


def test_smoke_run_writes_tables_and_json(tmp_path, capsys):
    out = tmp_path / "expert_predictability.json"
    bench.main(
        [
            "--seeds",
            "1",
            "--tasks",
            "LidarAvoid-v0",
            "--episodes",
            "2",
            "--test-episodes",
            "1",
            "--closed-loop",
            "1",
            "--epochs",
            "1",
            "--out",
            str(out),
        ]
    )
    printed = capsys.readouterr().out
    assert "Label predictors on the test episodes" in printed and "Closed loop" in printed
    result = json.loads(out.read_text())
    rows = result["runs"]["as demonstrated"]["LidarAvoid-v0"][0]["rows"]
    assert set(bench.LABEL_PREDICTORS) | set(bench.CLOSED_LOOP) <= set(rows)
    assert rows["noise-free expert, delayed (ceiling)"]["accuracy"] > rows["majority class"]["accuracy"]
    assert result["protocol"]["seeds"] == [0]  # run on its own: a tuning seed; the sealed ones are the final report's


def test_closest_return_reads_the_nearest_beam_of_each_of_the_two_newest_scans():
    observations = np.full((1, 3, 8), 5.0, np.float32)
    observations[0, 0, 2] = 1.0  # newest scan: nearest at beam 2 of 8, 90 degrees (left)
    observations[0, 1, 6] = 2.0  # the scan before: beam 6, 270 degrees
    observations[0, 2, 0] = 0.5  # older scans are not read
    features = bench.closest_return(observations)
    np.testing.assert_allclose(features, [[1.0, 2.0, 0.0, 0.0, 1.0, -1.0]], atol=1e-6)
    assert bench.closest_return(observations[0]).shape == (1, 6)  # one observation (L, F) is one row
    with pytest.raises(ValueError, match="not both"):
        bench.run({"as demonstrated": ["LidarAvoid-v0"]}, [0], ["as demonstrated"])


def test_every_variant_can_be_named_on_the_command_line():
    assert all("," not in name for name in bench.VARIANTS)  # --variants splits on commas
