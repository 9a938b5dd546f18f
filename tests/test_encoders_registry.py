"""
Agreement tests generated from the one encoder registry (``sb3_hdc.encoders.registry.REGISTRY``): for every
kind, the torch encoder, its numpy twin and its controller file agree. A new kind gets these tests by being
registered (its torch class declares ``twin`` and ``example_space``); nobody writes them for it.
"""

import importlib
import json
import warnings
from types import SimpleNamespace

import numpy as np
import pytest
import torch as th

from sb3_hdc.deploy import HDCController, NumpyStreamingActor, export
from sb3_hdc.encoders import ENCODERS, REGISTRY, HDEncoder, make_encoder
from sb3_hdc.hdcq.policies import HDCPolicy
from sb3_hdc.serialization import safe_classes

KINDS = list(REGISTRY)
N_ACTIONS = 5


def torch_class(kind: str) -> type[HDEncoder]:
    module, name = REGISTRY[kind].torch_class.split(":")
    return getattr(importlib.import_module(module), name)


def example_policy(kind: str, seed: int = 0, **encoder_kwargs) -> HDCPolicy:
    """An HDC policy on the kind's example space with random action hypervectors (no env, no training)."""
    from gymnasium import spaces

    th.manual_seed(seed)
    space = torch_class(kind).example_space()
    policy = HDCPolicy(
        space, spaces.Discrete(N_ACTIONS), lambda _: 1.0, dim=256, encoder=kind, encoder_kwargs=encoder_kwargs or None
    )
    policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(seed))
    return policy


def observations(policy: HDCPolicy, n: int, seed: int = 0) -> np.ndarray:
    space = policy.observation_space
    space.seed(seed)
    return np.stack([space.sample() for _ in range(n)])


def test_the_registry_and_the_torch_encoders_are_one_table():
    assert list(ENCODERS) == KINDS
    for kind, twin in REGISTRY.items():
        cls = ENCODERS[kind]
        assert cls is torch_class(kind) and cls.twin is twin and twin.kind == kind
        assert safe_classes()[f"sb3_hdc.encoders.{cls.__name__}"] is cls  # files name it by its public path


@pytest.mark.parametrize("kind", KINDS)
def test_twin_encodes_frames_as_the_torch_encoder(kind):
    policy = example_policy(kind)
    encoder, twin = policy.encoder, REGISTRY[kind].from_encoder(policy.encoder)
    assert twin.dim == encoder.dim and tuple(twin.frame_shape) == tuple(encoder.frame_shape)
    obs = observations(policy, 20)
    frames = encoder.frames(th.as_tensor(obs)).reshape(-1, *encoder.frame_shape)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        expected = encoder.encode_frames(frames).numpy() > 0
    got = np.stack([twin.encode(twin.check(frame)) for frame in frames.numpy()])
    assert (got != expected).mean() < 1e-3  # float rounding at sign(cos) = 0 only


@pytest.mark.parametrize("kind", KINDS)
def test_controller_file_round_trips_and_decides_as_predict(kind, tmp_path):
    policy = example_policy(kind, seed=1)
    path = export(SimpleNamespace(policy=policy), tmp_path / f"{kind.replace('+', '_')}.hdc")
    controller = HDCController.load(path)
    assert controller.header["encoder"] == kind and controller.header["dim"] == policy.encoder.dim
    # the file holds exactly the twin's schema: its settings in the header, its arrays and the action hypervectors
    twin = REGISTRY[kind]
    with np.load(path, allow_pickle=False) as data:
        names = set(data.files) - {"header", "checksum"}
        header = json.loads(data["header"].tobytes())
    assert names == set(twin.array_shapes(header)) | {"action_hypervectors"}
    assert set(twin.settings) <= set(header)
    # a twin from the file encodes as the twin from the live encoder
    live, from_file = twin.from_encoder(policy.encoder), controller.actor.encoder
    for frame in policy.encoder.frames(th.as_tensor(observations(policy, 5, seed=2))).reshape(-1, *policy.encoder.frame_shape):
        frame = frame.numpy()
        assert np.array_equal(live.encode(live.check(frame)), from_file.encode(from_file.check(frame)))
    # decisions: the numpy actor on the stacked observation, as the torch policy's predict
    actor = NumpyStreamingActor.from_policy(policy)
    obs = observations(policy, 10, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        predicted = policy.predict(obs, deterministic=True)[0]
        scores = policy.q_values(policy.encode(th.as_tensor(obs))).numpy()
    for one, expected, score in zip(obs, predicted, scores):
        action = actor.reset(one)
        tied = np.sort(score)[-2] >= score.max() - 1e-5 * max(1.0, np.abs(score).max())
        assert action == int(expected) or tied


@pytest.mark.parametrize("kind", KINDS)
def test_controller_file_refuses_a_missing_or_reshaped_array(kind, tmp_path):
    policy = example_policy(kind)
    path = export(SimpleNamespace(policy=policy), tmp_path / "model.hdc")
    arrays = dict(np.load(path, allow_pickle=False))
    header = json.loads(arrays.pop("header").tobytes())
    arrays.pop("checksum")
    HDCController(header, arrays)
    for name in set(arrays) - {"action_hypervectors"}:
        with pytest.raises(ValueError, match=f"lacks the array {name!r}"):
            HDCController(header, {k: v for k, v in arrays.items() if k != name})
        with pytest.raises(ValueError, match=f"The array {name!r} has shape"):
            HDCController(header, {**arrays, name: np.zeros((*arrays[name].shape, 2), arrays[name].dtype)})
    for key in REGISTRY[kind].settings:
        with pytest.raises(ValueError, match=f"lacks.*{key}"):
            HDCController({k: v for k, v in header.items() if k != key}, arrays)


def test_make_encoder_names_every_kind_when_refusing_one():
    from gymnasium import spaces

    with pytest.raises(ValueError, match="accepted: 'auto', " + ", ".join(map(repr, KINDS)).replace("+", r"\+")):
        make_encoder(spaces.Box(0, 1, (3, 8)), "spiral")
