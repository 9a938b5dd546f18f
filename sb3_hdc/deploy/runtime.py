"""
One decision per frame in numpy: the encoder's numpy twin (:mod:`sb3_hdc.encoders.registry`: every kind
has one), the temporal window and the argmax over the action hypervectors (or an imitation policy's
:func:`stop_when_unsure`), equal to the torch model's (:class:`~sb3_hdc.HDCPolicy`) up to float rounding.

The single-scan path is the one a robot runs, so it is written for it:

- the twin encodes the newest frame into preallocated arrays (the circular twin: one cumulative sum for
  the pivot weights, then ``C * D`` multiply-adds);
- the window keeps the count of ``+1`` components of ``E = sum_l rho^l(H_l)`` in a rotating
  frame: a permutation of the whole bundle is a change of offset, not a copy, so a new frame costs
  two slice additions and two slice subtractions of ``D`` booleans;
- the scores ``<A_a, E>`` come from one matrix-vector product with a view of the action
  hypervectors written twice side by side (the offset picks the view, nothing is rolled).
"""

import math
from typing import Any

import numpy as np

from sb3_hdc.compiled import available as compiled_loops_available
from sb3_hdc.deploy import kernels
from sb3_hdc.encoders.categorical_numpy import NumpyDiscreteEncoder, NumpyMultiDiscreteEncoder
from sb3_hdc.encoders.circular_numpy import NumpyCircularEncoder
from sb3_hdc.encoders.combined_numpy import NumpyNearestAndCircularEncoder
from sb3_hdc.encoders.level_numpy import NumpyLevelEncoder
from sb3_hdc.encoders.registry import numpy_encoder
from sb3_hdc.encoders.rff_numpy import NumpyRFFEncoder
from sb3_hdc.encoders.scan_features_numpy import NumpyCorridorEncoder, NumpyNearestReturnEncoder
from sb3_hdc.encoders.twin import NumpyEncoder
from sb3_hdc.tensors import to_numpy

__all__ = [
    "NumpyCircularEncoder",
    "NumpyCorridorEncoder",
    "NumpyDiscreteEncoder",
    "NumpyLevelEncoder",
    "NumpyMultiDiscreteEncoder",
    "NumpyNearestAndCircularEncoder",
    "NumpyNearestReturnEncoder",
    "NumpyRFFEncoder",
    "NumpyStreamingActor",
    "check_decision_rule",
    "decision_rule",
    "numpy_encoder",
    "stop_when_unsure",
]


def stop_when_unsure(scores: Any, negative: int | None, margin: float) -> Any:
    """
    The decision rule of an imitation policy: the best-scoring action, unless it beats the negative
    action ('stop') by less than ``margin * |its score|``; then the negative action. This is the
    paper's "recognition of inaction when uncertain" (V-A) made explicit; ``margin=0`` (or
    ``negative=None``) is the plain argmax of Algorithm 1. The rule is scale-free, so scores
    proportional to the torch model's similarities decide alike. Ties go to the lowest action index.

    One function for the robot and for training: a ``(A,)`` numpy array of one decision's scores gives
    a Python int (the robot's path, no allocation beyond numpy's argmax); a ``(n, A)`` array gives ``(n,)``
    actions, and a ``(n, A)`` torch tensor gives a ``(n,)`` long tensor on its device.

    :param scores: similarities to every action hypervector, ``(A,)`` or ``(n, A)``
    :param negative: index of the negative action (None: plain argmax)
    :param margin: relative margin the best action must win by (0: plain argmax)
    """
    if isinstance(scores, np.ndarray) and scores.ndim == 1:
        best = int(np.argmax(scores))
        if negative is None or margin <= 0:
            return best
        return int(negative) if scores[best] - scores[negative] < margin * abs(scores[best]) else best
    array = to_numpy(scores)
    best = np.argmax(array, axis=-1)
    if negative is not None and margin > 0:
        best_score = np.take_along_axis(array, best[..., None], axis=-1)[..., 0]
        unsure = best_score - array[..., negative] < margin * np.abs(best_score)
        best = np.where(unsure, int(negative), best)
    if hasattr(scores, "new_tensor"):  # a torch tensor: the actions on its device, as a long tensor
        return scores.new_tensor(best).long()
    return best


#: how :class:`NumpyStreamingActor` runs a decision (its ``kernel`` argument)
KERNELS = ("auto", "numpy")


def decision_rule(policy: Any) -> tuple[float, int | None]:
    """A policy's stop margin and negative action: an imitation policy's, or ``(0.0, None)`` (the argmax)."""
    negative = getattr(policy, "negative_action", None)
    return float(getattr(policy, "stop_margin", 0.0)), None if negative is None else int(negative)


