"""The blind reference policies: honest floors that never look at the observation.

``replay`` plays back, open loop, the reference expert's actions on the same env and variant from
another seed; ``mean-action`` repeats the expert's mean action (for navigation: driving straight
ahead at the expert's nominal speed). A row where either scores well does not measure perception.
Both record their demonstrations on the fly in a private copy of the env, from a seed block of
their own (far from every protocol and from the data), so they need no data and repeat exactly.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from crossformer_bench.data.datasets import EPISODE_STEPS
from crossformer_bench.policies.base import ChunkExecutor, Policy
from crossformer_bench.policies.scripted import ScriptedPolicy

BLIND_SEED_BASE = 20_000_000  # replayed demos: episode seed s replays the demo of seed base + s
MEAN_SEED_BASE = 21_000_000  # the demos the mean action is taken over
MEAN_EPISODES = 4
DEMO_IMAGE_SIZE = 16  # the private env's cameras: experts read sim state, not pixels

# Private env copies and mean actions, by env id and the arguments it was made with.
_PRIVATE: dict[tuple[str, str], gym.Env] = {}
_MEANS: dict[tuple[str, str], np.ndarray] = {}


def _env_args(env: gym.Env) -> dict[str, Any]:
    """What ``env`` was made with, less what only changes its pixels."""
    kwargs = dict(env.spec.kwargs) if env.spec is not None else {}
    for k in ("image_size", "render_mode", "render_size"):
        kwargs.pop(k, None)
    return kwargs


def _key(env: gym.Env) -> tuple[str, str]:
    return env.unwrapped.task_spec.id, repr(sorted(_env_args(env).items()))


def _private_env(env: gym.Env) -> gym.Env:
    key = _key(env)
    if key not in _PRIVATE:
        _PRIVATE[key] = gym.make(key[0], image_size=DEMO_IMAGE_SIZE, **_env_args(env))
    return _PRIVATE[key]


def expert_demo(env: gym.Env, seed: int, variant: str | None = None) -> np.ndarray:
    """The reference expert's actions ``(T, A)`` on a private copy of ``env`` from ``seed``
    (in ``variant``), at most the dataset's episode cap (Go1: 400 steps of its 25 minutes)."""
    demo_env = _private_env(env)
    u = demo_env.unwrapped
    cap = EPISODE_STEPS.get(u.task_spec.embodiment)
    expert = ChunkExecutor(ScriptedPolicy(demo_env))
    obs, info = demo_env.reset(seed=seed, options={"variant": variant} if variant else None)
    expert.reset(info["task"], seed=seed)
    actions, done = [], False
    while not done and (cap is None or len(actions) < cap):
        action = expert(obs)
        obs, _, terminated, truncated, _ = demo_env.step(action)
        actions.append(np.asarray(action, dtype=np.float32))
        done = terminated or truncated
    return np.asarray(actions)


class ReplayPolicy(Policy):
    """Open-loop replay of the expert's episode on the same env and variant from seed
    ``BLIND_SEED_BASE + s``, looped if the episode outlasts it; one action a call."""

    name = "replay"

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.env = env
        self._actions = np.zeros((1, *self.action_space.shape), np.float32)
        self._t = 0

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        base = BLIND_SEED_BASE + (0 if seed is None else seed)
        self._actions = expert_demo(self.env, base, self.env.unwrapped.variant)
        self._t = 0

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        action = self._actions[self._t % len(self._actions)]
        self._t += 1
        return action[None]


class MeanActionPolicy(Policy):
    """The expert's mean action over ``MEAN_EPISODES`` demonstrations, every step; for
    navigation, a waypoint straight ahead at the expert's nominal speed."""

    name = "mean-action"

    def __init__(self, env: gym.Env):
        super().__init__(env)
        u = env.unwrapped
        key = _key(env)
        if key not in _MEANS:
            if u.task_spec.head == "nav":
                ahead = u.expert_speed / u.task_spec.control_hz
                _MEANS[key] = np.array([ahead, 0.0], dtype=np.float32)
            else:
                demos = [expert_demo(env, MEAN_SEED_BASE + k) for k in range(MEAN_EPISODES)]
                _MEANS[key] = np.concatenate(demos).mean(axis=0).astype(np.float32)
        self.action = _MEANS[key]

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        """Nothing to reset: the action never changes."""

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        return self.action[None].copy()
