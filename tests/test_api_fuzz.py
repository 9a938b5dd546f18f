"""
Property-based probes of the public API (hypothesis): random observations, spaces, hyperparameters and
corrupted files. Every call either works or raises a ValueError / TypeError (a file's own errors:
ValueError, FileNotFoundError) that says what was wrong, and a refused call leaves the model as it was.
"""

import pathlib
import tempfile

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sb3_hdc import HDCQ, make_encoder
from sb3_hdc.deploy import HDCController, export
from tests.lidar_stub import StubLidarEnv

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
REFUSALS = (ValueError, TypeError)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[HDCQ, pathlib.Path]:
    folder = tmp_path_factory.mktemp("fuzz")
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256), learning_starts=10, seed=0)
    model.learn(40)
    model.save(folder / "model.zip")
    model.save_replay_buffer(folder / "buffer")
    export(model, folder / "controller.hdc")
    return model, folder


def snapshot(model: HDCQ) -> dict[str, th.Tensor]:
    return {name: tensor.clone() for name, tensor in model.policy.state_dict().items()}


values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.sampled_from([0.0, -1.0, 1e30, -1e30, 3.0, np.nan, np.inf]),
)


@FUZZ
@given(
    batch=st.integers(0, 3),
    rows=st.integers(1, 4),
    beams=st.sampled_from([71, 72, 73]),
    fill=values,
    dtype=st.sampled_from([np.float32, np.float64, np.int64, np.uint8]),
)
def test_predict_takes_any_array_or_refuses_it_and_changes_nothing(trained, batch, rows, beams, fill, dtype):
    model, _ = trained
    before = snapshot(model)
    assume(np.isfinite(fill) or dtype in (np.float32, np.float64))  # an integer array holds no NaN
    with np.errstate(invalid="ignore", over="ignore"):
        obs = np.full((batch, rows, beams), fill).astype(dtype)
    try:
        actions, _ = model.predict(obs, deterministic=True)
    except REFUSALS:
        pass
    else:
        actions = np.asarray(actions).reshape(-1)
        assert all(model.action_space.contains(int(a)) for a in actions)
    assert all(th.equal(before[name], tensor) for name, tensor in model.policy.state_dict().items())


@FUZZ
@given(
    learning_rate=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.1, 1.0])),
    batch_size=st.integers(-2, 70),
    gamma=st.one_of(st.floats(allow_nan=True), st.sampled_from([0.0, 0.99, 1.0])),
    dim=st.sampled_from([-8, 0, 7, 64, 256]),
    buffer_size=st.integers(-1, 200),
)
def test_hyperparameters_work_or_are_refused_by_name(learning_rate, batch_size, gamma, dim, buffer_size):
    arguments = dict(learning_rate=learning_rate, batch_size=batch_size, gamma=gamma, buffer_size=buffer_size)
    try:
        model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=dim), learning_starts=5, seed=0, **arguments)
    except REFUSALS as error:
        named = [name for name in (*arguments, "dim") if name in str(error)]
        assert named, f"the error names no argument: {error}"
        return
    try:
        model.learn(12)
    except RuntimeError as error:  # a step so large that the update overflows is stopped, not kept
        assert "diverged" in str(error) and learning_rate > 1
        return
    assert th.isfinite(model.policy.action_hypervectors).all()


def box_spaces() -> st.SearchStrategy:
    shapes = st.lists(st.integers(1, 6), min_size=0, max_size=3).map(tuple)
    return st.builds(
        lambda shape, low, dtype: spaces.Box(low, low + 2.0, shape, dtype),
        shapes,
        st.floats(-5, 5),
        st.sampled_from([np.float32, np.float64]),
    )


@FUZZ
@given(
    space=st.one_of(
        box_spaces(),
        st.builds(spaces.Discrete, st.integers(1, 20), start=st.integers(-3, 3)),
        st.builds(spaces.MultiBinary, st.integers(1, 4)),
        st.builds(lambda n: spaces.Box(0, 255, (n, n), np.uint8), st.integers(2, 8)),
    ),
    encoder=st.sampled_from(["auto", "circular", "rff", "discrete", "level", "unknown"]),
)
def test_any_space_gets_an_encoder_or_a_clear_refusal(space, encoder):
    try:
        built = make_encoder(space, encoder, dim=64)
    except REFUSALS as error:
        assert str(error), "an empty error message"
        return
    sample = np.stack([space.sample() for _ in range(2)])
    assert built(th.as_tensor(sample)).shape == (2, 64)


def corrupted(data: bytes, flips: list[tuple[int, int]], cut: int | None) -> bytes:
    damaged = bytearray(data)
    for position, value in flips:
        damaged[position % len(damaged)] = value
    return bytes(damaged[:cut] if cut is not None else damaged)


damage = dict(
    flips=st.lists(st.tuples(st.integers(0, 10**9), st.integers(0, 255)), min_size=0, max_size=4),
    cut=st.one_of(st.none(), st.integers(0, 4000)),
)


@FUZZ
@given(**damage)
def test_corrupted_files_are_refused_with_a_value_error(trained, flips, cut):
    model, folder = trained
    from sb3_hdc.envs import demonstrations

    before = snapshot(model)
    buffer = model.replay_buffer
    with tempfile.TemporaryDirectory() as tmp:
        for source, load in (
            (folder / "model.zip", HDCQ.load),
            (folder / "buffer.pkl", model.load_replay_buffer),
            (folder / "controller.hdc", HDCController.load),
            (folder / "model.zip", demonstrations.load),
        ):
            damaged = pathlib.Path(tmp) / f"damaged{source.suffix}"
            damaged.write_bytes(corrupted(source.read_bytes(), flips, cut))
            try:
                load(damaged)
            except ValueError:
                pass
    assert all(th.equal(before[name], tensor) for name, tensor in model.policy.state_dict().items())
    assert model.replay_buffer is buffer or model.replay_buffer.size() == buffer.size()
