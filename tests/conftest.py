import os
import subprocess
import tempfile
from pathlib import Path

import gymnasium as gym
import pytest
from hypothesis import settings as hypothesis_settings
from hypothesis.configuration import set_hypothesis_home_dir

from tests.lidar_stub import StubLidarEnv

# hypothesis keeps no example database and its cache in a temporary folder, not .hypothesis/ in the checkout,
# and draws the same examples every run, so that CI is reproducible
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="hypothesis-"))
hypothesis_settings.register_profile("sb3-hdc", database=None, derandomize=True)
hypothesis_settings.load_profile("sb3-hdc")
# numba caches compiled loops beside a module's bytecode by default; a test run keeps them in a temporary folder
# (read when numba is imported, which sb3_hdc.compiled does only at the first compilation, after this)
os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="numba-cache-"))

CHECKOUT = Path(__file__).resolve().parent.parent
# what a test run may leave in the checkout: caches and the editable install's metadata
ALLOWED = ("__pycache__", ".pytest_cache", ".ruff_cache", ".egg-info")


def _checkout_files() -> set[str] | None:
    """Untracked and ignored paths of the checkout (None outside a git checkout)."""
    try:
        out = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=all", "--ignored"],
            cwd=CHECKOUT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    paths = {line[3:] for line in out.splitlines() if line[:2] in ("??", "!!")}
    return {path for path in paths if not any(part in path for part in ALLOWED)}


def pytest_sessionstart(session: pytest.Session) -> None:
    session.config._checkout_before = _checkout_files()  # type: ignore[attr-defined]


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Tests write only to temporary folders: fail the run if it left new files in the checkout."""
    before, after = session.config._checkout_before, _checkout_files()  # type: ignore[attr-defined]
    if before is None or after is None:
        return
    new = sorted(after - before)
    if new:
        print(f"\nThe tests wrote into the checkout {CHECKOUT}: {new[:10]}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture
def lidar_env() -> StubLidarEnv:
    """A small LiDAR-shaped env (3 scans of 72 beams) for fast algorithm tests."""
    return gym.wrappers.TimeLimit(StubLidarEnv(), max_episode_steps=50)  # type: ignore[return-value]
