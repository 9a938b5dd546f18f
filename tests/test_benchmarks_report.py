"""The report generator (``python -m benchmarks.report``) on its tiny budget, and the policy maps it draws."""

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import seeds, sweep
from benchmarks.report import budgets, common, driver, render, seal
from benchmarks.report.parts import classic, il, il_fresh, nav2, nav2_ceiling, nav2_long, per, real_logs, rl
from sb3_hdc import experiment
from sb3_hdc.policy_maps import policy_map


class AlwaysLeft:
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.int64(3), None


def test_policy_map_places_the_robot_on_a_grid():
    grid = policy_map(AlwaysLeft(), "LidarNav1-v0", seed=0, resolution=1.0)
    actions = grid["actions"]
    assert actions.shape == (len(grid["ys"]), len(grid["xs"])) == (5, 6)
    assert set(np.unique(actions)) == {-1, 3}  # -1 where the central boxes leave no room
    assert (actions == -1).sum() >= 1 and grid["obstacles"]


def test_report_runs_on_a_tiny_budget(tmp_path):
    driver.main(["--budget", "tiny", "--out", str(tmp_path), "--workers", "1"])
    text = (tmp_path / "RESULTS.md").read_text()
    headings = ("Fig. 5a", "Fig. 5b", "Fig. 5c", "Fig. 6a", "Fig. 6b-e", "uniform replay on NAV2", "Classic control")
    for heading in (*headings, "the exported controller file", "Categorical features", *budgets.PART_HEADINGS.values()):
        assert heading in text
    assert "torch 2.13" in text and "seeds [0]" in text and "budget `tiny`" in text and "--budget tiny" in text
    # without --final: tuning seeds from 0, said under every section, and no sealed seed spent
    assert (
        "seeds [100]" not in text and text.count("A probe on tuning seeds (not the final report).") >= len(budgets.PARTS) - 1
    )
    # the protocol: reference rows in every RL and IL table, intervals, no tuning seed among the report's
    assert text.count("| always stop |") >= 2 and "| majority class |" in text and "| random |" in text
    assert "95% CI" in text and "not shown to have learned" in text
    assert "LidarNav2-v0: target HDCQ final return >= 1 (the whole interval: " in text
    # the summary opens the report: the headline lines of every section rendered here, linked, none kept
    glance = text[text.index("## At a glance") : text.index("\n## ", text.index("## At a glance") + 1)]
    assert "Not summarized" not in glance and "| [Classic control: CartPole-v1](#classic-control-cartpole-v1) |" in glance
    assert "(#drawn-map-nav2-at-five-times-the-budget) | LidarNav2-v0: HDCQ's final return against the target" in glance
    assert "LidarNav2-v0: HDCQ with the map curriculum vs without, final return" in text and "| HDCQ, no curriculum |" in text
    assert "Acrobot-v1: the read-out of DQN's Q on HDCQ's hypervectors against DQN: **" in text
    # the fresh-seed part runs the per-task row and BC again, with the reference rows, and nothing else
    fresh = text[text.index("## Imitation on fresh seeds") :].split("\n## ")[0]
    assert "| LidarAvoid-v0 | HDC-IL one setting per task |" in fresh and "| LidarAvoid-v0 | always stop |" in fresh
    assert "| LidarAvoid-v0 | HDC-IL |" not in fresh and "On the fresh seeds [1]:" in fresh
    for figure in (
        "fig5a_imitation",
        "fig5b_rl",
        "fig5c_efficiency",
        "fig6a_ablations",
        "fig6be_policy_maps",
        "fig6_per",
        "fig6_per_sparse",
        "nav2",
        "nav2_long",
        "classic_CartPole-v1",
        "ablation_sweeps",
    ):
        assert (tmp_path / "figures" / f"{figure}.png").stat().st_size > 10_000
    # the text is rendered from the saved results alone: re-rendering them gives RESULTS.md byte for byte
    driver.main(["--budget", "tiny", "--out", str(tmp_path), "--parts", "", "--resume"])
    assert (tmp_path / "RESULTS.md").read_text() == text
    # --resume redoes one part from the others' saved results (the maps from the saved per checkpoints)
    (tmp_path / "figures" / "fig6be_policy_maps.png").unlink()
    driver.main(["--budget", "tiny", "--out", str(tmp_path), "--parts", "maps", "--resume"])
    assert "Fig. 5b" in (tmp_path / "RESULTS.md").read_text() and (tmp_path / "figures" / "fig6be_policy_maps.png").exists()


def test_per_check_needs_uniform_to_fail_or_be_clearly_slower():
    def runs(scores):
        return [dict(steps=[1000, 2000, 3000, 4000], scores=scores, final_score=scores[-1])]

    def verdict(prioritized, uniform):
        lines = per.checks({"Nav": {"HDCQ": runs(prioritized), "HDCQ-uniform": runs(uniform)}}, {})
        assert lines[0] == "Nav: HDCQ: no reference policy" and len(lines) == 3
        return lines[-1].split("; final score")[0]

    assert verdict([0, 5, 5, 5], [0, 0, 0, 1]).endswith("met)") and "uniform 8,000 steps" in verdict(
        [0, 5, 5, 5], [0, 0, 0, 1]
    )
    assert verdict([0, 4, 5, 5], [0, 0, 0, 4]).endswith("met)")  # 2,000 against 4,000 steps
    assert verdict([0, 0, 5, 5], [0, 0, 0, 4.5]).endswith("MISSED)")  # 3,000 against 4,000: not clearly faster
    assert verdict([0, 0, 1, 1], [5, 5, 5, 5]).endswith("MISSED)")
    # several seeds: the whole interval of uniform's steps over PER's must clear 1.5x
    lines = per.checks(
        {"Nav": {"HDCQ": runs([0, 5, 5, 5]) * 2 + runs([0, 0, 0, 5]), "HDCQ-uniform": runs([0, 0, 0, 5]) * 3}}, {}
    )
    assert "for the whole interval: undecided" in lines[-1]  # 2x, 2x and 1x: the interval spans 1.5x


