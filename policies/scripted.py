"""The ``scripted`` reference policy: each env's own expert, which reads privileged sim state."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from crossformer_bench.policies.base import Policy


class ScriptedPolicy(Policy):
    """Each env's reference expert (scripted, or RL for Go1), via ``env.unwrapped.make_expert``.

    ``noise`` is the expert's action-noise scale, used by data generators for diversity; 0 is the
    reference expert that the benchmark requires to solve >= 95% of the protocol seeds.
    """

    name = "scripted"
    reads_env_state = True

    def __init__(self, env: gym.Env, noise: float = 0.0):
        super().__init__(env)
        make_expert = getattr(env.unwrapped, "make_expert", None)
        if make_expert is None:
            raise ValueError(
                f"env {env.unwrapped.spec.id if env.unwrapped.spec else env} has no expert"
            )
        self.expert = make_expert(noise=noise)

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self.expert.reset(seed=seed)

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        return np.atleast_2d(self.expert.act(observation))
