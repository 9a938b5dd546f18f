"""benchmarks/dim_sweep.py: its settings and the sealed seeds it refuses."""

import pytest

from benchmarks import dim_sweep


def test_a_setting_is_merged_into_a_config_entrys_policy_kwargs():
    base = {"dim": 10_000, "history": 3, "encoder_kwargs": {"bandwidth": 0.5}}
    kwargs = dim_sweep.policy_kwargs("permuted-4096", base)
    assert kwargs == {"dim": 4096, "history": 3, "encoder_kwargs": {"bandwidth": 0.5, "pivot_structure": "permuted"}}
    assert base["dim"] == 10_000 and "pivot_structure" not in base["encoder_kwargs"]  # the entry is not changed
    with pytest.raises(ValueError, match="STRUCTURE-D"):
        dim_sweep.parse_setting("sparse-4096")


@pytest.mark.parametrize("argv", [["--seeds", "0,100"], ["--settings", "dense-abc"]])
def test_sealed_seeds_and_bad_settings_are_refused_before_anything_runs(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        dim_sweep.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "sealed" in err or "STRUCTURE-D" in err
