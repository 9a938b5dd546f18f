"""
The circular encoding's numpy twin and file schema (kind ``"circular"``), for the robot's runtime.

The projection uses the pivots cut into their ``kappa`` component intervals (:mod:`sb3_hdc.encoders.layout`),
one small matrix-vector product each (``C * D`` multiply-adds, as
:meth:`sb3_hdc.encoders.CircularEncoder.projection`), with ``bandwidth / max_range`` folded into the stored
pivots, into preallocated arrays. numpy only.
"""

from typing import Any

import numpy as np

from sb3_hdc.encoders.layout import n_pivots, pivot_block_length, pivot_intervals
from sb3_hdc.encoders.twin import ScanTwin, float_arrays, scan_shapes
from sb3_hdc.tensors import to_numpy


class NumpyCircularEncoder(ScanTwin):
    """
    The circular encoding of one scan (paper IV-A), as :class:`sb3_hdc.encoders.CircularEncoder`
    computes it: ``H = sign(cos(bandwidth * sum_i (f_i / max_range) B_i + b))``, with the base
    hypervectors ``B_i`` interpolated between pivots every ``kappa`` beams and wrapped around.

    File schema: the settings ``n_features``, ``max_range``, ``kappa``, ``bandwidth``, ``pivot_structure``; the
    arrays ``phase`` ``(D,)`` and ``pivots`` ``(C, D)`` (dense), or ``pivot_block`` ``(C, block length)``,
    ``pivot_signs`` and ``pivot_permutations`` ``(kappa, C)`` (permuted).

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

    kind = "circular"
    torch_class = "sb3_hdc.encoders.circular:CircularEncoder"
    settings = ("n_features", "max_range", "kappa", "bandwidth", "pivot_structure")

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
        count, dim = pivots.shape
        if count != n_pivots(n_features, kappa) or phase.shape != (dim,):
            raise ValueError(
                f"pivots {pivots.shape} and phase {phase.shape} do not fit n_features={n_features}, kappa={kappa}: "
                f"expected ({n_pivots(n_features, kappa)}, D) and (D,)"
            )
        self.n_features, self.kappa, self.n_pivots, self.dim = int(n_features), int(kappa), count, dim
        self.bandwidth, self.max_range = float(bandwidth), float(max_range)
        self.phase = phase
        self._intervals = pivot_intervals(kappa, dim)  # block q = interval kappa-1-q, in component order
        # the pivots are stored times bandwidth / max_range, so raw ranges project straight to angles
        factor = np.float32(self.bandwidth / self.max_range)
        # weight of pivot j in block q: W[j, kappa - 1 - q], read from the flat (C, kappa) weights
        self._weight_index = (np.arange(count)[None, :] * kappa + (kappa - 1 - np.arange(kappa))[:, None]).reshape(-1)
        self._signs: np.ndarray | None = None
        if permuted is not None:
            block, signs, permutations = (np.asarray(a) for a in permuted)
            # row pi_q[j] of block q's weights is s_q[j] W_q[j]: gather each row from its source
            source = np.empty(kappa * count, dtype=np.int64)
            rows = (np.arange(kappa)[:, None] * count + permutations.astype(np.int64)).reshape(-1)
            source[rows] = np.arange(kappa * count)
            self._weight_index = self._weight_index[source]
            self._signs = signs.reshape(-1)[source].astype(np.float32).reshape(kappa, count)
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
        self._circular = np.zeros(kappa + count * kappa)
        self._cumulative = np.zeros(len(self._circular) + 1)
        self._angles = np.empty(dim, dtype=np.float32)
        # where component d's angle lies in project_blocks' output: unequal permuted blocks stay in their
        # (kappa, max length) product, read in place by the compiled window instead of copied into order
        self.component_source = np.arange(dim, dtype=np.int64)
        if self._signs is not None and not self._equal:
            length = self._block_out.shape[1]
            for q, (lo, hi) in enumerate(self._intervals):
                self.component_source[lo:hi] = q * length + np.arange(hi - lo)

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        arrays = float_arrays(phase=encoder.phase)
        if encoder.pivot_structure == "permuted":
            arrays |= float_arrays(pivot_block=encoder.pivot_block, pivot_signs=encoder.pivot_signs)
            arrays["pivot_permutations"] = to_numpy(encoder.pivot_permutations, np.int64, copy=True)
        else:
            arrays |= float_arrays(pivots=encoder.pivots)
        return arrays

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        n_features, dim = scan_shapes(header)
        kappa = header["kappa"]
        if not isinstance(kappa, int) or isinstance(kappa, bool) or not 1 <= kappa <= n_features:
            raise ValueError(f"kappa must be an integer in [1, n_features={n_features}], got {kappa!r}")
        count = n_pivots(n_features, kappa)
        if header["pivot_structure"] == "permuted":
            block = (count, pivot_block_length(kappa, dim))
            return {"phase": (dim,), "pivot_block": block, "pivot_signs": (kappa, count), "pivot_permutations": (kappa, count)}
        if header["pivot_structure"] == "dense":
            return {"phase": (dim,), "pivots": (count, dim)}
        raise ValueError(f"pivot_structure must be 'dense' or 'permuted', got {header['pivot_structure']!r}")

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyCircularEncoder":
        phase, permuted = arrays["phase"], None
        if header["pivot_structure"] == "permuted":
            permuted = (arrays["pivot_block"], arrays["pivot_signs"], arrays["pivot_permutations"])
            pivots = np.empty((arrays["pivot_block"].shape[0], len(phase)), dtype=np.float32)  # for its shape
        else:
            pivots = arrays["pivots"]
        return cls(pivots, phase, header["n_features"], header["kappa"], header["bandwidth"], header["max_range"], permuted)

    def kernel_arrays(self) -> tuple:
        """
        This twin's arrays in the order :func:`sb3_hdc.deploy.kernels.scan_weights` takes them after the scan:
        ``max_range, kappa, circular, weight_index, signs`` (the work array is this twin's own, so one twin serves
        one stream at a time, as it does in numpy).
        """
        signs = self._signs if self._signs is not None else np.ones((self.kappa, self.n_pivots), dtype=np.float32)
        index = np.ascontiguousarray(self._weight_index, dtype=np.int64)
        return np.float32(self.max_range), self.kappa, self._circular, index, np.ascontiguousarray(signs)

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
        if self._signs is not None:
            per_block *= self._signs
        return self.project(per_block)

    def project(self, per_block: np.ndarray) -> np.ndarray:
        """
        The angles from each block's pivot weights (signed, for permuted pivots), ``(kappa, C)`` float32: the
        products with the pivot blocks, into the buffer :meth:`angles` returns.
        """
        out = self._angles
        if self._signs is not None:  # permuted pivots: one product with the shared block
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

    def project_blocks(self, per_block: np.ndarray) -> np.ndarray:
        """
        :meth:`project`'s products, flat, without putting unequal permuted blocks into component order: component
        ``d``'s angle is at :attr:`component_source` ``[d]`` (a buffer the next call reuses).
        """
        if self._signs is not None and not self._equal:
            np.matmul(per_block, self._shared_block, out=self._block_out)
            return self._block_out.reshape(-1)
        return self.project(per_block)

    def projection(self, scan: np.ndarray) -> np.ndarray:
        """``sum_i (f_i / max_range) B_i``, ``(D,)``, as :meth:`sb3_hdc.encoders.CircularEncoder.projection` (a copy)."""
        return self.angles(scan) / np.float32(self.bandwidth)

    def encode(self, scan: np.ndarray) -> np.ndarray:
        """
        The frame hypervector of one checked scan (:meth:`check`) as booleans, ``H > 0`` (``sign(0) = +1``).

        :param scan: ``(F,)`` ranges in metres, finite
        :return: ``(D,)`` bool
        """
        angle = self.angles(scan)
        angle += self.phase
        return np.cos(angle, out=angle) >= 0
