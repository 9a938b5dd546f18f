"""How predictable the AVO and TRA experts' labels are (benchmarks/expert_predictability.py)."""

from pathlib import Path

from benchmarks import expert_predictability as predictability_bench
from benchmarks.report.budgets import PART_HEADINGS, seeds_of
from benchmarks.report.common import Context, section_head
from benchmarks.report.parts.il import tra_change_text


def run(budget: dict, context: Context) -> dict:
    """How predictable AVO's and TRA's labels are, and what bounds imitation there (``benchmarks/expert_predictability``)."""
    workers = context.workers
    b = budget["experts"]
    tasks = {t for ts in b["variants"].values() for t in ts}
    episodes, test_episodes = (None if n is None else dict.fromkeys(tasks, n) for n in (b["episodes"], b["test_episodes"]))
    result = predictability_bench.run(
        b["variants"], seeds_of(b), None, b["epochs"], b["closed_loop"], episodes, test_episodes, workers=workers
    )
    return {"runs": result["runs"], **b}


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    experts = parts["experts"]
    tables, checks = predictability_bench.summarize(experts["runs"])
    variants = ", ".join(f"'{v}' on {', '.join(tasks)}" for v, tasks in experts["variants"].items())
    text += [
        *section_head(PART_HEADINGS["experts"], experts),
        "On AVO's and TRA's former demonstrations always-stop matched both learners. "
        "`benchmarks/expert_predictability.py` asks whether the demonstrations allow better: how far the labels are "
        "from the expert's own noise-free decision (reaction delay, hesitation, neighbouring-direction noise), and "
        "how well stronger predictors do on the same test episodes: the noise-free expert (the ceiling), an MLP on the "
        "true state the expert sees (positions and velocities), the same on a snapshot without velocities (at best what "
        "one scan shows), a kNN on the observation, the same MLP on the scan's closest return (the range and bearing "
        "of the nearest return in the two newest scans: a learner on the same scans as BC and HDC-IL that is told "
        "what to look at), BC and HDC-IL. Targets (the issue's): plain accuracy >= majority "
        "class + 5 points, closed loop >= 1.3x always stop, 'met' only where the whole interval clears it. "
        f"Variants: {variants}. **The change this led to:** AVO's expert used to score 'stop' among its choices "
        "inside its 1.5 m trigger, and 'stop' won every tie of its capped scores, so it stood still whenever the "
        "obstacle's predicted course passed by, which only the obstacle's velocity tells ('AVO stop-scoring expert' "
        "below). It now always moves inside the trigger (`AvoidExpert.first_scored = 1`, `envs/experts.py`), so "
        "'stop' means what one scan shows; the first section's AVO rows are on the new expert's demonstrations. "
        + tra_change_text(parts.get("il", {}).get("protocol", {}).get("env_kwargs", {}).get("LidarTrack-v0"))
        + "TRA's expert is unchanged; its variants look for what hides its labels from the learners: 'TRA one "
        "person' (one walker "
        "instead of three: the crowd), 'reactive experts' (an expert that always moves outside its comfort band, "
        "aiming at where the person is, not where it will be: the person's velocity), 'TRA 12 m hall (one person)' "
        "(a 12 m arena instead of 7 m: walls mostly beyond the band the robot keeps), 'TRA 2.5 m range (one person)' "
        "(the LiDAR limited to 2.5 m, half a metre past where the task loses the person: farther walls read as no "
        "return) and 'TRA 12 m hall and 2.5 m range (one person)', where in most scans the person is the only "
        "return. Read the closest-return MLP against BC and HDC-IL: where it clears the majority and they do not, "
        "the scans hold what the labels need, and what defeats the learners is finding the person among the other "
        "returns from the whole scan (HDC-IL's encoding is a kernel over the whole scan, as the kNN's distance is). "
        "**What this led to for HDC-IL:** an encoder that keeps only each scan's nearest return "
        "(`NearestReturnEncoder`, `encoder=\"nearest\"`); the first section's 'HDC-IL nearest return' row is "
        "HDC-IL with it on the tasks as that section runs them, and the tables below have it for every variant. "
        "It and the "
        "closest-return MLP see only the "
        "closest return, which while the task runs is inside 2.5 m, so their rows with the 2.5 m range repeat "
        "those without it. 'HDC-IL nearest+circular' (where the part has it) is HDC-IL with that encoding and "
        "the paper's circular encoding of the whole scan side by side (`NearestAndCircularEncoder`, "
        '`encoder="nearest+circular"`, no stop margin): the closest return plus the walls. '
        f"{experts['seeds']} seeds; mean [95% CI] over seeds.",
        "",
        tables,
        *[f"- {c}" for c in checks],
        "",
    ]
    return text
