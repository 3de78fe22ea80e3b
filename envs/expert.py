"""What every scripted expert shares: the noise option, a seeded generator and a phase machine.

``make_expert(noise)`` of each env returns a subclass; ``reset(seed)`` restarts it for an episode
(the ``scripted`` policy calls it with the episode seed, so noisy experts repeat too).
"""

from __future__ import annotations

import numpy as np


class PhaseExpert:
    """A phase machine over ``PHASES`` (the first is the start) with ``noise`` >= 0."""

    PHASES: tuple[str, ...] = ()

    def __init__(self, env, noise: float = 0.0):
        if noise < 0:
            raise ValueError(f"noise must be >= 0, got {noise}")
        self.env = env
        self.noise = float(noise)
        self.reset(seed=None)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.phase = self.PHASES[0]
        self.counter = 0
