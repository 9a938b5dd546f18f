"""What the parts share: training jobs in worker processes, reference rows, verdict lines and a section's head."""

import hashlib
import json
import string
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from benchmarks.report.budgets import CLASSIC_VARIANTS, DEFAULT_EVALUATIONS, THRESHOLDS
from sb3_hdc import evaluation
from sb3_hdc.experiment import plot_learning_curves, reference_runs, run_jobs, summary_table

#: the report's prose, one markdown file per passage, with ``$name`` where a value goes (:func:`prose`)
TEMPLATES = Path(__file__).resolve().parent / "templates"


def prose(name: str, **values: Any) -> str:
    """
    The text of ``templates/NAME.md`` (less its last newline) with ``values`` in its ``$name`` places
    (:class:`string.Template`: every place must get a value, and ``$$`` is a dollar sign).
    """
    return string.Template((TEMPLATES / f"{name}.md").read_text().removesuffix("\n")).substitute(values)


@dataclass(frozen=True)
class Context:
    """
    What a part's ``run`` may need beside its budget.

    :param out: where RESULTS.md, ``figures/`` and ``results/report/`` go
    :param workers: training processes at a time (one thread each; default 2)
    :param parts: the parts run or loaded before it (efficiency reads the il part's runs, maps the per part's
        checkpoints)
    :param classic_variants: the classic part's learners to train (default both, HDCQ and DQN)
    :param resume: ``--resume``: the classic part keeps its saved results' other variants' runs
        (``out/results/report/classic.json``)
    :param real_logs: the folder of the real_logs part's files (default None: none found, the part says so)
    :param cache: where the part keeps each finished training run until the part is saved (default None: nowhere),
        so that a final part cut off resumes where it stopped (:func:`run_pool`)
    """

    out: Path = Path(".")
    workers: int = 2
    parts: dict = field(default_factory=dict)
    classic_variants: tuple[str, ...] = CLASSIC_VARIANTS
    resume: bool = False
    real_logs: str | None = None
    cache: Path | None = None


def run_pool(
    jobs: list[dict], workers: int, cache: Path | None = None, work: Callable[[dict], dict] | None = None
) -> list[dict]:
    """
    Run training jobs (``work``, default ``experiment.run_job``) through :func:`sb3_hdc.experiment.run_jobs`, in
    ``workers`` processes of one thread each, their results in the jobs' order. With a ``cache`` folder each run is
    kept there under a hash of its job the moment it finishes, and a job found there is not trained again: a part that
    was cut off (a session's end, a killed process) resumes where it stopped. The cache is only as good as the code it
    ran on: the report keeps one per final part, under one configuration.
    """
    results: list[dict | None] = [cached_run(cache, job) for job in jobs]
    todo = [i for i, result in enumerate(results) if result is None]
    if len(todo) < len(jobs):
        print(f"{len(jobs) - len(todo)} of {len(jobs)} runs kept from {cache}")

    def finished(k: int, result: dict) -> None:
        results[todo[k]] = result
        if cache is not None:
            keep_run(cache, jobs[todo[k]], result)

    run_jobs([jobs[i] for i in todo], workers, work=work, on_finished=finished)
    return results  # type: ignore[return-value]


def _plain(value: Any) -> Any:
    """JSON for what a job or a run holds beside JSON's own types: paths as text, numpy numbers as floats."""
    return str(value) if isinstance(value, Path) else float(value)


def job_key(job: dict) -> str:
    """A training job's name in a run cache: a hash of its arguments."""
    return hashlib.sha1(json.dumps(job, sort_keys=True, default=_plain).encode()).hexdigest()[:16]


def cached_run(cache: Path | None, job: dict) -> dict | None:
    """The run of ``job`` kept in ``cache`` (:func:`run_pool`), or None."""
    path = None if cache is None else cache / f"{job_key(job)}.json"
    if path is None or not path.is_file():
        return None
    kept = json.loads(path.read_text())
    return kept["result"] if kept.get("job") == json.loads(json.dumps(job, default=_plain)) else None


def keep_run(cache: Path, job: dict, result: dict) -> None:
    """Write one finished run into ``cache`` (whole or not at all: a run cut off while written is trained again)."""
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"{job_key(job)}.json"
    partial = path.with_suffix(".partial")
    partial.write_text(json.dumps({"job": job, "result": result}, default=_plain))
    partial.replace(path)


def group(runs: list[dict]) -> dict[str, dict[str, list[dict]]]:
    """Runs by env id, then variant."""
    grouped: dict[str, dict[str, list[dict]]] = {}
    for run in runs:
        grouped.setdefault(run["env_id"], {}).setdefault(run["variant"], []).append(run)
    return grouped


def is_sealed(part: dict) -> bool:
    """Whether a saved part is the final report's, on sealed seeds (``report --final``, clean tree)."""
    return bool(part.get("made_by", {}).get("sealed"))


