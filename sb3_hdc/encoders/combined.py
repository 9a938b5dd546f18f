"""The nearest return and the whole scan side by side: :class:`NearestAndCircularEncoder`."""

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from sb3_hdc.checks import check_real
from sb3_hdc.encoders.base import DEFAULT_DIM, ScanEncoder
from sb3_hdc.encoders.circular import DEFAULT_PIVOT_STRUCTURE, CircularEncoder
from sb3_hdc.encoders.combined_numpy import NumpyNearestAndCircularEncoder
from sb3_hdc.encoders.layout import nearest_part_dim
from sb3_hdc.encoders.scan_features import NearestReturnEncoder


class NearestAndCircularEncoder(ScanEncoder):
    """
    Each scan encoded twice, side by side (not in the paper): its nearest return
    (:class:`NearestReturnEncoder`) in the first ``D_n`` components and the whole scan by the
    paper's circular encoding (:class:`CircularEncoder`) in the other ``D - D_n``::

        H = [H_nearest ; H_circular],     <H, H'> = <H_nearest, H_nearest'> + <H_circular, H_circular'>

    Side by side, the two similarities add, so the action hypervectors (a linear read-out) score
    each action as a term of where the closest return is plus a term of the whole scan. That is the
    shape of AVO's expert's choice (:class:`sb3_hdc.envs.experts.AvoidExpert`: the obstacle's closest
    approach plus the room left to the walls), which neither part holds alone: the whole scan's
    similarity is dominated by the walls, and the nearest return alone does not say where the walls
    are (RESULTS.md, "Imitation").

    Ranges are checked and clipped as :class:`ScanEncoder` says.

    :param n_features: beams per scan ``F`` (an integer >= 1)
    :param dim: hypervector dimension ``D`` (a multiple of 8, at least 16)
    :param kappa: beams per pivot of the circular part (an integer in ``[1, F]``, default 10)
    :param history: scans ``L`` bundled per observation (newest ``L`` rows of a ``(rows, F)`` observation)
    :param bandwidth: the nearest-return part's bandwidth (finite and > 0, default 3.0, as :class:`NearestReturnEncoder`)
    :param scan_bandwidth: the circular part's bandwidth (finite and > 0, default 0.2, as :class:`CircularEncoder`)
    :param range_scale: the nearest-return part's metres per unit of range (finite and > 0, default 1.0)
    :param nearest_share: the share of ``D`` for the nearest-return part (in ``(0, 1)``, default 0.5; ``D_n`` is
        rounded to the nearest multiple of 8, halves to even, and keeps at least 8 components for each part)
    :param max_range: the sensor's range limit (finite and > 0); scans are clipped to ``[0, max_range]``
    :param pivot_structure: the circular part's pivots, ``"permuted"`` (default) or ``"dense"`` (:class:`CircularEncoder`)
    """

    twin = NumpyNearestAndCircularEncoder

    @classmethod
    def example_space(cls) -> spaces.Space:
        return spaces.Box(0.0, 12.0, (2, 72), np.float32)

    def __init__(
        self,
        n_features: int,
        dim: int = DEFAULT_DIM,
        kappa: int = 10,
        history: int = 1,
        bandwidth: float = 3.0,
        scan_bandwidth: float = 0.2,
        range_scale: float = 1.0,
        nearest_share: float = 0.5,
        max_range: float = 1.0,
        pivot_structure: str = DEFAULT_PIVOT_STRUCTURE,
    ) -> None:
        super().__init__(n_features, dim, history, max_range)
        if self.dim < 16:
            raise ValueError(f"{type(self).__name__} needs dim >= 16 (8 components for each part), got {dim}")
        check_real("nearest_share", nearest_share, 0, 1, low_open=True, high_open=True)
        check_real("scan_bandwidth", scan_bandwidth, 0, low_open=True)  # by its own name, before the part checks it
        self.nearest_share = float(nearest_share)
        nearest_dim = nearest_part_dim(self.dim, self.nearest_share)
        self.nearest = NearestReturnEncoder(
            n_features, dim=nearest_dim, history=history, bandwidth=bandwidth, range_scale=range_scale, max_range=max_range
        )
        self.circular = CircularEncoder(
            n_features,
            dim=self.dim - nearest_dim,
            kappa=kappa,
            history=history,
            bandwidth=scan_bandwidth,
            max_range=max_range,
            pivot_structure=pivot_structure,
        )

    # the parts' settings under this class's argument names (a controller file's header reads them), read from the parts
    @property
    def nearest_dim(self) -> int:
        return self.nearest.dim

    @property
    def kappa(self) -> int:
        return self.circular.kappa

    @property
    def pivot_structure(self) -> str:
        return self.circular.pivot_structure

    @property
    def bandwidth(self) -> float:
        return self.nearest.bandwidth

    @property
    def scan_bandwidth(self) -> float:
        return self.circular.bandwidth

    @property
    def range_scale(self) -> float:
        return self.nearest.range_scale

    @classmethod
    def from_space(
        cls,
        observation_space: spaces.Space,
        dim: int = DEFAULT_DIM,
        kappa: int | None = None,
        history: int | None = None,
        **kwargs: Any,
    ) -> "NearestAndCircularEncoder":
        """A Box ``(L, F)`` of scans (or ``(F,)``); ``max_range`` defaults to the space's largest finite bound."""
        n_features, history = cls._space_arguments(observation_space, cls.__name__, history, kwargs)
        if kappa is not None:
            kwargs["kappa"] = kappa
        return cls(n_features, dim=dim, history=history, **kwargs)

    def encode_frames(self, frames: th.Tensor) -> th.Tensor:
        frames = self._in_range(frames.float())  # clipped once, with one warning, for both parts
        return th.cat([self.nearest.encode_frames(frames), self.circular.encode_frames(frames)], dim=1)

    def extra_repr(self) -> str:
        return f"{super().extra_repr()}, nearest_dim={self.nearest.dim}"
