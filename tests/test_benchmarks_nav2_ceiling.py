"""``benchmarks/nav2_ceiling.py``: the hand-written NAV2 policies that bound what a learner can score."""

import math

import gymnasium as gym
import numpy as np
import pytest

from benchmarks import nav2_ceiling
from sb3_hdc.envs.robot import STOP


@pytest.fixture
def env():
    env = gym.make("LidarNav2Fixed-v0")
    env.reset(seed=0)
    yield env
    env.close()


def scan_with_wall_ahead(n_beams: int, distance: float) -> np.ndarray:
    """Open space everywhere (12 m) but a wall across the robot's front at ``distance`` m."""
    angles = 2 * math.pi * np.arange(n_beams) / n_beams
    ranges = np.full(n_beams, 12.0)
    ahead = np.cos(angles) > 0.05
    ranges[ahead] = np.minimum(12.0, distance / np.cos(angles[ahead]))
    return ranges


def test_free_distance_reads_the_corridor_of_a_move(env):
    rule = nav2_ceiling.ReactiveNav(env, goal_known=False)
    ranges = scan_with_wall_ahead(rule.beam_angles.size, 0.6)
    assert rule.free_distance(ranges, 0.0) == pytest.approx(0.6, abs=0.01)  # straight into the wall
    assert rule.free_distance(ranges, math.pi / 2) > 5  # along it, to the left: the wall never enters the corridor
    ranges[::7] = np.inf  # dropped beams (the sensor reads nothing) block nothing
    assert rule.free_distance(ranges, 0.0) == pytest.approx(0.6, abs=0.01)


def test_reactive_rule_sidesteps_toward_its_aim_and_stops_when_boxed_in(env):
    rule = nav2_ceiling.ReactiveNav(env, goal_known=False, bearing=0.0)  # aims straight ahead
    n_beams = rule.beam_angles.size
    assert rule.predict(np.full((7, n_beams), 12.0))[0] == 1  # open space: straight on
    action = int(rule.predict(scan_with_wall_ahead(n_beams, 0.3)[None])[0])
    assert action in (3, 7)  # a wall 0.3 m ahead: the closest free moves to 0 degrees are left and right
    # 0.15 m from it, sliding along it would scrape it (the corridor is the robot's half-diagonal wide): back off
    assert int(rule.predict(scan_with_wall_ahead(n_beams, 0.15)[None])[0]) in (4, 5, 6)
    assert rule.predict(np.full((1, n_beams), 0.2))[0] == STOP  # boxed in


def test_rule_demonstrations_are_the_rules_actions_episode_by_episode(env):
    data = nav2_ceiling.rule_demonstrations("LidarNav2Fixed-v0", 2, seed=5)
    n = len(data["actions"])
    assert data["observations"].shape == (n, 7, 720) and data["episode_starts"].sum() == 2 and data["episode_starts"][0]
    rule = nav2_ceiling.ReactiveNav(env, goal_known=False)
    assert all(rule.predict(o)[0] == a for o, a in zip(data["observations"][:20], data["actions"][:20]))


def test_the_path_expert_reaches_the_goal_and_always_stop_scores_nothing():
    result = nav2_ceiling.measure(
        ("LidarNav2Fixed-v0",),
        seeds=1,
        episodes=1,
        imitate=("LidarNav2Fixed-v0",),
        il_episodes=(1, 2),
        il_epochs=1,
        il_test_episodes=1,
        bc_kwargs={"max_epochs": 15},
    )
    rows = result["tasks"]["LidarNav2Fixed-v0"]
    more = (f"{nav2_ceiling.IMITATION}, 2 episodes", f"{nav2_ceiling.BC_IMITATION}, 2 episodes")
    names = {
        "path expert",
        "reactive, goal bearing known",
        "reactive, scan only",
        nav2_ceiling.IMITATION,
        nav2_ceiling.BC_IMITATION,
        *more,
        "always stop",
        "random",
    }
    assert set(rows) == names and result["imitation"]["sizes"] == [1, 2]
    # each imitator learns the rule: on its own training episodes and on the held-out ones it matches the rule's
    # actions far more often than the majority action does (0.45 of them; the learners 0.93-0.99 when written)
    majority = result["imitation"]["majority"]["LidarNav2Fixed-v0"][0]
    assert 0.0 < majority < 0.7
    for learner in (nav2_ceiling.IMITATION, nav2_ceiling.BC_IMITATION, *more):
        assert len(rows[learner]["train_accuracy"]) == 1 and rows[learner]["train_accuracy"][0] > majority + 0.25
        assert len(rows[learner]["accuracy"]) == 1 and rows[learner]["accuracy"][0] > majority + 0.25
    for sizes in ((12, 0), (12, 12), ()):
        with pytest.raises(ValueError, match="il_episodes must be an integer >= 1"):
            nav2_ceiling.measure(("LidarNav2Fixed-v0",), il_episodes=sizes)
    assert rows["path expert"]["successes"] == [1.0] and rows["path expert"]["returns"][0] >= 1.5
    assert rows["always stop"]["returns"] == [0.0] and rows["always stop"]["successes"] == [0.0]
    assert "accuracy" not in rows["path expert"]
    text = "\n".join(nav2_ceiling.table(result))
    assert "| path expert | " in text and "| goal reached % | rule's held-out actions matched % (majority" in text
    assert "| on its training episodes % |" in text and f"| {more[0]} | " in text
    rows_of_table = [line for line in text.splitlines() if line.startswith("|")]
    assert len({line.count("|") for line in rows_of_table}) == 1  # hand-written, imitator and reference rows alike


def test_unknown_tasks_are_refused():
    with pytest.raises(SystemExit):
        nav2_ceiling.main(["--tasks", "LidarNav1-v0"])
    for sizes in ("0", "12,12", "twelve"):
        with pytest.raises(SystemExit):
            nav2_ceiling.main(["--il-episodes", sizes])


def test_a_table_without_training_shares_keeps_its_columns():
    rows = {"path expert": {"returns": [1.0], "successes": [1.0]}}
    rows[nav2_ceiling.IMITATION] = {"returns": [0.1], "successes": [0.0], "accuracy": [0.5]}  # a part made before
    text = nav2_ceiling.table({"tasks": {"Nav": rows}, "imitation": {"majority": {"Nav": [0.4]}}})
    assert "on its training episodes" not in "\n".join(text)
    assert len({line.count("|") for line in text if line.startswith("|")}) == 1
