"""The exported controller file: decision time, size, load time, memory (controller_speed.py)."""

from pathlib import Path

from benchmarks import controller_speed as controller_bench
from benchmarks.report.budgets import PART_HEADINGS
from benchmarks.report.common import Context, section_head


def run(budget: dict, context: Context) -> dict:
    return controller_bench.measure(budget["latency_repeats"])


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    robot = parts["robot"]
    us = robot["us"]
    text += [
        *section_head(PART_HEADINGS["robot"], robot),
        f"`benchmarks/controller_speed.py`: default HDCQ on `LidarEnv` (D = {robot['dim']}, L = 7, F = 720) exported with "
        "`sb3_hdc.deploy.export` and loaded by `HDCController.load`; one decision per new scan on one thread, "
        "against SB3's 3x512 `q_net` in torch and the same MLP in numpy (alternating rounds, best round each). "
        "Memory: the arrays a loaded controller holds (tracemalloc), and the resident memory of a fresh "
        "numpy-only process that imports `sb3_hdc.deploy`, loads the file and decides once.",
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
        f"The MLP: {us['mlp_torch']:.0f} us in torch, {us['mlp_numpy']:.0f} us in numpy. The RPLidar A1 delivers a "
        f"scan every 118 ms (paper V-A): the slowest controller's decision is "
        f"{max(v for k, v in us.items() if k.startswith('controller_')) / 118e3:.2%} of that period on this machine. "
        "The nearest-return controller encodes a scan with F comparisons and 3 x D multiply-adds, where the circular "
        "one needs C x D (C = 72 pivots).",
        "",
    ]
    return text
