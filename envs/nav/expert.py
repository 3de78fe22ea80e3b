"""The navigation expert: pure pursuit along the known map (or, recording a map, the route)."""

from __future__ import annotations

import math

import numpy as np

from crossformer_bench.envs.expert import PhaseExpert

DENSITY = 0.05  # m between the points the path is resampled to
LOOKAHEAD = 0.6  # m


def resample(path: np.ndarray, step: float = DENSITY) -> np.ndarray:
    """Points every ``step`` metres along the polyline ``path``."""
    seg = np.diff(path, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    s = np.r_[0.0, np.cumsum(lengths)]
    t = np.arange(0.0, s[-1], step)
    return np.c_[np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])]


class PathFollowingExpert(PhaseExpert):
    """Steers toward the point ``LOOKAHEAD`` ahead of its progress along the path, at the env's
    ``expert_speed``, slowing while it turns; progress only moves forward (a search window), so a
    path that doubles back past a wall is followed in order.

    Progress starts at the path's point nearest the robot (starts lie along the route's first
    part), and a look-ahead point behind the robot (a start facing away from the route) is turned
    toward on the spot. ``path`` defaults to the positions of the current topological map's nodes
    (the known map). ``noise`` adds Gaussian noise of ``noise`` times the step length to each
    waypoint.
    """

    PHASES = ("follow",)

    def __init__(self, env, noise: float = 0.0, path: np.ndarray | None = None):
        self.fixed_path = path
        super().__init__(env, noise)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.points: np.ndarray | None = None
        self.index = 0

    def _path(self) -> np.ndarray:
        env = self.env
        if self.fixed_path is not None:
            return resample(np.asarray(self.fixed_path, dtype=float))
        return resample(env.topomap().poses[:, :2])

    def lookahead(self) -> tuple[np.ndarray, float]:
        """Advance the progress along the path and return the look-ahead point in the robot's
        frame (x ahead, y left) and its distance."""
        x, y, yaw = self.env.robot_pose()
        if self.points is None:
            self.points = self._path()
            self.index = int(np.argmin(np.linalg.norm(self.points - [x, y], axis=1)))
        hi = min(len(self.points), self.index + int(2.0 / DENSITY))
        window = self.points[self.index : hi]
        self.index += int(np.argmin(np.linalg.norm(window - [x, y], axis=1)))
        target = self.points[min(len(self.points) - 1, self.index + int(LOOKAHEAD / DENSITY))]
        d = target - [x, y]
        c, s = math.cos(yaw), math.sin(yaw)
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        return local, float(np.linalg.norm(local))

    def act(self, observation) -> np.ndarray:
        env = self.env
        local, dist = self.lookahead()
        step = env.expert_speed / env.task_spec.control_hz
        alpha = math.atan2(local[1], local[0])
        reach = min(dist, step) * max(math.cos(alpha), 0.15)
        # A look-ahead point behind the robot: turn toward it on the spot (a waypoint to the side).
        turn = float(np.clip(alpha, -math.pi / 2, math.pi / 2))
        waypoint = reach * np.array([math.cos(turn), math.sin(turn)]) if dist > 1e-6 else local
        if self.noise:
            waypoint = waypoint + self.rng.normal(0.0, self.noise * env.step_length, 2)
        bound = env.step_length
        return np.clip(waypoint, -bound, bound).astype(np.float32)
