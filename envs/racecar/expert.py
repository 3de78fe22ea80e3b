"""The racecar's expert: pure pursuit along the map on arcs the car can drive.

The shared ``PathFollowingExpert`` slows down as the target swings sideways, which suits robots
that turn on the spot; a car turning at its minimum radius then crawls, and noise turns the crawl
into back-and-forth shunting. This one keeps rolling: the pure-pursuit curvature toward the
look-ahead point is clipped to the car's minimum turning radius, and the waypoint is the end of
that arc after one step at the expert speed (less in the tightest turns). Noise perturbs the
arc's curvature and length (perturbing the waypoint itself would swing the steering from lock to
lock). A car that ends up facing away from the path (more than about 70 degrees off) backs up
on the opposite lock for a few steps, a three-point turn, instead of pushing into a wall.
"""

from __future__ import annotations

import math

import numpy as np

from crossformer_bench.envs.nav.expert import PathFollowingExpert
from crossformer_bench.envs.racecar.navigation import MIN_TURN_RADIUS

TIGHT_TURN_SPEED = 0.7  # share of the expert speed while the steering is at its limit
REVERSE_ANGLE = 1.2  # rad: a look-ahead point this far off the heading starts a reversal
REVERSE_STEPS = 4


class CarPathFollowingExpert(PathFollowingExpert):
    """Pure pursuit with a curvature limit (see the module docstring)."""

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.reversing = 0
        self.reverse_kappa = 0.0

    def act(self, observation) -> np.ndarray:
        env = self.env
        local, dist = self.lookahead()
        step = env.expert_speed / env.task_spec.control_hz
        kappa_max = 1.0 / MIN_TURN_RADIUS
        alpha = math.atan2(local[1], local[0])
        if self.reversing == 0 and abs(alpha) > REVERSE_ANGLE and dist > 0.3:
            self.reversing, self.reverse_kappa = REVERSE_STEPS, -math.copysign(kappa_max, alpha)
        if self.reversing > 0:
            self.reversing -= 1
            kappa, length = self.reverse_kappa, -0.6 * step
        else:
            kappa = 2.0 * local[1] / max(dist * dist, 1e-6)  # the arc through the target
            tight = abs(kappa) >= kappa_max
            length = min(step * (TIGHT_TURN_SPEED if tight else 1.0), max(dist, 1e-3))
            if self.noise:
                kappa += self.rng.normal(0.0, self.noise * kappa_max)
                length *= float(np.clip(1.0 + self.rng.normal(0.0, self.noise), 0.5, 1.2))
        kappa = float(np.clip(kappa, -kappa_max, kappa_max))
        if abs(kappa) < 1e-6:
            waypoint = np.array([length, 0.0])
        else:
            waypoint = np.array(
                [math.sin(kappa * length) / kappa, (1.0 - math.cos(kappa * length)) / kappa]
            )
        bound = env.step_length
        return np.clip(waypoint, -bound, bound).astype(np.float32)