def test_nav2_target_needs_hdcq_at_one_and_at_least_dqn():
    def run(final):
        return dict(steps=[1000, 2000], scores=[0.0, final], final_score=final, updates_total=500, train_seconds_total=1.0)

    def target(hdcq, dqn):
        lines = nav2.checks({"Nav": {"HDCQ": [run(x) for x in hdcq], "DQN": [run(x) for x in dqn]}}, {})
        return lines[-1]

    assert target([1.4, 1.5, 1.6], [0.5, 1.0, 0.7]).endswith("**met**")  # the whole interval over 1.0, ahead of DQN
    assert target([1.0, 1.5], [0.5, 1.0]).endswith("**undecided**")  # mean 1.25, but two seeds: the interval spans 1.0
    assert target([0.5, 0.6, 0.55], [0.0, 0.0, 0.0]).endswith("**MISSED**")  # ahead of DQN, under 1.0
    assert target([2.0, 2.1, 2.05], [2.5, 2.6, 2.55]).endswith("**MISSED**")  # over 1.0, behind DQN


def test_nav2_long_checks_the_target_and_the_gain_over_the_shorter_budget():
    def run(at_20k, final):
        return dict(steps=[10_000, 20_000, 30_000], scores=[0.0, at_20k, final], final_score=final)

    lines = nav2_long.checks({"Nav": {"HDCQ": [run(0.1, 1.2), run(0.2, 1.4), run(0.1, 1.3)]}}, {})
    assert lines[-2] == (
        "Nav: HDCQ's final return against the target of 1 (the whole interval): 1.30 [1.05, 1.55]: **met** "
        "(DQN not run at this budget)"
    )
    assert lines[-1].startswith("Nav: HDCQ at the final evaluation vs at 20,000 steps (the nav2 part's budget): **ahead**")
    lines = nav2_long.checks({"Nav": {"HDCQ": [run(0.3, 0.2), run(0.2, 0.3), run(0.2, 0.2)]}}, {})
    assert "**MISSED**" in lines[-2] and "**level**" in lines[-1]
    assert nav2_long.score_at(run(0.5, 0.7), 15_000) == 0.5 and nav2_long.score_at(run(0.5, 0.7), 40_000) == 0.7


def test_nav2_ceiling_checks_put_the_scan_only_rule_against_always_stop_and_the_target():
    rows = {"reactive, scan only": {"returns": [1.5, 1.7, 1.6]}, "always stop": {"returns": [0.1, 0.0, 0.1]}}
    (line,) = nav2_ceiling.checks({"tasks": {"Nav": rows}})
    assert "against always stop: **ahead**" in line
    assert "against the learners' target of 1 (the whole interval): **met**" in line
    rows["reactive, scan only"]["returns"] = [0.5, 1.5, 1.2]  # mean 1.07 above 1, but the interval spans it
    (line,) = nav2_ceiling.checks({"tasks": {"Nav": rows}})
    assert line.endswith("(the whole interval): **undecided**")
    rows["reactive, scan only"]["returns"] = [1.5, 1.7, 1.6]
    rows["HDC-IL on the scan-only rule"] = {"returns": [-0.6, -0.5, -0.7]}
    imitated = nav2_ceiling.checks({"tasks": {"Nav": rows}})[1]
    assert "against the rule: **behind**" in imitated and imitated.endswith("against always stop: **behind**")
    rows["BC on the scan-only rule"] = {"returns": [0.2, 0.1, 0.3], "accuracy": [0.5, 0.6, 0.7]}
    bc = nav2_ceiling.checks({"tasks": {"Nav": rows}, "imitation": {"majority": {"Nav": [0.4, 0.4, 0.4]}}})[2]
    assert bc.startswith("Nav: BC on the scan-only rule's") and bc.endswith("(majority action 40%)")
    assert "it matches 60 [" in bc
    # several demonstration sizes: a line per size and learner, with the share on the training episodes
    rows["BC on the scan-only rule, 48 episodes"] = {"returns": [0.9] * 3, "accuracy": [0.8] * 3, "train_accuracy": [0.9] * 3}
    result = {"tasks": {"Nav": rows}, "imitation": {"sizes": [12, 48], "majority": {"Nav": [0.4, 0.4, 0.4]}}}
    lines = nav2_ceiling.checks(result)
    assert lines[2].startswith("Nav: BC on 12 episodes of the scan-only rule's") and len(lines) == 4
    assert lines[3].startswith("Nav: BC on 48 episodes of") and lines[3].endswith(
        "(majority action 40%), 90% on its training episodes"
    )
    rows["reactive, scan only"]["returns"] = [0.1, 0.0, 0.2]
    assert "**level**" in nav2_ceiling.checks({"tasks": {"Nav": rows}})[0]


