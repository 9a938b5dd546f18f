"""Fig. 5c: IL training time, RL minibatch update time, decision latency, busy machine, env speed."""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from benchmarks import busy_machine as busy_bench
from benchmarks import env_speed as env_speed_bench
from benchmarks import imitation_quality as il_bench
from benchmarks import imitation_speed as il_speed_bench
from benchmarks import latency as latency_bench
from benchmarks import train_step as train_step_bench
from benchmarks.report.budgets import PART_HEADINGS
from benchmarks.report.common import Context, section_head


def run(budget: dict, context: Context) -> dict:
    il = context.parts.get("il")
    result: dict = {
        "train_step": train_step_bench.measure(64, threads=1, **budget["train_step"]),
        "latency": latency_bench.measure(budget["latency_repeats"]),
        "busy_machine": busy_bench.measure(budget["busy_steps"]),
        "il_speed": il_speed_bench.measure(budget["il_speed_tasks"], budget["il_speed_episodes"], budget["il_speed_rounds"]),
    }
    with_resets, without_resets, resets = env_speed_bench.steps_per_second("LidarNav2-v0", budget["env_speed_steps"], "numpy")
    result["env_speed"] = {"steps_per_s": with_resets, "steps_per_s_without_resets": without_resets, "resets": resets}
    lidar = [] if il is None else [task for task in il["mean"] if task in il_bench.LIDAR]
    if lidar:  # a budget whose il part ran no LiDAR task has no ratio to give
        for name, key in (("il_time_ratio", "seconds_to_final_validation_accuracy"), ("il_learn_ratio", "train_seconds")):
            ratios = {task: il["mean"][task]["BC (3x512)"][key] / il["mean"][task]["HDC-IL"][key] for task in lidar}
            result[name] = {"per_task": ratios, "mean": float(np.mean(list(ratios.values())))}
    return result


def fig_efficiency(efficiency: dict, figures: Path) -> None:
    labels, ours, paper = [], [], []
    if "il_speed" in efficiency:
        labels.append("IL learn(), encoding incl.\n(BC / HDC-IL)")
        ours.append(efficiency["il_speed"]["learn_ratio_mean"])
        paper.append(14.2)
    elif "il_time_ratio" in efficiency:
        labels.append("IL training time\n(BC / HDC-IL)")
        ours.append(efficiency["il_time_ratio"]["mean"])
        paper.append(14.2)
    labels += ["RL minibatch update\n(DQN 3x512 / HDCQ)", "decision latency\n(MLP / HDC streaming)"]
    ours += [efficiency["train_step"]["speedup_vs_3x512"], efficiency["latency"]["ratio"]]
    paper += [5.3, 14.2]
    figure, axis = plt.subplots(figsize=(7.5, 4))
    x = np.arange(len(labels))
    axis.bar(x - 0.18, ours, 0.36, label="measured here")
    axis.bar(x + 0.18, paper, 0.36, label="paper (Raspberry Pi 4)")
    for xi, value in zip(x, ours):
        axis.text(xi - 0.18, value, f"{value:.1f}x", ha="center", va="bottom", fontsize=8)
    axis.axhline(1, color="k", lw=0.8)
    axis.set_xticks(x, labels, fontsize=8)
    axis.set_ylabel("HDC speed-up over the DNN (x)")
    axis.legend()
    figure.tight_layout()
    figure.savefig(figures / "fig5c_efficiency.png", dpi=110)
    plt.close(figure)


