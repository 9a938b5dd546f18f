"""
Numpy twins and file schemas of the scan-feature encoders: the nearest return (kind ``"nearest"``) and the
free corridors (kind ``"corridors"``). Each reduces a scan to a few numbers ``z`` and encodes
``H = sign(cos(bandwidth * z W + b))``, as :class:`sb3_hdc.encoders.scan_features.ScanFeatureEncoder`.
numpy only.
"""

from typing import Any

import numpy as np

from sb3_hdc.encoders.layout import bearing_cos_sin, corridor_factors
from sb3_hdc.encoders.twin import ScanTwin, float_arrays, scan_shapes


class ScanFeatureTwin(ScanTwin):
    """
    Base of the scan-feature twins: ``projection_matrix`` ``W`` ``(n_scan_features, D)`` and ``phase`` ``b``
    ``(D,)`` are the arrays; :meth:`scan_features` gives ``z``.

    :param projection_matrix: ``(n_scan_features, D)`` Gaussian ``W``
    :param phase: ``(D,)`` phase offsets ``b``
    :param n_features: beams per scan ``F``
    :param bandwidth: multiplies the projection
    :param max_range: the sensor's range limit (scans are clipped to it by :meth:`check`)
    """

    n_scan_features = 0

    def __init__(
        self, projection_matrix: np.ndarray, phase: np.ndarray, n_features: int, bandwidth: float, max_range: float
    ) -> None:
        projection_matrix, phase = np.asarray(projection_matrix, np.float32), np.asarray(phase, np.float32)
        dim = phase.shape[0] if phase.ndim == 1 else -1
        if projection_matrix.shape != (self.n_scan_features, dim):
            raise ValueError(
                f"projection_matrix {projection_matrix.shape} and phase {phase.shape} must be "
                f"({self.n_scan_features}, D) and (D,)"
            )
        self.n_features, self.dim = int(n_features), dim
        self.bandwidth, self.max_range = float(bandwidth), float(max_range)
        self.phase = phase
        self._weights = projection_matrix * np.float32(self.bandwidth)  # bandwidth folded in
        self._angles = np.empty(dim, dtype=np.float32)

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        return float_arrays(projection_matrix=encoder.projection_matrix, phase=encoder.phase)

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        _, dim = scan_shapes(header)
        return {"projection_matrix": (cls.n_scan_features_of(header), dim), "phase": (dim,)}

    @classmethod
    def n_scan_features_of(cls, header: dict[str, Any]) -> int:
        return cls.n_scan_features

    def scan_features(self, scan: np.ndarray) -> np.ndarray:
        """``z`` of one checked scan, ``(n_scan_features,)`` float32."""
        raise NotImplementedError

    def encode(self, scan: np.ndarray) -> np.ndarray:
        angle = np.matmul(self.scan_features(scan), self._weights, out=self._angles)
        angle += self.phase
        return np.cos(angle, out=angle) >= 0


class NumpyNearestReturnEncoder(ScanFeatureTwin):
    """
    The nearest-return encoding of one scan, as :class:`sb3_hdc.encoders.NearestReturnEncoder` computes it:
    ``z = (r / range_scale, cos theta, sin theta)`` of the scan's closest return (the first of equal minima).
    ``F`` comparisons and ``3 * D`` multiply-adds per scan.

    File schema: the settings ``n_features``, ``max_range``, ``bandwidth``, ``range_scale``; the arrays
    ``projection_matrix`` ``(3, D)`` and ``phase`` ``(D,)``.

    :param projection_matrix: ``(3, D)`` Gaussian ``W``
    :param phase: ``(D,)`` phase offsets ``b``
    :param n_features: beams per scan ``F``
    :param bandwidth: multiplies the projection
    :param range_scale: metres per unit of ``z``'s range
    :param max_range: the sensor's range limit
    """

    kind = "nearest"
    torch_class = "sb3_hdc.encoders.scan_features:NearestReturnEncoder"
    settings = ("n_features", "max_range", "bandwidth", "range_scale")
    n_scan_features = 3

    def __init__(
        self,
        projection_matrix: np.ndarray,
        phase: np.ndarray,
        n_features: int,
        bandwidth: float,
        range_scale: float,
        max_range: float,
    ) -> None:
        super().__init__(projection_matrix, phase, n_features, bandwidth, max_range)
        self.range_scale = float(range_scale)
        # the range row also takes 1 / range_scale, so z's range is the raw metres (the torch encoder divides
        # the range first; the rounding differs by about 1e-7)
        self._weights[0] /= np.float32(self.range_scale)
        self._bearings = bearing_cos_sin(n_features)
        self._z = np.empty(3, dtype=np.float32)
        self._clipped = np.empty(n_features, dtype=np.float32)

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyNearestReturnEncoder":
        return cls(
            arrays["projection_matrix"],
            arrays["phase"],
            header["n_features"],
            header["bandwidth"],
            header["range_scale"],
            header["max_range"],
        )

    def nearest_return(self, scan: np.ndarray) -> tuple[float, int]:
        """
        The range (m) and beam index of the scan's closest return, on the scan clipped to ``[0, max_range]``
        as the torch encoder clips it (so that ties, e.g. no return anywhere, go to the same beam).
        """
        clipped = np.clip(scan, 0.0, self.max_range, out=self._clipped)
        beam = int(np.argmin(clipped))
        return float(clipped[beam]), beam

    def scan_features(self, scan: np.ndarray) -> np.ndarray:
        distance, beam = self.nearest_return(scan)
        self._z[0] = distance
        self._z[1:] = self._bearings[beam]
        return self._z