def test_sweep_grid_and_dotted_overrides():
    assert sweep.parse_grid(["learning_rate=0.2,0.5", "average_per_action=True"]) == {
        "learning_rate": [0.2, 0.5],
        "average_per_action": [True],
    }
    with pytest.raises(SystemExit, match="key=v1,v2"):
        sweep.parse_grid(["learning_rate"])
    # a value may be a list (its commas do not split it), or a quoted string
    assert sweep.parse_grid(["bandwidth=[0.3,1.2],[1,2]", "learning_rate='lin_0.1'"]) == {
        "bandwidth": [[0.3, 1.2], [1, 2]],
        "learning_rate": ["lin_0.1"],
    }
    with pytest.raises(SystemExit, match="literals"):
        sweep.parse_grid(["learning_rate=lin_0.1"])
    # --setting names one whole setting; "" is the config itself
    assert sweep.parse_setting("learning_rate=1.2 policy_kwargs.dim=10000 huber_delta=None") == {
        "learning_rate": 1.2,
        "policy_kwargs.dim": 10000,
        "huber_delta": None,
    }
    assert sweep.parse_setting("") == {}
    with pytest.raises(SystemExit, match="key=value, separated by spaces; got 'learning_rate'"):
        sweep.parse_setting("learning_rate")
    with pytest.raises(SystemExit, match="either --grid .* or --setting"):
        sweep.main(["--env", "CartPole-v1", "--steps", "10", "--grid", "gamma=0.9", "--setting", ""])
    overrides = sweep.overrides_for("HDCQ", "LidarNav1-v0", {"policy_kwargs.encoder_kwargs.bandwidth": 0.5, "gamma": 0.9})
    # the entry's other policy_kwargs are kept; the config itself is not changed
    assert overrides == {"policy_kwargs": {"dim": 4096, "kappa": 10, "encoder_kwargs": {"bandwidth": 0.5}}, "gamma": 0.9}
    assert "encoder_kwargs" not in sweep.load_hyperparameters("hdcq", "LidarNav1-v0")[2]["policy_kwargs"]


def test_sections_of_parts_not_at_hand_are_kept_as_they_stand(tmp_path):
    robot, acrobot = budgets.PART_HEADINGS["robot"], classic.classic_heading("Acrobot-v1")
    old = f"# old title\n\nold machine\n\n## {acrobot}\n\nold classic\n\n## {robot}\n\nold robot table\n\n## Withdrawn\n\nx"
    (tmp_path / "RESULTS.md").write_text(old)
    text = (tmp_path / "RESULTS.md").read_text()
    fresh = f"# title\n\nmachine\n\n## {robot}\n\nnew robot table\n"
    merged = render.with_kept_sections(fresh, {"robot": {}}, tmp_path / "RESULTS.md")
    # the fresh head and robot section, the classic section kept in PARTS order, the unknown section dropped
    assert merged == f"# title\n\nmachine\n\n## {robot}\n\nnew robot table\n\n## {acrobot}\n\nold classic\n"
    assert render.with_kept_sections(fresh, {}, tmp_path / "missing.md") == "# title\n\nmachine\n\n"
    assert "old robot table" in render.with_kept_sections(fresh, {}, tmp_path / "RESULTS.md") and text == old


def test_classic_part_keeps_the_sections_of_tasks_it_did_not_run(tmp_path):
    acrobot, cartpole, car = (classic.classic_heading(t) for t in ("Acrobot-v1", "CartPole-v1", "MountainCar-v0"))
    (tmp_path / "RESULTS.md").write_text(f"# t\n\n## {acrobot}\n\nold acrobot\n\n## {car}\n\nold car\n")
    fresh = f"# t\n\n## {car}\n\nnew car\n\n## {cartpole}\n\nnew cartpole\n"
    merged = render.with_kept_sections(fresh, {"classic": {}}, tmp_path / "RESULTS.md")
    # a task run anew replaces its section, a task not run keeps its own; in the order of ZOO_BUDGETS
    assert merged == f"# t\n\n## {cartpole}\n\nnew cartpole\n\n## {acrobot}\n\nold acrobot\n\n## {car}\n\nnew car\n"
    # a section of another part that happens to start like the classic part's is not the classic part's
    assert render.headings_of("classic", {"Classic control of something": ""}) == []


def test_classic_tasks_are_checked_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SystemExit):
        driver.main(["--budget", "tiny", "--out", str(tmp_path), "--parts", "classic", "--classic-tasks", "Pendulum-v1"])
    assert "--classic-tasks takes names of CartPole-v1, Acrobot-v1, MountainCar-v0" in capsys.readouterr().err
    assert not (tmp_path / "results").exists()


