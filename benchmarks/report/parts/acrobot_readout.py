"""Can HDCQ's hypervectors hold DQN's Acrobot policy (benchmarks/acrobot_readout.py)."""

from pathlib import Path

from benchmarks import acrobot_readout as acrobot_readout_bench
from benchmarks import seeds as seed_rules
from benchmarks.report.budgets import PART_HEADINGS, budget_of
from benchmarks.report.common import Context, prose, section_head
from sb3_hdc import evaluation


def run(budget: dict, context: Context) -> dict:
    b = budget["acrobot_readout"]
    return acrobot_readout_bench.run(
        seed_rules.run_seeds(1)[0], b["dqn_steps"], b["episodes"], b["eval_episodes"], b["label_eps"]
    )


def checks(result: dict) -> list[str]:
    """The read-out against its teacher (episode scores), and what that says of the gap."""
    dqn, readout = (result["scores"][name] for name in acrobot_readout_bench.POLICIES)
    said = evaluation.verdict(readout, dqn)
    meaning = (
        "a linear read-out of the hypervectors acts as DQN does: HDCQ's gap is in its learning (TD targets, closed-form steps)"
        if said != "behind"
        else "the encoder cannot hold DQN's policy as a linear read-out: HDCQ's gap is (at least partly) its features"
    )
    return [
        f"Acrobot-v1: the read-out of DQN's Q on HDCQ's hypervectors against DQN: **{said}** "
        f"({evaluation.format_interval(readout)} vs {evaluation.format_interval(dqn)}); it keeps "
        f"{100 * result['agreement']:.0f}% of DQN's greedy actions on held-out states: {meaning}"
    ]


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    readout = parts["acrobot_readout"]
    text += [
        *section_head(PART_HEADINGS["acrobot_readout"], readout),
        prose("acrobot_readout", random_percent=f"{100 * budget_of(readout)['acrobot_readout']['label_eps']:.0f}"),
        "",
        *acrobot_readout_bench.table(readout).splitlines(),
        "",
        *[f"- {line}" for line in checks(readout)],
        "",
    ]
    return text
