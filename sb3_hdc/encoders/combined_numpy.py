"""The nearest-and-circular encoding's numpy twin and file schema (kind ``"nearest+circular"``). numpy only."""

from typing import Any

import numpy as np

from sb3_hdc.encoders.circular_numpy import NumpyCircularEncoder
from sb3_hdc.encoders.scan_features_numpy import NumpyNearestReturnEncoder
from sb3_hdc.encoders.twin import ScanTwin, float_arrays, scan_shapes


class NumpyNearestAndCircularEncoder(ScanTwin):
    """
    Both encodings of one scan side by side, as :class:`sb3_hdc.encoders.NearestAndCircularEncoder`
    computes them: the nearest-return part's ``D_n`` components, then the circular part's.

    File schema: the settings ``n_features``, ``max_range``, ``kappa``, ``bandwidth`` (the nearest part's),
    ``scan_bandwidth`` (the circular part's), ``range_scale``, ``pivot_structure``, ``nearest_dim``; the arrays
    ``projection_matrix`` ``(3, D_n)``, ``phase`` ``(D,)`` (the parts' phases end to end) and the circular
    part's pivots (as :class:`NumpyCircularEncoder`'s, for ``D - D_n``).

    :param nearest: the nearest-return part
    :param circular: the circular part (the same ``F``)
    """

    kind = "nearest+circular"
    torch_class = "sb3_hdc.encoders.combined:NearestAndCircularEncoder"
    settings = (
        "n_features",
        "max_range",
        "kappa",
        "bandwidth",
        "scan_bandwidth",
        "range_scale",
        "pivot_structure",
        "nearest_dim",
    )

    def __init__(self, nearest: NumpyNearestReturnEncoder, circular: NumpyCircularEncoder) -> None:
        if nearest.n_features != circular.n_features:
            raise ValueError(f"The parts encode scans of {nearest.n_features} and {circular.n_features} beams")
        self.nearest, self.circular = nearest, circular
        self.n_features, self.dim = nearest.n_features, nearest.dim + circular.dim
        self.max_range = circular.max_range

    @staticmethod
    def _nearest_dim(header: dict[str, Any]) -> int:
        nearest_dim, dim = header["nearest_dim"], header["dim"]
        if not isinstance(nearest_dim, int) or nearest_dim % 8 or not 8 <= nearest_dim <= dim - 8:
            raise ValueError(f"nearest_dim must be a multiple of 8 in [8, D - 8] (D={dim}), got {nearest_dim!r}")
        return nearest_dim

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        arrays = NumpyCircularEncoder.arrays_of(encoder.circular)
        nearest = float_arrays(projection_matrix=encoder.nearest.projection_matrix, phase=encoder.nearest.phase)
        return arrays | {
            "projection_matrix": nearest["projection_matrix"],
            "phase": np.concatenate([nearest["phase"], arrays["phase"]]),
        }

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        _, dim = scan_shapes(header)
        nearest_dim = cls._nearest_dim(header)
        circular = NumpyCircularEncoder.array_shapes({**header, "dim": dim - nearest_dim})
        return {"phase": (dim,), "projection_matrix": (3, nearest_dim)} | {k: v for k, v in circular.items() if k != "phase"}

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyNearestAndCircularEncoder":
        nearest_dim, phase = header["nearest_dim"], arrays["phase"]
        nearest = NumpyNearestReturnEncoder.from_file(header, {**arrays, "phase": phase[:nearest_dim]})
        circular_header = {**header, "dim": header["dim"] - nearest_dim, "bandwidth": header["scan_bandwidth"]}
        circular = NumpyCircularEncoder.from_file(circular_header, {**arrays, "phase": phase[nearest_dim:]})
        return cls(nearest, circular)

    def encode(self, scan: np.ndarray) -> np.ndarray:
        return np.concatenate([self.nearest.encode(scan), self.circular.encode(scan)])