def training_jobs(
    steps_by_task: dict[str, int], variants: list[str], seeds: list[int], eval_episodes: int, evaluations: dict[str, int]
) -> list[dict]:
    """Jobs for :func:`run_pool`: every task, variant and seed, scored ``evaluations[task]`` times over the budget."""
    return [
        dict(
            variant=variant,
            env_id=task,
            timesteps=steps,
            seed=seed,
            eval_freq=max(steps // evaluations.get(task, DEFAULT_EVALUATIONS), 1),
            eval_episodes=eval_episodes,
            threshold=THRESHOLDS.get(task),
        )
        for task, steps in steps_by_task.items()
        for variant in variants
        for seed in seeds
    ]


def references_of(tasks: list[str], seeds: list[int], eval_episodes: int) -> dict[str, dict[str, list[dict]]]:
    """The do-nothing and random policies on each task, on every run's evaluation episodes."""
    return {task: reference_runs(task, seeds, eval_episodes) for task in tasks}


def keyword_text(kwargs: dict) -> str:
    """Keyword arguments as a call writes them: ``n_people=1, arena=12.0``."""
    return ", ".join(f"{k}={v!r}" for k, v in kwargs.items())


def seeds_text(seeds: list[int]) -> str:
    """``100-114`` for consecutive seeds, else the list."""
    consecutive = len(seeds) > 1 and seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    return f"{seeds[0]}-{seeds[-1]}" if consecutive else str(seeds)


def fig_rl(grouped: dict, references: dict, figures: Path, name: str) -> None:
    tasks = list(grouped)
    figure, axes = plt.subplots(2, len(tasks), figsize=(4.6 * len(tasks), 7.5), squeeze=False)
    for i, task in enumerate(tasks):
        plot_learning_curves(
            grouped[task], task, figures / name, axes=(axes[0, i], axes[1, i]), references=references.get(task)
        )
    figure.tight_layout()
    figure.savefig(figures / name, dpi=100)
    plt.close(figure)


def mean_of(runs: list[dict], key: str) -> float:
    """Mean of one figure over the seeds' runs."""
    return float(np.mean([run[key] for run in runs]))


def finals(runs: list[dict]) -> list[float]:
    return [run["final_score"] for run in runs]


def against_do_nothing(name: str, runs: list[dict], references: dict[str, list[dict]]) -> str:
    """The claim against the reference policies: ``learned`` only when ahead of every one of them (final scores)."""
    if not references:
        return f"{name}: no reference policy"
    claim, said = evaluation.learned_verdict(finals(runs), {ref: finals(ref_runs) for ref, ref_runs in references.items()})
    detail = "; ".join(
        f"{said[reference]} of {reference} ({evaluation.format_interval(finals(runs))} vs "
        f"{evaluation.format_interval(finals(ref_runs))})"
        for reference, ref_runs in references.items()
    )
    return f"{name} {claim}: {detail}"


def steps_to_threshold(runs: list[dict], threshold: float) -> str:
    reached = [evaluation.first_step_at(r["steps"], r["scores"], threshold) for r in runs]
    hit = [step for step in reached if step is not None]
    return f"{np.median(hit):,.0f} steps (median of {len(hit)}/{len(runs)} seeds)" if hit else f"never (0/{len(runs)} seeds)"


def updates_per_step(runs: list[dict]) -> float:
    return float(np.mean([r["updates_total"] / r["steps"][-1] for r in runs]))


def curves_section(
    part: dict, figures: Path, heading: str, figure: str, alt: str, description: str, checks: Callable[[dict, dict], list[str]]
) -> list[str]:
    """A report section of learning curves: figure, the method's description, one table per task, check lines."""
    grouped = group(part["runs"])
    references = part.get("references", {})
    fig_rl(grouped, references, figures, figure)
    tables = [summary_table(variants, task, references.get(task), THRESHOLDS.get(task)) for task, variants in grouped.items()]
    return [
        *section_head(heading, part),
        description,
        "",
        f"![{alt}](figures/{figure})",
        "",
        *tables,
        *[f"- {line}" for line in checks(grouped, references)],
        "",
    ]


def section_head(heading: str, part: dict) -> list[str]:
    """The lines that open a part's section of RESULTS.md: its heading and how the part was made."""
    return [f"## {heading}", "", provenance(part), ""]


def provenance(part: dict) -> str:
    """The line under each section: the command, budget, seeds and date that made its numbers."""
    made = part.get("made_by", {})
    minutes = made.get("minutes", float("nan"))
    return (
        f"*Made by `{made.get('command', '?')}` (budget `{made.get('budget', '?')}`, "
        f"{'no seeds: timings of seed-0 models' if made.get('seeds') == [] else 'seeds ' + str(made.get('seeds', '?'))}, "
        f"{made.get('workers', '?')} worker processes, sb3-hdc commit {made.get('commit', '?')}) on {made.get('date', '?')} "
        f"in {minutes:.0f} min; machine as above, "
        f"{'CPU ' + made['cpu'] if 'cpu' in made else 'its CPU not recorded (parts made before 2e14330)'}"
        f"{'; ' + made['machine'] if 'machine' in made else ''}. {seed_status(made)}*"
    )


def seed_status(made: dict) -> str:
    """How a part's seeds stand under the seal: final on sealed seeds, a probe on tuning seeds, or made before it."""
    if made.get("sealed"):
        code = ", ".join(f"{path} {tree[:10]}" for path, tree in made.get("configuration", {}).items())
        return f"Final report on sealed seeds, clean tree ({code})."
    if "sealed" in made:
        return "A probe on tuning seeds (not the final report)."
    return (
        "Made before the seeds were sealed (2026-12-22): earlier tuning had seen some of these seeds "
        "(issue 38's audit), so read its verdicts as on tuning seeds."
    )


def earlier_runs(part: dict) -> str:
    """Where a part's runs of some variants were kept from an earlier run of it (``--classic-variants``), say which."""
    if "earlier" not in part:
        return ""
    made = part["earlier"]["made_by"]
    return (
        f" {' and '.join(part['earlier']['variants'])}'s runs are kept from an earlier run of this part, "
        f"`{made.get('command', '?')}` (sb3-hdc commit {made.get('commit', '?')}, {made.get('date', '?')}), "
        "on the same tasks, budgets and seeds."
    )