class NumpyCorridorEncoder(ScanFeatureTwin):
    """
    The free-corridor encoding of one scan, as :class:`sb3_hdc.encoders.CorridorEncoder` computes it:
    ``z_k = f_k / cap``, with ``f_k`` how far a corridor of half-width ``half_width`` along direction
    ``phi_k = 2 pi k / K`` runs before a return falls inside it, capped at ``cap``. ``K * F`` multiply-compares
    and ``K * D`` multiply-adds per scan.

    File schema: the settings ``n_features``, ``max_range``, ``bandwidth``, ``n_directions``, ``half_width``,
    ``cap``; the arrays ``projection_matrix`` ``(K, D)`` and ``phase`` ``(D,)``.

    :param projection_matrix: ``(K, D)`` Gaussian ``W``
    :param phase: ``(D,)`` phase offsets ``b``
    :param n_features: beams per scan ``F``
    :param bandwidth: multiplies the projection
    :param half_width: the corridor's half-width (m)
    :param cap: metres beyond which a corridor counts as free
    :param max_range: the sensor's range limit
    """

    kind = "corridors"
    torch_class = "sb3_hdc.encoders.scan_features:CorridorEncoder"
    settings = ("n_features", "max_range", "bandwidth", "n_directions", "half_width", "cap")

    def __init__(
        self,
        projection_matrix: np.ndarray,
        phase: np.ndarray,
        n_features: int,
        bandwidth: float,
        half_width: float,
        cap: float,
        max_range: float,
    ) -> None:
        self.n_scan_features = self.n_directions = int(np.shape(projection_matrix)[0])
        super().__init__(projection_matrix, phase, n_features, bandwidth, max_range)
        self.half_width, self.cap = float(half_width), float(cap)
        self._along, self._across = corridor_factors(n_features, self.n_directions)

    @classmethod
    def n_scan_features_of(cls, header: dict[str, Any]) -> int:
        n_directions = header["n_directions"]
        if not isinstance(n_directions, int) or isinstance(n_directions, bool) or n_directions < 1:
            raise ValueError(f"n_directions must be a positive integer, got {n_directions!r}")
        return n_directions

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyCorridorEncoder":
        return cls(
            arrays["projection_matrix"],
            arrays["phase"],
            header["n_features"],
            header["bandwidth"],
            header["half_width"],
            header["cap"],
            header["max_range"],
        )

    def free_corridors(self, scan: np.ndarray) -> np.ndarray:
        """``f_k``: the free corridor length in each direction, capped at ``cap``, ``(K,)`` metres."""
        along = scan * self._along  # (K, F)
        blocking = (along > 0) & (scan * self._across < np.float32(self.half_width))
        return np.minimum(np.where(blocking, along, np.inf).min(axis=1), np.float32(self.cap)).astype(np.float32)

    def scan_features(self, scan: np.ndarray) -> np.ndarray:
        return self.free_corridors(scan) / np.float32(self.cap)
