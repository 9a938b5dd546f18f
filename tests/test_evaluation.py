"""The evaluation protocol (sb3_hdc.evaluation): reference policies, intervals, verdicts, and how experiments use them."""

import gymnasium as gym
import numpy as np
import pytest

from sb3_hdc import evaluation
from sb3_hdc.checks import InvalidTypeError
from sb3_hdc.configs import make_eval_env, make_model
from sb3_hdc.envs.scaling import ScaleRanges
from sb3_hdc.experiment import LearningCurve, reference_runs, summary_table
from sb3_hdc.imitation import majority_action, scores_on_test_episodes


def test_reference_policies_do_nothing_or_act_at_random():
    policies = evaluation.reference_policies("LidarAvoid-v0", seed=3)
    assert list(policies) == ["always stop", "random"]
    stack = np.zeros((7, 720), np.float32)
    assert policies["always stop"].predict(stack)[0] == 0 and policies["always stop"].predict(stack)[0].shape == ()
    assert policies["always stop"].predict(np.zeros((4, 7, 720)))[0].tolist() == [0, 0, 0, 0]
    draws = policies["random"].predict(np.zeros((2000, 7, 720)))[0]
    assert draws.shape == (2000,) and set(np.unique(draws)) == set(range(9))
    again = evaluation.reference_policies("LidarAvoid-v0", seed=3)["random"].predict(np.zeros((2000, 7, 720)))[0]
    assert np.array_equal(draws, again)  # seeded
    assert list(evaluation.reference_policies("CartPole-v1")) == ["random"]  # no action does nothing there
    assert list(evaluation.reference_policies("MountainCar-v0")) == ["do nothing", "random"]
    with_majority = evaluation.reference_policies("GridNav-v0", majority=2)
    assert list(with_majority) == ["majority class", "random"] and with_majority["majority class"].predict(np.zeros(7))[0] == 2
    with pytest.raises(ValueError, match=r"action must be an action of Discrete\(3\), an integer in \[0, 2\], got 5"):
        evaluation.ConstantPolicy(gym.spaces.Box(0, 1, (2,)), gym.spaces.Discrete(3), 5)


def test_t_quantile_matches_the_table_of_student_s_t():
    for df, expected in [(1, 12.7062), (2, 4.3027), (4, 2.7764), (9, 2.2622), (29, 2.0452), (1000, 1.9623)]:
        assert evaluation.t_quantile(0.95, df) == pytest.approx(expected, abs=1e-4)
    assert evaluation.t_quantile(0.99, 4) == pytest.approx(4.6041, abs=1e-4)
    assert evaluation.t_quantile(0.5, 3) == pytest.approx(0.7649, abs=1e-4)
    with pytest.raises(ValueError, match="df"):
        evaluation.t_quantile(0.95, 0)


def test_mean_interval_is_student_s_t_and_covers_95_percent_where_the_bootstrap_does_not():
    mean, low, high = evaluation.mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    assert mean == 3.0 and high - mean == pytest.approx(2.7764 * np.std([1, 2, 3, 4, 5], ddof=1) / np.sqrt(5), abs=1e-3)
    assert evaluation.mean_interval([7.0]) == (7.0, 7.0, 7.0) and evaluation.mean_interval([3, 3, 3]) == (3.0, 3.0, 3.0)
    with pytest.raises(ValueError, match="finite"):
        evaluation.mean_interval([1.0, float("inf")])
    with pytest.raises(ValueError, match="at least one"):
        evaluation.mean_interval([])
    # coverage by simulation: normal per-seed values around a known mean
    rng = np.random.default_rng(0)
    for n_seeds in (3, 5, 10):
        samples = rng.normal(10.0, 3.0, (4000, n_seeds))
        covered = [low <= 10.0 <= high for _, low, high in map(evaluation.mean_interval, samples)]
        assert 0.935 <= np.mean(covered) <= 0.965, (n_seeds, np.mean(covered))
    bootstrap = [
        low <= 10.0 <= high for _, low, high in (evaluation.bootstrap_interval(s, n_resamples=400) for s in samples[:1000, :5])
    ]
    assert np.mean(bootstrap) < 0.90  # the percentile bootstrap is narrower than its label at 5 seeds


def test_target_verdict_needs_the_whole_interval_past_the_target():
    assert evaluation.target_verdict([10, 11, 12, 11, 10], 5) == "met"
    assert evaluation.target_verdict([1, 2, 3, 2, 1], 5) == "MISSED"
    assert evaluation.target_verdict([3, 7, 4, 6, 5], 5) == "undecided"  # the mean sits on it
    assert evaluation.target_verdict([6.0, 5.5], 5) == "undecided"  # two seeds: t(1) makes the interval wide
    assert evaluation.target_verdict([14.9], 14.2) == "met" and evaluation.target_verdict([7.6], 14.2) == "MISSED"


