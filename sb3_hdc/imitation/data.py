"""Demonstrations as the imitation learners take them: checked arrays of observations and actions."""

import pathlib
import zipfile
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.utils import get_device, set_random_seed

from sb3_hdc.checks import check_int
from sb3_hdc.envs.demonstrations import check_demonstrations, load
from sb3_hdc.threads import with_own_threads


class Demonstrations(NamedTuple):
    observations: np.ndarray  # (N, *obs_shape) float32
    actions: np.ndarray  # (N,) int64, env actions (start..start+n-1 of a Discrete(n, start) space)
    episode_starts: np.ndarray  # (N,) bool


DEMONSTRATIONS_FILE = (
    "a demonstrations file is an .npz written by sb3_hdc.envs.demonstrations (record + save, or its command line)"
)


def _check_demonstrations_file(path: pathlib.Path) -> None:
    """Refuse, with a clear message, a file that is not an ``.npz`` (zip) archive (an ``.npy`` array, a pickle, text)."""
    if not path.is_file():
        return  # sb3_hdc.envs.demonstrations.load says it does not exist
    if zipfile.is_zipfile(path):
        return
    with path.open("rb") as file:
        is_npy = file.read(6) == b"\x93NUMPY"
    what = "a single .npy array" if is_npy else f"not an .npz archive (suffix {path.suffix!r})"
    raise ValueError(
        f"{path} is {what}; {DEMONSTRATIONS_FILE}, holding observations, actions and episode_starts. "
        "Arrays in memory can be given as a dict or an (observations, actions) pair instead."
    )


def action_indices(actions: np.ndarray, action_space: spaces.Discrete) -> np.ndarray:
    """Rows of the action hypervectors (or logits) of env actions: ``actions - start`` (the same array if ``start`` is 0)."""
    start = int(action_space.start)
    return actions - start if start else actions


def check_action(name: str, action: Any, action_space: spaces.Discrete, allow_none: bool = False) -> None:
    """
    Refuse an argument that is not an action of ``action_space`` (``start..start+n-1``), or None where allowed.

    :raises TypeError: if it is not an integer (bools included)
    :raises ValueError: if it is out of range
    """
    if allow_none and action is None:
        return
    first, last = int(action_space.start), int(action_space.start) + int(action_space.n) - 1
    check_int(name, action, first, last, accepted=f"an action in {first}..{last}{' or None' if allow_none else ''}")


def as_demonstrations(source: Any, observation_space: spaces.Space, action_space: spaces.Discrete) -> Demonstrations:
    """
    Demonstrations from a file, a dict or an ``(observations, actions)`` pair, checked against the spaces.

    :param source: a path to an ``.npz`` of :mod:`sb3_hdc.envs.demonstrations`, a dict with ``observations``,
        ``actions`` (env actions, ``start..start+n-1``; and optionally ``episode_starts``), or a pair of arrays
    :param observation_space: the learner's observation space
    :param action_space: the learner's action space
    :raises ValueError: saying what does not fit (an ``.npy`` or other non-``.npz`` file included)
    """
    if isinstance(source, (str, pathlib.Path)):
        _check_demonstrations_file(pathlib.Path(source))
        source = load(source)
    if isinstance(source, tuple) and len(source) == 2:
        source = {"observations": source[0], "actions": source[1]}
    if not isinstance(source, dict) or "observations" not in source or "actions" not in source:
        raise ValueError(
            "Demonstrations must be a .npz path, a dict with 'observations' and 'actions', or a pair of arrays; "
            f"got {type(source).__name__}"
        )
    start = int(action_space.start)
    observations, actions, starts = check_demonstrations(
        source["observations"],
        source["actions"],
        source.get("episode_starts"),
        observation_space,
        action_space if start == 0 else None,  # its check knows actions 0..n-1 only: with a start, checked below
    )
    if start:
        last = start + int(action_space.n) - 1
        if actions.min() < start or actions.max() > last:
            raise ValueError(
                f"The demonstrations: actions span [{actions.min()}, {actions.max()}]; the model accepts {start}..{last} "
                f"(the env actions of {action_space})"
            )
    return Demonstrations(observations, actions, starts)


def split_episodes(
    data: Demonstrations, validation_fraction: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """
    Training and validation indices. Whole episodes are held out when there are several (consecutive
    steps are nearly identical, so a per-sample split would leak); otherwise single samples.

    :param data: demonstrations
    :param validation_fraction: fraction of the episodes (or samples) held out
    :param rng: generator of the split (a seed gives the same split to every learner)
    """
    n = len(data.actions)
    if validation_fraction <= 0:
        return np.arange(n), np.zeros(0, dtype=np.int64)
    episode = np.cumsum(data.episode_starts) - 1
    n_episodes = int(episode[-1]) + 1
    if n_episodes >= 2:
        n_val = max(1, int(round(validation_fraction * n_episodes)))
        is_val = np.isin(episode, rng.choice(n_episodes, size=n_val, replace=False))
    else:
        is_val = rng.random(n) < validation_fraction
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def resolve_spaces(
    env: gym.Env | str | None, observation_space: spaces.Space | None, action_space: spaces.Space | None
) -> tuple[spaces.Space, spaces.Discrete]:
    """The spaces of an env (or env id), or the ones given; the action space must be Discrete."""
    if isinstance(env, str):
        env = gym.make(env)
    if env is not None:
        observation_space, action_space = env.observation_space, env.action_space
    if observation_space is None or action_space is None:
        raise ValueError("Give an env (or env id), or both observation_space and action_space")
    if not isinstance(action_space, spaces.Discrete):
        raise ValueError(f"Imitation learners support Discrete action spaces only, got {action_space}")
    return observation_space, action_space


class PolicyLearner:
    """What the imitation learners share: a ``policy`` (an SB3 ``BasePolicy``) that predicts."""

    policy: Any
    device: th.device

    def _setup_device(self, device: th.device | str, seed: int | None) -> None:
        """Pick the device and seed the generators (before the policy's random weights or bases are drawn)."""
        self.device = get_device(device)
        if seed is not None:
            set_random_seed(seed, using_cuda=self.device.type == "cuda")

    @with_own_threads
    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict``: the policy's action for one observation or a batch (on the learner's ``n_threads``)."""
        return self.policy.predict(observation, state, episode_start, deterministic)