def test_classic_variants_keep_the_other_variants_saved_runs(tmp_path):
    import json

    base = ["--budget", "tiny", "--out", str(tmp_path), "--workers", "1", "--parts", "classic"]
    driver.main([*base, "--classic-variants", "DQN"])  # nothing saved: DQN alone
    first = json.loads((tmp_path / "results" / "report" / "classic.json").read_text())
    assert {r["variant"] for r in first["runs"]} == {"DQN"} and "earlier" not in first
    driver.main([*base, "--classic-variants", "HDCQ", "--resume"])
    second = json.loads((tmp_path / "results" / "report" / "classic.json").read_text())
    dqn = [r for r in second["runs"] if r["variant"] == "DQN"]
    assert dqn == first["runs"] and {r["variant"] for r in second["runs"]} == {"HDCQ", "DQN"}
    assert second["earlier"]["variants"] == ["DQN"] and second["earlier"]["made_by"] == first["made_by"]
    text = (tmp_path / "RESULTS.md").read_text()
    assert "DQN's runs are kept from an earlier run of this part" in text
    # no wall-clock ratio across two runs (maybe two machines)
    assert "wall-clock DQN / HDCQ = not compared (DQN from another run of the part)" in text
    # a third run keeps DQN's runs again: their provenance is still the run that trained them, not the second
    driver.main([*base, "--classic-variants", "HDCQ", "--resume"])
    third = json.loads((tmp_path / "results" / "report" / "classic.json").read_text())
    assert [r for r in third["runs"] if r["variant"] == "DQN"] == first["runs"]
    assert third["earlier"]["variants"] == ["DQN"] and third["earlier"]["made_by"] == first["made_by"] != second["made_by"]
    # runs of which some were trained by the saved part and some kept by it have no one provenance
    saved = {"made_by": second["made_by"], "earlier": {"variants": ["DQN"], "made_by": first["made_by"]}}
    assert classic.made_by_of(saved, ["HDCQ"]) == second["made_by"]
    with pytest.raises(SystemExit, match="no one provenance"):
        classic.made_by_of(saved, ["HDCQ", "DQN"])
    with pytest.raises(SystemExit, match="lacks some"):  # seeds or budgets the saved part does not have
        driver.main([*base, "--classic-variants", "HDCQ", "--resume", "--budget", "full", "--classic-tasks", "Acrobot-v1"])


def test_a_classic_run_of_some_tasks_keeps_the_saved_part_s_other_tasks(tmp_path):
    import json

    base = ["--budget", "tiny", "--out", str(tmp_path), "--workers", "1", "--parts", "classic"]
    driver.main(base)
    store = tmp_path / "results" / "report" / "classic.json"
    cartpole = json.loads(store.read_text())
    # a saved part of another task (Acrobot's, made by another commit): CartPole's runs relabelled
    acrobot = {
        "runs": [{**run, "env_id": "Acrobot-v1"} for run in cartpole["runs"]],
        "budgets": {"Acrobot-v1": 1_200},
        "references": {"Acrobot-v1": cartpole["references"]["CartPole-v1"]},
        "made_by": {**cartpole["made_by"], "commit": "0000000"},
    }
    store.write_text(json.dumps(acrobot))
    for _ in range(2):  # a second run keeps Acrobot's provenance: the run that trained it, not the one that kept it
        driver.main([*base, "--resume"])
        part = json.loads(store.read_text())
        assert [r for r in part["runs"] if r["env_id"] == "Acrobot-v1"] == acrobot["runs"]
        assert part["kept_tasks"] == {"Acrobot-v1": {"made_by": acrobot["made_by"]}}
        assert part["budgets"] == {"Acrobot-v1": 1_200, "CartPole-v1": 1_200}
        assert set(part["references"]) == set(part["budgets"])
    sections = render.sections_of((tmp_path / "RESULTS.md").read_text())[1]
    assert "sb3-hdc commit 0000000" in sections[classic.classic_heading("Acrobot-v1")]
    assert "sb3-hdc commit 0000000" not in sections[classic.classic_heading("CartPole-v1")]
    # keeping the other variants' runs of tasks trained by different runs of the part: no one provenance
    store.write_text(json.dumps({**part, "made_by": {"x": 1}}))
    with pytest.raises(SystemExit, match="come from different runs of the part"):
        classic.run(
            {**budgets.BUDGETS["tiny"], "classic": part["budgets"]},
            common.Context(tmp_path, 1, classic_variants=("HDCQ",), resume=True),
        )


def test_classic_wall_clock_ratio_only_within_one_run():
    def runs(seconds):
        return [
            {
                "final_score": -80.0 - s,
                "scores": [-90.0, -80.0 - s],
                "steps": [5, 10],
                "train_seconds_total": seconds,
                "updates_total": 10,
            }
            for s in range(3)
        ]

    grouped = {"Acrobot-v1": {"HDCQ": runs(2.0), "DQN": runs(5.0)}}
    assert "wall-clock DQN / HDCQ = 2.50x" in classic.checks(grouped, {})[-1]
    kept = classic.checks(grouped, {}, {"variants": ["DQN"], "made_by": {}})[-1]
    assert "wall-clock DQN / HDCQ = not compared (DQN from another run of the part)" in kept and "2.50x" not in kept


def test_the_il_section_scales_negative_aware_accuracy_by_the_experts_parts_rows():
    def run(expert: float, bc: float) -> dict:
        rows = {
            "noise-free expert, current state": dict(negative_aware_accuracy=expert, accuracy=expert - 0.1),
            "MLP on the scan's closest return": dict(negative_aware_accuracy=0.9, accuracy=0.8),
            "BC (3x512)": dict(negative_aware_accuracy=bc, accuracy=0.6),
            "always stop": dict(negative_aware_accuracy=1.0, accuracy=0.65),
        }
        return {"rows": rows}

    experts = {"runs": {"as demonstrated": {"LidarTrack-v0": [run(0.90, 0.99), run(0.94, 0.97)]}}}
    (line,) = il.negative_aware_scale(experts)
    assert line.startswith("LidarTrack-v0, for scale ('as demonstrated' episodes of the experts part below, 2 seeds)")
    assert "noise-free expert, current state 92.0% (82.0% plain)" in line
    assert "BC (3x512) 98.0% (60.0% plain)" in line and "always stop 100.0% (65.0% plain)" in line
    del experts["runs"]["as demonstrated"]["LidarTrack-v0"][1]["rows"]["MLP on the scan's closest return"]
    assert "closest return" not in il.negative_aware_scale(experts)[0]  # a row missing from a seed is left out
    assert il.negative_aware_scale({}) == [] and il.negative_aware_scale({"runs": {"reactive experts": {}}}) == []

    # a task the IL part runs with env arguments is scaled by the variant with the same arguments and the task's expert
    experts["runs"]["TRA one person"] = {"LidarTrack-v0": [run(0.91, 0.88)]}
    experts["runs"]["TRA one person (reactive expert)"] = {"LidarTrack-v0": [run(0.5, 0.5)]}
    (line,) = il.negative_aware_scale(experts, {"LidarTrack-v0": {"n_people": 1}})
    assert line.startswith("LidarTrack-v0, for scale ('TRA one person' episodes of the experts part below, 1 seeds)")
    assert "BC (3x512) 88.0%" in line
    assert il.negative_aware_scale(experts, {"LidarTrack-v0": {"n_people": 7}}) == []
    assert il.tra_change_text(None) == "" and il.tra_change_text({}) == ""
    said = il.tra_change_text({"n_people": 1})
    assert "the first section runs TRA with `n_people=1`" in said and "this part's 'TRA one person'" in said
    assert "this part's" not in il.tra_change_text({"n_people": 7})


