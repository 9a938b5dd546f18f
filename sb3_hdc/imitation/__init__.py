from sb3_hdc.imitation.baselines import BehaviorCloning, SinglePassHDC
from sb3_hdc.imitation.data import Demonstrations, as_demonstrations
from sb3_hdc.imitation.hdc_imitation import (
    HDCImitation,
    HDCImitationPolicy,
    hard_negative_weights,
    hard_negatives,
    stop_when_unsure,
)
from sb3_hdc.imitation.logs import actions_from_velocities, from_carmen, from_rosbag
from sb3_hdc.imitation.metrics import (
    accuracy,
    closed_loop_score,
    confusion_matrix,
    majority_action,
    negative_aware_accuracy,
    scores_on_test_episodes,
)

__all__ = [
    "BehaviorCloning",
    "Demonstrations",
    "HDCImitation",
    "HDCImitationPolicy",
    "SinglePassHDC",
    "accuracy",
    "actions_from_velocities",
    "as_demonstrations",
    "closed_loop_score",
    "confusion_matrix",
    "from_carmen",
    "from_rosbag",
    "hard_negative_weights",
    "hard_negatives",
    "majority_action",
    "negative_aware_accuracy",
    "stop_when_unsure",
    "scores_on_test_episodes",
]
