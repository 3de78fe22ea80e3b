"""A tiny test-only env with the benchmark's env contract, and its spec row.

A 2-D point must reach a target: dict observation, bounded Box action, the task in the reset
info, ``is_success`` and ``score`` in the step info, and ``make_expert(noise)`` for the
``scripted`` policy. Its id is not in ``spec.ENVS``; the runner registers it in each worker from
``TOY_SPEC.entry_point`` (this module is importable there because workers inherit ``sys.path``).
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crossformer_bench.spec import LANGUAGE, SUCCESS, EnvSpec

TOY_ID = "Test/ToyReach-v0"
TOY_SPEC = EnvSpec(
    id=TOY_ID,
    embodiment="WidowX",
    task="reach the target",
    modality=LANGUAGE,
    paper_trials=4,
    metric=SUCCESS,
    max_episode_steps=20,
    entry_point="toy_env:ToyReachEnv",
)
STEP = 0.2
# The slow variant's reset takes this long: an episode that is still running when a test stops
# the run (Ctrl-C), long enough that waiting for it would show.
SLOW_RESET_S = 6.0
SLOW_SPEC = replace(TOY_SPEC, id="Test/ToyReachSlow-v0", entry_point="toy_env:SlowToyReachEnv")


class ToyReachEnv(gym.Env):
    """Move a point in [-1, 1]^2 by at most ``STEP`` per axis a step until it is within 0.05 of
    the target; the episode terminates on success."""

    metadata = {"render_modes": []}
    # A control step of 0.1 s in ten substeps, so latency runs can land a command mid-step.
    dt, n_substeps = 0.1, 10

    def __init__(self, image_size: int = 8):
        self.observation_space = spaces.Dict(
            {
                "image_primary": spaces.Box(0, 255, (image_size, image_size, 3), np.uint8),
                "state": spaces.Box(-1.0, 1.0, (4,), np.float32),
            }
        )
        self.action_space = spaces.Box(-STEP, STEP, (2,), np.float32)
        self._image = np.zeros((image_size, image_size, 3), np.uint8)

    def _obs(self):
        return {
            "image_primary": self._image.copy(),
            "state": np.concatenate([self._pos, self._target]),
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._pos = self.np_random.uniform(-1, 1, 2).astype(np.float32)
        self._target = self.np_random.uniform(-1, 1, 2).astype(np.float32)
        return self._obs(), {"task": {"language_instruction": TOY_SPEC.task}}

    def hold_action(self, action, substeps: int) -> None:
        self._held = (np.asarray(action, np.float32), substeps)

    def step(self, action):
        held, self._held = getattr(self, "_held", None), None
        if held is not None:  # the held action for its share of the step, then the new one
            share = held[1] / self.n_substeps
            action = share * held[0] + (1 - share) * np.asarray(action, np.float32)
        self._pos = np.clip(self._pos + action, -1, 1).astype(np.float32)
        success = bool(np.linalg.norm(self._pos - self._target) < 0.05)
        info = {"is_success": success, "score": float(success)}
        return self._obs(), float(success), success, False, info

    def make_expert(self, noise: float = 0.0):
        return ToyExpert(noise)


class SlowToyReachEnv(ToyReachEnv):
    """The toy task with a reset that takes ``SLOW_RESET_S`` seconds (``$TOY_SLOW_RESET_S`` if
    set) on every seed but 0, so one episode ends at once while the others are still running."""

    def reset(self, *, seed=None, options=None):
        if seed != 0:
            time.sleep(float(os.environ.get("TOY_SLOW_RESET_S", SLOW_RESET_S)))
        return super().reset(seed=seed, options=options)


class ToyExpert:
    """Steps straight at the target (reads it from the state), plus optional action noise."""

    def __init__(self, noise: float):
        self.noise = noise
        self._rng = np.random.default_rng(0)

    def reset(self, seed=None):
        self._rng = np.random.default_rng(seed)

    def act(self, obs):
        pos, target = obs["state"][:2], obs["state"][2:]
        action = target - pos + self.noise * self._rng.standard_normal(2)
        return np.clip(action, -STEP, STEP)
