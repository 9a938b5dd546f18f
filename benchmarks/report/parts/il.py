"""Imitation (Fig. 5a) and its ablations (Fig. 6a): HDC-IL's rows, BC and the references on the LiDAR tasks."""

from pathlib import Path

import numpy as np

from benchmarks import expert_predictability as predictability_bench
from benchmarks import imitation_quality as il_bench
from benchmarks.report.budgets import PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, keyword_text, section_head


def run(budget: dict, context: Context) -> dict:
    workers = context.workers
    result = il_bench.run(
        budget["il_tasks"],
        seeds_of(budget),
        budget["il_epochs"],
        budget["il_episodes"],
        budget["il_closed_loop"],
        test_episodes=budget["il_test_episodes"],
        workers=workers,
    )
    return {k: result[k] for k in ("runs", "mean", "checks", "table", "protocol")}


def nearest_return_text(protocol: dict) -> str:
    """What the IL table's 'HDC-IL nearest return' row is, with the setting its run used ('' for runs without it)."""
    policy = protocol.get("nearest_return_policy")
    if policy is None:
        return ""
    margin = protocol.get("nearest_return_stop_margin")
    margin_text = (
        ""
        if margin is None
        else f"'{il_bench.NEAREST_RETURN} stop margin {margin}' is HDC-IL with the same encoder acting by "
        f"`stop_when_unsure` (stop unless the best action beats stop by {margin} of its similarity; one margin "
        "for every task, chosen on tuning seeds 0-2 by `python -m benchmarks.nearest_return_tuning --stop-margins ...`). "
    )
    per_task = protocol.get("per_task_settings")
    per_task_text = (
        ""
        if not per_task
        else f"'{il_bench.PER_TASK}' is the issue's one configuration per task: "
        + "; ".join(
            f"{task} `policy_kwargs={setting['policy_kwargs']}` acting by `stop_when_unsure` with margin "
            f"{setting['stop_margin']}"
            for task, setting in per_task.items()
        )
        + " ('nearest+circular' is `NearestAndCircularEncoder`: the nearest-return and the circular encodings side by "
        "side, so the read-out adds a term of the closest return to a term of the walls). Each chosen on tuning seeds "
        "0-2 by `python -m benchmarks.nearest_return_tuning --stop-margins 0,0.1,0.15,0.2,0.25,0.3,0.35,0.5 --policies "
        "nearest,nearest+circular`: per task the smallest margin meeting BC's targets, and of the two settings the one "
        "further ahead of the majority class; what each margin trades there, BC's negative-aware target against the "
        "majority class + 5 points, is plotted in [il_per_task_front.png](figures/il_per_task_front.png) (the table: "
        "`benchmarks/sweeps/il-per-task-margins.csv`). TRA's margin was then set on a finer grid where that front "
        "crosses BC's target (`--tasks LidarTrack-v0 --stop-margins 0,0.1,0.15,0.16,0.17,0.18,0.19,0.2,0.25 --policies "
        "nearest`: [il_tra_fine_margins_front.png](figures/il_tra_fine_margins_front.png)), and AVO's the same way "
        "(`--tasks LidarAvoid-v0 --stop-margins 0.2,0.21,0.22,0.23,0.24,0.25 --policies nearest+circular`, the table "
        "`benchmarks/sweeps/il-avo-fine-margins.csv`); a narrower kernel "
        "(bandwidth 8), level at margin 0 and higher on negative-aware accuracy there, met BC's targets only at margin "
        "0.5 and lost ([il_tra_bandwidth_front.png](figures/il_tra_bandwidth_front.png)). "
    )
    return (
        f"'{il_bench.NEAREST_RETURN}' (LiDAR tasks) is HDC-IL with the nearest-return encoder (ours, not the paper's: "
        f"each scan by the range and bearing of its closest return; `policy_kwargs={policy}`, one setting for every "
        "task, chosen on tuning seeds 0-2 by `python -m benchmarks.nearest_return_tuning`) instead of the circular "
        "encoding; the other HDC-IL rows use the circular encoding. " + margin_text + per_task_text
    )


#: the experts part's rows that show what negative-aware accuracy a policy that moves can reach
NEGATIVE_AWARE_SCALE = ("noise-free expert, current state", "MLP on the scan's closest return", "BC (3x512)", "always stop")


def experts_variant_of(task: str, env_kwargs: dict) -> str | None:
    """The experts part's variant that runs ``task`` as the IL part does: the same env arguments and the task's own
    expert (None where there is none)."""
    return next(
        (
            name
            for name, (variant_env, expert, factor) in predictability_bench.VARIANTS.items()
            if variant_env == env_kwargs and not expert and factor == 1
        ),
        None,
    )