def test_learned_only_when_ahead_of_every_reference():
    always_stop, random = [100, 102, 98, 101, 99], [60, 80, 70, 75, 65]
    assert evaluation.learned_verdict([150, 155, 148, 152, 151], {"always stop": always_stop, "random": random}) == (
        "learned",
        {"always stop": "ahead", "random": "ahead"},
    )
    claim, said = evaluation.learned_verdict([100, 140, 90, 130, 95], {"always stop": always_stop, "random": random})
    assert claim == "not shown to have learned" and said == {"always stop": "level", "random": "ahead"}
    assert evaluation.learned_verdict([150.0], {"always stop": [100.0]})[0] == "not shown to have learned"  # one seed
    assert evaluation.learned_verdict([150, 151, 152], {}) == ("not shown to have learned", {})


def test_bootstrap_interval_and_verdict():
    mean, low, high = evaluation.bootstrap_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    assert mean == 3.0 and 1.0 <= low < 3.0 < high <= 5.0
    assert evaluation.bootstrap_interval([1.0, 2.0, 3.0, 4.0, 5.0]) == (mean, low, high)  # same values, same interval
    assert evaluation.bootstrap_interval([7.0]) == (7.0, 7.0, 7.0)
    wide = evaluation.bootstrap_interval([0.0, 10.0, 0.0, 10.0, 5.0])
    assert wide[2] - wide[1] > high - low
    assert evaluation.verdict([10, 11, 12, 11, 10], [1, 2, 3, 2, 1]) == "ahead"
    assert evaluation.verdict([1, 2, 3, 2, 1], [10, 11, 12, 11, 10]) == "behind"
    # a higher mean is not "ahead" while the intervals overlap (TRA's 149 +- 110 against 122 +- 15)
    assert evaluation.verdict([40, 300, 60, 250, 100], [110, 120, 130, 125, 127]) == "level"
    assert evaluation.verdict([100.0], [1.0]) == "level"  # one seed resolves nothing
    with pytest.raises(ValueError, match="finite"):
        evaluation.bootstrap_interval([1.0, float("nan")])
    with pytest.raises(ValueError, match="at least one"):
        evaluation.bootstrap_interval([])
    for confidence in (0, 1, 1.5, float("nan")):
        with pytest.raises(ValueError, match=r"confidence must be a finite number in \(0, 1\)"):
            evaluation.bootstrap_interval([1.0, 2.0], confidence=confidence)
    with pytest.raises(InvalidTypeError, match="confidence"):
        evaluation.bootstrap_interval([1.0, 2.0], confidence="0.9")


