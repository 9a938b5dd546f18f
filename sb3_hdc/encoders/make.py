"""Which encoder an observation space gets, and building it: :func:`make_encoder`."""

import importlib
import re
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space

from sb3_hdc.encoders.base import DEFAULT_DIM, HDEncoder
from sb3_hdc.encoders.registry import REGISTRY
from sb3_hdc.encoders.twin import NumpyEncoder
from sb3_hdc.serialization import register_safe_class

#: what ``encoder="auto"`` picks for a Box of each rank
AUTO_BY_RANK = {1: "rff", 2: "circular"}


def _torch_class(twin: type[NumpyEncoder]) -> type[HDEncoder]:
    module, name = twin.torch_class.split(":")
    return getattr(importlib.import_module(module), name)


#: kind -> torch encoder class, read off the one registry (:data:`sb3_hdc.encoders.registry.REGISTRY`)
ENCODERS: dict[str, type[HDEncoder]] = {kind: _torch_class(twin) for kind, twin in REGISTRY.items()}
for _encoder_class in ENCODERS.values():  # files name them by their public path
    register_safe_class(_encoder_class, f"sb3_hdc.encoders.{_encoder_class.__name__}")


def check_observation_space(space: spaces.Space) -> None:
    """
    Raise a clear error for observation spaces the HDC encoders cannot take.

    A 2-D ``Box`` of ``uint8`` (a grayscale image such as ``Box(0, 255, (64, 64), uint8)``) is
    refused too: the encoders would take its rows for a stack of LiDAR scans. So is anything
    SB3's :func:`~stable_baselines3.common.preprocessing.is_image_space` calls an image.

    :param space: an observation space
    :raises ValueError: naming the space and the supported ones
    """
    if isinstance(space, spaces.Box) and (
        (len(space.shape) == 2 and space.dtype == np.uint8) or is_image_space(space, check_channels=False)
    ):
        raise ValueError(
            f"Unsupported observation space {space}: it looks like an image (uint8 pixels), which the HDC encoders "
            "would take for a stack of LiDAR scans. HDC encoders accept: Box of shape (F,) (random Fourier "
            "features) or (L, F) of float ranges (LiDAR scan history, circular encoding), and Discrete. For a "
            "scan stack stored as uint8, cast the observations to float32 with a wrapper."
        )
    if isinstance(space, spaces.Discrete) or (isinstance(space, spaces.Box) and len(space.shape) in (1, 2)):
        return
    if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
        return
    shown = " ".join(str(space).split())  # one line, for a multi-dimensional space too
    raise ValueError(
        f"Unsupported observation space {shown}. HDC encoders accept: Box of shape (F,) (random Fourier "
        "features) or (L, F) (LiDAR scan history, circular encoding), Discrete, and 1-D MultiDiscrete (categorical "
        "features). Dict, Tuple, MultiBinary, multi-dimensional MultiDiscrete and image spaces are not supported; "
        "flatten them with a wrapper."
    )


def make_encoder(
    observation_space: spaces.Space,
    encoder: str | type[HDEncoder] = "auto",
    dim: int = DEFAULT_DIM,
    kappa: int | None = None,
    history: int | None = None,
    **encoder_kwargs: Any,
) -> HDEncoder:
    """
    Build the encoder for an observation space: the class's :meth:`HDEncoder.from_space`.

    ``"auto"`` picks :class:`CircularEncoder` for a 2-D ``Box`` ``(L, F)`` (a stack of LiDAR scans,
    newest first), :class:`RFFEncoder` for a 1-D ``Box``, :class:`DiscreteEncoder` for ``Discrete`` and
    :class:`MultiDiscreteEncoder` for a 1-D ``MultiDiscrete`` (categorical features).

    :param observation_space: the environment's observation space
    :param encoder: ``"auto"``, a name from :data:`ENCODERS` or an :class:`HDEncoder` subclass (a user's
        class is built the same way, through its ``from_space``)
    :param dim: hypervector dimension ``D``
    :param kappa: beams per pivot (circular encoder only; default 10)
    :param history: frames ``L`` to bundle (circular/level encoders; default all rows of the observation)
    :param encoder_kwargs: further keyword arguments of the encoder class (e.g. ``bandwidth``)
    :return: the encoder
    """
    check_observation_space(observation_space)
    if encoder == "auto":
        if isinstance(observation_space, spaces.Discrete):
            encoder = "discrete"
        elif isinstance(observation_space, spaces.MultiDiscrete):
            encoder = "multidiscrete"
        else:
            encoder = AUTO_BY_RANK[len(observation_space.shape)]
    encoder_class = ENCODERS.get(encoder) if isinstance(encoder, str) else encoder
    if not (isinstance(encoder_class, type) and issubclass(encoder_class, HDEncoder)):
        raise ValueError(
            f"Unknown encoder {encoder!r}; accepted: 'auto', {', '.join(map(repr, ENCODERS))} or an HDEncoder subclass"
        )
    try:
        return encoder_class.from_space(observation_space, dim=dim, kappa=kappa, history=history, **encoder_kwargs)
    except TypeError as error:
        unexpected = re.search(r"unexpected keyword argument '(\w+)'", str(error))
        if unexpected is None:
            raise
        raise ValueError(
            f"{encoder_class.__name__} does not take [{unexpected.group(1)!r}] in encoder_kwargs; "
            f"see help({encoder_class.__name__}) for the arguments it takes"
        ) from error
