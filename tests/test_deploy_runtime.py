import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch as th

from sb3_hdc import HDCQ, CircularEncoder
from sb3_hdc.deploy import NumpyCircularEncoder, NumpyStreamingActor
from sb3_hdc.hdcq.policies import StreamingActor
from tests.lidar_stub import StubLidarEnv

RUNTIME = Path(__file__).resolve().parent.parent / "sb3_hdc" / "deploy" / "runtime.py"


@pytest.mark.parametrize("structure", ["dense", "permuted"])
@pytest.mark.parametrize("dim, kappa", [(800, 10), (808, 7), (96, 72)])
def test_numpy_encoder_equals_the_torch_encoder(dim, kappa, structure):
    th.manual_seed(0)
    encoder = CircularEncoder(72, dim=dim, kappa=kappa, bandwidth=0.7, max_range=3.0, pivot_structure=structure)
    twin = NumpyCircularEncoder.from_encoder(encoder)
    scans = th.rand(20, 72) * 3.0
    assert np.allclose(twin.projection(scans[0].numpy()), encoder.projection(scans[:1])[0].numpy(), atol=1e-4)
    expected = encoder.encode_frames(scans).numpy() > 0
    got = np.stack([twin.encode(scan.numpy()) for scan in scans])
    assert (got != expected).mean() < 1e-3  # float rounding at sign(cos) = 0 only


@pytest.mark.parametrize("structure", ["dense", "permuted"])
def test_numpy_actor_decides_action_for_action_as_the_torch_model(structure):
    policy_kwargs = dict(dim=1000, encoder_kwargs=dict(pivot_structure=structure))
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=policy_kwargs, learning_starts=0, seed=3)
    model.learn(200)
    # a learned stub policy nearly always stops; random action hypervectors make every decision count
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(0))
    env = StubLidarEnv()
    torch_actor, numpy_actor = StreamingActor(model.policy), NumpyStreamingActor.from_policy(model.policy)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    decisions = []
    for step in range(150):
        if step == 0 or step == 75:  # a new episode: the window restarts from a full stack
            obs, _ = env.reset(seed=step)
            pair = (torch_actor.reset(obs), numpy_actor.reset(obs))
        else:
            obs, _, terminated, _, _ = env.step(int(rng.integers(0, 9)))
            pair = (torch_actor.act(obs[0]), numpy_actor.act(obs[0]))
        predicted = int(model.predict(obs, deterministic=True)[0])
        expected_scores = (model.policy.q_values(model.policy.encode(th.as_tensor(obs)[None]))[0]).numpy()
        assert np.allclose(numpy_actor.scores(), expected_scores, atol=1e-4)
        decisions.append((*pair, predicted))
    assert all(a == b == c for a, b, c in decisions)
    assert len({d[0] for d in decisions}) > 1  # the test sees more than one action


def test_numpy_actor_refuses_bad_input():
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256))
    actor = NumpyStreamingActor.from_policy(model.policy)
    scan = np.ones(72, dtype=np.float32)
    with pytest.raises(RuntimeError, match="reset"):
        actor.act(scan)
    with pytest.raises(ValueError, match="stack"):
        actor.reset(scan)
    actor.reset(np.ones((3, 72), dtype=np.float32))
    with pytest.raises(ValueError, match="72 ranges"):
        actor.act(np.ones(71))
    with pytest.raises(ValueError, match="NaN or inf"):
        actor.act(np.full(72, np.nan))
    rff = HDCQ("HDCPolicy", "CartPole-v1", policy_kwargs=dict(dim=256))
    NumpyStreamingActor.from_policy(rff.policy)  # every registered kind has a twin, RFF included
    rff.policy.encoder.twin = None  # as a user's own encoder without a numpy twin
    with pytest.raises(ValueError, match="no registered numpy twin"):
        NumpyStreamingActor.from_policy(rff.policy)