def test_every_policy_meets_the_same_episodes():
    # episode i starts from seed + i, whatever the policy did in episode i - 1
    class Starts(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.recorded = []

        def reset(self, **kwargs):
            observation, info = self.env.reset(**kwargs)
            self.recorded.append(np.asarray(self.env.unwrapped.robot.position).copy())
            return observation, info

    env = gym.make("LidarAvoid-v0")
    starts = {}
    for name, policy in evaluation.reference_policies("LidarAvoid-v0", seed=0).items():
        recording = Starts(env)
        played = evaluation.run_episodes(policy, recording, 3, seed=50)
        assert played["lengths"].shape == (3,) and np.all(played["lengths"] >= 1)
        starts[name] = np.array(recording.recorded)
    assert np.allclose(starts["always stop"], starts["random"])
    assert not np.allclose(starts["always stop"][0], starts["always stop"][1])  # and the episodes differ
    with pytest.raises(ValueError, match="n_episodes must be a positive integer, got 0"):
        evaluation.run_episodes(evaluation.reference_policies("LidarAvoid-v0")["random"], env, 0, seed=0)
    with pytest.raises(InvalidTypeError, match="n_episodes"):
        evaluation.run_episodes(evaluation.reference_policies("LidarAvoid-v0")["random"], env, 2.0, seed=0)


def test_first_step_at_a_fixed_threshold():
    assert evaluation.first_step_at([1000, 2000, 3000], [1.0, 5.0, 4.0], 4.0) == 2000
    assert evaluation.first_step_at([1000, 2000, 3000], [1.0, 2.0, 3.0], 4.0) is None
    with pytest.raises(ValueError, match="differ in shape"):
        evaluation.first_step_at([1000, 2000], [1.0], 1.0)


def test_scale_ranges_gives_dqn_the_encoders_scale():
    env = ScaleRanges(gym.make("LidarAvoid-v0"))
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped.lidar.max_range
    assert np.all(env.scale == np.float32(1 / raw))
    assert env.observation_space.high.max() == 1.0 and obs.dtype == np.float32
    assert 0.0 <= obs.min() and obs.max() <= 1.0 and obs.max() > 0.05
    raw_obs, _ = gym.make("LidarAvoid-v0").reset(seed=0)
    assert np.allclose(obs * raw, raw_obs, atol=1e-5)
    with pytest.raises(ValueError, match="Box"):
        ScaleRanges(gym.make("FrozenLake-v1"))
    with pytest.raises(ValueError, match="finite, positive upper bound"):
        ScaleRanges(gym.make("CartPole-v1"))
    # DQN's LiDAR entries train and are scored on scaled ranges; HDCQ's encoder scales by itself
    dqn = make_model("DQN", "LidarAvoid-v0", seed=0, learning_starts=10, buffer_size=100)
    assert dqn.observation_space.high.max() == 1.0
    assert isinstance(make_eval_env("dqn", "LidarAvoid-v0"), ScaleRanges)
    assert not isinstance(make_eval_env("hdcq", "LidarAvoid-v0"), ScaleRanges)
    # the evaluation env keeps the observation wrappers, not the reward shaping: the score is the task's
    from sb3_hdc.envs.shaping import ProgressShaping

    nav, chain = make_eval_env("dqn", "LidarNav1-v0"), []
    while isinstance(nav, gym.Wrapper):
        chain.append(type(nav))
        nav = nav.env
    assert chain[0] is ScaleRanges and ProgressShaping not in chain


def test_no_evaluation_before_the_first_update():
    model = make_model("HDCQ", "CartPole-v1", seed=0, learning_starts=200, policy_kwargs=dict(dim=256))
    curve = LearningCurve("CartPole-v1", eval_freq=100, n_eval_episodes=1, seed=0)
    model.learn(400, callback=curve)
    steps = [point[0] for point in curve.points]
    updates = [point[3] for point in curve.points]
    assert steps == [300, 400] and all(u > 0 for u in updates)  # 100 and 200 came before any update
    assert updates == sorted(updates) and len(curve.points[0][4]) == 1


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(eval_freq=0), ValueError, "eval_freq must be a positive integer, got 0"),
        (dict(eval_freq=100.0), InvalidTypeError, "eval_freq"),
        (dict(n_eval_episodes=-1), ValueError, "n_eval_episodes must be a positive integer, got -1"),
        (dict(n_eval_episodes=True), InvalidTypeError, "n_eval_episodes"),
    ],
)
def test_learning_curve_checks_its_counts(kwargs, error, message):
    with pytest.raises(error, match=message):
        LearningCurve("CartPole-v1", **{**dict(eval_freq=100, n_eval_episodes=1, seed=0), **kwargs})


def test_reference_runs_use_each_runs_evaluation_episodes():
    refs = reference_runs("LidarAvoid-v0", [100, 101], eval_episodes=2)
    stop = refs["always stop"]
    assert [r["seed"] for r in stop] == [100, 101] and all(len(r["episode_scores"][0]) == 2 for r in stop)
    # doing nothing survives until an obstacle arrives: more than a step, less than the whole episode
    assert all(1 < r["final_score"] < 300 for r in stop)
    table = summary_table({}, "LidarAvoid-v0", refs)
    assert "| always stop |" in table and "| random |" in table


def test_imitation_is_scored_on_test_data_against_the_majority_class():
    assert majority_action(np.array([2, 0, 2, 1])) == 2
    with pytest.raises(ValueError, match="No labels"):
        majority_action(np.array([], dtype=np.int64))
    env = gym.make("GridNav-v0")
    test = {"observations": np.stack([env.observation_space.sample() for _ in range(20)]), "actions": np.full(20, 3)}
    always_three = evaluation.ConstantPolicy(env.observation_space, env.action_space, 3)
    scores = scores_on_test_episodes(always_three, test, "GridNav-v0", negative=None, closed_loop_episodes=1)
    assert scores["accuracy"] == 1.0 and scores["test_samples"] == 20
    never_three = evaluation.ConstantPolicy(env.observation_space, env.action_space, 1)
    assert scores_on_test_episodes(never_three, test, "GridNav-v0", negative=None, closed_loop_episodes=1)["accuracy"] == 0.0
