"""
One decision per scan in numpy: the circular encoding of the newest scan (or its nearest-return
encoding, :class:`NumpyNearestReturnEncoder`, or both, :class:`NumpyNearestAndCircularEncoder`), the
temporal window and the argmax over the action hypervectors (or an imitation policy's
:func:`stop_when_unsure`), equal to the torch model's (:class:`~sb3_hdc.HDCPolicy`) up to float rounding.

The single-scan path is the one a robot runs, so it is written for it:

- the pivot weights are window sums of the circular scan (one cumulative sum), and the projection
  uses the pivots cut into their ``kappa`` component intervals, one small matrix-vector product
  each (``C * D`` multiply-adds, as in :meth:`sb3_hdc.encoders.CircularEncoder.projection`), with
  ``bandwidth / max_range`` folded into the stored pivots, into preallocated arrays;
- the window keeps the count of ``+1`` components of ``E = sum_l rho^l(H_l)`` in a rotating
  frame: a permutation of the whole bundle is a change of offset, not a copy, so a new scan costs
  two slice additions and two slice subtractions of ``D`` booleans;
- the scores ``<A_a, E>`` come from one matrix-vector product with a view of the action
  hypervectors written twice side by side (the offset picks the view, nothing is rolled).
"""

import math
from typing import Any

import numpy as np


def _as_array(tensor: Any, dtype: type = np.float32) -> np.ndarray:
    """A numpy copy of a numpy array or of a torch tensor (read through ``.detach().cpu()``; torch is not imported)."""
    if hasattr(tensor, "detach"):
        tensor = tensor.detach().cpu().numpy()
    return np.array(tensor, dtype=dtype, copy=True)


def _checked_scan(scan: np.ndarray, n_features: int) -> np.ndarray:
    """One scan as an array, refused unless it holds ``n_features`` finite ranges."""
    scan = np.asarray(scan)
    if scan.shape != (n_features,):
        raise ValueError(f"Expected one scan of {n_features} ranges, got shape {scan.shape}")
    if not np.isfinite(scan).all():
        raise ValueError("The scan contains NaN or inf: replace LiDAR no-returns by the maximum range before encoding")
    return scan


