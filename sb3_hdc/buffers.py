"""
Replay buffers that store hypervector encodings instead of raw observations (paper IV-C).

:class:`HDCReplayBuffer` keeps every *frame* hypervector (one LiDAR scan's ``H``) once,
bit-packed, in a ring shared by all transitions; a transition holds only the serial numbers of
the ``L`` frames of its observation and of its next observation. Consecutive transitions of an
episode share ``L - 1`` frames, so a transition costs about one packed frame (``D / 8`` bytes)
instead of two raw ``L x F`` float stacks, and ``sample`` rebuilds ``E_t`` and ``E_(t+1)`` from
the packed frames without re-encoding any scan.

:class:`PrioritizedHDCReplayBuffer` adds the paper's prioritized replay by *surprise*
``|q_true - q_pred|`` of each transition under the action hypervectors of the moment it was
stored, with a vectorized sum-tree.
"""

import warnings
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer, ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

from sb3_hdc.checks import check_bool, check_int, check_real
from sb3_hdc.encoders import CircularEncoder, HDEncoder
from sb3_hdc.encoders.registry import numpy_encoder
from sb3_hdc.hypervectors import bipolar_sums, check_countable, pack_bipolar, slide_twice_counts, twice_positive_counts
from sb3_hdc.serialization import register_safe_class
from sb3_hdc.sum_tree import SumTree
from sb3_hdc.tensors import to_numpy


class HDCReplayBufferSamples(NamedTuple):
    """
    A mini-batch of encoded transitions: SB3's ``ReplayBufferSamples`` with the encodings ``E_t`` and
    ``E_(t+1)`` in place of the observations, and, as SB3's samples carry ``discounts``, the
    importance-sampling ``weights`` (None: uniform) and the flat ``indices`` for ``update_priorities``.
    """

    encodings: th.Tensor
    actions: th.Tensor
    next_encodings: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None = None
    weights: th.Tensor | None = None
    indices: np.ndarray | None = None


#: ``surprise(encodings, actions, rewards, dones, next_encodings) -> |q_true - q_pred|`` (tensors)
SurpriseFn = Callable[[th.Tensor, th.Tensor, th.Tensor, th.Tensor, th.Tensor], th.Tensor]


class _Stack(NamedTuple):
    """The ``L`` frames of one stored observation: their serials, hypervectors and unscaled bundle."""

    serials: np.ndarray  # (L,) int64
    hvs: th.Tensor  # (L, D), newest first
    total: th.Tensor  # (D,): sum_l rho^l(H_l), unscaled


class _EnvCache(NamedTuple):
    """The last next-observation stored for one env: its raw frames, its stack and its encoding ``E``."""

    raw_frames: np.ndarray
    stack: _Stack
    encoding: th.Tensor


class _FrameTwin:
    """
    A step's few new scans encoded on the CPU through the circular encoder's numpy twin: a single scan costs the
    torch encoder's two dozen small tensor operations (about 220 us at D = 4096), the twin's a few array calls
    (about 60 us). The twin is taken again whenever the encoder's bases change (a loaded state dict). Its bits are
    the torch encoder's up to float rounding (the registry's agreement tests; 5 of 12.3M bits differed on 3,000
    simulated scans), and scans outside ``[0, max_range]`` or not finite go to the torch encoder, which warns
    and clips, or refuses, as it does elsewhere.
    """

    def __init__(self) -> None:
        self._twin: Any = None
        self._taken: tuple = ()

    def encode(self, encoder: HDEncoder, frames: np.ndarray) -> np.ndarray | None:
        """``(n, D)`` booleans ``H > 0`` of ``(n, F)`` scans, or None where the torch encoder must take them."""
        frames = np.asarray(frames, dtype=np.float32)
        if not (np.isfinite(frames).all() and frames.min() >= 0 and frames.max() <= encoder.max_range):
            return None
        # the encoder's own buffer dict (it has no submodules): Module.buffers()'s generator costs more than the scan
        tensors = encoder._buffers.values() if not encoder._modules else encoder.buffers()
        state = (id(encoder), *((tensor.data_ptr(), tensor._version) for tensor in tensors if tensor is not None))
        if state != self._taken:
            self._twin, self._taken = numpy_encoder(encoder), state
        return np.stack([self._twin.encode(frame) for frame in frames])


class _FramePlan(NamedTuple):
    """Where one env's step takes its frames from: its cache, or new frames (rows into the step's new frames)."""

    cached: bool  # the observation is the env's cached stack (the previous step's next observation)
    obs_rows: np.ndarray | None  # else, (L,): the observation's rows among the new frames
    shifted: bool  # the next observation is the observation shifted by one new frame
    next_rows: np.ndarray  # the next observation's rows among the new frames: (1,) if shifted, else (L,)


UNSHARED_STEPS_WARNING = 100  # consecutive in-episode steps with no shared frame before the buffer warns