def check_decision_rule(stop_margin: Any, negative_action: Any, n_actions: int) -> None:
    """Refuse a stop margin or negative action the decision rule cannot use, naming what is accepted."""
    is_number = isinstance(stop_margin, (int, float, np.number)) and not isinstance(stop_margin, bool)
    if not (is_number and math.isfinite(stop_margin) and stop_margin >= 0):
        raise ValueError(f"stop_margin must be a finite number >= 0, got {stop_margin!r}")
    valid_index = isinstance(negative_action, (int, np.integer)) and not isinstance(negative_action, bool)
    if negative_action is not None and not (valid_index and 0 <= int(negative_action) < n_actions):
        raise ValueError(f"negative_action must be None or an action index in [0, {n_actions - 1}], got {negative_action!r}")


class NumpyStreamingActor:
    """
    Decisions for a stream of frames (scans): ``argmax_a <A_a, E_t>`` (or, with a stop margin, the imitation
    rule :func:`stop_when_unsure`) with ``E_t = sum_(l < L) rho^l(H_(t-l))`` (temporal bundling with
    permutation, paper IV-A), updated by one new frame per decision. Equal, action for action, to
    :class:`sb3_hdc.hdcq.policies.StreamingActor` and to the policy's ``predict`` on the stacked
    observation, except in float-rounding ties.

    .. code-block:: python

        actor = NumpyStreamingActor.from_policy(model.policy)
        action = actor.reset(first_observation)  # (L, F) stack, newest scan first
        action = actor.act(new_scan)  # (F,) newest scan only

    :param encoder: the encoder's numpy twin (any registered kind, :mod:`sb3_hdc.encoders.registry`)
    :param action_hypervectors: ``(n_actions, D)``
    :param history: frames ``L`` bundled per decision
    :param stop_margin: the imitation rule's margin (a finite number >= 0; default 0: the argmax)
    :param negative_action: index of the negative action ('stop') for the rule (default None: the argmax)
    :param kernel: ``"auto"`` (default): a circular encoder's decision runs as one compiled kernel
        (:mod:`sb3_hdc.deploy.kernels`) where numba is installed (the extra ``fast``), else in numpy;
        ``"numpy"``: always numpy
    """

    def __init__(
        self,
        encoder: NumpyEncoder,
        action_hypervectors: np.ndarray,
        history: int,
        stop_margin: float = 0.0,
        negative_action: int | None = None,
        kernel: str = "auto",
    ) -> None:
        action_hypervectors = np.asarray(action_hypervectors, dtype=np.float32)
        if action_hypervectors.ndim != 2 or action_hypervectors.shape[1] != encoder.dim:
            raise ValueError(f"action_hypervectors must be (n_actions, D={encoder.dim}), got {action_hypervectors.shape}")
        check_decision_rule(stop_margin, negative_action, len(action_hypervectors))
        self.stop_margin = float(stop_margin)
        self.negative_action = None if negative_action is None else int(negative_action)
        self.encoder, self.history, self.dim = encoder, int(history), encoder.dim
        # <A, E> = <A, 2 * count - L> with count the number of +1 components: 2 <A, count> - L sum(A)
        self._twice = np.concatenate([action_hypervectors, action_hypervectors], axis=1)
        self._offset_term = self.history * action_hypervectors.sum(axis=1)
        self._scale = 1.0 / math.sqrt(self.history * self.dim)
        self._count = np.zeros(self.dim, dtype=np.float32)  # component d of E's count sits at (d - t) mod D
        self._ring = np.zeros((self.history, self.dim), dtype=bool)  # the last L frames, oldest at _oldest
        self._oldest, self._time, self._started = 0, 0, False
        self._scores = np.zeros(len(action_hypervectors), dtype=np.float32)
        if kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {', '.join(map(repr, KERNELS))}, got {kernel!r}")
        self.kernel = kernel
        self._compiled = kernel == "auto" and compiled_loops_available() and type(encoder) is NumpyCircularEncoder
        self._take_encoder(encoder)
        if self._compiled:  # compile now (about a second, once per process), not at the robot's first scan
            scratch = (np.zeros(self.dim, dtype=bool), np.zeros_like(self._count))
            kernels.scan_weights(np.zeros(encoder.n_features, dtype=np.float32), *self._kernel_arrays, self._per_block)
            kernels.window(
                encoder.project_blocks(self._per_block),
                encoder.component_source,
                encoder.phase,
                scratch[0],
                scratch[0],
                1,
                self.history,
                scratch[1],
            )

    def _take_encoder(self, encoder: NumpyEncoder) -> None:
        """Use ``encoder`` (a twin of the same kind and shape), with the compiled path's arrays of it."""
        self.encoder = encoder
        if self._compiled:
            self._kernel_arrays = encoder.kernel_arrays()
            self._per_block = np.zeros((encoder.kappa, encoder.n_pivots), dtype=np.float32)

    @classmethod
    def from_policy(cls, policy: Any) -> "NumpyStreamingActor":
        """The numpy twin of a trained :class:`~sb3_hdc.HDCPolicy` (a snapshot of its action hypervectors), with
        an imitation policy's stop margin and negative action."""
        return cls(
            numpy_encoder(policy.encoder),
            to_numpy(policy.action_hypervectors, np.float32, copy=True),
            policy.encoder.history,
            *decision_rule(policy),
        )

    @property
    def n_actions(self) -> int:
        return len(self._twice)

    def action_hypervector(self, action: int) -> np.ndarray:
        """A copy of action ``action``'s hypervector ``A_a``, ``(D,)``."""
        return self._twice[action, : self.dim].copy()

    def set_action_hypervector(self, action: int, vector: np.ndarray) -> None:
        """Replace ``A_a`` (e.g. after an operator's correction); the next decision scores with it."""
        vector = np.asarray(vector, dtype=np.float32)
        if vector.shape != (self.dim,) or not np.isfinite(vector).all():
            raise ValueError(f"An action hypervector is D={self.dim} finite numbers, got shape {vector.shape}")
        self._store(action, vector)

    def _store(self, rows: int | slice, vectors: np.ndarray) -> None:
        """Write action hypervectors (checked by the caller) into both halves of the doubled view, and their sums."""
        self._twice[rows, : self.dim] = vectors
        self._twice[rows, self.dim :] = vectors
        self._offset_term[rows] = self.history * vectors.sum(axis=-1)

    def _rotate_in(self, frame: np.ndarray, lag_time: int, sign: int) -> None:
        """Add (``sign=1``) or remove (``-1``) ``rho^(t - lag_time)(H)`` of a frame that arrived at ``lag_time``."""
        shift = -lag_time % self.dim  # rho^m(H)[d] = H[d - m], stored at (d - t): H[i] lands at (i - lag_time)
        count = self._count
        if sign > 0:
            count[shift:] += frame[: self.dim - shift]
            count[:shift] += frame[self.dim - shift :]
        else:
            count[shift:] -= frame[: self.dim - shift]
            count[:shift] -= frame[self.dim - shift :]

    def reset(self, observation: np.ndarray) -> int:
        """Start a window from a full observation (``(L, F)`` for scans: newest first); returns its action."""
        frames = self.encoder.frames(observation)
        if len(frames) < self.history:
            raise ValueError(
                f"reset expects a stack of at least L={self.history} frames of shape {self.encoder.frame_shape} "
                f"(newest first), got {np.shape(observation)}"
            )
        self._sync()
        self._count[:] = 0
        self._time = 0
        for age, frame in enumerate(frames[: self.history][::-1]):  # oldest first
            self._time = age
            self._ring[age] = self.encoder.encode(self.encoder.check(frame))
            self._rotate_in(self._ring[age], age, 1)
        self._oldest, self._started = 0, True
        return self._decide()

    def act(self, frame: np.ndarray) -> int:
        """Push the newest frame (one scan), drop the oldest, and return the action."""
        if not self._started:
            raise RuntimeError("Call reset(observation) before act(scan)")
        self._sync()
        if self._compiled:
            return self._act_compiled(frame)
        hypervector = self.encoder.encode(self.encoder.check(frame))
        self._time += 1
        self._rotate_in(self._ring[self._oldest], self._time - self.history, -1)
        self._ring[self._oldest] = hypervector
        self._rotate_in(hypervector, self._time, 1)
        self._oldest = (self._oldest + 1) % self.history
        return self._decide()

    def _act_compiled(self, frame: np.ndarray) -> int:
        """:meth:`act` through :mod:`sb3_hdc.deploy.kernels`: compiled weights, numpy's product, compiled window, scores."""
        scan = np.asarray(frame, dtype=np.float32)
        if scan.ndim != 1 or scan.shape[0] != self.encoder.n_features:
            return self._act_refused(frame)
        if kernels.scan_weights(scan, *self._kernel_arrays, self._per_block) != kernels.OK:
            return self._act_refused(frame)
        slot = self._ring[self._oldest]
        self._time += 1
        encoder = self.encoder
        angles = encoder.project_blocks(self._per_block)
        kernels.window(angles, encoder.component_source, encoder.phase, slot, slot, self._time, self.history, self._count)
        self._oldest = (self._oldest + 1) % self.history
        return self._decide()

    def _act_refused(self, frame: np.ndarray) -> int:
        self.encoder.check(frame)  # raises the numpy path's error, naming what is wrong
        raise AssertionError("the compiled kernel refused a scan that the numpy check accepts")

    def _decide(self) -> int:
        offset = -self._time % self.dim
        # sum_d A[d] count[(d - t) mod D] = sum_i A[(i + t) mod D] count[i]: a view of A written twice
        view = self._twice[:, self.dim - offset : 2 * self.dim - offset] if offset else self._twice[:, : self.dim]
        np.matmul(view, self._count, out=self._scores)
        self._scores *= 2.0
        self._scores -= self._offset_term
        return self._choose()

    def _sync(self) -> None:
        """Before a decision: nothing here (:class:`PolicyStreamingActor` takes its policy's changes)."""

    def _choose(self) -> int:
        """The action the decision rule picks from the last scores."""
        return stop_when_unsure(self._scores, self.negative_action, self.stop_margin)

    def scores(self) -> np.ndarray:
        """The last decision's similarities ``<A_a, E>`` (``E`` scaled as the torch model's), ``(n_actions,)``."""
        return self._scores * self._scale

    def encoding(self) -> np.ndarray:
        """The last decision's encoding ``E`` (scaled as the torch model's), ``(D,)``."""
        stored = 2.0 * self._count - self.history  # component d of E is stored at (d - t) mod D
        return np.roll(stored, self._time % self.dim) * self._scale


