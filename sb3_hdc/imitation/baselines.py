"""
The baselines HDC imitation is compared with (paper V-A), trained on the same data, split and seeds:

- :class:`BehaviorCloning`: the paper's DNN, 3 fully connected layers of 512 units, cross-entropy,
  Adam, early stopping on the validation split. (The ``imitation`` library pins SB3 2.2 and
  gymnasium 0.29, so this small trainer lives here.) Its policy predicts like an SB3 policy.
- :class:`SinglePassHDC`: the older HDC robot approach: value hypervector bound to position
  hypervector, bundled over features (:class:`~sb3_hdc.encoders.LevelEncoder`, newest scan only),
  and one single-pass bundle per action.
"""

import pathlib
import time
import zipfile
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_flattened_obs_dim, preprocess_obs
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.common.utils import get_device
from tqdm import tqdm

from sb3_hdc import serialization
from sb3_hdc.checks import check_bool, check_dim, check_int, check_real
from sb3_hdc.hdcq.policies import HDCPolicy
from sb3_hdc.imitation.data import (
    PolicyLearner,
    action_indices,
    as_demonstrations,
    check_action,
    resolve_spaces,
    split_episodes,
)
from sb3_hdc.imitation.metrics import accuracy, negative_aware_accuracy
from sb3_hdc.tensors import to_numpy


@serialization.register_safe_class
class BCPolicy(BasePolicy):
    """
    An MLP classifier over flattened observations, predicting the action with the highest logit. A ``Box``
    is scaled by its finite bounds; ``Discrete`` and ``MultiDiscrete`` categories are one-hot encoded, as SB3's
    ``preprocess_obs`` does for its own policies. Logit ``i`` is the env action ``start + i`` of a
    ``Discrete(n, start)`` action space: ``predict`` returns env actions.

    :param observation_space: a Box, Discrete or MultiDiscrete observation space
    :param action_space: a Discrete action space
    :param net_arch: hidden layer sizes, integers >= 1 (default the paper's 3 x 512)
    """

    def __init__(
        self, observation_space: spaces.Space, action_space: spaces.Discrete, net_arch: tuple[int, ...] = (512, 512, 512)
    ):
        message = f"net_arch must be a sequence of layer sizes (integers >= 1), got {net_arch!r}"
        if isinstance(net_arch, (str, bytes)) or not hasattr(net_arch, "__iter__"):
            raise TypeError(message)
        if any(isinstance(size, (bool, np.bool_)) or not isinstance(size, (int, np.integer)) for size in net_arch):
            raise TypeError(message)
        if any(size < 1 for size in net_arch):
            raise ValueError(message)
        super().__init__(observation_space, action_space)
        self.net_arch = tuple(net_arch)
        if not isinstance(observation_space, (spaces.Box, spaces.Discrete, spaces.MultiDiscrete)):
            raise ValueError(
                f"BehaviorCloning supports Box, Discrete and MultiDiscrete observation spaces, got {observation_space}"
            )
        self.categorical = not isinstance(observation_space, spaces.Box)
        n_inputs = get_flattened_obs_dim(observation_space)  # one input per category of a categorical space
        scale = np.ones(n_inputs)
        if not self.categorical:
            high = np.abs(np.asarray(observation_space.high, dtype=np.float64)).reshape(-1)
            scale = np.where(np.isfinite(high) & (high > 0), 1.0 / np.where(high > 0, high, 1.0), 1.0)
        self.register_buffer("input_scale", th.as_tensor(scale, dtype=th.float32))
        self.n_inputs = n_inputs
        self.action_start = int(action_space.start)  # env action of logit 0
        self.net = th.nn.Sequential(*create_mlp(n_inputs, int(action_space.n), list(self.net_arch)))

    def forward(self, obs: PyTorchObs) -> th.Tensor:  # type: ignore[override]
        assert isinstance(obs, th.Tensor)
        if self.categorical:
            obs = preprocess_obs(obs.long(), self.observation_space)  # one-hot
        return self.net(obs.float().reshape(obs.shape[0], self.n_inputs) * self.input_scale)

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        actions = self(observation).argmax(dim=1)
        return actions + self.action_start if self.action_start else actions

    def _get_constructor_parameters(self) -> dict[str, Any]:
        # only what __init__ takes (BasePolicy's own list has feature-extractor arguments)
        return dict(observation_space=self.observation_space, action_space=self.action_space, net_arch=self.net_arch)

    def save(self, path: str | pathlib.Path) -> None:  # type: ignore[override]
        """Save the policy (constructor arguments in safe forms, weights) to a zip, atomically, without pickle."""
        data = {"bc_policy": True, **self._get_constructor_parameters()}
        serialization.write_zip(path, data, {"policy": self.state_dict()})

    @classmethod
    def load(cls, path: str | pathlib.Path, device: th.device | str = "auto", trusted: bool = False) -> "BCPolicy":  # type: ignore[override]
        """
        Load a policy saved with :meth:`save`. A file of SB3's ``BasePolicy.save`` (a pickle) is refused
        unless ``trusted``, since loading it runs code from the file.
        """
        if zipfile.is_zipfile(path) and "data" not in zipfile.ZipFile(path).namelist():
            if not trusted:
                raise serialization.UnsafeFileError(
                    f"{path} is a policy file of SB3's BasePolicy.save, a pickle that would run code when loaded; "
                    "pass trusted=True only for a file you trust"
                )
            return super().load(str(path), device=device)
        data, params, _ = serialization.read_zip(path, device=device, trusted=trusted)
        if not data.pop("bc_policy", False) or "policy" not in params:
            raise ValueError(f"{path} is not a BC policy file")
        serialization.check_finite(params, path)
        policy = cls(**data).to(get_device(device))
        policy.load_state_dict(params["policy"])
        return policy


