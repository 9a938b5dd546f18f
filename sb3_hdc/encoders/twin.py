"""
The base of the numpy twins: what one encoder kind declares, in one place, for the robot's runtime.

A twin (:class:`NumpyEncoder` subclass) encodes one frame at a time in numpy, as its torch encoder does
(the same bits, up to float rounding near ``cos = 0``), and declares the encoder's *file schema*: the
kind name that files record (also the name :func:`sb3_hdc.encoders.make_encoder` takes), the settings
the header holds, the arrays and their shapes. A twin is built from a file's header and arrays only
(:meth:`NumpyEncoder.from_file`); :meth:`NumpyEncoder.from_encoder` goes through the same path, so a
controller file and a live torch encoder give the same twin. numpy is all this module imports.
"""

from typing import Any, ClassVar

import numpy as np

from sb3_hdc.tensors import to_numpy


def plain(value: Any) -> Any:
    """A setting as JSON holds it: numpy scalars as Python numbers."""
    return value.item() if isinstance(value, np.generic) else value


class NumpyEncoder:
    """
    One encoder kind's numpy twin and file schema.

    Subclasses set :attr:`kind`, :attr:`torch_class` and :attr:`settings`, and implement
    :meth:`arrays_of`, :meth:`array_shapes`, :meth:`from_file`, :meth:`check` and :meth:`encode`.
    Instances have ``dim`` (``D``) and ``frame_shape`` (one frame, as the torch encoder's).
    """

    #: the name files record and ``make_encoder`` takes (the registry's key)
    kind: ClassVar[str] = ""
    #: ``"module:Class"`` of the torch encoder (not imported here: the robot has no torch)
    torch_class: ClassVar[str] = ""
    #: the header keys this kind adds to the common ones (``dim``, ``history``), read off the torch encoder
    settings: ClassVar[tuple[str, ...]] = ()
    dim: int
    frame_shape: tuple[int, ...]

    @classmethod
    def header_of(cls, encoder: Any) -> dict[str, Any]:
        """The header entries of a torch encoder of this kind: ``dim``, ``history`` and :attr:`settings`."""
        return {"dim": int(encoder.dim), "history": int(encoder.history)} | {
            key: plain(getattr(encoder, key)) for key in cls.settings
        }

    @classmethod
    def arrays_of(cls, encoder: Any) -> dict[str, np.ndarray]:
        """The arrays a file holds for a torch encoder of this kind (its bases, as numpy)."""
        raise NotImplementedError

    @classmethod
    def array_shapes(cls, header: dict[str, Any]) -> dict[str, tuple[int, ...]]:
        """The shape of each array a file with this header must hold (refuses settings that make none)."""
        raise NotImplementedError

    @classmethod
    def from_file(cls, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> "NumpyEncoder":
        """The twin a validated header and its arrays describe."""
        raise NotImplementedError

    @classmethod
    def from_encoder(cls, encoder: Any) -> "NumpyEncoder":
        """The twin of a trained torch encoder of this kind (through the file path: header, arrays, twin)."""
        if getattr(encoder, "twin", None) is not cls:
            raise ValueError(f"Expected a {cls.torch_class.split(':')[-1]}, got {type(encoder).__name__}")
        return cls.from_file(cls.header_of(encoder), cls.arrays_of(encoder))

    def check(self, frame: Any) -> np.ndarray:
        """One frame as the runtime takes it, or a ``ValueError`` naming what is wrong and what is accepted."""
        raise NotImplementedError

    def encode(self, frame: np.ndarray) -> np.ndarray:
        """The frame hypervector of one checked frame as booleans, ``H > 0`` (``sign(0) = +1``), ``(D,)``."""
        raise NotImplementedError

    def frames(self, observation: Any) -> np.ndarray:
        """An observation's frames, newest first, ``(rows, *frame_shape)`` (a single frame gives one row)."""
        observation = np.asarray(observation)
        size = int(np.prod(self.frame_shape, dtype=np.int64))
        if observation.size == 0 or observation.size % max(size, 1):
            raise ValueError(f"Expected frames of shape {self.frame_shape}, got an observation of shape {observation.shape}")
        return observation.reshape(-1, *self.frame_shape)


def float_arrays(**tensors: Any) -> dict[str, np.ndarray]:
    """Named tensors as float32 numpy copies."""
    return {name: to_numpy(tensor, np.float32, copy=True) for name, tensor in tensors.items()}


def finite_frame(frame: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A frame of ``shape`` with finite values (float32), else a ``ValueError`` naming the problem."""
    array = np.asarray(frame, dtype=np.float32)
    if array.shape != shape:
        raise ValueError(f"Expected one {what} of shape {shape}, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"The {what} contains NaN or inf; the encoder needs finite values")
    return array


class ScanTwin(NumpyEncoder):
    """Base of the scan encoders' twins: a frame is one LiDAR scan of ``F`` ranges in metres."""

    n_features: int
    max_range: float

    @property
    def frame_shape(self) -> tuple[int, ...]:  # type: ignore[override]
        return (self.n_features,)

    def check(self, frame: Any) -> np.ndarray:
        """
        One scan: ``F`` finite ranges >= 0, in metres; a range beyond ``max_range`` reads as ``max_range``
        (the simulated sensor reports nothing farther, and the torch encoder clips alike).
        """
        ranges = np.asarray(frame, dtype=np.float32)
        if ranges.shape != (self.n_features,):
            raise ValueError(f"Expected one scan of {self.n_features} ranges (this encoder's F), got shape {ranges.shape}")
        if not np.isfinite(ranges).all():
            raise ValueError(
                "The scan contains NaN or inf: replace LiDAR no-returns by the maximum range before encoding "
                "(sb3_hdc.deploy.lidar_adapters does: missing -> max range)"
            )
        if (ranges < 0).any():
            raise ValueError(f"The scan has negative ranges (min {ranges.min()}); ranges are metres >= 0")
        return np.minimum(ranges, np.float32(self.max_range))


def scan_shapes(header: dict[str, Any]) -> tuple[int, int]:
    """``(F, D)`` of a scan encoder's header, checked to be positive integers."""
    n_features, dim = header["n_features"], header["dim"]
    for name, value in (("n_features", n_features), ("dim", dim)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return n_features, dim
