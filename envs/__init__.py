"""
Gymnasium environments of sb3-hdc, registered on ``import envs`` (and on ``import sb3_hdc``).

:func:`register_envs` is the registration hook: it registers every id in :data:`ENV_SPECS`
once (gymnasium 1.x has no plugin entry points, so registration happens on import).
The LiDAR robot tasks of the paper are added to :data:`ENV_SPECS` as they are built.
"""

from typing import Any

import gymnasium as gym

# id -> keyword arguments of gymnasium.register (entry_point, max_episode_steps, kwargs)
ENV_SPECS: dict[str, dict[str, Any]] = {}


def register_envs() -> list[str]:
    """Register the package's environments with gymnasium (idempotent); return their ids."""
    for env_id, spec in ENV_SPECS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, **spec)
    return list(ENV_SPECS)


register_envs()
