"""
Categorical features on GridNav-v0 (RORB): HDC-IL with the MultiDiscrete encoding (a value codebook
bound to per-feature position hypervectors, bundled over the features) against HDC-IL with random
Fourier features on the Box form of the same observation, and behaviour cloning (3x512 MLP) on the
Box form. The expert acts from the env's state, so one seed gives the same episodes in both forms:
every method sees the same demonstrations, split and seeds.

Data that chose nothing: each learner trains and selects its model on the training episodes; the
accuracy is on test episodes from other seeds, the closed-loop return on closed-loop seeds of their
own. Reference rows on the same data: the training labels' majority class, and a random policy.
Values: mean over seeds with a 95% Student-t interval; "ahead"/"behind" only where intervals separate.

    python -m benchmarks.categorical [--seeds 5] [--episodes 60] [--test-episodes 40] [--epochs 20]

Writes benchmarks/results/categorical.json.
"""

import argparse

import gymnasium as gym
import numpy as np

from benchmarks.common import save_result
from benchmarks.imitation_quality import seeds_for
from benchmarks.seeds import run_seeds
from sb3_hdc import BehaviorCloning, HDCImitation
from sb3_hdc import evaluation as protocol
from sb3_hdc.envs import demonstrations
from sb3_hdc.imitation import majority_action, scores_on_test_episodes

TASK = "GridNav-v0"
FORMS = {"box": {}, "multidiscrete": {"observation": "multidiscrete"}}
METHODS = {  # name -> (observation form, learner)
    "HDC-IL, MultiDiscrete encoding": "multidiscrete",
    "HDC-IL, RFF on the Box form": "box",
    "BC (3x512), Box form": "box",
}


def run_seed(index: int, episodes: int, test_episodes: int, epochs: int, closed_loop: int) -> dict[str, dict[str, float]]:
    """The ``index``-th seed's rows; its data and its models take the same protocol seed (sealed under --final)."""
    seed = protocol_seed(index)
    seeds = seeds_for(seed)
    data, test = {}, {}
    for form, kwargs in FORMS.items():
        data[form] = demonstrations.record(TASK, episodes, seed=seeds["train"], env_kwargs=kwargs)
        test[form] = demonstrations.record(TASK, test_episodes, seed=seeds["test"], env_kwargs=kwargs)
    assert np.array_equal(data["box"]["actions"], data["multidiscrete"]["actions"]), "the two forms must be the same episodes"
    rows: dict[str, dict[str, float]] = {}
    for name, form in METHODS.items():
        if name.startswith("BC"):
            model = BehaviorCloning(TASK, seed=seed, negative_action=None).learn(data[form])
        else:
            env = gym.make(TASK, **FORMS[form])
            model = HDCImitation(env, seed=seed, negative_action=None).learn(data[form], epochs=epochs)
        scores = scores_on_test_episodes(
            model, test[form], TASK, None, closed_loop, seeds["closed_loop"], env_kwargs=FORMS[form] or None
        )
        rows[name] = {"accuracy": scores["accuracy"], "closed_loop": scores["closed_loop_score"]}
    references = protocol.reference_policies(TASK, seed=seed, majority=majority_action(data["box"]["actions"]))
    for name, policy in references.items():
        scores = scores_on_test_episodes(policy, test["box"], TASK, None, closed_loop, seeds["closed_loop"])
        rows[name] = {"accuracy": scores["accuracy"], "closed_loop": scores["closed_loop_score"]}
    return rows


def protocol_seed(index: int) -> int:
    """The ``index``-th seed of a run: sealed under ``benchmarks.report --final``, a tuning seed otherwise."""
    return run_seeds(1, index)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=60, help="training demonstrations (the imitation benchmark's)")
    parser.add_argument("--test-episodes", type=int, default=40)
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--closed-loop", type=int, default=10, help="closed-loop episodes per seed")
    args = parser.parse_args()
    runs = [run_seed(i, args.episodes, args.test_episodes, args.epochs, args.closed_loop) for i in range(args.seeds)]
    names = list(runs[0])
    print(f"{TASK}, {args.seeds} seeds, {args.episodes} training / {args.test_episodes} test episodes; mean [95% CI]")
    print(f"{'':34} {'test accuracy %':>24} {'closed-loop return':>24}")
    for name in names:
        accuracy = [100 * run[name]["accuracy"] for run in runs]
        closed = [run[name]["closed_loop"] for run in runs]
        print(f"{name:34} {protocol.format_interval(accuracy):>24} {protocol.format_interval(closed, 2):>24}")
    md, rff = "HDC-IL, MultiDiscrete encoding", "HDC-IL, RFF on the Box form"
    for other in (rff, "BC (3x512), Box form", "majority class"):
        for key, what in (("accuracy", "accuracy"), ("closed_loop", "closed-loop return")):
            verdict = protocol.verdict([r[md][key] for r in runs], [r[other][key] for r in runs])
            print(f"MultiDiscrete HDC-IL against {other}, {what}: {verdict}")
    print(f"written to {save_result('categorical', {'runs': runs, 'args': vars(args)})}")


if __name__ == "__main__":
    main()
