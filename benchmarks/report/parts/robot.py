"""The exported controller file: decision time, size, load time, memory (controller_speed.py)."""

from pathlib import Path

from benchmarks import controller_speed as controller_bench
from benchmarks.report.budgets import PART_HEADINGS
from benchmarks.report.common import Context, prose, section_head


def run(budget: dict, context: Context) -> dict:
    return controller_bench.measure(budget["latency_repeats"])


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    robot = parts["robot"]
    us = robot["us"]
    text += [
        *section_head(PART_HEADINGS["robot"], robot),
        prose("robot_intro", dim=robot["dim"]),
        "",
        "| controller | decision | vs MLP torch | vs MLP numpy | file | load | arrays held | resident (numpy alone) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for structure in [name for name in controller_bench.CONTROLLERS if name in robot]:
        s, mine = robot[structure], us[f"controller_{structure}"]
        process = s.get("process") or {}
        resident = f"{process['with_controller'] / 1e6:.1f} MB ({process['numpy_alone'] / 1e6:.1f} MB)" if process else "n/a"
        text.append(
            f"| {controller_bench.CONTROLLER_NAMES[structure]} | {mine:.0f} us | {us['mlp_torch'] / mine:.1f}x | "
            f"{us['mlp_numpy'] / mine:.1f}x | "
            f"{s['file_bytes'] / 1e6:.2f} MB | {s['load_s'] * 1e3:.1f} ms | {s['array_bytes'] / 1e6:.2f} MB | {resident} |"
        )
    text += [
        "",
        prose(
            "robot",
            mlp_torch_us=f"{us['mlp_torch']:.0f}",
            mlp_numpy_us=f"{us['mlp_numpy']:.0f}",
            slowest_share=f"{max(v for k, v in us.items() if k.startswith('controller_')) / 118e3:.2%}",
        ),
        "",
    ]
    return text