def run_without_the_training_stack(module: Path, name: str, use: str) -> None:
    """Load one deploy module by its file in a fresh interpreter where torch, SB3, gymnasium, pymunk and
    sb3_hdc cannot be imported, then run ``use`` (Python code that uses the module as ``name``)."""
    blocked = ("torch", "stable_baselines3", "gymnasium", "pymunk", "sb3_hdc")
    code = (
        "import sys, importlib.util\n"
        f"for blocked_name in {blocked!r}: sys.modules[blocked_name] = None  # importing any of them now fails\n"
        f"spec = importlib.util.spec_from_file_location({name!r}, {str(module)!r})\n"
        f"{name} = importlib.util.module_from_spec(spec); spec.loader.exec_module({name})\n"
        "import numpy as np\n" + use
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


def test_the_lidar_adapters_need_numpy_only():
    run_without_the_training_stack(
        RUNTIME.parent / "lidar_adapters.py",
        "lidar",
        "print(lidar.from_rplidar([(15, 10.0, 1500.0), (15, 200.0, 900.0)]).shape)\n",
    )


def test_the_runtime_needs_numpy_only():
    """``sb3_hdc.deploy`` and every registered twin, in an interpreter where the training stack cannot be imported."""
    blocked = ("torch", "stable_baselines3", "gymnasium", "pymunk")
    code = (
        "import sys\n"
        f"for name in {blocked!r}: sys.modules[name] = None  # importing any of them now fails\n"
        "import numpy as np\n"
        "from sb3_hdc.deploy import NumpyCircularEncoder, NumpyStreamingActor\n"
        "from sb3_hdc.encoders.registry import REGISTRY\n"
        "enc = NumpyCircularEncoder(np.ones((8, 80), np.float32), np.zeros(80, np.float32), 72, 9, 1.0, 3.0)\n"
        "actor = NumpyStreamingActor(enc, np.eye(3, 80, dtype=np.float32), 2)\n"
        "print(actor.reset(np.ones((2, 72))), actor.act(np.ones(72)), sorted(REGISTRY))\n"
        f"assert not [name for name in {blocked!r} if sys.modules.get(name) is not None]\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "circular" in result.stdout and "corridors" in result.stdout


@pytest.mark.parametrize(
    ("structure", "dim", "kappa"),
    [("permuted", 1000, 8), ("dense", 1000, 8), ("dense", 1000, 7), ("permuted", 1000, 7), ("permuted", 4096, 10)],
)
def test_the_compiled_kernel_decides_as_the_numpy_path(structure, dim, kappa):
    pytest.importorskip("numba")
    policy_kwargs = dict(dim=dim, kappa=kappa, encoder_kwargs=dict(pivot_structure=structure))
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=policy_kwargs, seed=4)
    model.policy.action_hypervectors.normal_(generator=th.Generator().manual_seed(2))
    compiled = NumpyStreamingActor.from_policy(model.policy)
    numpy_path = NumpyStreamingActor(
        NumpyCircularEncoder.from_encoder(model.policy.encoder), model.policy.action_hypervectors.numpy(), 3, kernel="numpy"
    )
    assert compiled._compiled and not numpy_path._compiled
    env, rng = StubLidarEnv(), np.random.default_rng(1)
    obs, _ = env.reset(seed=5)
    assert compiled.reset(obs) == numpy_path.reset(obs)
    high = float(env.observation_space.high.max())
    scan = obs[0]
    for step in range(120):
        # a drifting scan with ranges of every size, some beyond max_range (clipped alike)
        scan = np.clip(scan + rng.normal(0, 0.3, scan.shape), 0, 1.3 * high).astype(np.float32)
        assert compiled.act(scan) == numpy_path.act(scan), step
        assert np.allclose(compiled.scores(), numpy_path.scores(), rtol=1e-4, atol=1e-4)
        assert np.array_equal(compiled.encoding(), numpy_path.encoding())  # the same window, bit for bit
    for bad, message in [(np.full(72, np.nan), "NaN or inf"), (-np.ones(72), "negative"), (np.ones(71), "72 ranges")]:
        with pytest.raises(ValueError, match=message):
            compiled.act(bad.astype(np.float32))
    assert np.array_equal(compiled.encoding(), numpy_path.encoding())  # a refused scan changes nothing


def test_the_kernel_argument_is_checked_and_numpy_can_be_asked_for():
    model = HDCQ("HDCPolicy", StubLidarEnv(), policy_kwargs=dict(dim=256))
    twin = NumpyCircularEncoder.from_encoder(model.policy.encoder)
    assert not NumpyStreamingActor(twin, model.policy.action_hypervectors.numpy(), 3, kernel="numpy")._compiled
    with pytest.raises(ValueError, match="kernel must be one of 'auto', 'numpy'"):
        NumpyStreamingActor(twin, model.policy.action_hypervectors.numpy(), 3, kernel="cuda")