def section(parts: dict, figures: Path) -> list[str]:
    """The part's section of RESULTS.md, from its saved results in ``parts`` (figures into ``figures``)."""
    text: list[str] = []
    efficiency = parts["efficiency"]
    fig_efficiency(efficiency, figures)
    step, latency = efficiency["train_step"], efficiency["latency"]
    text += [
        *section_head(PART_HEADINGS["efficiency"], efficiency),
        "![Fig. 5c](figures/fig5c_efficiency.png)",
        "",
        "| measure (one thread) | HDC | DNN (3x512) | HDC speed-up | paper |",
        "|---|---|---|---|---|",
    ]
    if "il_speed" in efficiency:
        speed = efficiency["il_speed"]
        hdc = np.mean([r["hdc_learn_s"] for r in speed["per_task"].values()])
        bc = np.mean([r["bc_learn_s"] for r in speed["per_task"].values()])
        text += [
            f"| IL, whole `learn()`, encoding included (`imitation_speed.py`, mean over {len(speed['per_task'])} "
            f"LiDAR tasks) | {hdc:.1f} s | {bc:.1f} s | {speed['learn_ratio_mean']:.1f}x | 14.2x |",
            f"| IL, time to the final validation accuracy (same runs) | | | {speed['to_final_ratio_mean']:.1f}x | 14.2x |",
        ]
    if "il_learn_ratio" in efficiency:
        workers = parts.get("il", {}).get("made_by", {}).get("workers", "?")
        text.append(
            f"| IL, whole `learn()`, from the imitation part's runs ({workers} at a time; mean over the LiDAR tasks) | | "
            "| "
            f"{efficiency['il_learn_ratio']['mean']:.1f}x | 14.2x |"
        )
    text += [
        f"| RL minibatch update (batch 64) | {step['hdcq_ms']:.2f} ms | {step['dqn_3x512_ms']:.2f} ms | "
        f"{step['speedup_vs_3x512']:.1f}x | 5.3x |",
    ]
    if "us" in latency:  # latency.py's table, as it prints it
        text += latency_bench.rows(latency)
    else:  # a part saved before the default actor was measured
        text.append(
            f"| decision per LiDAR scan: numpy runtime vs SB3's q_net in torch | {latency['hdc_streaming_us']:.0f} us | "
            f"{latency['mlp_3x512_forward_us']:.0f} us | {latency['ratio']:.1f}x | 14.2x |"
        )
    if "mlp_3x512_numpy_us" in latency:
        text += [
            f"| decision: numpy runtime vs the same MLP in numpy | {latency['hdc_streaming_us']:.0f} us | "
            f"{latency['mlp_3x512_numpy_us']:.0f} us | {latency['ratio_numpy_mlp']:.1f}x | |",
            f"| decision: torch streaming actor vs q_net in torch | {latency['hdc_torch_streaming_us']:.0f} us | "
            f"{latency['mlp_3x512_forward_us']:.0f} us | {latency['ratio_torch_hdc']:.1f}x | |",
            f"| decision: numpy runtime, `pivot_structure='permuted'` (then an option, now the default) | "
            f"{latency['hdc_permuted_pivots_us']:.0f} us | {latency['mlp_3x512_forward_us']:.0f} us | "
            f"{latency['ratio_permuted_pivots']:.1f}x | |",
        ]
    text.append("")
    if "busy_machine" in efficiency:
        busy = efficiency["busy_machine"]
        ours, default = busy["n_threads_1"], busy["torch_default"]
        text += [
            f"- On a busy machine (one other CPU-bound process on the {busy['cpus']} cores), HDCQ on `LidarEnv` keeps "
            f"{ours['busy_over_idle']:.0%} of its idle speed ({ours['busy_steps_per_s']:.0f} against "
            f"{ours['idle_steps_per_s']:.0f} steps/s) with its default `n_threads=1`; with "
            f"{busy['torch_default_threads']} threads (one per CPU, torch's default) it keeps "
            f"{default['busy_over_idle']:.0%} (target: within 25%).",
        ]
    if "env_speed" in efficiency:
        speed = efficiency["env_speed"]
        text += [
            f"- `LidarNav2-v0` runs {speed['steps_per_s']:.0f} steps/s counting its {speed['resets']} resets "
            f"({speed['steps_per_s_without_resets']:.0f} without them), random actions, one core "
            f"(target >= {env_speed_bench.TARGET}).",
        ]
    text.append("")
    return text
