"""The ``random`` reference policy: uniform samples from the env's action space."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from crossformer_bench.policies.base import Policy


class RandomPolicy(Policy):
    """Samples each action uniformly within the action space's bounds, one chunk per call.

    Seeded from the episode seed at ``reset`` so a rerun draws the same actions. The benchmark
    requires every task to score near 0 with this policy.
    """

    name = "random"

    def __init__(self, env: gym.Env, chunk: int = 1):
        super().__init__(env)
        self.chunk = chunk
        self._rng = np.random.default_rng(0)

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        space = self.action_space
        low = np.broadcast_to(space.low, space.shape).ravel()
        high = np.broadcast_to(space.high, space.shape).ravel()
        return self._rng.uniform(low, high, size=(self.chunk, low.size))
