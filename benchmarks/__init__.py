"""
The benchmark scripts of the checkout (not part of the installed package). Run one from the repository root as
``python -m benchmarks.NAME [args]``, or as ``sb3-hdc bench NAME [args]`` (``sb3-hdc bench list`` shows them all);
each writes its figures to ``benchmarks/results/NAME.json``.

- ``memory``: bytes per stored transition of the prioritized HDC buffer
- ``per_cost``: prioritized sample + priority update against SB3's uniform replay
- ``train_step``: one ``train()`` gradient step, HDCQ against DQN's MLPs
- ``latency``: single-thread decision latency for one new scan, HDC against the 3x512 MLP
- ``controller``: the robot's exported controller file: decision time, size, load time, memory
- ``busy_machine``: HDCQ's training speed idle and beside another CPU-bound process
- ``env_speed``: env steps per second, vectorized LiDAR against pymunk per-ray queries
- ``experts``: success of the scripted experts
- ``imitation_quality``: HDC imitation against behaviour cloning and single-pass HDC, with the ablations
- ``imitation_speed``: imitation training time, HDC-IL against BC
- ``pivot_structure``: HDC-IL accuracy with dense and with permuted pivots
- ``sweep``: hand sweep of hyperparameters around a zoo-config entry
- ``report``: the paper's evaluation, written as ``RESULTS.md`` with its figures
- ``common``: the shared pieces (timing, the LiDAR-shaped env, result files)

This file imports nothing: ``python -m benchmarks.NAME`` runs it first, and scripts such as ``latency`` set
``OPENBLAS_NUM_THREADS`` before numpy loads.
"""
