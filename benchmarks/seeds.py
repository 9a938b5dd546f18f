"""
The seeds of the benchmarks, in a module that imports nothing, so that the report and the scripts it
runs can all take them from here.
"""

#: The report's seeds start here: no hyperparameter of zoo_configs/ was chosen on them (the hand probes used 0 and 1);
#: tuning runs take seeds below it.
FIRST_SEED = 100