class PolicyStreamingActor(NumpyStreamingActor):
    """
    :class:`NumpyStreamingActor` that follows a live CPU :class:`~sb3_hdc.HDCPolicy` (what ``policy.streaming_actor()``
    gives on the CPU): before each decision it compares the version counter of the policy's action hypervectors
    and its stop margin with those it last took (a few hundred nanoseconds), and takes the hypervectors and the
    decision rule again when either changed (about 75 us at D = 10,000), so it decides as ``policy.predict`` does
    after every update, at the numpy runtime's speed. The encoder's bases, and a replaced hypervector tensor, are
    taken at :meth:`reset` (they change only when a state dict is loaded). Actions are env actions (the action
    space's ``start`` added), as :class:`~sb3_hdc.hdcq.policies.StreamingActor` returns.

    :param policy: the policy to follow (on the CPU; its encoder's kind has a numpy twin)
    """

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        super().__init__(
            numpy_encoder(policy.encoder),
            to_numpy(policy.action_hypervectors, np.float32, copy=True),
            policy.encoder.history,
            *decision_rule(policy),
        )
        self._action_start = int(policy.action_start)
        self._vectors = policy.action_hypervectors
        self._version = self._vectors._version
        self._encoder_taken = self._encoder_state()

    def _encoder_state(self) -> tuple:
        return tuple((buffer.data_ptr(), buffer._version) for buffer in self.policy.encoder.buffers())

    def refresh(self) -> None:
        """Take the policy's action hypervectors and decision rule now (done before a decision when they changed)."""
        self._vectors = self.policy.action_hypervectors
        vectors = to_numpy(self._vectors, np.float32)
        if vectors.shape != self._twice[:, : self.dim].shape:
            raise ValueError(
                f"The policy's action hypervectors are now {tuple(vectors.shape)}, not {self._twice[:, : self.dim].shape}"
            )
        stop_margin, negative = decision_rule(self.policy)
        check_decision_rule(stop_margin, negative, len(vectors))
        self._store(slice(None), vectors)
        self.stop_margin, self.negative_action = stop_margin, negative
        self._version = self._vectors._version

    def reset(self, observation: np.ndarray) -> int:
        if self._encoder_state() != self._encoder_taken:  # new bases (a loaded state dict): a new twin
            self._take_encoder(numpy_encoder(self.policy.encoder))
            self._encoder_taken = self._encoder_state()
        self.refresh()  # a replaced tensor or a new negative action, too
        return super().reset(observation)

    def _sync(self) -> None:
        # the instance dict, not getattr: a policy without a margin would go through nn.Module's slow __getattr__
        if self._vectors._version != self._version or self.policy.__dict__.get("stop_margin", 0.0) != self.stop_margin:
            self.refresh()

    def _choose(self) -> int:
        return super()._choose() + self._action_start