def test_the_fresh_seeds_are_pooled_with_the_il_parts_only_under_the_same_protocol():
    def rows(accuracy: float, closed_loop: float, n: int) -> list[dict]:
        return [dict(accuracy=accuracy, negative_aware_accuracy=0.9, closed_loop_score=closed_loop, **TIMES) for _ in range(n)]

    TIMES = dict(train_seconds=1.0, seconds_to_final_validation_accuracy=1.0)
    task = "LidarAvoid-v0"
    protocol = dict(
        episodes={task: 20},
        env_kwargs={task: {}},
        test_episodes={task: 10},
        closed_loop_episodes=10,
        epochs=20,
        per_task_settings={task: {"policy_kwargs": {"encoder": "nearest"}, "stop_margin": 0.24}},
    )
    names = (il_fresh.il_bench.PER_TASK, "BC (3x512)", "majority class", "always stop", "random")
    il = {
        "runs": {task: {n: rows(0.6, 150.0, 5) for n in (*names, "HDC-IL")}, "LidarTrack-v0": {}},
        "protocol": {**protocol, "seeds": [100, 101, 102, 103, 104]},
    }
    fresh = {"runs": {task: {n: rows(0.7, 130.0, 2) for n in names}}, "protocol": {**protocol, "seeds": [105, 106]}}
    fresh["runs"][task][il_fresh.il_bench.PER_TASK] = rows(0.8, 260.0, 2)  # +10 points and 2x on the fresh seeds
    pooled, why_not = il_fresh.pooled_il_runs(il, fresh)
    assert why_not == "" and set(pooled[task]) == set(names)  # only the rows both ran
    assert [r["accuracy"] for r in pooled[task]["BC (3x512)"]] == [0.6] * 5 + [0.7] * 2
    # an IL part saved before it recorded its epochs takes them from its budget
    old = {**il, "protocol": {k: v for k, v in il["protocol"].items() if k != "epochs"}, "made_by": {"budget": "short"}}
    assert il_fresh.pooled_il_runs(old, fresh)[1] == ""
    unknown = {**old, "made_by": {"budget": "no such budget"}}  # no epochs to be had: refused, not guessed
    assert "other settings (epochs)" in il_fresh.pooled_il_runs(unknown, fresh)[1]
    # a task the fresh part does not run may differ
    other = {**il, "protocol": {**il["protocol"], "env_kwargs": {task: {}, "LidarTrack-v0": {"n_people": 3}}}}
    assert il_fresh.pooled_il_runs(other, fresh)[1] == ""
    for change, reason in (
        ({"epochs": 2}, "other settings (epochs)"),
        ({"episodes": {task: 8}}, "other settings (episodes)"),
        ({"test_episodes": {task: 4}}, "other settings (test_episodes)"),
        ({"closed_loop_episodes": 3}, "other settings (closed_loop_episodes)"),
        ({"env_kwargs": {task: {"n_people": 1}}}, "other settings (env_kwargs)"),
        ({"per_task_settings": {task: {"policy_kwargs": {}, "stop_margin": 0.3}}}, "other settings (per_task_settings)"),
        ({"seeds": [104, 105]}, "both parts ran seeds [104]"),
    ):
        assert reason in il_fresh.pooled_il_runs(il, {**fresh, "protocol": {**fresh["protocol"], **change}})[1]
    assert "no runs of LidarNav1-v0" in il_fresh.pooled_il_runs(il, {**fresh, "runs": {"LidarNav1-v0": {}}})[1]

    section = "\n".join(il_fresh.il_fresh_section({**fresh, "table": "TABLE\n", "made_by": {"seeds": [105, 106]}}, il))
    fresh_lines, pooled_lines = section.split("On the fresh seeds [105, 106]:")[1].split("On all 7 seeds (100-106)")
    per_task = f"{il_fresh.il_bench.PER_TASK} plain accuracy - majority class ="
    assert f"{per_task} +10.0" in fresh_lines
    assert f"{il_fresh.il_bench.PER_TASK} closed loop / always stop = 2.00x" in fresh_lines
    assert f"{per_task} +2.9" in pooled_lines  # (5 x 0 + 2 x 10) / 7 points over the pooled seeds
    assert "the first section's demonstrations' recipe" in section
    refused = "\n".join(il_fresh.il_fresh_section({**fresh, "table": "", "made_by": {}}, None))
    assert "Not pooled" in refused and "the first section's demonstrations' recipe" not in refused
    assert common.seeds_text([100, 101, 102]) == "100-102" and common.seeds_text([100, 105]) == "[100, 105]"
    # before the seal the text tells the margins' history; on sealed seeds it does not, and the two are never pooled
    assert "refined after that section's first test run" in section and "first 5 seeds are the ones" in section
    made = {"sealed": True, "commit": "abc1234"}
    sealed_il = {**il, "made_by": {**made, "seeds": il["protocol"]["seeds"]}}
    sealed_fresh = {**fresh, "table": "", "made_by": {**made, "seeds": [105, 106]}}
    assert "sealed seeds and the other before the seal" in il_fresh.pooled_il_runs(il, sealed_fresh)[1]
    sealed_section = "\n".join(il_fresh.il_fresh_section(sealed_fresh, sealed_il))
    assert "refined" not in sealed_section and "both sets of seeds are sealed" in sealed_section
    assert "both made at commit abc1234" in sealed_section
    # sealed parts on different code are not pooled, however alike their protocols
    other_code = {**sealed_fresh, "made_by": {**sealed_fresh["made_by"], "configuration": {"sb3_hdc": "1234"}}}
    assert "ran on different code" in il_fresh.pooled_il_runs(sealed_il, other_code)[1]
    assert render.seeds_note(sealed_il) == "5 sealed" and render.seeds_note(il) == "0, before the seal"