def tra_change_text(env_kwargs: dict | None) -> str:
    """The experts section's sentence on the IL section's TRA where that section runs it with env arguments ('' where
    it runs TRA as registered, or has not run it)."""
    if not env_kwargs:
        return ""
    variant = experts_variant_of("LidarTrack-v0", env_kwargs)
    arguments = keyword_text(env_kwargs)
    return (
        "**And for TRA:** as demonstrated (three people walking), BC stops almost everywhere, so its negative-aware "
        "accuracy is always-stop's and above the noise-free expert's on the current state, and 'HDC-IL >= BC - 2 points' "
        f"asks HDC-IL to do nothing too; the first section runs TRA with `{arguments}` (`imitation_quality.TASK_KWARGS`)"
        + (f", this part's '{variant}'. " if variant else ". ")
    )


def negative_aware_scale(experts: dict, env_kwargs: dict[str, dict] | None = None) -> list[str]:
    """
    For reading the IL section's negative-aware targets: the negative-aware and plain accuracy of the
    noise-free expert on the current state, the closest-return MLP, BC and always-stop on the experts
    part's episodes of each task as the IL part runs it (``env_kwargs``, per task; default: as registered, the
    'as demonstrated' variant); means over its seeds, [] where the part lacks them.
    """
    lines = []
    tasks = {task for runs in experts.get("runs", {}).values() for task in runs}
    for task in sorted(tasks):
        variant = experts_variant_of(task, (env_kwargs or {}).get(task, {}))
        runs = experts.get("runs", {}).get(variant, {}).get(task)
        if not runs:
            continue
        cells = []
        for name in [n for n in NEGATIVE_AWARE_SCALE if all(n in run["rows"] for run in runs)]:
            row = {
                k: np.mean([run["rows"][name].get(k, np.nan) for run in runs]) for k in ("negative_aware_accuracy", "accuracy")
            }
            cells.append(f"{name} {100 * row['negative_aware_accuracy']:.1f}% ({100 * row['accuracy']:.1f}% plain)")
        if cells:
            lines.append(
                f"{task}, for scale ('{variant}' episodes of the experts part below, {len(runs)} seeds): negative-aware "
                f"accuracy of {'; '.join(cells)}"
            )
    return lines


def fig_il(il: dict, figures: Path) -> list[str]:
    tasks = list(il["mean"])
    seeds = len(next(iter(next(iter(il["runs"].values())).values())))
    methods = ["HDC-IL", *il_bench.NEAREST_RETURN_ROWS, il_bench.PER_TASK, "BC (3x512)", "single-pass HDC"]
    il_bench.plot(
        il["runs"],
        tasks,
        seeds,
        figures / "fig5a_imitation.png",
        [m for m in methods if any(m in il["runs"][t] for t in tasks)],
    )
    il_bench.plot(
        il["runs"], tasks, seeds, figures / "fig6a_ablations.png", ["HDC-IL", "HDC-IL no circular", "HDC-IL no mining"]
    )
    return ["fig5a_imitation.png", "fig6a_ablations.png"]


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    il = {**parts["il"], **il_bench.summarize(parts["il"]["runs"])}  # the text of today's checks, from the saved runs
    fig_il(il, figures)
    protocol = il.get("protocol", {})
    text += [
        *section_head(PART_HEADINGS["il"], il),
        "Scripted experts' demonstrations (`sb3_hdc.envs.experts`): the same training episodes, "
        "validation split (10% of them) "
        "and seeds for every method, and separate test episodes from other seeds ("
        + ", ".join(
            f"{task} {n} training / {protocol.get('test_episodes', {}).get(task, '?')} test"
            for task, n in protocol.get("episodes", {}).items()
        )
        + " episodes"
        + "".join(
            f"; {task} with `{keyword_text(kwargs)}`" for task, kwargs in protocol.get("env_kwargs", {}).items() if kwargs
        )
        + f"). Accuracies on the test episodes; closed-loop score: the learned policy driving its env for "
        f"{protocol.get('closed_loop_episodes', '?')} episodes (steps survived on AVO/TRA, return on the others). "
        "'majority class' predicts the training demonstrations' most frequent action everywhere, 'always stop' the "
        "stop action, 'random' a uniform draw. "
        + nearest_return_text(protocol)
        + "Negative-aware accuracy counts 'stop' as correct for any label, so "
        "always-stop scores 100% on it: read it next to plain accuracy and the closed-loop score. Values: mean over "
        "seeds [95% Student-t interval].",
        "",
        "![Fig. 5a](figures/fig5a_imitation.png)",
        "",
        "![Fig. 6a](figures/fig6a_ablations.png)",
        "",
        il["table"],
        *[f"- {c}" for c in il["checks"]],
        *[f"- {line}" for line in negative_aware_scale(parts.get("experts", {}), protocol.get("env_kwargs"))],
        "",
    ]
    return text
