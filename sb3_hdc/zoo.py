"""
Run rl-zoo3 with the HDC algorithms registered (rl-zoo3 has no plugin mechanism).

.. code-block:: bash

    pip install "sb3-hdc[zoo]"
    python -m sb3_hdc.zoo train --algo hdcq --env CartPole-v1 -conf zoo_configs/hdcq.yml
    python -m sb3_hdc.zoo enjoy --algo hdcq --env CartPole-v1 -f logs/

Everything after ``train`` / ``enjoy`` goes to rl-zoo3's own command line.
"""

import sys

from sb3_hdc.hdcq import HDCQ

ALGOS = {"hdcq": HDCQ}


def register() -> None:
    """Add the HDC algorithms to rl-zoo3's algorithm table."""
    try:
        import rl_zoo3
    except ImportError as error:  # pragma: no cover - depends on the optional extra
        raise ImportError('rl-zoo3 is not installed: pip install "sb3-hdc[zoo]"') from error
    rl_zoo3.ALGOS.update(ALGOS)
    import rl_zoo3.utils

    rl_zoo3.utils.ALGOS.update(ALGOS)


def main(argv: list[str] | None = None) -> None:
    """``python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments]``."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in ("train", "enjoy"):
        raise SystemExit("usage: python -m sb3_hdc.zoo {train,enjoy} [rl-zoo3 arguments, e.g. --algo hdcq --env CartPole-v1]")
    register()
    sys.argv = [f"rl_zoo3 {argv[0]}", *argv[1:]]
    if argv[0] == "train":
        import rl_zoo3.train

        rl_zoo3.train.train()
    else:
        import rl_zoo3.enjoy

        rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