def test_the_fresh_part_refuses_the_reports_own_seeds_and_the_benchmark_unknown_rows():
    budget = {**budgets.BUDGETS["tiny"], "il_fresh": {**budgets.BUDGETS["tiny"]["il_fresh"], "seed_offset": 0}}
    with pytest.raises(ValueError, match="must not overlap the report's seeds"):
        il_fresh.run(budget, common.Context(workers=1))
    with pytest.raises(ValueError, match="methods must be a non-empty list of"):
        il_fresh.il_bench.run(["LidarAvoid-v0"], [0], 1, methods=["HDC-IL typo"])
    with pytest.raises(ValueError, match="methods must be a non-empty list of"):
        il_fresh.il_bench.run(["LidarAvoid-v0"], [0], 1, methods=[])


def test_the_report_is_a_package_of_parts_each_with_its_run_and_section():
    from benchmarks.report.parts import PART_MODULES

    assert tuple(PART_MODULES) == budgets.PARTS
    for name, module in PART_MODULES.items():
        assert callable(module.run) and callable(module.section), name
        assert module.__name__ == f"benchmarks.report.parts.{name}"
    with_checks = {name for name, module in PART_MODULES.items() if hasattr(module, "checks")}
    assert {"rl", "per", "nav2", "nav2_long", "nav2_ceiling", "classic", "acrobot_readout"} <= with_checks
    head = common.prose("head", first_seed=7)
    assert head.startswith("# ReactHD") and "Seeds from 7 on are sealed" in head and "$" not in head
    with pytest.raises(KeyError):  # a place without a value is refused, not left in the text
        common.prose("head")


def test_python_m_benchmarks_lists_the_scripts(capsys):
    from benchmarks.__main__ import main, scripts

    listed = scripts()
    assert {"latency", "imitation_quality", "imitation_speed", "train_step", "report", "sweep"} <= set(listed)
    assert not {"common", "seeds", "__init__", "__main__"} & set(listed)  # the shared modules and the package: no scripts
    assert listed["report"].startswith("The paper's evaluation")
    main()
    assert [line.split()[0] for line in capsys.readouterr().out.splitlines()[: len(listed)]] == list(listed)


def test_the_seeds_module_imports_nothing():
    """The report and the scripts it runs all take their seeds from benchmarks.seeds: it imports nothing of the project."""
    import ast
    from pathlib import Path

    from benchmarks import seeds

    tree = ast.parse(Path(seeds.__file__).read_text())
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert imported and not {name.split(".")[0] for name in imported} & {"benchmarks", "sb3_hdc", "envs"}
    assert seal.FIRST_SEED == seeds.FIRST_SEED == 100


def test_the_real_logs_part_scores_the_logs_it_finds_and_says_which_it_did_not(tmp_path):
    from tests.test_benchmarks_real_logs import breezyslam_log, rorb_file

    logs = tmp_path / "logs"
    logs.mkdir()
    breezyslam_log(logs / "exp1.dat", n=40)
    rorb_file(logs / "game_dat.out")
    part = real_logs.run(budgets.BUDGETS["tiny"], common.Context(real_logs=str(logs)))
    assert sorted(part["results"]) == ["Mines exp1", "RORB"]
    assert part["results"]["RORB"]["n_train"] == 800 and part["results"]["Mines exp1"]["n_train"] == 31  # first 80%
    assert len(part["results"]["RORB"]["accuracy"]["HDC-IL"]) == 1  # the tiny budget's one seed
    text = render.write_report({"real_logs": part}, tmp_path).read_text()
    section = text[text.index("## " + budgets.PART_HEADINGS["real_logs"]) :]
    assert "| RORB | 800 / 100 |" in section and "| Mines exp1 | 31 / 8 |" in section
    assert "- RORB: HDC-IL >= 0.85: **" in section and "- Mines exp1: HDC-IL >= majority + 5: **" in section
    assert "Not found, so not run: FR079 (freiburg-079-corrected.log), ACES (aces-corrected.log)" in section
    nothing = real_logs.run(budgets.BUDGETS["tiny"], common.Context(real_logs=str(tmp_path / "nowhere")))
    text = render.write_report({"real_logs": nothing}, tmp_path).read_text()
    assert "Not run: none of the files was found" in text


