"""
The report's parts, one module each: ``run(budget, context)`` makes its results (a JSON-able dict, saved as
``results/report/PART.json``), ``checks`` (where it has them) says its verdicts, and ``section(parts, figures)``
renders its section of RESULTS.md from the saved results alone.
"""

from types import ModuleType

from benchmarks.report.parts import (
    ablations,
    acrobot_readout,
    categorical,
    classic,
    efficiency,
    equal_compute,
    experts,
    il,
    il_fresh,
    maps,
    nav2,
    nav2_ceiling,
    nav2_long,
    per,
    per_sparse,
    real_logs,
    rl,
    robot,
)

#: each part's module, in the order of :data:`benchmarks.report.budgets.PARTS` (the order the parts run and their
#: sections stand)
PART_MODULES: dict[str, ModuleType] = {
    "il": il,
    "il_fresh": il_fresh,
    "experts": experts,
    "ablations": ablations,
    "rl": rl,
    "nav2": nav2,
    "nav2_ceiling": nav2_ceiling,
    "nav2_long": nav2_long,
    "efficiency": efficiency,
    "robot": robot,
    "categorical": categorical,
    "per": per,
    "per_sparse": per_sparse,
    "maps": maps,
    "classic": classic,
    "equal_compute": equal_compute,
    "acrobot_readout": acrobot_readout,
    "real_logs": real_logs,
}
