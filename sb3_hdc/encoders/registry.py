"""
The one registry of encoder kinds: kind name -> numpy twin, which declares the kind's file schema and
names its torch class. ``make_encoder`` takes these names, controller files record them, and the
agreement tests are generated from this table. numpy only: the robot's runtime reads it without torch.

Adding an encoder: a torch class (an :class:`~sb3_hdc.encoders.HDEncoder` subclass whose ``twin`` is the
numpy twin, with an ``example_space``) and a twin module beside it, then one line here.
"""

from typing import Any

from sb3_hdc.encoders.categorical_numpy import NumpyDiscreteEncoder, NumpyMultiDiscreteEncoder
from sb3_hdc.encoders.circular_numpy import NumpyCircularEncoder
from sb3_hdc.encoders.combined_numpy import NumpyNearestAndCircularEncoder
from sb3_hdc.encoders.level_numpy import NumpyLevelEncoder
from sb3_hdc.encoders.rff_numpy import NumpyRFFEncoder
from sb3_hdc.encoders.scan_features_numpy import NumpyCorridorEncoder, NumpyNearestReturnEncoder
from sb3_hdc.encoders.twin import NumpyEncoder

#: kind -> numpy twin, in the order error messages list them
REGISTRY: dict[str, type[NumpyEncoder]] = {
    twin.kind: twin
    for twin in (
        NumpyCircularEncoder,
        NumpyNearestReturnEncoder,
        NumpyNearestAndCircularEncoder,
        NumpyCorridorEncoder,
        NumpyRFFEncoder,
        NumpyDiscreteEncoder,
        NumpyLevelEncoder,
        NumpyMultiDiscreteEncoder,
    )
}


def twin_class(kind: str) -> type[NumpyEncoder]:
    """The numpy twin of an encoder kind, or a ``ValueError`` listing the kinds."""
    if kind not in REGISTRY:
        raise ValueError(f"Unknown encoder kind {kind!r}; this runtime reads {', '.join(map(repr, REGISTRY))}")
    return REGISTRY[kind]


def has_twin(encoder: Any, exact_class: bool = False) -> bool:
    """
    Whether a torch encoder's class has a registered numpy twin.

    :param exact_class: only if the encoder is of the twin's own torch class, not a subclass (which may encode
        otherwise)
    """
    twin = getattr(encoder, "twin", None)
    if twin is None or REGISTRY.get(getattr(twin, "kind", None)) is not twin:
        return False
    return not exact_class or f"{type(encoder).__module__}:{type(encoder).__qualname__}" == twin.torch_class


def twin_of(encoder: Any) -> type[NumpyEncoder]:
    """The registered numpy twin class of a torch encoder, or a ``ValueError`` naming the encoders that have one."""
    if not has_twin(encoder):
        raise ValueError(
            f"{type(encoder).__name__} has no registered numpy twin; the runtime encodes with "
            f"{', '.join(REGISTRY[kind].torch_class.split(':')[1] for kind in REGISTRY)}"
        )
    return encoder.twin


def numpy_encoder(encoder: Any) -> NumpyEncoder:
    """The numpy twin of a trained torch encoder (any registered kind)."""
    return twin_of(encoder).from_encoder(encoder)