def test_final_runs_only_on_a_clean_tree_and_others_only_outside_the_final_results(tmp_path, monkeypatch):
    monkeypatch.setattr(seal, "tree_changes", lambda out: [" M sb3_hdc/hdcq/hdcq.py"])
    with pytest.raises(SystemExit, match="clean tree only.*sb3_hdc/hdcq/hdcq.py"):
        driver.main(["--budget", "tiny", "--final", "--parts", "categorical", "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="an --out of its own"):
        driver.main(["--budget", "tiny", "--parts", "categorical"])  # tuning seeds into benchmarks/: refused
    assert seal.tree_changes(Path(seal.ROOT) / "benchmarks") != ["git unavailable"]


def test_a_changed_configuration_is_scored_on_seeds_nothing_has_seen():
    one, other = {"sb3_hdc": "a"}, {"sb3_hdc": "b"}
    assert seal.sealed_first_seed({"spent": []}, ["il"], one) == seal.FIRST_SEED
    spent = {"spent": [{"part": "il", "first_seed": 100, "seeds": [100, 101], "configuration": one}]}
    assert seal.sealed_first_seed(spent, ["il"], one) == 100  # a rerun of the same configuration repeats its seeds
    assert seal.sealed_first_seed(spent, ["il"], other) == 102  # changed: after every seed spent
    assert seal.sealed_first_seed(spent, ["il", "rl"], one) == 102  # rl was never scored on this configuration
    committed = seal.read_ledger()  # the parts made before the seal spent 100-114
    assert max(seed for entry in committed["spent"] for seed in entry["seeds"]) >= 114
    assert seal.sealed_first_seed(committed, ["il"], seal.configuration()) > 114


def test_the_configuration_is_the_code_not_the_reports_outputs(tmp_path, monkeypatch):
    import subprocess

    def commit(path: str, text: str) -> dict[str, str]:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text(text)
        for command in (["add", "-A"], ["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", path]):
            subprocess.run(["git", *command], cwd=tmp_path, check=True)
        return seal.configuration()

    subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
    monkeypatch.setattr(seal, "ROOT", tmp_path)
    first = commit("benchmarks/part.py", "x = 1\n")
    # a final run's results committed: the same configuration, so a rerun repeats its seeds
    assert commit("benchmarks/results/report/il.json", "{}") == first
    assert commit("benchmarks/RESULTS.md", "# results") == commit("benchmarks/sealed_seeds.json", "{}") == first
    changed = commit("benchmarks/part.py", "x = 2\n")  # the code changed: another configuration
    assert changed["benchmarks"] != first["benchmarks"] and changed["sb3_hdc"] == first["sb3_hdc"] == "unknown"


def test_a_final_part_runs_on_sealed_seeds_and_records_them(tmp_path, monkeypatch):
    # the seal moved down to seed 10 for this test: it exercises the sealed path without running a sealed seed
    monkeypatch.setattr(seeds, "FIRST_SEED", 10)
    monkeypatch.setattr(seal, "FIRST_SEED", 10)
    ledger = tmp_path / "sealed_seeds.json"
    ledger.write_text(json.dumps({"spent": [{"part": "x", "first_seed": 10, "seeds": [10, 11], "configuration": {}}]}))
    monkeypatch.setattr(seal, "tree_changes", lambda out: [])
    monkeypatch.setattr(seal, "LEDGER", ledger)
    monkeypatch.setattr(seal, "configuration", lambda: {"sb3_hdc": "tree-a"})
    driver.main(["--budget", "tiny", "--final", "--parts", "categorical", "--out", str(tmp_path)])
    made = json.loads((tmp_path / "results" / "report" / "categorical.json").read_text())["made_by"]
    assert made["seeds"] == [12] and made["sealed"] and made["configuration"] == {"sb3_hdc": "tree-a"}
    assert "Final report on sealed seeds, clean tree (sb3_hdc tree-a)." in (tmp_path / "RESULTS.md").read_text()
    assert json.loads(ledger.read_text())["spent"][-1]["seeds"] == [12]
    assert seeds.first_seed() == 0  # unsealed again after the run
    with pytest.raises(ValueError, match="sealed for the final report"):
        seeds.run_seeds(1, 10)  # outside a final run, no script reaches a sealed seed


def test_a_final_part_cut_off_resumes_on_its_seeds_and_its_finished_runs(tmp_path, monkeypatch):
    monkeypatch.setattr(seeds, "FIRST_SEED", 10)  # as above: the sealed path, without a sealed seed
    monkeypatch.setattr(seal, "FIRST_SEED", 10)
    ledger = tmp_path / "sealed_seeds.json"
    ledger.write_text(json.dumps({"spent": []}))
    monkeypatch.setattr(seal, "tree_changes", lambda out: [])
    monkeypatch.setattr(seal, "LEDGER", ledger)
    monkeypatch.setattr(seal, "configuration", lambda: {"sb3_hdc": "tree-a"})
    real_run_job, trained = experiment.run_job, []

    def cut_off_after_one(job):
        if trained:
            raise RuntimeError("cut off")
        trained.append(job)
        return real_run_job(job)

    monkeypatch.setattr(experiment, "run_job", cut_off_after_one)
    argv = ["--budget", "tiny", "--final", "--parts", "rl,categorical", "--workers", "1", "--out", str(tmp_path)]
    with pytest.raises(RuntimeError, match="cut off"):
        driver.main(argv)
    # the seeds of every part asked for are spent from the start, and the finished run is kept
    spent = json.loads(ledger.read_text())["spent"]
    assert [(e["part"], e["seeds"], e["finished"]) for e in spent] == [("rl", [10], False), ("categorical", [10], False)]
    cache = tmp_path / "results" / "report" / "unfinished" / "rl"
    assert len(list(cache.glob("*.json"))) == 1
    resumed: list[dict] = []
    monkeypatch.setattr(experiment, "run_job", lambda job: resumed.append(job) or real_run_job(job))
    driver.main(argv)
    part = json.loads((tmp_path / "results" / "report" / "rl.json").read_text())
    assert len(part["runs"]) == len(resumed) + 1 == len(budgets.BUDGETS["tiny"]["rl_variants"])
    assert trained[0] not in resumed and {run["seed"] for run in part["runs"]} == {10}
    spent = json.loads(ledger.read_text())["spent"]  # the same entries, now finished
    assert [(e["part"], e["seeds"], e["finished"]) for e in spent] == [("rl", [10], True), ("categorical", [10], True)]
    assert not cache.exists()  # its runs are in the saved part


def test_a_run_cache_gives_back_a_run_only_for_its_own_job(tmp_path):
    job = {"variant": "HDCQ", "env_id": "CartPole-v1", "seed": 3, "log_dir": tmp_path}
    run = {"final_score": np.float64(9.5), "scores": [1.0, 9.5]}
    assert common.cached_run(tmp_path, job) is None
    common.keep_run(tmp_path, job, run)
    assert common.cached_run(tmp_path, job) == {"final_score": 9.5, "scores": [1.0, 9.5]}
    assert common.cached_run(tmp_path, {**job, "seed": 4}) is None
    assert common.cached_run(None, job) is None
    assert not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize(
    "module, argv",
    [
        ("sweep", ["--env", "CartPole-v1", "--steps", "10", "--seeds", "0", "100"]),
        ("acrobot_readout", ["--seed", "100"]),
        ("float_paths", ["--seed", "101"]),
        ("dim_sweep", ["--seeds", "1,100"]),
        ("il_early_stopping", ["--seeds", "100"]),
        ("pivot_structure", ["--seeds", "100"]),
    ],
)
def test_tuning_and_probe_scripts_refuse_sealed_seeds(module, argv, capsys):
    import importlib

    with pytest.raises(SystemExit):
        importlib.import_module(f"benchmarks.{module}").main(argv)
    assert "sealed for the final report" in capsys.readouterr().err


def test_the_committed_results_re_render_byte_for_byte(tmp_path):
    """benchmarks/RESULTS.md is what the committed result files render to (on any machine): no number typed in."""
    import shutil

    committed = Path(seal.ROOT) / "benchmarks"
    shutil.copy(committed / "RESULTS.md", tmp_path / "RESULTS.md")  # the sections without saved results are kept
    shutil.copytree(committed / "results" / "report", tmp_path / "results" / "report")
    driver.main(["--parts", "", "--resume", "--out", str(tmp_path)])
    assert (tmp_path / "RESULTS.md").read_text() == (committed / "RESULTS.md").read_text()


def test_a_variant_that_leaves_the_entry_as_it_is_is_not_compared_with_it(monkeypatch):
    from sb3_hdc.configs import is_redundant

    # the NAV2 entries set the paper's dense pivots themselves: HDCQ-dense is HDCQ there, and nowhere else
    assert is_redundant("HDCQ-dense", "LidarNav2Fixed-v0") and not is_redundant("HDCQ-dense", "LidarAvoid-v0")
    assert not is_redundant("HDCQ-uniform", "LidarNav2Fixed-v0")
    assert not any(is_redundant(plain, "LidarNav2Fixed-v0") for plain in ("HDCQ", "DQN"))  # they change nothing
    with pytest.raises(ValueError, match="Unknown variant 'HDCQ-sparse'"):
        is_redundant("HDCQ-sparse", "LidarAvoid-v0")
    jobs: list[dict] = []
    monkeypatch.setattr(rl, "run_pool", lambda todo, workers, cache: jobs.extend(todo) or [])
    monkeypatch.setattr(rl, "references_of", lambda tasks, seeds, episodes: {})
    budget = {**budgets.BUDGETS["short"], "seeds": 1, "rl_steps": {"LidarAvoid-v0": 100, "LidarNav2Fixed-v0": 100}}
    rl.run(budget, common.Context())
    ran = {(job["env_id"], job["variant"]) for job in jobs}
    assert ("LidarAvoid-v0", "HDCQ-dense") in ran and ("LidarNav2Fixed-v0", "HDCQ-dense") not in ran
    assert ("LidarNav2Fixed-v0", "HDCQ") in ran and ("LidarNav2Fixed-v0", "DQN") in ran

    def runs(score: float) -> list[dict]:
        return [dict(final_score=score + seed, train_seconds_total=10.0) for seed in range(3)]

    grouped = {task: {"HDCQ": runs(1.0), "HDCQ-dense": runs(1.0)} for task in ("LidarAvoid-v0", "LidarNav2Fixed-v0")}
    lines = rl.checks(grouped, {})
    assert any(line.startswith("LidarAvoid-v0: permuted vs dense pivots, final score: **level**") for line in lines)
    assert "LidarNav2Fixed-v0: permuted vs dense pivots: not compared" in "\n".join(lines)
    assert not any(line.startswith("LidarNav2Fixed-v0: permuted vs dense pivots, final score") for line in lines)