class NumpyCircularEncoder:
    """
    The circular encoding of one scan (paper IV-A), as :class:`sb3_hdc.encoders.CircularEncoder`
    computes it: ``H = sign(cos(bandwidth * sum_i (f_i / max_range) B_i + b))``, with the base
    hypervectors ``B_i`` interpolated between pivots every ``kappa`` beams and wrapped around.

    :param pivots: ``(C, D)`` pivot hypervectors, ``C = ceil(F / kappa)``
    :param phase: ``(D,)`` phase offsets ``b``
    :param n_features: beams per scan ``F``
    :param kappa: beams per pivot segment
    :param bandwidth: multiplies the projection
    :param max_range: range that maps to 1 before projecting
    :param permuted: for pivots of ``pivot_structure="permuted"``: the shared Gaussian block
        ``(C, D / kappa)``, the signs ``(kappa, C)`` and the permutations ``(kappa, C)``; the
        projection is then one product with the block (``pivots`` are used for their shape only)
    """

    def __init__(
        self,
        pivots: np.ndarray,
        phase: np.ndarray,
        n_features: int,
        kappa: int,
        bandwidth: float,
        max_range: float,
        permuted: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        pivots, phase = np.asarray(pivots, dtype=np.float32), np.asarray(phase, dtype=np.float32)
        n_pivots, dim = pivots.shape
        if n_pivots != math.ceil(n_features / kappa) or phase.shape != (dim,):
            raise ValueError(
                f"pivots {pivots.shape} and phase {phase.shape} do not fit n_features={n_features}, kappa={kappa}: "
                f"expected ({math.ceil(n_features / kappa)}, D) and (D,)"
            )
        self.n_features, self.kappa, self.n_pivots, self.dim = int(n_features), int(kappa), n_pivots, dim
        self.bandwidth, self.max_range = float(bandwidth), float(max_range)
        self.phase = phase
        # component d of beam j*kappa + lambda comes from pivot j iff d < cuts[lambda]: interval k is
        # [cuts[k+1], cuts[k]), where pivot j has one weight; block q = kappa-1-k in component order
        cuts = [((kappa - lam) * dim) // kappa for lam in range(kappa + 1)]
        self._intervals = [(cuts[k + 1], cuts[k]) for k in reversed(range(kappa))]
        # the pivots are stored times bandwidth / max_range, so raw ranges project straight to angles
        factor = np.float32(self.bandwidth / self.max_range)
        # weight of pivot j in block q: W[j, kappa - 1 - q], read from the flat (C, kappa) weights
        self._weight_index = (np.arange(n_pivots)[None, :] * kappa + (kappa - 1 - np.arange(kappa))[:, None]).reshape(-1)
        self._signs: np.ndarray | None = None
        if permuted is not None:
            block, signs, permutations = (np.asarray(a) for a in permuted)
            # row pi_q[j] of block q's weights is s_q[j] W_q[j]: gather each row from its source
            source = np.empty(kappa * n_pivots, dtype=np.int64)
            rows = (np.arange(kappa)[:, None] * n_pivots + permutations.astype(np.int64)).reshape(-1)
            source[rows] = np.arange(kappa * n_pivots)
            self._weight_index = self._weight_index[source]
            self._signs = signs.reshape(-1)[source].astype(np.float32).reshape(kappa, n_pivots)
            self._shared_block = np.ascontiguousarray(block, dtype=np.float32) * factor  # (C, max length)
            self._block_out = np.empty((kappa, block.shape[1]), dtype=np.float32)
        else:
            self._blocks = [np.ascontiguousarray(pivots[:, lo:hi]) * factor for lo, hi in self._intervals]  # (C, length)
        # equal intervals (kappa divides D, as by default): one product straight into the output
        self._equal = len({hi - lo for lo, hi in self._intervals}) == 1
        self._stacked = np.stack(self._blocks) if permuted is None and self._equal else None  # (kappa, C, length)
        if self._stacked is not None:
            self._blocks = list(self._stacked)  # views: the pivots are held once
        # circular window sums of the scan: kappa wrapped beams, then the beams padded to C * kappa
        self._circular = np.zeros(kappa + n_pivots * kappa)
        self._cumulative = np.zeros(len(self._circular) + 1)
        self._angles = np.empty(dim, dtype=np.float32)

    @classmethod
    def from_encoder(cls, encoder: Any) -> "NumpyCircularEncoder":
        """The numpy twin of a trained :class:`sb3_hdc.encoders.CircularEncoder`."""
        if type(encoder).__name__ != "CircularEncoder":
            raise ValueError(f"The numpy runtime encodes LiDAR scans with the circular encoder; got {type(encoder).__name__}")
        permuted = None
        if getattr(encoder, "pivot_structure", "dense") == "permuted":
            permuted = (
                _as_array(encoder.pivot_block),
                _as_array(encoder.pivot_signs),
                _as_array(encoder.pivot_permutations, np.int64),
            )
        return cls(
            _as_array(encoder.pivots),
            _as_array(encoder.phase),
            encoder.n_features,
            encoder.kappa,
            encoder.bandwidth,
            encoder.max_range,
            permuted,
        )

    def weights(self, scan: np.ndarray) -> np.ndarray:
        """
        ``W[j, k]``: weight of pivot ``j`` on the components of interval ``k``, ``(C, kappa)``, in
        metres: the beams ``lambda <= k`` of segment ``j`` and ``lambda > k`` of segment ``j - 1``
        (whose next pivot is ``j``; segment ``-1`` is the last, the wrap-around). That is the sum of the
        ``kappa`` beams ending at beam ``j * kappa + k`` of the circular scan: one cumulative sum.
        """
        kappa, circular = self.kappa, self._circular
        circular[kappa : kappa + self.n_features] = scan
        circular[:kappa] = circular[-kappa:]
        np.cumsum(circular, out=self._cumulative[1:])
        return (self._cumulative[kappa + 1 :] - self._cumulative[1:-kappa]).reshape(self.n_pivots, kappa)

    def angles(self, scan: np.ndarray) -> np.ndarray:
        """``bandwidth * sum_i (f_i / max_range) B_i``, ``(D,)`` (a buffer the next call reuses)."""
        per_block = self.weights(scan).reshape(-1)[self._weight_index].astype(np.float32).reshape(self.kappa, -1)
        out = self._angles
        if self._signs is not None:  # permuted pivots: one product with the shared block
            per_block *= self._signs
            if self._equal:
                np.matmul(per_block, self._shared_block, out=out.reshape(self.kappa, -1))
                return out
            np.matmul(per_block, self._shared_block, out=self._block_out)
            for q, (lo, hi) in enumerate(self._intervals):
                out[lo:hi] = self._block_out[q, : hi - lo]
            return out
        if self._stacked is not None:
            np.matmul(per_block[:, None, :], self._stacked, out=out.reshape(self.kappa, 1, -1))
            return out
        for weights, (lo, hi), block in zip(per_block, self._intervals, self._blocks):
            np.matmul(weights, block, out=out[lo:hi])
        return out

    def projection(self, scan: np.ndarray) -> np.ndarray:
        """``sum_i (f_i / max_range) B_i``, ``(D,)``, as :meth:`sb3_hdc.encoders.CircularEncoder.projection` (a copy)."""
        return self.angles(scan) / np.float32(self.bandwidth)

    def encode(self, scan: np.ndarray) -> np.ndarray:
        """
        The frame hypervector of one scan as booleans, ``H > 0`` (``sign(0) = +1``).

        :param scan: ``(F,)`` ranges in metres, finite
        :return: ``(D,)`` bool
        """
        scan = _checked_scan(scan, self.n_features)
        angle = self.angles(scan)
        angle += self.phase
        return np.cos(angle, out=angle) >= 0


class NumpyNearestReturnEncoder:
    """
    The nearest-return encoding of one scan, as :class:`sb3_hdc.encoders.NearestReturnEncoder`
    computes it: ``H = sign(cos(bandwidth * z W + b))`` with ``z = (r / range_scale, cos theta,
    sin theta)`` of the scan's closest return (the first of equal minima). ``F`` comparisons and
    ``3 * D`` multiply-adds per scan.

    :param projection_matrix: ``(3, D)`` Gaussian ``W``
    :param phase: ``(D,)`` phase offsets ``b``
    :param n_features: beams per scan ``F``
    :param bandwidth: multiplies the projection
    :param range_scale: metres per unit of ``z``'s range
    :param max_range: the sensor's range limit (scans are expected clipped to it, as the controller does)
    """

    def __init__(
        self,
        projection_matrix: np.ndarray,
        phase: np.ndarray,
        n_features: int,
        bandwidth: float,
        range_scale: float,
        max_range: float,
    ) -> None:
        projection_matrix, phase = np.asarray(projection_matrix, np.float32), np.asarray(phase, np.float32)
        dim = phase.shape[0] if phase.ndim == 1 else -1
        if projection_matrix.shape != (3, dim):
            raise ValueError(f"projection_matrix {projection_matrix.shape} and phase {phase.shape} must be (3, D) and (D,)")
        self.n_features, self.dim = int(n_features), dim
        self.bandwidth, self.range_scale, self.max_range = float(bandwidth), float(range_scale), float(max_range)
        self.phase = phase
        # bandwidth folded in: the range row also takes 1 / range_scale, so z's range is the raw metres (the
        # torch encoder divides the range first; the rounding differs by about 1e-7)
        self._weights = projection_matrix * np.float32(self.bandwidth)
        self._weights[0] /= np.float32(self.range_scale)
        bearings = 2 * np.pi * np.arange(n_features, dtype=np.float64) / n_features
        self._bearings = np.stack([np.cos(bearings), np.sin(bearings)], axis=1).astype(np.float32)
        self._clipped = np.empty(n_features, dtype=np.float32)
        self._z = np.empty(3, dtype=np.float32)
        self._angles = np.empty(dim, dtype=np.float32)

    @classmethod
    def from_encoder(cls, encoder: Any) -> "NumpyNearestReturnEncoder":
        """The numpy twin of a trained :class:`sb3_hdc.encoders.NearestReturnEncoder`."""
        if type(encoder).__name__ != "NearestReturnEncoder":
            raise ValueError(f"Expected a NearestReturnEncoder, got {type(encoder).__name__}")
        return cls(
            _as_array(encoder.projection_matrix),
            _as_array(encoder.phase),
            encoder.n_features,
            encoder.bandwidth,
            encoder.range_scale,
            encoder.max_range,
        )

    def nearest_return(self, scan: np.ndarray) -> tuple[float, int]:
        """
        The range (m) and beam index of the scan's closest return, on the scan clipped to
        ``[0, max_range]`` as the torch encoder clips it (so that ties, e.g. no return anywhere, go to
        the same beam).
        """
        clipped = np.clip(scan, 0.0, self.max_range, out=self._clipped)
        beam = int(np.argmin(clipped))
        return float(clipped[beam]), beam

    def encode(self, scan: np.ndarray) -> np.ndarray:
        """
        The frame hypervector of one scan as booleans, ``H > 0`` (``sign(0) = +1``).

        :param scan: ``(F,)`` ranges in metres, finite
        :return: ``(D,)`` bool
        """
        scan = _checked_scan(scan, self.n_features)
        distance, beam = self.nearest_return(scan)
        z = self._z
        z[0] = distance
        z[1:] = self._bearings[beam]
        angle = np.matmul(z, self._weights, out=self._angles)
        angle += self.phase
        return np.cos(angle, out=angle) >= 0


class NumpyNearestAndCircularEncoder:
    """
    Both encodings of one scan side by side, as :class:`sb3_hdc.encoders.NearestAndCircularEncoder`
    computes them: the nearest-return part's ``D_n`` components, then the circular part's.

    :param nearest: the nearest-return part
    :param circular: the circular part (the same ``F``)
    """

    def __init__(self, nearest: NumpyNearestReturnEncoder, circular: NumpyCircularEncoder) -> None:
        if nearest.n_features != circular.n_features:
            raise ValueError(f"The parts encode scans of {nearest.n_features} and {circular.n_features} beams")
        self.nearest, self.circular = nearest, circular
        self.n_features, self.dim = nearest.n_features, nearest.dim + circular.dim

    @classmethod
    def from_encoder(cls, encoder: Any) -> "NumpyNearestAndCircularEncoder":
        """The numpy twin of a trained :class:`sb3_hdc.encoders.NearestAndCircularEncoder`."""
        if type(encoder).__name__ != "NearestAndCircularEncoder":
            raise ValueError(f"Expected a NearestAndCircularEncoder, got {type(encoder).__name__}")
        nearest, circular = encoder.nearest, encoder.circular
        return cls(NumpyNearestReturnEncoder.from_encoder(nearest), NumpyCircularEncoder.from_encoder(circular))

    def encode(self, scan: np.ndarray) -> np.ndarray:
        """
        The frame hypervector of one scan as booleans, ``H > 0`` (``sign(0) = +1``).

        :param scan: ``(F,)`` ranges in metres, finite
        :return: ``(D,)`` bool
        """
        return np.concatenate([self.nearest.encode(scan), self.circular.encode(scan)])


#: the numpy twin of each torch scan encoder, by the torch class's name
NUMPY_ENCODERS: dict[str, Any] = {
    "CircularEncoder": NumpyCircularEncoder,
    "NearestReturnEncoder": NumpyNearestReturnEncoder,
    "NearestAndCircularEncoder": NumpyNearestAndCircularEncoder,
}


def numpy_encoder(encoder: Any) -> Any:
    """The numpy twin of a trained torch scan encoder (circular, nearest-return or both side by side)."""
    twin = NUMPY_ENCODERS.get(type(encoder).__name__)
    if twin is None:
        raise ValueError(
            "The numpy runtime encodes LiDAR scans with the circular encoder (CircularEncoder), the nearest-return "
            f"encoder (NearestReturnEncoder) or both (NearestAndCircularEncoder); got {type(encoder).__name__}"
        )
    return twin.from_encoder(encoder)


def stop_when_unsure(scores: np.ndarray, negative: int | None, margin: float) -> int:
    """
    One decision by the imitation rule (numpy twin of :func:`sb3_hdc.imitation.hdc_imitation.stop_when_unsure`):
    the best-scoring action, unless it beats the negative action ('stop') by less than
    ``margin * |its score|``; then the negative action. ``margin=0`` or ``negative=None``: the argmax.
    The rule is scale-free, so scores proportional to the torch model's similarities decide alike.

    :param scores: ``(n_actions,)`` scores
    :param negative: index of the negative action (None: argmax)
    :param margin: relative margin the best action must win by (0: argmax)
    """
    best = int(np.argmax(scores))
    if negative is None or margin <= 0:
        return best
    return int(negative) if scores[best] - scores[negative] < margin * abs(scores[best]) else best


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
    Decisions for a stream of scans: ``argmax_a <A_a, E_t>`` (or, with a stop margin, the imitation
    rule :func:`stop_when_unsure`) with ``E_t = sum_(l < L) rho^l(H_(t-l))`` (temporal bundling with
    permutation, paper IV-A), updated by one new scan per decision. Equal, action for action, to
    :class:`sb3_hdc.hdcq.policies.StreamingActor` and to the policy's ``predict`` on the stacked
    observation, except in float-rounding ties.

    .. code-block:: python

        actor = NumpyStreamingActor.from_policy(model.policy)
        action = actor.reset(first_observation)  # (L, F) stack, newest scan first
        action = actor.act(new_scan)  # (F,) newest scan only

    :param encoder: the scan encoder (:class:`NumpyCircularEncoder`, :class:`NumpyNearestReturnEncoder` or
        :class:`NumpyNearestAndCircularEncoder`)
    :param action_hypervectors: ``(n_actions, D)``
    :param history: scans ``L`` bundled per decision
    :param stop_margin: the imitation rule's margin (a finite number >= 0; default 0: the argmax)
    :param negative_action: index of the negative action ('stop') for the rule (default None: the argmax)
    """

    def __init__(
        self,
        encoder: "NumpyCircularEncoder | NumpyNearestReturnEncoder | NumpyNearestAndCircularEncoder",
        action_hypervectors: np.ndarray,
        history: int,
        stop_margin: float = 0.0,
        negative_action: int | None = None,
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

    @classmethod
    def from_policy(cls, policy: Any) -> "NumpyStreamingActor":
        """The numpy twin of a trained :class:`~sb3_hdc.HDCPolicy` (a snapshot of its action hypervectors), with
        an imitation policy's stop margin and negative action."""
        return cls(
            numpy_encoder(policy.encoder),
            _as_array(policy.action_hypervectors),
            policy.encoder.history,
            *decision_rule(policy),
        )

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
        """Start a window from a full ``(L, F)`` observation (newest scan first); returns its action."""
        observation = np.asarray(observation)
        if observation.ndim != 2 or observation.shape[0] < self.history:
            raise ValueError(f"reset expects a stack of at least L={self.history} scans (L, F), got {observation.shape}")
        self._count[:] = 0
        self._time = 0
        for age, scan in enumerate(observation[: self.history][::-1]):  # oldest first
            self._time = age
            self._ring[age] = self.encoder.encode(scan)
            self._rotate_in(self._ring[age], age, 1)
        self._oldest, self._started = 0, True
        return self._decide()

    def act(self, scan: np.ndarray) -> int:
        """Push the newest scan, drop the oldest, and return the greedy action."""
        if not self._started:
            raise RuntimeError("Call reset(observation) before act(scan)")
        frame = self.encoder.encode(scan)
        self._time += 1
        self._rotate_in(self._ring[self._oldest], self._time - self.history, -1)
        self._ring[self._oldest] = frame
        self._rotate_in(frame, self._time, 1)
        self._oldest = (self._oldest + 1) % self.history
        return self._decide()

    def _decide(self) -> int:
        offset = -self._time % self.dim
        # sum_d A[d] count[(d - t) mod D] = sum_i A[(i + t) mod D] count[i]: a view of A written twice
        view = self._twice[:, self.dim - offset : 2 * self.dim - offset] if offset else self._twice[:, : self.dim]
        np.matmul(view, self._count, out=self._scores)
        self._scores *= 2.0
        self._scores -= self._offset_term
        return stop_when_unsure(self._scores, self.negative_action, self.stop_margin)

    def scores(self) -> np.ndarray:
        """The last decision's similarities ``<A_a, E>`` (``E`` scaled as the torch model's), ``(n_actions,)``."""
        return self._scores * self._scale
