"""
The seeds of the benchmarks, in a module that imports nothing of the project, so that the report and the scripts
it runs can all take them from here.

Seeds from :data:`FIRST_SEED` on are **sealed**: only the final report (``python -m benchmarks.report --final``, on a
clean tree) runs them. Every other run (a script run on its own, a probe, a tuning sweep, the report without
``--final``) takes seeds below it: :func:`first_seed` is 0 there, and :func:`check_tuning_seeds` refuses sealed ones.
"""

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

#: The sealed seeds start here: no hyperparameter may be chosen on them; tuning and probing runs take seeds below it.
FIRST_SEED = 100

_first_seed = 0  # the first seed of the runs this process makes: 0 unless the final report unsealed a range


def first_seed() -> int:
    """The first seed of a report part's or a script's runs: 0 (tuning seeds), or, inside :func:`sealed`, the
    sealed range's first seed."""
    return _first_seed


@contextmanager
def sealed(first: int) -> Iterator[None]:
    """
    Runs the block on sealed seeds from ``first`` on (``first >= FIRST_SEED``): for ``benchmarks.report --final``
    alone, which checks the tree is clean and records which sealed seeds each configuration has spent.
    """
    global _first_seed
    if isinstance(first, bool) or not isinstance(first, int) or first < FIRST_SEED:
        raise ValueError(f"sealed runs start at a seed >= {FIRST_SEED}, got {first!r}")
    previous, _first_seed = _first_seed, first
    try:
        yield
    finally:
        _first_seed = previous


def check_tuning_seeds(seeds: Sequence[int]) -> list[int]:
    """
    The seeds of a tuning or probing run, refused from ``FIRST_SEED`` on: those are sealed for the final report.

    :raises ValueError: naming the sealed seeds and what is accepted
    """
    seeds = [int(seed) for seed in seeds]
    sealed_seeds = [seed for seed in seeds if seed >= FIRST_SEED]
    if not seeds or sealed_seeds or any(seed < 0 for seed in seeds):
        raise ValueError(
            f"seeds {seeds} refused: tuning and probing runs take seeds in 0..{FIRST_SEED - 1}; "
            f"seeds from {FIRST_SEED} on are sealed for the final report (python -m benchmarks.report --final)"
        )
    return seeds


def run_seeds(n: int, offset: int = 0) -> list[int]:
    """
    ``n`` consecutive seeds from :func:`first_seed` ``+ offset``: the report's seeds inside :func:`sealed`, tuning
    seeds (checked by :func:`check_tuning_seeds`) everywhere else.
    """
    seeds = [first_seed() + offset + i for i in range(n)]
    return seeds if first_seed() >= FIRST_SEED else check_tuning_seeds(seeds)
