"""
The baselines HDC imitation is compared with (paper V-A), trained on the same data, split and seeds:

- :class:`BehaviorCloning`: the paper's DNN, 3 fully connected layers of 512 units, cross-entropy,
  Adam, early stopping on the validation split. (The ``imitation`` library pins SB3 2.2 and
  gymnasium 0.29, so this small trainer lives here.) Its policy predicts like an SB3 policy.
- :class:`SinglePassHDC`: the older HDC robot approach: value hypervector bound to position
  hypervector, bundled over features (:class:`~sb3_hdc.encoders.LevelEncoder`, newest scan only),
  and one single-pass bundle per action.
"""

import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs
from tqdm import tqdm

from sb3_hdc.hdcq.policies import HDCPolicy
from sb3_hdc.imitation.data import PolicyLearner, as_demonstrations, resolve_spaces, split_episodes
from sb3_hdc.imitation.metrics import accuracy, negative_aware_accuracy


class BCPolicy(BasePolicy):
    """
    An MLP classifier over flattened observations (scaled by the observation space's finite bounds),
    predicting the action with the highest logit.

    :param observation_space: a Box observation space
    :param action_space: a Discrete action space
    :param net_arch: hidden layer sizes (default the paper's 3 x 512)
    """

    def __init__(
        self, observation_space: spaces.Box, action_space: spaces.Discrete, net_arch: tuple[int, ...] = (512, 512, 512)
    ):
        super().__init__(observation_space, action_space)
        self.net_arch = tuple(net_arch)
        high = np.abs(np.asarray(observation_space.high, dtype=np.float64)).reshape(-1)
        scale = np.where(np.isfinite(high) & (high > 0), 1.0 / np.where(high > 0, high, 1.0), 1.0)
        self.register_buffer("input_scale", th.as_tensor(scale, dtype=th.float32))
        n_inputs = int(np.prod(observation_space.shape))
        self.net = th.nn.Sequential(*create_mlp(n_inputs, int(action_space.n), list(self.net_arch)))

    def forward(self, obs: PyTorchObs) -> th.Tensor:  # type: ignore[override]
        assert isinstance(obs, th.Tensor)
        return self.net(obs.float().reshape(obs.shape[0], -1) * self.input_scale)

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self(observation).argmax(dim=1)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        # only what __init__ takes (BasePolicy's own list has feature-extractor arguments)
        return dict(observation_space=self.observation_space, action_space=self.action_space, net_arch=self.net_arch)


class BehaviorCloning(PolicyLearner):
    """
    Behaviour cloning with the paper's DNN.

    :param env: the env (or env id) the demonstrations come from
    :param observation_space: the observation space, when no env is given
    :param action_space: the Discrete action space, when no env is given
    :param net_arch: hidden layers (default 3 x 512)
    :param learning_rate: Adam step size
    :param batch_size: mini-batch size
    :param max_epochs: epochs at most
    :param patience: epochs without a better validation loss before stopping
    :param validation_fraction: fraction of the episodes held out (same split as HDCImitation for a seed)
    :param negative_action: the 'stop' action for the negative-aware accuracy (None: plain accuracy)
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
        self.observation_space, self.action_space = resolve_spaces(env, observation_space, action_space)
        self.learning_rate, self.batch_size = learning_rate, batch_size
        self.max_epochs, self.patience, self.validation_fraction = max_epochs, patience, validation_fraction
        self.negative_action, self.seed = negative_action, seed
        self._setup_device(device, seed)
        self.policy = BCPolicy(self.observation_space, self.action_space, net_arch).to(self.device)  # type: ignore[arg-type]
        self.epoch_log: list[dict[str, float]] = []  # one record per epoch

    def learn(self, demonstrations: Any, progress_bar: bool = False) -> "BehaviorCloning":
        """Train on demonstrations (a file, a dict or an (observations, actions) pair)."""
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        rng = np.random.default_rng(self.seed)
        train_idx, val_idx = split_episodes(data, self.validation_fraction, rng)
        if len(val_idx) == 0:
            val_idx = train_idx
        start = time.perf_counter()
        obs = th.as_tensor(data.observations, device=self.device)
        labels = th.as_tensor(data.actions, device=self.device)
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
                predicted, truth = logits.argmax(dim=1).cpu().numpy(), data.actions[val_idx]
            self.epoch_log.append(
                {
                    "epoch": epoch + 1,
                    "seconds": time.perf_counter() - start,
                    "val_loss": val_loss,
                    "val_negative_aware_accuracy": negative_aware_accuracy(truth, predicted, self.negative_action),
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
    The older HDC robot learner: level/position encoding of the newest frame and one bundle per
    action in a single pass; the action is the most (cosine-)similar bundle.

    :param env: the env (or env id) the demonstrations come from
    :param observation_space: the observation space, when no env is given
    :param action_space: the Discrete action space, when no env is given
    :param dim: hypervector dimension
    :param levels: quantisation levels of the value hypervectors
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
        self.seed = seed
        self.observation_space, self.action_space = resolve_spaces(env, observation_space, action_space)
        self._setup_device(device, seed)
        history = 1 if len(self.observation_space.shape) == 2 else None
        encoder_kwargs = {"levels": levels}
        self.policy = HDCPolicy(
            self.observation_space,
            self.action_space,
            lambda _: 0.0,
            encoder="level",
            dim=dim,
            history=history,
            encoder_kwargs=encoder_kwargs,
        ).to(self.device)

    @th.no_grad()
    def learn(self, demonstrations: Any, validation_fraction: float = 0.1, seed: int | None = None) -> "SinglePassHDC":
        """
        One pass: ``A_a = normalise(sum of the encodings labelled a)`` over the training split.

        :param seed: seed of the split (default: the constructor's, so every learner of one seed holds out the same episodes)
        """
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        seed = self.seed if seed is None else seed
        train_idx, _ = split_episodes(data, validation_fraction, np.random.default_rng(seed))
        start = time.perf_counter()
        action_hvs = self.policy.action_hypervectors
        action_hvs.zero_()
        encodings = self.policy.encoder.encode_sequence(data.observations[train_idx])
        action_hvs.index_add_(0, th.as_tensor(data.actions[train_idx], device=self.device), encodings)
        action_hvs /= action_hvs.norm(dim=1, keepdim=True).clamp_min(1e-12)
        self.train_seconds = time.perf_counter() - start
        return self
