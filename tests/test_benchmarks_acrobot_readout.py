import pytest
import torch as th

from benchmarks import acrobot_readout


def test_ridge_readout_recovers_a_linear_q_function_and_shrinks_with_the_ridge():
    gen = th.Generator().manual_seed(0)
    encodings = th.randn(50, 200, generator=gen)
    true_a = th.randn(3, 200, generator=gen)
    q = encodings @ true_a.T
    fitted = acrobot_readout.ridge_readout(encodings, q, 1e-8)
    assert th.allclose(encodings @ fitted.T, q, atol=1e-3)
    assert acrobot_readout.ridge_readout(encodings, q, 100.0).norm() < fitted.norm()
    with pytest.raises(ValueError, match="ridge must be > 0"):
        acrobot_readout.ridge_readout(encodings, q, 0.0)


def test_readout_run_scores_the_teacher_and_the_readout_on_the_same_episodes(capsys):
    result = acrobot_readout.main(["--dqn-steps", "200", "--episodes", "2", "--eval-episodes", "1"])
    assert set(result["scores"]) == {"DQN (the teacher)", "read-out of DQN's Q on HDCQ's hypervectors"}
    assert all(len(scores) == 1 for scores in result["scores"].values())
    # the ridge is the one whose held-out agreement is best, and the read-out carries DQN's Q: better than its mean on
    # held-out states (R^2 0.32 when written) and most of its greedy actions (88% of 3 actions when written)
    by_ridge = result["agreement_by_ridge"]
    assert result["ridge"] in acrobot_readout.RIDGES and set(by_ridge) == {str(r) for r in acrobot_readout.RIDGES}
    assert result["agreement"] == by_ridge[str(result["ridge"])] == max(by_ridge.values())
    assert result["held_out_r2"] > 0.1 and result["agreement"] > 0.6
    assert result["dim"] == 4096 and result["samples"] > 2  # HDCQ's entry's encoder
    assert "| read-out of DQN's Q on HDCQ's hypervectors |" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="at least 2"):
        acrobot_readout.main(["--dqn-steps", "10", "--episodes", "1"])
