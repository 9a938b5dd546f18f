"""
The benchmark scripts of the checkout: the lab's, not part of the installed package, which depends on
none of them. Run one from the repository root as ``python -m benchmarks.NAME [args]``;
``python -m benchmarks`` lists them, each with the first line of its docstring. Each writes its figures
to ``benchmarks/results/NAME.json``; ``report`` writes ``RESULTS.md`` with its figures, from the others.

The modules that are no scripts: ``common`` (timing, the LiDAR-shaped env, result files) and
``seeds`` (the report's seeds, ``FIRST_SEED`` on; it imports nothing, so that every script can take
them without an import cycle through the report).

This file imports nothing: ``python -m benchmarks.NAME`` runs it first, and scripts such as ``latency`` set
``OPENBLAS_NUM_THREADS`` before numpy loads.
"""