class BehaviorCloning(PolicyLearner):
    """
    Behaviour cloning with the paper's DNN.

    Actions are env actions (demonstrations, ``negative_action``, ``predict``): ``start..start+n-1``
    of a ``Discrete(n, start)`` space.

    :param env: the env (or env id) the demonstrations come from
    :param observation_space: the observation space, when no env is given
    :param action_space: the Discrete action space, when no env is given
    :param net_arch: hidden layers (default 3 x 512)
    :param learning_rate: Adam step size (a finite number > 0)
    :param batch_size: mini-batch size (an integer >= 1)
    :param max_epochs: epochs at most (an integer >= 1)
    :param patience: epochs without a better validation loss before stopping (an integer >= 1)
    :param validation_fraction: fraction of the episodes held out (same split as HDCImitation for a seed), in [0, 1)
    :param negative_action: the 'stop' action for the negative-aware accuracy, an action of the action space
        (None: plain accuracy)
    :param seed: seed of the weights, the split and the batches
    :param device: torch device
    """

    def __init__(
        self,
        env: gym.Env | str | None = None,
        observation_space: spaces.Space | None = None,
        action_space: spaces.Space | None = None,
        net_arch: tuple[int, ...] = (512, 512, 512),
        learning_rate: float = 1e-3,
        batch_size: int = 256,
        max_epochs: int = 100,
        patience: int = 5,
        validation_fraction: float = 0.1,
        negative_action: int | None = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
    ) -> None:
        check_real("learning_rate", learning_rate, 0, low_open=True)
        batch_size = check_int("batch_size", batch_size, 1)
        max_epochs = check_int("max_epochs", max_epochs, 1)
        patience = check_int("patience", patience, 1)
        check_real("validation_fraction", validation_fraction, 0, 1, high_open=True)
        self.observation_space, self.action_space = resolve_spaces(env, observation_space, action_space)
        check_action("negative_action", negative_action, self.action_space, allow_none=True)
        self.learning_rate, self.batch_size = learning_rate, batch_size
        self.max_epochs, self.patience, self.validation_fraction = max_epochs, patience, validation_fraction
        self.negative_action, self.seed = negative_action, seed
        self._setup_device(device, seed)
        self.policy = BCPolicy(self.observation_space, self.action_space, net_arch).to(self.device)  # type: ignore[arg-type]
        self.epoch_log: list[dict[str, float]] = []  # one record per epoch

    def learn(self, demonstrations: Any, progress_bar: bool = False) -> "BehaviorCloning":
        """
        Train on demonstrations (a file, a dict or an (observations, actions) pair, env actions). A refused
        call leaves the model as it was.

        :param demonstrations: see :func:`~sb3_hdc.imitation.as_demonstrations`
        :param progress_bar: show a progress bar over epochs (a bool)
        """
        check_bool("progress_bar", progress_bar)
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        rng = np.random.default_rng(self.seed)
        train_idx, val_idx = split_episodes(data, self.validation_fraction, rng)
        if len(val_idx) == 0:
            val_idx = train_idx
        start = time.perf_counter()
        obs = th.as_tensor(data.observations, device=self.device)
        labels = th.as_tensor(action_indices(data.actions, self.action_space), device=self.device)
        negative = None if self.negative_action is None else self.negative_action - int(self.action_space.start)
        optimizer = th.optim.Adam(self.policy.parameters(), lr=self.learning_rate)
        best_loss, best_state, waited = float("inf"), None, 0
        self.epoch_log, self.best_epoch = [], 1
        for epoch in tqdm(range(self.max_epochs), desc="behaviour cloning epochs", disable=not progress_bar):
            self.policy.train()
            for batch in np.array_split(rng.permutation(train_idx), max(1, len(train_idx) // self.batch_size)):
                batch_t = th.as_tensor(batch, device=self.device)
                loss = th.nn.functional.cross_entropy(self.policy(obs[batch_t]), labels[batch_t])
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
            self.policy.eval()
            with th.no_grad():
                val_t = th.as_tensor(val_idx, device=self.device)
                logits = self.policy(obs[val_t])
                val_loss = float(th.nn.functional.cross_entropy(logits, labels[val_t]))
                predicted, truth = to_numpy(logits.argmax(dim=1)), to_numpy(labels[val_t])
            self.epoch_log.append(
                {
                    "epoch": epoch + 1,
                    "seconds": time.perf_counter() - start,
                    "val_loss": val_loss,
                    "val_negative_aware_accuracy": negative_aware_accuracy(truth, predicted, negative),
                    "val_accuracy": accuracy(truth, predicted),
                }
            )
            if val_loss < best_loss - 1e-4:
                best_loss, waited, self.best_epoch = val_loss, 0, epoch + 1
                best_state = {k: v.clone() for k, v in self.policy.state_dict().items()}
            else:
                waited += 1
                if waited >= self.patience:
                    break
        if best_state is not None:  # the epoch kept is the last one that improved by more than the tolerance
            self.policy.load_state_dict(best_state)
        self.train_seconds = time.perf_counter() - start
        self.validation_indices = val_idx
        return self


class SinglePassHDC(PolicyLearner):
    """
    The older HDC robot learner (the paper's [13]): one bundle per action in a single pass; the action is the
    most (cosine-)similar bundle. A ``Box`` observation gets the level/position encoding of its newest frame; a
    ``Discrete`` or ``MultiDiscrete`` one (categories, as in the RORB grid task) gets [13]'s own encoding, a value
    hypervector bound to its feature's position hypervector and bundled over the features
    (:class:`~sb3_hdc.encoders.MultiDiscreteEncoder`).

    :param env: the env (or env id) the demonstrations come from
    :param observation_space: the observation space, when no env is given
    :param action_space: the Discrete action space, when no env is given
    :param dim: hypervector dimension (a positive multiple of 8)
    :param levels: quantisation levels of the value hypervectors of a ``Box`` (an integer >= 2)
    :param seed: seed of the random hypervectors and of the validation split
    :param device: torch device
    """

    def __init__(
        self,
        env: gym.Env | str | None = None,
        observation_space: spaces.Space | None = None,
        action_space: spaces.Space | None = None,
        dim: int = 10_000,
        levels: int = 16,
        seed: int | None = None,
        device: th.device | str = "auto",
    ) -> None:
        check_dim(dim)
        check_int("levels", levels, 2)
        self.seed = seed
        self.observation_space, self.action_space = resolve_spaces(env, observation_space, action_space)
        self._setup_device(device, seed)
        if isinstance(self.observation_space, (spaces.Discrete, spaces.MultiDiscrete)):
            encoding: dict[str, Any] = {"encoder": "auto"}  # the categories' own encoder
        else:
            history = 1 if len(self.observation_space.shape) == 2 else None
            encoding = {"encoder": "level", "history": history, "encoder_kwargs": {"levels": levels}}
        self.policy = HDCPolicy(self.observation_space, self.action_space, lambda _: 0.0, dim=dim, **encoding).to(self.device)

    @th.no_grad()
    def learn(self, demonstrations: Any, validation_fraction: float = 0.1, seed: int | None = None) -> "SinglePassHDC":
        """
        One pass: ``A_a = normalise(sum of the encodings labelled a)`` over the training split. A refused
        call leaves the model as it was.

        :param demonstrations: see :func:`~sb3_hdc.imitation.as_demonstrations` (env actions)
        :param validation_fraction: fraction of the episodes held out, in [0, 1)
        :param seed: seed of the split (default: the constructor's, so every learner of one seed holds out the same episodes)
        """
        check_real("validation_fraction", validation_fraction, 0, 1, high_open=True)
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        seed = self.seed if seed is None else seed
        train_idx, _ = split_episodes(data, validation_fraction, np.random.default_rng(seed))
        start = time.perf_counter()
        action_hvs = self.policy.action_hypervectors
        encodings = self.policy.encoder.encode_sequence(data.observations[train_idx])  # may refuse: before any change
        action_hvs.zero_()
        labels = action_indices(data.actions[train_idx], self.action_space)
        action_hvs.index_add_(0, th.as_tensor(labels, device=self.device), encodings)
        action_hvs /= action_hvs.norm(dim=1, keepdim=True).clamp_min(1e-12)
        self.train_seconds = time.perf_counter() - start
        return self
