import pathlib
from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule

from sb3_hdc import serialization
from sb3_hdc.checks import InvalidTypeError
from sb3_hdc.encoders import HDEncoder, TemporalWindow, make_encoder
from sb3_hdc.encoders.base import DEFAULT_DIM
from sb3_hdc.serialization import register_safe_class

if TYPE_CHECKING:
    from sb3_hdc.deploy.runtime import PolicyStreamingActor


@register_safe_class
class HDCPolicy(BasePolicy):
    """
    HDC Q-function (paper IV-C): one *action hypervector* ``A_a`` per action, and
    ``Q(s, a) = <A_a, E(s)>`` with ``E`` the encoder's hypervector of the observation.
    A target copy ``A'`` gives the bootstrap values. Both start at zero.

    Everything is a torch buffer (no gradients): the action hypervectors are updated in closed
    form by :class:`~sb3_hdc.HDCQ`.

    Row ``i`` of the action hypervectors is the env action ``start + i`` of a ``Discrete(n, start)``
    action space: :meth:`q_values` and :meth:`td_errors` work on indices ``0..n-1``, while
    :meth:`predict` (and ``forward``) return env actions ``start..start+n-1``.

    :param observation_space: Observation space (Box of shape (F,) or (L, F), or Discrete)
    :param action_space: Action space (Discrete)
    :param lr_schedule: learning rate schedule (kept for SB3's interface; HDCQ reads its own)
    :param encoder: ``"auto"`` (circular for (L, F) scan stacks, RFF for flat Box, codebook for
        Discrete, bound value-position codebooks for MultiDiscrete), or a kind of the encoder registry
        (:data:`sb3_hdc.encoders.registry.REGISTRY`): ``"circular"``, ``"nearest"`` (scans by their nearest return),
        ``"nearest+circular"`` (both side by side), ``"corridors"`` (scans by their free corridors), ``"rff"``,
        ``"discrete"``, ``"level"``, ``"multidiscrete"``; or an ``HDEncoder`` class
    :param dim: hypervector dimension ``D``, a positive multiple of 8 (default :data:`~sb3_hdc.encoders.base.DEFAULT_DIM`)
    :param kappa: beams per pivot of the circular encoder (default 10)
    :param history: scans ``L`` bundled per observation (default: all rows of the observation)
    :param encoder_kwargs: further encoder arguments, e.g. ``dict(bandwidth=2.0)``
    """

    action_space: spaces.Discrete

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        lr_schedule: Schedule,
        encoder: str | type[HDEncoder] = "auto",
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        encoder_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"HDCPolicy supports Discrete action spaces only, got {action_space}")
        if encoder_kwargs is not None and not isinstance(encoder_kwargs, dict):
            raise InvalidTypeError(f"encoder_kwargs must be a dict or None, got {encoder_kwargs!r}")
        super().__init__(observation_space, action_space)
        self.encoder_name = encoder
        self.dim = dim
        self.kappa = kappa
        self.history = history
        self.encoder_kwargs = dict(encoder_kwargs or {})
        self.encoder = make_encoder(observation_space, encoder, dim=dim, kappa=kappa, history=history, **self.encoder_kwargs)
        n_actions = int(action_space.n)
        self.action_start = int(action_space.start)  # env action of row 0 of the action hypervectors
        self.register_buffer("action_hypervectors", th.zeros(n_actions, dim))
        self.register_buffer("target_action_hypervectors", th.zeros(n_actions, dim))

    @property
    def device(self) -> th.device:
        """The device of the hypervectors (SB3's default looks at parameters only, and there are none)."""
        return self.action_hypervectors.device

    def encode(self, obs: PyTorchObs) -> th.Tensor:
        """
        Encodings ``E`` of a batch of observations, ``(B, D)``. For a long time-ordered sequence
        (a demonstration dataset), ``policy.encoder.encode_sequence`` encodes each scan once.
        """
        assert isinstance(obs, th.Tensor), "HDCPolicy does not support Dict observations"
        return self.encoder(obs)

    def q_values(self, encodings: th.Tensor) -> th.Tensor:
        """``<A_a, E>`` for every action, ``(B, n_actions)``."""
        return encodings @ self.action_hypervectors.T

    def target_q_values(self, encodings: th.Tensor) -> th.Tensor:
        """``<A'_a, E>`` for every action, ``(B, n_actions)``."""
        return encodings @ self.target_action_hypervectors.T

    def td_errors(
        self,
        encodings: th.Tensor,
        actions: th.Tensor,
        rewards: th.Tensor,
        dones: th.Tensor,
        next_encodings: th.Tensor,
        discounts: th.Tensor | float,
    ) -> th.Tensor:
        """
        ``q_true - q_pred`` with ``q_pred = <A_(a_t), E_t>`` and
        ``q_true = r_t + gamma * (1 - done) * max_a <A'_a, E_(t+1)>`` (no bootstrap on termination).

        :param encodings: ``E_t``, ``(B, D)``
        :param actions: ``(B, 1)`` action indices (env action minus the action space's ``start``)
        :param rewards: ``(B, 1)``
        :param dones: ``(B, 1)`` termination flags (timeouts already removed)
        :param next_encodings: ``E_(t+1)``, ``(B, D)``
        :param discounts: ``gamma`` (or per-sample discounts ``(B, 1)``)
        :return: ``(B,)``
        """
        q_pred = th.gather(self.q_values(encodings), 1, actions.long().reshape(-1, 1))
        next_q = self.target_q_values(next_encodings).max(dim=1, keepdim=True).values
        q_true = rewards + (1.0 - dones) * discounts * next_q
        return (q_true - q_pred).reshape(-1)

    def forward(self, obs: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def decide(self, encodings: th.Tensor) -> th.Tensor:
        """The decision rule: action indices (env action minus ``start``) for a batch of encodings, ``(B,)``;
        the greedy ``argmax_a <A_a, E>``."""
        return self.q_values(encodings).argmax(dim=1)

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self.to_env_actions(self.decide(self.encode(observation)).reshape(-1))

    def to_env_actions(self, indices: th.Tensor) -> th.Tensor:
        """Env actions of action indices: ``index + start`` (the same tensor where ``start`` is 0)."""
        return indices + self.action_start if self.action_start else indices

    def update_target(self) -> None:
        """``A' <- A``."""
        self.target_action_hypervectors.copy_(self.action_hypervectors)

    def streaming_actor(self) -> "StreamingActor | PolicyStreamingActor":
        """
        An actor that encodes one new scan per decision by the policy's decision rule. On the CPU it is the
        numpy runtime (:class:`~sb3_hdc.deploy.runtime.PolicyStreamingActor`, about twice as fast as torch at
        one scan), which takes the action hypervectors again whenever they changed; on another device, or for
        an encoder of a class other than a registered twin's (a user's subclass), the torch
        :class:`StreamingActor`. Both return env actions.
        """
        from sb3_hdc.deploy.runtime import PolicyStreamingActor  # numpy only: no cycle, no cost until asked for
        from sb3_hdc.encoders.registry import has_twin

        if self.action_hypervectors.device.type == "cpu" and has_twin(self.encoder, exact_class=True):
            return PolicyStreamingActor(self)
        return StreamingActor(self)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.pop("normalize_images", None)  # BaseModel's, which __init__ does not take (observations are encoded, not images)
        data.update(
            dict(
                lr_schedule=self._dummy_schedule,
                encoder=self.encoder_name,
                dim=self.dim,
                kappa=self.kappa,
                history=self.history,
                encoder_kwargs=self.encoder_kwargs,
            )
        )
        return data

    def save(self, path: str | pathlib.Path) -> None:  # type: ignore[override]
        """
        Save the policy alone (SB3's ``policy.save``): its constructor arguments in safe forms and its
        hypervectors, in a zip written atomically, without pickle (see :mod:`sb3_hdc.serialization`).

        :param path: the file (``.zip`` added without a suffix)
        """
        data = {key: value for key, value in self._get_constructor_parameters().items() if key != "lr_schedule"}
        serialization.write_zip(path, {"hdc_policy": type(self).__name__, **data}, {"policy": self.state_dict()})

    @classmethod
    def load(cls, path: str | pathlib.Path, device: th.device | str = "auto", trusted: bool = False) -> "HDCPolicy":  # type: ignore[override]
        """
        Load a policy saved with :meth:`save` (SB3's ``policy.load``), exactly.

        :param path: the file
        :param device: the device to load onto
        :param trusted: accept pickled constructor arguments (a custom encoder class), which run code from the file
        :raises ValueError: for a file that is not a policy file of this class
        """
        from stable_baselines3.common.utils import get_device

        data, params, _ = serialization.read_zip(path, device=device, trusted=trusted)
        saved_class = data.pop("hdc_policy", None)
        if saved_class != cls.__name__ or "policy" not in params:
            what = f"a {saved_class} file" if saved_class else "not an HDC policy file"
            raise ValueError(f"{path} is {what}, not one of {cls.__name__}.save")
        serialization.check_finite(params, path)
        policy = cls(lr_schedule=cls._dummy_schedule, **data).to(get_device(device))
        policy.load_state_dict(params["policy"])
        return policy


class StreamingActor:
    """
    Action selection for a robot that receives one scan at a time, by the policy's decision rule
    (:meth:`HDCPolicy.decide`: the greedy argmax, or an imitation policy's ``stop_when_unsure``): the
    temporal bundle is updated incrementally (:class:`~sb3_hdc.encoders.TemporalWindow`), so a
    decision costs one scan encoding plus ``n_actions`` dot products, whatever ``L``.

    .. code-block:: python

        actor = model.policy.streaming_actor()
        action = actor.reset(first_observation)  # full (L, F) stack
        action = actor.act(new_scan)  # (F,) newest scan only

    :param policy: a trained :class:`HDCPolicy`
    """

    def __init__(self, policy: HDCPolicy) -> None:
        self.policy = policy
        self.window: TemporalWindow = policy.encoder.stream()

    @th.inference_mode()
    def reset(self, observation: np.ndarray) -> int:
        """Start from a full observation; returns the action for it."""
        return self._decide(self.window.reset(observation))

    @th.inference_mode()
    def act(self, scan: np.ndarray) -> int:
        """Push the newest scan and return the action."""
        return self._decide(self.window.push(scan))

    def _decide(self, encoding: th.Tensor) -> int:
        """The env action (``start`` added) the policy's decision rule (:meth:`HDCPolicy.decide`) picks."""
        return int(self.policy.decide(encoding[None])[0]) + self.policy.action_start
