"""The random-Fourier-feature encoding's numpy twin and file schema (kind ``"rff"``). numpy only."""

from typing import Any

import numpy as np

from sb3_hdc.encoders.twin import NumpyEncoder, finite_frame, float_arrays


class NumpyRFFEncoder(NumpyEncoder):
    """
    Random Fourier features of one flat observation, as :class:`sb3_hdc.encoders.RFFEncoder` computes them:
    ``H = sign(cos(bandwidth * (x * s) W + b))``.

    File schema: the settings ``n_features``, ``bandwidth``; the arrays ``input_scale`` ``(F,)``,
    ``projection_matrix`` ``(F, D)`` and ``phase`` ``(D,)``.

    :param projection_matrix: ``(F, D)`` Gaussian ``W``
    :param phase: ``(D,)`` phase offsets ``b``
    :param input_scale: ``(F,)`` per-feature scale ``s``
    :param bandwidth: multiplies the projection
    """

    kind = "rff"
    torch_class = "sb3_hdc.encoders.rff:RFFEncoder"
    settings = ("n_features", "bandwidth")

    def __init__(self, projection_matrix: np.ndarray, phase: np.ndarray, input_scale: np.ndarray, bandwidth: float) -> None:
        self.projection_matrix = np.asarray(projection_matrix, np.float32)
        self.phase, self.input_scale = np.asarray(phase, np.float32), np.asarray(input_scale, np.float32)
        self.n_features, self.dim = self.projection_matrix.shape
        if self.phase.shape != (self.dim,) or self.input_scale.shape != (self.n_features,):
            raise ValueError(
                f"projection_matrix {self.projection_matrix.shape}, phase {self.phase.shape} and input_scale "
                f"{self.input_scale.shape} must be (F, D), (D,) and (F,)"
            )
        self.bandwidth = float(bandwidth)
        self.frame_shape = (self.n_features,)

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        return float_arrays(projection_matrix=encoder.projection_matrix, phase=encoder.phase, input_scale=encoder.input_scale)

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        n_features, dim = header["n_features"], header["dim"]
        return {"projection_matrix": (n_features, dim), "phase": (dim,), "input_scale": (n_features,)}

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyRFFEncoder":
        return cls(arrays["projection_matrix"], arrays["phase"], arrays["input_scale"], header["bandwidth"])

    def check(self, frame: Any) -> np.ndarray:
        """One observation, flattened: ``F`` finite numbers."""
        return finite_frame(np.asarray(frame, dtype=np.float32).reshape(-1), self.frame_shape, "observation")

    def encode(self, frame: np.ndarray) -> np.ndarray:
        angle = (self.bandwidth * (frame * self.input_scale)) @ self.projection_matrix
        angle += self.phase
        return np.cos(angle, out=angle) >= 0
