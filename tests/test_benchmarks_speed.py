"""The issue-37 speed scripts: what they refuse, and that what they time computes what it says."""

import json
import subprocess
import sys

import numpy as np
import pytest

from benchmarks import il_early_stopping, seeds, train_wallclock
from benchmarks.common import ROOT


def test_tuning_seeds_are_refused_from_the_first_sealed_seed_on():
    assert seeds.check_tuning_seeds((0, 99)) == [0, 99]
    for bad in ([100], [3, 101], [], [-1]):
        with pytest.raises(ValueError, match="sealed for the final report"):
            seeds.check_tuning_seeds(bad)


@pytest.mark.parametrize(
    ("main", "argv"),
    [
        (il_early_stopping.main, ["--seeds", "0,100"]),
        (il_early_stopping.main, ["--patience", "0"]),
        (train_wallclock.main, ["--seed", "100"]),
    ],
)
def test_the_scripts_refuse_sealed_seeds_and_bad_settings_before_anything_runs(main, argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "sealed" in err or "patience" in err


def test_train_wallclock_times_both_learners_at_equal_steps():
    result = train_wallclock.measure(("LidarAvoid-v0",), steps=40, seed=0)
    row = result["tasks"]["LidarAvoid-v0"]
    assert result["threads"] == 1 and row["HDCQ"]["wall_s"] > 0 and row["DQN"]["cpu_s"] > 0
    assert row["wall_ratio"] == pytest.approx(row["DQN"]["wall_s"] / row["HDCQ"]["wall_s"])


def test_the_fastfood_kernel_is_the_dense_fastfood_product():
    pytest.importorskip("numba")
    from benchmarks.fastfood_projection import _fastfood
    from sb3_hdc.compiled import compiled

    d, n_blocks, rng = 16, 2, np.random.default_rng(0)
    hadamard = np.array([[1.0]])
    while len(hadamard) < d:
        hadamard = np.block([[hadamard, hadamard], [hadamard, -hadamard]])
    scan = rng.uniform(0, 5, 11).astype(np.float32)  # zero-padded to d
    signs = rng.choice([-1.0, 1.0], (n_blocks, d)).astype(np.float32)
    permutation = np.stack([rng.permutation(d) for _ in range(n_blocks)])
    gaussian, scale = (rng.standard_normal((n_blocks, d)).astype(np.float32) for _ in range(2))
    out = np.zeros(n_blocks * d, dtype=np.float32)
    compiled(_fastfood)(scan, signs, permutation, gaussian, scale, np.zeros((2, d), np.float32), out)
    x = np.zeros(d)
    x[: len(scan)] = scan
    for block in range(n_blocks):
        first = hadamard @ (signs[block] * x)
        expected = scale[block] * (hadamard @ (gaussian[block] * first[permutation[block]]))
        np.testing.assert_allclose(out[block * d : (block + 1) * d], expected, rtol=1e-4, atol=1e-3)


def test_equal_compute_gives_each_learner_the_same_cpu_budget_and_judges_by_the_rule():
    from benchmarks import equal_compute

    budget = 0.5
    # in a process of its own, as the script runs: CPU time is the process's, and earlier tests' threads add to it
    code = (
        "import json; from benchmarks import equal_compute; "
        f"print(json.dumps(equal_compute.measure(('CartPole-v1',), n_seeds=2, cpu_seconds={budget}, eval_episodes=1)))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    result = json.loads(run.stdout.strip().splitlines()[-1])
    task = result["tasks"]["CartPole-v1"]
    assert result["seeds"] == [0, 1] and set(task["runs"]) == {"HDCQ", "DQN"} and set(task["references"]) == {"random"}
    for runs in task["runs"].values():
        # stopped at the first step past the budget (or at its learn() total, reached first); a round of gradient
        # steps under way when it passes finishes first (rl-zoo's CartPole DQN: 128 of them every 256 steps), so the
        # overshoot is at most about one round
        for run in runs:
            assert (budget <= run["cpu_s"] or run["steps"] >= run["total_timesteps"]) and run["cpu_s"] < budget + 3.0
            assert run["steps"] > 0
    hdcq_steps = {run["steps"] for run in task["runs"]["HDCQ"]}
    lines = equal_compute.checks(result)
    assert lines[0].startswith("CartPole-v1: HDCQ vs DQN after 0.5 CPU-s each: **level**")  # two seeds of 1 episode
    assert len(lines) == 3 and all("learned" in line for line in lines[1:]) and min(hdcq_steps) > 0
    # each run's learn() total is the steps its learner reached in the budget on the calibration seed, so its
    # schedules run their course; results from before (no total: 10M steps, epsilon never decayed) say so
    assert not equal_compute.schedules_stretched(result) and "exploring" not in lines[0]
    for runs in task["runs"].values():
        assert len({run["total_timesteps"] for run in runs}) == 1 and runs[0]["total_timesteps"] > 0
    for runs in task["runs"].values():
        for run in runs:
            del run["total_timesteps"]
    assert equal_compute.schedules_stretched(result) and "both still exploring" in equal_compute.checks(result)[0]
    with pytest.raises(ValueError, match="cpu_seconds must be a finite number > 0"):
        equal_compute.measure(("CartPole-v1",), cpu_seconds=0.0)
    with pytest.raises(ValueError, match="sealed for the final report"):
        equal_compute.measure(("CartPole-v1",), n_seeds=101, cpu_seconds=1.0)
