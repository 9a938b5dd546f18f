import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from sb3_hdc.evaluation import TaskFacts, reference_policies, task_facts
from sb3_hdc.experiment import episode_scores
from sb3_hdc.imitation.metrics import closed_loop_score

EXPECTED = {
    "LidarEnv": TaskFacts("steps survived", 0),  # its default task is obstacle avoidance
    "LidarAvoid-v0": TaskFacts("steps survived", 0),
    "LidarTrack-v0": TaskFacts("steps survived", 0),
    "LidarNav1-v0": TaskFacts("return", 0),
    "LidarNav2-v0": TaskFacts("return", 0),
    "LidarNav2Fixed-v0": TaskFacts("return", 0),
    "GridNav-v0": TaskFacts("return", None),
    "CartPole-v1": TaskFacts("return", None),
    "Acrobot-v1": TaskFacts("return", 1),
    "MountainCar-v0": TaskFacts("return", 1),
}


@pytest.mark.parametrize("env_id", sorted(EXPECTED))
def test_every_task_declares_its_score_and_stop_action(env_id):
    assert task_facts(env_id) == EXPECTED[env_id]
    names = set(reference_policies(env_id))
    assert ("always stop" in names or "do nothing" in names) == (EXPECTED[env_id].stop_action is not None)


def test_lidar_env_is_scored_by_its_task_everywhere():
    """LidarEnv(task="nav2") is navigation: scored by return, by the experiments and by the imitation metrics alike."""
    policy = reference_policies("LidarNav2-v0")["always stop"]
    env = gym.wrappers.RecordEpisodeStatistics(gym.make("LidarEnv", task="nav2"))
    assert task_facts(env) == TaskFacts("return", 0)
    scores = episode_scores(policy, "LidarEnv", 2, seed=0, env=env)
    closed = closed_loop_score(policy, "LidarEnv", n_episodes=2, seed=0, env_kwargs={"task": "nav2"})
    assert np.isclose(scores.mean(), closed["score"]) and np.isclose(closed["score"], closed["mean_return"])
    avoid = closed_loop_score(policy, "LidarEnv", n_episodes=2, seed=0)  # the default task: steps survived
    assert avoid["score"] == avoid["mean_length"]


class Declared(gym.Env):
    observation_space = gym.spaces.Box(0, 1, (2,))
    action_space = gym.spaces.Discrete(3)
    metadata = {"score": "steps survived", "stop_action": 2}


def test_a_users_env_declares_facts_in_its_metadata():
    assert task_facts(Declared()) == TaskFacts("steps survived", 2)
    Declared.metadata = {"score": "distance"}
    with pytest.raises(ValueError, match="declares score 'distance'"):
        task_facts(Declared())


def test_the_training_stack_does_not_import_the_simulator_until_an_env_is_made():
    code = (
        "import sys\n"
        "from sb3_hdc import HDCQ, HDCImitation\n"
        "import sb3_hdc.experiment, sb3_hdc.cli, sb3_hdc.zoo, sb3_hdc.evaluation\n"
        "assert 'pymunk' not in sys.modules, 'pymunk imported by the training stack'\n"
        "import gymnasium as gym\n"
        "gym.make('LidarEnv')\n"
        "assert 'pymunk' in sys.modules\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
