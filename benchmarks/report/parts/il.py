"""Imitation (Fig. 5a) and its ablations (Fig. 6a): HDC-IL's rows, BC and the references on the LiDAR tasks."""

from pathlib import Path

import numpy as np

from benchmarks import expert_predictability as predictability_bench
from benchmarks import imitation_quality as il_bench
from benchmarks.report.budgets import PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, keyword_text, prose, section_head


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
    margin_text = "" if margin is None else prose("il_stop_margin", nearest_return_row=il_bench.NEAREST_RETURN, margin=margin)
    per_task = protocol.get("per_task_settings")
    per_task_text = (
        ""
        if not per_task
        else prose(
            "il_per_task",
            per_task_row=il_bench.PER_TASK,
            settings="; ".join(
                f"{task} `policy_kwargs={setting['policy_kwargs']}` acting by `stop_when_unsure` with margin "
                f"{setting['stop_margin']}"
                for task, setting in per_task.items()
            ),
        )
    )
    return prose(
        "il_nearest_return",
        nearest_return_row=il_bench.NEAREST_RETURN,
        policy=policy,
        margin_text=margin_text,
        per_task_text=per_task_text,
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
    return prose("il_tra_change", arguments=arguments, variant=f", this part's '{variant}'. " if variant else ". ")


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
        prose(
            "il",
            episodes=", ".join(
                f"{task} {n} training / {protocol.get('test_episodes', {}).get(task, '?')} test"
                for task, n in protocol.get("episodes", {}).items()
            ),
            env_arguments="".join(
                f"; {task} with `{keyword_text(kwargs)}`" for task, kwargs in protocol.get("env_kwargs", {}).items() if kwargs
            ),
            closed_loop_episodes=protocol.get("closed_loop_episodes", "?"),
            nearest_return=nearest_return_text(protocol),
        ),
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
