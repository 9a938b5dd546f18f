"""
The seeds of the benchmarks, in a module that imports nothing, so that the report and the scripts it
runs can all take them from here.
"""

#: The report's seeds start here: no hyperparameter of zoo_configs/ was chosen on them (the hand probes used 0 and 1);
#: tuning runs take seeds below it.
FIRST_SEED = 100


def check_tuning_seeds(seeds: list[int] | tuple[int, ...]) -> list[int]:
    """
    The seeds of a tuning or probing run, refused from ``FIRST_SEED`` on: those are sealed for the final report.

    :raises ValueError: naming the sealed seeds and what is accepted
    """
    seeds = [int(seed) for seed in seeds]
    sealed = [seed for seed in seeds if seed >= FIRST_SEED]
    if not seeds or sealed or any(seed < 0 for seed in seeds):
        raise ValueError(
            f"seeds {seeds} refused: tuning and probing runs take seeds in 0..{FIRST_SEED - 1}; "
            f"seeds from {FIRST_SEED} on are sealed for the final report"
        )
    return seeds
