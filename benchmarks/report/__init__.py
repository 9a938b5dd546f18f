"""
The paper's evaluation (section V, Figures 5 and 6) on our simulator: writes RESULTS.md and its PNG
figures, every number from runs made by this script.

    python -m benchmarks.report --final               # the "short" budget (under 2 h) on sealed seeds, clean tree
    python -m benchmarks.report --budget tiny --out /tmp/report   # a smoke run on tuning seeds (the tests use it)
    python -m benchmarks.report --final --parts per,maps --resume   # redo some parts, reuse the others' results

Parts: ``il`` (Fig. 5a imitation, 6a ablations), ``il_fresh`` (the il part's per-task HDC-IL and BC on AVO and
TRA again, on ten seeds after the report's: the targets on those seeds and on all fifteen), ``experts`` (how
predictable the AVO and TRA experts' labels are, and what bounds imitation there: ``benchmarks/expert_predictability.py``),
``ablations`` (HDC-IL against kappa, bandwidth, episodes and mining, and on held-out bearings:
``benchmarks/ablation_sweeps.py``), ``rl`` (Fig. 5b: HDCQ and DQN with the paper's
3x512 MLP on AVO, TRA, NAV1 and NAV2 on a fixed map; ``--budget full`` runs it on 10 seeds at the same
steps), ``nav2`` (HDCQ and DQN on both NAV2s at the rl part's
budget, drawn maps through the map curriculum of ``envs/curriculum.py``), ``nav2_ceiling``
(what hand-written policies score on NAV2: ``benchmarks/nav2_ceiling.py``), ``nav2_long`` (HDCQ on drawn
maps at five times that budget), ``efficiency`` (Fig. 5c: IL training time, RL
minibatch update time, decision latency), ``robot`` (the exported controller file: decision time,
size, load time, memory), ``categorical`` (GridNav-v0 as MultiDiscrete: HDC-IL with both encodings
against BC), ``per`` (Fig. 6: prioritized against uniform replay on
the fixed-map NAV2 at a longer budget), ``per_sparse`` (the same runs without reward shaping),
``maps`` (Fig. 6b-e: fixed-map NAV2 policy maps of HDCQ
with and without PER after several budgets; needs ``per``), ``classic`` (CartPole-v1, Acrobot-v1,
MountainCar-v0 at rl-zoo's step budgets, a section per task; not in the short budget; ``--classic-tasks`` picks
some, and the sections of the others stay as they stand), ``equal_compute`` (HDCQ against DQN after the
same CPU-seconds on one thread each, on the rl part's four LiDAR tasks, CartPole and Acrobot:
``benchmarks/equal_compute.py``; not in the short budget),
``acrobot_readout`` (can HDCQ's hypervectors hold DQN's Acrobot policy: ``benchmarks/acrobot_readout.py``;
not in the short budget).
Every part follows the
protocol of :mod:`sb3_hdc.evaluation`: reference rows (always stop, random), sealed seeds from
``FIRST_SEED`` under ``--final`` alone (on a clean tree; ``benchmarks/sealed_seeds.json`` keeps which seeds each part
spent on which code, from the moment the command starts), tuning seeds from 0 otherwise, 95% Student-t intervals over
seeds. A final part keeps each finished training run in ``OUT/results/report/unfinished/PART/`` until the part is saved:
cut off (a session's end, a kill), it resumes on the same seeds, with the same command, where it stopped. Each part's raw
results go to ``OUT/results/report/PART.json`` (``--resume`` reuses them; git keeps them, checkpoints
aside, so a clone can re-render and resume from the parts saved since they were kept); the section of
a part neither redone nor saved there (parts made before that) stays in RESULTS.md as it stands, with
its own provenance line.
"""

import os

# numpy's BLAS on one thread before numpy loads: the latency rows compare one-thread decisions, and the two
# training workers share the two cores (torch's threads are set per job, not by this)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
