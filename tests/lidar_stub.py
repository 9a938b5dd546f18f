"""
A small LiDAR-shaped environment for fast algorithm tests and benchmarks (the real robot world is
``envs``; this one has no physics, so tests of HDCQ's machinery stay quick and exact).

A point robot in the square room [-1, 1]^2 reads the distance to the walls along ``n_beams``
beams (beam 0 along +x, counter-clockwise), stacked over the last ``history`` steps, newest first
(the first scan of an episode is repeated to fill the stack). 9 actions: stop and 8 directions.
Reward +1 per step; -10 and termination closer than 0.1 to a wall.
"""

import gymnasium as gym
import numpy as np
from gymnasium import spaces

DIRECTIONS = np.array([[0.0, 0.0]] + [[np.cos(a), np.sin(a)] for a in np.arange(8) * np.pi / 4], dtype=np.float64)


class StubLidarEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(self, n_beams: int = 72, history: int = 3, max_range: float = 3.0, render_mode: str | None = None):
        self.n_beams, self.history, self.max_range = n_beams, history, max_range
        self.render_mode = render_mode
        self.observation_space = spaces.Box(0.0, max_range, (history, n_beams), np.float32)
        self.action_space = spaces.Discrete(9)
        angles = np.arange(n_beams) * 2 * np.pi / n_beams
        self._cos, self._sin = np.cos(angles), np.sin(angles)

    def _scan(self) -> np.ndarray:
        x, y = self.pos
        with np.errstate(divide="ignore"):
            tx = np.where(self._cos > 0, (1 - x) / self._cos, np.where(self._cos < 0, (-1 - x) / self._cos, np.inf))
            ty = np.where(self._sin > 0, (1 - y) / self._sin, np.where(self._sin < 0, (-1 - y) / self._sin, np.inf))
        return np.minimum(np.minimum(tx, ty), self.max_range).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-0.5, 0.5, size=2)
        self.stack = np.repeat(self._scan()[None], self.history, axis=0)
        return self.stack.copy(), {}

    def step(self, action):
        self.pos = self.pos + 0.1 * DIRECTIONS[int(action)]
        self.stack = np.concatenate([self._scan()[None], self.stack[:-1]], axis=0)
        crashed = bool(np.abs(self.pos).max() > 0.9)
        return self.stack.copy(), -10.0 if crashed else 1.0, crashed, False, {"pose": self.pos.copy()}

    def render(self):
        return np.zeros((8, 8, 3), dtype=np.uint8)


def assert_stub_rollout_decides_alike(model, numpy_actor, controller, steps: int = 120) -> None:
    """
    Drive a ``StubLidarEnv`` by random actions for ``steps`` steps and hold a torch model (``predict``), its numpy
    streaming actor and a loaded controller file to the same decision on every observation, and the controller's
    scores to the model's Q-values; the decisions must not all be one action (a weak check otherwise).
    """
    import torch as th

    env, rng = StubLidarEnv(), np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    decisions = [(numpy_actor.reset(obs), controller.act(obs[0]), int(model.predict(obs)[0]))]
    for _ in range(steps):
        obs, _, terminated, _, _ = env.step(int(rng.integers(0, 9)))
        if terminated:
            obs, _ = env.reset()
            controller.reset()
            decisions.append((numpy_actor.reset(obs), controller.act(obs[0]), int(model.predict(obs)[0])))
            continue
        decisions.append((numpy_actor.act(obs[0]), controller.act(obs[0]), int(model.predict(obs)[0])))
        scores = model.policy.q_values(model.policy.encode(th.as_tensor(obs)[None]))[0].numpy()
        assert np.allclose(controller.scores(), scores, atol=1e-4)
    assert all(a == b == c for a, b, c in decisions)
    assert len({d[0] for d in decisions}) > 1