@register_safe_class
class HDCReplayBuffer(ReplayBuffer):
    """
    Uniform replay buffer of hypervector encodings (see the module docstring).

    The buffer is created before the policy (SB3's ``_setup_model`` order); HDCQ then calls
    :meth:`attach` with the policy's encoder. The encoder is not pickled with the buffer: after
    ``load_replay_buffer`` HDCQ attaches it again, and the buffer checks it is the one its frames
    were encoded with (the encoder's fingerprint is taken when the first frame is stored).

    The prioritization hooks HDCQ calls on every buffer (:meth:`flush_surprise`, :meth:`anneal`,
    :meth:`update_priorities`) do nothing here; :class:`PrioritizedHDCReplayBuffer` implements them.

    Actions are stored as indices ``0..n-1`` into the action hypervectors: for a
    ``Discrete(n, start)`` space, the env action minus ``start`` (HDCQ stores them so).

    :param buffer_size: max number of transitions (an integer >= 1; shared by the envs, as in SB3)
    :param observation_space: observation space
    :param action_space: action space (Discrete)
    :param device: PyTorch device of the sampled tensors
    :param n_envs: number of parallel environments (an integer >= 1)
    :param optimize_memory_usage: not supported (frames are already shared); must be False
    :param handle_timeout_termination: treat ``TimeLimit.truncated`` as non-terminal (bootstrap), as SB3 does
    :param n_steps: sample ``n_steps``-step returns, as SB3's ``NStepReplayBuffer`` (an integer >= 1; 1, the
        default, is the one-step transition). A sample's reward is ``sum_k gamma^k r_(t+k)`` up to the first
        end of episode (termination or truncation) or the newest stored step, its next encoding is that last
        step's, and its ``discounts`` are ``gamma^k`` for the ``k`` steps taken
    :param gamma: the discount of the n-step return (finite, in [0, 1]; HDCQ passes its own ``gamma``)
    """

    observations: None  # type: ignore[assignment]
    next_observations: None  # type: ignore[assignment]
    importance_exponent: float | None = None  # uniform replay: no importance sampling

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_steps: int = 1,
        gamma: float = 0.99,
    ) -> None:
        check_int("buffer_size", buffer_size, 1)
        check_int("n_steps", n_steps, 1)
        check_real("gamma", gamma, 0, 1)
        check_int("n_envs", n_envs, 1)
        if check_bool("optimize_memory_usage", optimize_memory_usage):
            raise ValueError(
                f"{type(self).__name__} already shares frames between consecutive transitions; use optimize_memory_usage=False"
            )
        check_bool("handle_timeout_termination", handle_timeout_termination)
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"{type(self).__name__} supports Discrete action spaces only, got {action_space}")
        # Not ReplayBuffer.__init__: it would allocate raw observation arrays.
        BaseBuffer.__init__(self, buffer_size, observation_space, action_space, device, n_envs=n_envs)
        self.buffer_size = max(buffer_size // n_envs, 1)
        self.optimize_memory_usage = False
        self.handle_timeout_termination = handle_timeout_termination
        self.n_steps = int(n_steps)
        self.gamma = float(gamma)
        self.observations = None
        self.next_observations = None
        self.actions = np.zeros((self.buffer_size, self.n_envs, self.action_dim), dtype=np.int64)
        self.rewards = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.dones = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.timeouts = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.encoder: HDEncoder | None = None
        self.encoder_fingerprint: str | None = None
        # Frame ring: frame with serial s lives in row s % len(frames).
        self.frames = np.zeros((0, 0), dtype=np.uint8)
        self.frames_written = 0
        self.obs_serials = np.zeros((0, 0, 0), dtype=np.int64)
        self.next_serials = np.zeros((0, 0, 0), dtype=np.int64)
        self.oldest_serials = np.zeros(self.buffer_size, dtype=np.int64)  # per position: the oldest frame it holds
        self._env_cache: list[_EnvCache | None] = [None] * self.n_envs
        self._unshared_steps = np.zeros(self.n_envs, dtype=np.int64)
        self._warned_unshared = False
        self._frame_twin = _FrameTwin()  # the CPU path of a step's new scans (_encode_new_frames)

    # --- encoder -------------------------------------------------------------------------------

    def attach(self, encoder: HDEncoder, surprise: SurpriseFn | None = None) -> None:
        """
        Give the buffer the encoder its frames are (or were) encoded with.

        :param encoder: the policy's encoder
        :param surprise: the surprise of transitions (used by the prioritized buffer; ignored here)
        :raises ValueError: if the buffer already holds frames of a different encoder
        """
        if (
            self.size() > 0
            and self.encoder_fingerprint is not None
            and encoder_fingerprint(encoder) != self.encoder_fingerprint
        ):
            raise ValueError(
                "This replay buffer holds frames encoded by a different encoder (other bases, dimension or "
                "history) than the model's; its encodings would be meaningless. Load it into the model that "
                "filled it, or start a new buffer."
            )
        self.encoder = encoder
        if self.frames.shape[1] != encoder.dim // 8:
            history = encoder.history
            check_countable(history)  # the sampled bundles are counted in uint8
            capacity = self.buffer_size * self.n_envs + 2 * history * self.n_envs + 8
            self.frames = np.zeros((capacity, encoder.dim // 8), dtype=np.uint8)
            self.obs_serials = np.zeros((self.buffer_size, self.n_envs, history), dtype=np.int64)
            self.next_serials = np.zeros((self.buffer_size, self.n_envs, history), dtype=np.int64)
            self.frames_written = 0
            self.reset()

    # --- the prioritization hooks (no-ops for uniform replay) ---------------------------------------

    def flush_surprise(self) -> None:
        """Compute the pending surprises (prioritized buffer); nothing is pending in uniform replay."""

    def anneal(self, progress_remaining: float) -> None:
        """Set the importance-sampling exponent for the training progress (prioritized buffer)."""

    def update_priorities(self, indices: np.ndarray, surprise: np.ndarray | th.Tensor) -> None:
        """Set the priorities of sampled transitions from their new surprise (prioritized buffer)."""

    def _require_encoder(self) -> HDEncoder:
        if self.encoder is None:
            raise RuntimeError(f"{type(self).__name__} has no encoder: call attach(policy.encoder) first")
        return self.encoder

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["encoder"] = None  # the model re-attaches its encoder after loading
        state.pop("_frame_twin", None)  # a cache of the encoder, taken again after loading
        state["_env_cache"] = [None] * self.n_envs
        return state

    # --- storing -------------------------------------------------------------------------------

    def _frames_of(self, obs: np.ndarray) -> np.ndarray:
        """``(n_envs, L, *frame_shape)`` frames of a batch of observations, newest first."""
        encoder = self._require_encoder()
        return encoder.frames(obs)

    # Frame sharing. A stored observation's frames come from two places only: frames encoded at
    # this add, and its env's cached stack (the next observation stored at the previous add, which
    # the rollout hands back as the new observation). So, per env, the oldest frame a transition
    # holds never precedes the oldest one of the transition stored before it: ``oldest_serials``
    # (per position, over envs) is nondecreasing in insertion order. A frame is live while the
    # oldest surviving transition or a cache holds it; ``add`` checks the ordering and
    # ``_reserve_frames`` grows the ring instead of overwriting a live frame.

    def _oldest_live_serial(self) -> int:
        """The oldest serial still needed once position ``pos`` is overwritten (stored transitions and caches)."""
        candidates = [c.stack.serials.min() for c in self._env_cache if c is not None]
        if self.full:
            candidates.append(self.oldest_serials[(self.pos + 1) % self.buffer_size])
        elif self.pos > 0:
            candidates.append(self.oldest_serials[0])
        return int(min(candidates)) if candidates else self.frames_written

    def _reserve_frames(self, n_new: int) -> np.ndarray:
        """Serials for ``n_new`` frames, growing the ring rather than overwriting live frames."""
        capacity = len(self.frames)
        oldest_live = self._oldest_live_serial()
        needed = self.frames_written + n_new - oldest_live
        if needed > capacity:
            new_capacity = max(needed, int(capacity * 1.25) + 1)
            grown = np.zeros((new_capacity, self.frames.shape[1]), dtype=np.uint8)
            live = np.arange(oldest_live, self.frames_written)
            grown[live % new_capacity] = self.frames[live % capacity]
            self.frames = grown
        serials = np.arange(self.frames_written, self.frames_written + n_new)
        self.frames_written += n_new
        return serials

    @staticmethod
    def _new_rows(rows: np.ndarray, to_encode: list[np.ndarray]) -> np.ndarray:
        """
        Queue the frames of ``rows`` for encoding and return their indices in ``to_encode``; a row
        equal to the row before it (the padding of a stack at reset) shares that row's frame.
        """
        indices = np.empty(len(rows), dtype=np.int64)
        for i, row in enumerate(rows):
            if i > 0 and np.array_equal(row, rows[i - 1]):
                indices[i] = indices[i - 1]
            else:
                to_encode.append(row)
                indices[i] = len(to_encode) - 1
        return indices

    def _warn_if_unshared(self, env: int, obs_frames: np.ndarray, next_frames: np.ndarray, done: bool) -> None:
        """Warn once when in-episode steps share no frame: the stack is probably not newest first."""
        if self._warned_unshared or done or self.encoder.history < 2:  # type: ignore[union-attr]
            return
        if np.array_equal(next_frames[:-1], obs_frames[1:]) and not np.array_equal(obs_frames[1:], obs_frames[:-1]):
            reason = "the observation stacks are oldest first"
        else:
            self._unshared_steps[env] += 1
            if self._unshared_steps[env] < UNSHARED_STEPS_WARNING:
                return
            reason = f"{UNSHARED_STEPS_WARNING} consecutive in-episode steps shared no frame"
        self._warned_unshared = True
        warnings.warn(
            f"{type(self).__name__}: {reason}. The HDC encoders expect the frames of an observation newest "
            "first (row 0 the newest scan, as sb3_hdc.envs.world stacks them), so that a step shares L - 1 frames with "
            "the one before; now every step encodes L frames (slower, the same encodings). Check any wrapper "
            "that reorders the stack.",
            stacklevel=4,  # the caller of add (add -> _track_sharing -> here)
        )

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """
        Store one step of every env: encode the frames that are new, pack them into the frame ring
        and store the transition as the serials of its frames.

        :param obs: the observations, ``(n_envs, *obs_shape)`` (an array, or a tensor on any device)
        :param next_obs: the next observations, ``(n_envs, *obs_shape)``
        :param action: the action indices ``0..n-1``, ``n_envs * action_dim`` of them
        :param reward: the rewards, ``(n_envs,)``
        :param done: the ends of episode, ``(n_envs,)``
        :param infos: the envs' info dicts (``TimeLimit.truncated`` marks a timeout)
        :raises ValueError: on a wrong shape or action, or frames the encoder refuses (the buffer is left as it was)
        """
        encoder = self._require_encoder()
        obs, next_obs, actions = self._checked_step(obs, next_obs, action)
        obs_frames, next_frames = self._frames_of(obs), self._frames_of(next_obs)
        dones = to_numpy(done).reshape(self.n_envs)
        plans, to_encode = self._plan_shared_frames(obs_frames, next_frames)
        # encode first: an encoder that refuses the frames (NaN, negative ranges) leaves the buffer as it was
        new_hvs = self._encode_new_frames(to_encode)
        self._track_sharing(plans, obs_frames, next_frames, dones)
        if self.encoder_fingerprint is None:  # the first frames: remember whose encoding they are
            self.encoder_fingerprint = encoder_fingerprint(encoder)
        new_serials = self._write_packed_frames(new_hvs)
        stacks = [self._stacks_of(env, plan, new_hvs, new_serials) for env, plan in enumerate(plans)]
        next_encodings = self._write_serials_and_caches(stacks, next_frames)
        self._write_transition(actions, reward, dones, infos)
        self._on_add(self.pos, th.stack([obs_stack.total for obs_stack, _ in stacks]) * encoder.scale, next_encodings)
        self._advance()

    def _checked_step(
        self, obs: np.ndarray | th.Tensor, next_obs: np.ndarray | th.Tensor, action: np.ndarray | th.Tensor
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Check the shapes of a step's observations and its action indices.

        :param obs: the observations (an array, or a tensor on any device), ``n_envs * prod(obs_shape)`` values
        :param next_obs: the next observations, likewise
        :param action: the action indices, ``n_envs * action_dim`` whole numbers in ``0..n-1``
        :return: the observations and next observations as ``(n_envs, *obs_shape)`` arrays (Discrete
            observations arrive as ``(n_envs,)``, as in SB3's ``ReplayBuffer.add``), and the actions as an array
        :raises ValueError: on a wrong number of values or an action out of ``0..n-1``
        """
        expected = (self.n_envs, *self.obs_shape)
        obs, next_obs = to_numpy(obs), to_numpy(next_obs)  # SB3 passes arrays; a tensor may lie on a GPU
        for name, value in (("obs", obs), ("next_obs", next_obs)):
            if np.size(value) != np.prod(expected):
                raise ValueError(f"{name} has shape {np.shape(value)}, expected {expected} (n_envs, *obs_shape)")
        actions = to_numpy(action)
        n_actions = int(self.action_space.n)  # type: ignore[attr-defined]
        if actions.size != self.n_envs * self.action_dim or not (
            np.all(actions == np.round(actions)) and np.all(actions >= 0) and np.all(actions < n_actions)
        ):
            raise ValueError(
                f"action must hold {self.n_envs} action indices in 0..{n_actions - 1} (the env action minus the "
                f"space's start), got {actions.tolist()}"
            )
        return obs.reshape(expected), next_obs.reshape(expected), actions

    def _plan_shared_frames(
        self, obs_frames: np.ndarray, next_frames: np.ndarray
    ) -> tuple[list[_FramePlan], list[np.ndarray]]:
        """
        Decide, per env, which frames of a step are new and which are shared with the previous step:
        the observation is the env's cached stack or new rows, and the next observation is the
        observation shifted by one new frame or new rows.

        :param obs_frames: ``(n_envs, L, *frame_shape)`` frames of the observations, newest first
        :param next_frames: ``(n_envs, L, *frame_shape)`` frames of the next observations, newest first
        :return: each env's plan, and the new frames to encode (the plans' rows index them)
        """
        history = self._require_encoder().history
        to_encode: list[np.ndarray] = []
        plans = []
        for env in range(self.n_envs):
            cache = self._env_cache[env]
            cached = cache is not None and np.array_equal(obs_frames[env], cache.raw_frames)
            obs_rows = None if cached else self._new_rows(obs_frames[env], to_encode)
            shifted = history > 1 and np.array_equal(next_frames[env, 1:], obs_frames[env, :-1])
            next_rows = self._new_rows(next_frames[env, :1] if shifted else next_frames[env], to_encode)
            plans.append(_FramePlan(cached, obs_rows, shifted, next_rows))
        return plans, to_encode

    def _encode_new_frames(self, to_encode: list[np.ndarray]) -> th.Tensor:
        """
        Encode the new frames of a step, before anything is stored. A step has at least one per env
        (the next observation's newest frame).

        :param to_encode: the frames, each ``frame_shape``
        :return: their hypervectors ``(len(to_encode), D)`` on the encoder's device
        :raises ValueError: if the encoder refuses the frames (NaN, negative ranges)
        """
        encoder = self._require_encoder()
        device = next(iter(encoder.buffers())).device
        frames = np.stack(to_encode)
        if device.type == "cpu" and type(encoder) is CircularEncoder:
            bits = self.__dict__.setdefault("_frame_twin", _FrameTwin()).encode(encoder, frames)
            if bits is not None:
                return th.from_numpy(np.where(bits, np.float32(1.0), np.float32(-1.0)))
        return encoder.encode_frames(th.as_tensor(frames, device=device))

    def _track_sharing(
        self, plans: list[_FramePlan], obs_frames: np.ndarray, next_frames: np.ndarray, dones: np.ndarray
    ) -> None:
        """
        Count, per env, the consecutive steps that shared no frame, and warn once when they point to a
        stack that is not newest first (:meth:`_warn_if_unshared`).

        :param plans: the step's plans (:meth:`_plan_shared_frames`)
        :param obs_frames: ``(n_envs, L, *frame_shape)`` frames of the observations
        :param next_frames: ``(n_envs, L, *frame_shape)`` frames of the next observations
        :param dones: ``(n_envs,)`` ends of episode (a step that ends its episode shares nothing with the next)
        """
        for env, plan in enumerate(plans):
            if plan.shifted:
                self._unshared_steps[env] = 0
            else:
                self._warn_if_unshared(env, obs_frames[env], next_frames[env], bool(dones[env]))

    def _write_packed_frames(self, new_hvs: th.Tensor) -> np.ndarray:
        """
        Pack new frame hypervectors into the frame ring (growing it rather than overwriting live frames).

        :param new_hvs: ``(n_new, D)`` bipolar hypervectors
        :return: the serials given to them, ``(n_new,)``
        """
        new_serials = self._reserve_frames(len(new_hvs))
        self.frames[new_serials % len(self.frames)] = pack_bipolar(new_hvs)
        return new_serials

    def _stacks_of(self, env: int, plan: _FramePlan, new_hvs: th.Tensor, new_serials: np.ndarray) -> tuple[_Stack, _Stack]:
        """
        The stacks of one env's observation and next observation, from its cache and the new frames.
        Where the next observation is the observation shifted by one new frame, its bundle slides:
        ``E_(t+1) = H_(t+1) + rho(E_t) - rho^L(H_(t-L+1))``.

        :param env: env index
        :param plan: its plan (:meth:`_plan_shared_frames`)
        :param new_hvs: ``(n_new, D)`` hypervectors of the step's new frames
        :param new_serials: ``(n_new,)`` their serials
        :return: the observation's stack and the next observation's
        """
        encoder = self._require_encoder()
        if plan.cached:
            obs_stack = self._env_cache[env].stack  # type: ignore[union-attr]
        else:
            obs_stack = self._new_stack(plan.obs_rows, new_hvs, new_serials)  # type: ignore[arg-type]
        if not plan.shifted:
            return obs_stack, self._new_stack(plan.next_rows, new_hvs, new_serials)
        newest = new_hvs[int(plan.next_rows[0])][None]
        next_stack = _Stack(
            np.concatenate([new_serials[plan.next_rows], obs_stack.serials[:-1]]),
            th.cat([newest, obs_stack.hvs[:-1]]),
            encoder.slide(obs_stack.total[None], newest, obs_stack.hvs[-1:])[0],
        )
        return obs_stack, next_stack

    def _new_stack(self, rows: np.ndarray, new_hvs: th.Tensor, new_serials: np.ndarray) -> _Stack:
        """
        A stack of new frames only.

        :param rows: ``(L,)`` the stack's rows among the step's new frames, newest first
        :param new_hvs: ``(n_new, D)`` hypervectors of the step's new frames
        :param new_serials: ``(n_new,)`` their serials
        """
        hvs = new_hvs[th.as_tensor(rows)]
        return _Stack(new_serials[rows], hvs, self._require_encoder().temporal_sum(hvs[None])[0])

    def _write_serials_and_caches(self, stacks: list[tuple[_Stack, _Stack]], next_frames: np.ndarray) -> th.Tensor:
        """
        Store the serials of the frames of transition ``pos`` and cache each env's next observation
        (the rollout hands it back as the next step's observation).

        :param stacks: per env, the observation's stack and the next observation's (:meth:`_stacks_of`)
        :param next_frames: ``(n_envs, L, *frame_shape)`` raw frames of the next observations
        :return: the next encodings ``E_(t+1)``, ``(n_envs, D)``
        """
        scale = self._require_encoder().scale
        next_encodings = []
        for env, (obs_stack, next_stack) in enumerate(stacks):
            self.obs_serials[self.pos, env] = obs_stack.serials
            self.next_serials[self.pos, env] = next_stack.serials
            next_encoding = next_stack.total * scale
            self._env_cache[env] = _EnvCache(next_frames[env].copy(), next_stack, next_encoding)
            next_encodings.append(next_encoding)
        return th.stack(next_encodings)

    def _write_transition(
        self, actions: np.ndarray, reward: np.ndarray, dones: np.ndarray, infos: list[dict[str, Any]]
    ) -> None:
        """
        Store the rest of transition ``pos``, once its serials are: the oldest frame it holds (checking
        the frame-liveness ordering), its actions, rewards, ends of episode and timeouts.

        :param actions: the checked action indices, ``n_envs * action_dim`` of them
        :param reward: the rewards, ``(n_envs,)``
        :param dones: ``(n_envs,)`` ends of episode
        :param infos: the envs' info dicts (``TimeLimit.truncated`` marks a timeout)
        :raises RuntimeError: if the transition holds a frame older than the transition before it does
        """
        oldest = int(min(self.obs_serials[self.pos].min(), self.next_serials[self.pos].min()))
        previous = (self.pos - 1) % self.buffer_size
        if (self.full or self.pos > 0) and oldest < self.oldest_serials[previous]:
            raise RuntimeError(
                f"Frame liveness broken: transition {self.pos} holds serial {oldest}, older than "
                f"{self.oldest_serials[previous]} of the transition before it"
            )
        self.oldest_serials[self.pos] = oldest
        self.actions[self.pos] = actions.reshape((self.n_envs, self.action_dim))
        self.rewards[self.pos] = to_numpy(reward)
        self.dones[self.pos] = dones
        if self.handle_timeout_termination:
            self.timeouts[self.pos] = np.array([info.get("TimeLimit.truncated", False) for info in infos])

    def _advance(self) -> None:
        """Move to the next position of the ring."""
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def _on_add(self, pos: int, encodings: th.Tensor, next_encodings: th.Tensor) -> None:
        """Hook run after transition ``pos`` is stored, with its encodings (used by the prioritized buffer)."""

    def reset(self) -> None:
        super().reset()
        self._env_cache = [None] * self.n_envs
        self.encoder_fingerprint = None  # an empty buffer takes the encoder it is attached to

    def last_encoding(self, env: int, observation: np.ndarray) -> th.Tensor | None:
        """
        The encoding ``E`` of env ``env``'s last stored next-observation if ``observation`` is that
        observation (the usual case during a rollout: the agent acts on the observation it just
        stored), else ``None``. It lets HDCQ choose an action without encoding the scans again.

        :param env: env index
        :param observation: one observation, ``obs_shape``
        :return: ``(D,)`` on the encoder's device, or ``None``
        """
        cache = self._env_cache[env]
        if cache is None or self.encoder is None:
            return None
        frames = self._frames_of(to_numpy(observation).reshape(1, *self.obs_shape))[0]
        if not np.array_equal(frames, cache.raw_frames):
            return None
        return cache.encoding

    # --- sampling ------------------------------------------------------------------------------

    def encodings(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, last_inds: np.ndarray | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """
        Rebuild ``E_t`` and ``E_(t+1)`` of stored transitions from their packed frames
        (:func:`~sb3_hdc.hypervectors.twice_positive_counts`), without re-encoding any scan. Within an
        episode ``E_(t+1)`` slides from ``E_t`` (one frame in, one out), exactly, in integers.

        :param batch_inds: positions of the transitions
        :param env_indices: their envs
        :param last_inds: positions whose next observations to take (n-step returns); None: ``batch_inds``
        :return: two float tensors ``(B, D)`` on the buffer's device
        """
        encoder = self._require_encoder()
        last_inds = batch_inds if last_inds is None else last_inds
        obs_serials = self.obs_serials[batch_inds, env_indices] % len(self.frames)
        next_serials = self.next_serials[last_inds, env_indices] % len(self.frames)
        history = obs_serials.shape[1]
        counts = twice_positive_counts(self.frames[obs_serials])
        next_counts = np.empty_like(counts)
        # the next observation shares all but its newest frame with the observation, except at resets
        slides = np.all(next_serials[:, 1:] == obs_serials[:, :-1], axis=1) if history > 1 else np.zeros(len(counts), bool)
        if slides.any():
            rows = np.flatnonzero(slides)
            newest, oldest = self.frames[next_serials[rows, 0]], self.frames[obs_serials[rows, -1]]
            next_counts[rows] = slide_twice_counts(counts[rows], newest, oldest, history)
        if not slides.all():
            rows = np.flatnonzero(~slides)
            next_counts[rows] = twice_positive_counts(self.frames[next_serials[rows]])
        both = bipolar_sums(np.concatenate([counts, next_counts]), history, encoder.scale).to(self.device)
        return both[: len(batch_inds)], both[len(batch_inds) :]

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> HDCReplayBufferSamples:  # type: ignore[override]
        if env is not None and getattr(env, "norm_obs", False):
            raise ValueError(
                "HDC replay buffers store encodings of raw observations and cannot apply VecNormalize's "
                "observation normalization; use VecNormalize(norm_obs=False) or none"
            )
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        return self._samples(batch_inds, env_indices, env=env)

    def n_step_returns(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        The n-step returns of stored transitions, as SB3's ``NStepReplayBuffer`` computes them.

        A return runs over ``k <= n_steps`` stored steps and stops at the first that ends its
        episode (terminated or truncated) or at the newest stored step (the ring's next position
        holds an older episode, or nothing yet).

        :param batch_inds: positions of the transitions
        :param env_indices: their envs
        :param env: a ``VecNormalize`` wrapper whose reward normalization applies to each ``r``, or None
        :return: ``sum_(j<k) gamma^j r_(t+j)`` as ``(B,)``, ``gamma^k`` as ``(B,)``, and the
            positions of the last steps, ``t + k - 1`` (in the ring), as ``(B,)``
        """
        steps = np.arange(self.n_steps)
        indices = (batch_inds[:, None] + steps) % self.buffer_size  # (B, n_steps)
        envs = env_indices[:, None]
        newest = (self.pos - 1) % self.buffer_size
        ends = (self.dones[indices, envs] > 0) | (self.timeouts[indices, envs] > 0) | (indices == newest)
        taken = np.where(ends.any(axis=1), ends.argmax(axis=1), self.n_steps - 1) + 1  # k, the steps summed
        in_return = steps[None] < taken[:, None]
        discounted = self._normalize_reward(self.rewards[indices, envs], env) * (self.gamma**steps)[None] * in_return
        last_inds = indices[np.arange(len(batch_inds)), taken - 1]
        return discounted.sum(axis=1, dtype=np.float32), (self.gamma**taken).astype(np.float32), last_inds

    def _samples(
        self,
        batch_inds: np.ndarray,
        env_indices: np.ndarray,
        weights: th.Tensor | None = None,
        env: VecNormalize | None = None,
    ) -> HDCReplayBufferSamples:
        # rewards are stored as the env gave them; VecNormalize(norm_reward=True) scales them here, as in SB3
        if self.n_steps == 1:
            rewards = self._normalize_reward(self.rewards[batch_inds, env_indices], env)
            discounts, last_inds = None, batch_inds
        else:
            rewards, step_discounts, last_inds = self.n_step_returns(batch_inds, env_indices, env)
            discounts = self.to_torch(step_discounts.reshape(-1, 1))
        encodings, next_encodings = self.encodings(batch_inds, env_indices, last_inds)
        dones = self.dones[last_inds, env_indices] * (1 - self.timeouts[last_inds, env_indices])
        return HDCReplayBufferSamples(
            encodings=encodings,
            actions=self.to_torch(self.actions[batch_inds, env_indices]),
            next_encodings=next_encodings,
            dones=self.to_torch(dones.reshape(-1, 1)),
            rewards=self.to_torch(rewards.reshape(-1, 1)),
            discounts=discounts,
            weights=weights,
            indices=batch_inds * self.n_envs + env_indices,
        )

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> HDCReplayBufferSamples:  # type: ignore[override]
        """
        Uniformly sample a batch of encoded transitions.

        :param batch_size: number of transitions (an integer >= 1)
        :param env: a ``VecNormalize`` wrapper or None (observation normalization is not supported)
        """
        check_int("batch_size", batch_size, 1)
        return BaseBuffer.sample(self, batch_size, env)  # type: ignore[return-value]

    def nbytes(self) -> int:
        """Bytes held by the stored data (frames, serials, actions, rewards, flags, priorities)."""
        return sum(value.nbytes for value in self.__dict__.values() if isinstance(value, np.ndarray)) + sum(
            value.nodes.nbytes for value in self.__dict__.values() if isinstance(value, SumTree)
        )


@register_safe_class
class PrioritizedHDCReplayBuffer(HDCReplayBuffer):
    """
    The paper's prioritized replay by *surprise* (IV-C, last paragraph), on top of
    :class:`HDCReplayBuffer`.

    - A stored transition's priority is ``p = (surprise + epsilon) ** alpha``, with its surprise
      ``|q_true - q_pred|`` under the action and target hypervectors of the moment it was stored
      (HDCQ attaches the function).
    - **When the surprise is computed** (this is its one home): the transitions stored since the
      last computation wait, and :meth:`flush_surprise` computes their surprises together, in one
      batch. It runs before anything that could change the hypervectors or read the priorities:
      before every draw (:meth:`draw`, and :meth:`update_priorities`, which follows a train step),
      before the target hypervectors change (HDCQ's ``_on_step`` calls it), before pickling
      (``__getstate__``), and when 256 transitions (or the whole ring) wait, so that the ring never
      overwrites a waiting position. Nothing else changes the hypervectors in between, so every
      priority is the surprise at insertion, at a fraction of the per-step cost.
    - ``sample`` draws transitions with probability ``P(i) = p_i / sum_k p_k`` from a vectorized
      sum-tree and returns importance-sampling weights ``w_i = (N * P(i)) ** -importance_exponent / max_batch(w)``;
      HDCQ multiplies each sample's step by ``w`` (the paper multiplies the weights with its learning rate).
    - After each train step HDCQ calls :meth:`update_priorities` with the new surprises.
    - The importance exponent is annealed linearly from ``importance_exponent`` to ``importance_exponent_final`` as
      training progresses (:meth:`anneal`).

    :param buffer_size: max number of transitions (an integer >= 1; shared by the envs, as in SB3)
    :param observation_space: observation space
    :param action_space: action space (Discrete)
    :param device: PyTorch device of the sampled tensors
    :param n_envs: number of parallel environments (an integer >= 1)
    :param optimize_memory_usage: not supported; must be False
    :param handle_timeout_termination: treat ``TimeLimit.truncated`` as non-terminal (bootstrap)
    :param alpha: priority exponent (finite, >= 0; 0 gives uniform sampling)
    :param importance_exponent: initial importance-sampling exponent, in [0, 1] (Schaul et al.'s beta; here
        beta is HDCQ's learning rate, as in the paper)
    :param importance_exponent_final: the importance-sampling exponent at the end of training, in [0, 1]
    :param epsilon: added to the surprise so that no transition has zero probability (finite, > 0)
    :param n_steps: n-step returns (see :class:`HDCReplayBuffer`). A transition's priority at insertion is its
        one-step surprise (the later rewards of its return are not stored yet); the updates after each
        train step use the n-step surprise
    :param gamma: the discount of the n-step return (see :class:`HDCReplayBuffer`)
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        alpha: float = 0.6,
        importance_exponent: float = 0.4,
        importance_exponent_final: float = 1.0,
        epsilon: float = 1e-2,
        n_steps: int = 1,
        gamma: float = 0.99,
    ) -> None:
        check_real("alpha", alpha, 0)
        check_real("importance_exponent", importance_exponent, 0, 1)
        check_real("importance_exponent_final", importance_exponent_final, 0, 1)
        check_real("epsilon", epsilon, 0, low_open=True)
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device,
            n_envs,
            optimize_memory_usage,
            handle_timeout_termination,
            n_steps=n_steps,
            gamma=gamma,
        )
        self.alpha = alpha
        self.importance_exponent_initial = importance_exponent
        self.importance_exponent_final = importance_exponent_final
        self.importance_exponent = importance_exponent
        self.epsilon = epsilon
        self.tree = SumTree(self.buffer_size * self.n_envs)
        self.surprise_fn: SurpriseFn | None = None
        # transitions whose surprise is still to be computed: (pos, encodings, next_encodings)
        self._pending: list[tuple[int, th.Tensor, th.Tensor]] = []

    def attach(self, encoder: HDEncoder, surprise: SurpriseFn | None = None) -> None:
        """
        :param encoder: the policy's encoder
        :param surprise: ``f(encodings, actions, rewards, dones, next_encodings) -> |q_true - q_pred|``
            (tensors; ``dones`` already exclude timeouts). Without it, new transitions get the
            largest priority seen so far.
        """
        super().attach(encoder)
        self.surprise_fn = surprise

    def __getstate__(self) -> dict[str, Any]:
        self.flush_surprise()
        state = super().__getstate__()
        state["surprise_fn"] = None
        state["_pending"] = []
        return state

    def priority(self, surprise: np.ndarray | th.Tensor) -> np.ndarray:
        """``(surprise + epsilon) ** alpha``, of an array or of a tensor on any device."""
        return (np.abs(to_numpy(surprise, dtype=np.float64)) + self.epsilon) ** self.alpha

    def _on_add(self, pos: int, encodings: th.Tensor, next_encodings: th.Tensor) -> None:
        if self.surprise_fn is None:
            flat = pos * self.n_envs + np.arange(self.n_envs)
            live = self.tree[np.arange(self.size() * self.n_envs)] if self.size() else np.ones(1)
            self.tree.update(flat, np.full(self.n_envs, max(float(live.max()), self.priority(np.zeros(1))[0])))
            return
        self._pending.append((pos, encodings, next_encodings))
        # the ring must not overwrite a position whose surprise is still to be computed
        if len(self._pending) >= min(self.buffer_size, 256):
            self.flush_surprise()

    def flush_surprise(self) -> None:
        """
        Compute the surprise of the transitions stored since the last call, in one batch, and set
        their priorities. Run it before anything that changes the action or target hypervectors
        (:meth:`sample` runs it itself), so that each priority is the surprise at insertion.
        """
        if not self._pending or self.surprise_fn is None:
            return
        positions = np.array([pos for pos, _, _ in self._pending])
        encodings = th.cat([e for _, e, _ in self._pending])
        next_encodings = th.cat([e for _, _, e in self._pending])
        self._pending = []
        device = encodings.device
        dones = self.dones[positions] * (1 - self.timeouts[positions])
        surprise = self.surprise_fn(
            encodings,
            th.as_tensor(self.actions[positions].reshape(-1, self.action_dim), device=device),
            th.as_tensor(self.rewards[positions].reshape(-1, 1), device=device),
            th.as_tensor(dones.reshape(-1, 1), device=device),
            next_encodings,
        )
        flat = (positions[:, None] * self.n_envs + np.arange(self.n_envs)).reshape(-1)
        self.tree.update(flat, self.priority(surprise.reshape(-1)))

    def anneal(self, progress_remaining: float) -> None:
        """Set the importance exponent for the training progress (``progress_remaining`` goes from 1 to 0)."""
        progress = min(max(1.0 - progress_remaining, 0.0), 1.0)
        self.importance_exponent = self.importance_exponent_initial + progress * (
            self.importance_exponent_final - self.importance_exponent_initial
        )

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> HDCReplayBufferSamples:  # type: ignore[override]
        """
        Sample a batch proportionally to priority, with importance-sampling weights.

        :param batch_size: number of transitions (an integer >= 1)
        :param env: a ``VecNormalize`` wrapper or None (observation normalization is not supported)
        """
        check_int("batch_size", batch_size, 1)
        if env is not None and getattr(env, "norm_obs", False):
            return self._get_samples(np.zeros(1, dtype=np.int64), env)  # raises the clear error
        if self.size() == 0:
            raise ValueError("Cannot sample from an empty replay buffer")
        flat, weights = self.draw(batch_size)
        batch_inds, env_indices = np.divmod(flat, self.n_envs)
        return self._samples(batch_inds, env_indices, self.to_torch(weights.reshape(-1, 1).astype(np.float32)), env)

    def draw(self, batch_size: int) -> tuple[np.ndarray, np.ndarray]:
        """
        The prioritization alone: flat indices drawn proportionally to priority, and their
        importance-sampling weights ``(N * P(i)) ** -importance_exponent``, normalised by the batch maximum.

        :param batch_size: number of transitions (an integer >= 1)
        """
        check_int("batch_size", batch_size, 1)
        self.flush_surprise()
        flat = self.tree.sample(batch_size)
        probabilities = self.tree[flat] / self.tree.total
        weights = (self.size() * self.n_envs * probabilities) ** -self.importance_exponent
        return flat, weights / weights.max()

    def update_priorities(self, indices: np.ndarray, surprise: np.ndarray | th.Tensor) -> None:
        """
        Set the priorities of sampled transitions from their new surprise ``|q_true - q_pred|``.

        :param indices: the ``indices`` field of the sampled batch
        :param surprise: new surprise per sampled transition: an array, or a tensor on any device (HDCQ passes
            one on the policy's device), read through :func:`~sb3_hdc.tensors.to_numpy`
        """
        self.flush_surprise()
        self.tree.update(to_numpy(indices), self.priority(surprise).reshape(-1))

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "tree"):
            self.tree = SumTree(self.buffer_size * self.n_envs)
        self._pending = []


def encoder_fingerprint(encoder: HDEncoder) -> str:
    """A short digest of an encoder's class, shape parameters and random bases."""
    import hashlib

    digest = hashlib.sha1(f"{type(encoder).__name__}:{encoder.dim}:{encoder.history}".encode())
    for name, tensor in sorted(encoder.state_dict().items()):
        digest.update(name.encode())
        digest.update(to_numpy(tensor).tobytes())  # C order, whatever the tensor's strides
    return digest.hexdigest()
