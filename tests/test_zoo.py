import pytest

from sb3_hdc import HDCQ

pytest.importorskip("rl_zoo3")


def test_rl_zoo_trains_and_saves_hdcq(tmp_path):
    from pathlib import Path

    from sb3_hdc.zoo import main

    config = Path(__file__).parent.parent / "zoo_configs" / "hdcq.yml"
    main(
        [
            "train",
            "--algo",
            "hdcq",
            "--env",
            "CartPole-v1",
            "-conf",
            str(config),
            "-n",
            "300",
            "-f",
            str(tmp_path),
            "--seed",
            "0",
        ]
    )
    saved = tmp_path / "hdcq" / "CartPole-v1_1" / "CartPole-v1.zip"
    model = HDCQ.load(saved)
    assert model.policy.encoder.dim == 2048 and model.lr_schedule(1.0) == 0.2


def test_zoo_usage_error():
    from sb3_hdc.zoo import main

    with pytest.raises(SystemExit, match="usage"):
        main(["fly"])
