"""A policy written outside crossformer-bench: ``--policy hold_still:make`` scores it.

It ignores the cameras and returns the zero action every step (no motion for the delta-pose arms
and the navigation waypoint; the benchmark clips actions to each action space). Replace ``act``
with your model.
"""

import numpy as np

from crossformer_bench.policies import Policy


class HoldStill(Policy):
    """Holds still: the zero action, one step a chunk."""

    name = "hold_still"

    def reset(self, task, seed=None):
        self.instruction = task.get("language_instruction", "")

    def act(self, observation):
        return np.zeros((1, *self.action_space.shape), dtype=np.float32)


def make(env):
    """The factory ``--policy hold_still:make`` calls with each env."""
    return HoldStill(env)
