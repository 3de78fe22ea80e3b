"""Scripted pick-and-place expert for the WidowX tasks: IK waypoints from privileged state.

It reads the task's ``PickPlacePlan`` (grasp and release poses from the true object poses) and
the controller's commanded TCP pose, and emits Bridge delta actions toward the next waypoint:
above the grasp, down, close, lift, carry above the release point, down, open, retreat.
``noise`` adds Gaussian noise to each motion, its scale ``noise`` times the size of that motion,
for data diversity: trajectories wander on the way and the noise fades as the TCP converges on a
waypoint, so the closed-loop tracking still gets there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.base import angle_wrap
from crossformer_bench.envs.expert import PhaseExpert

if TYPE_CHECKING:
    from crossformer_bench.envs.widowx.tabletop import WidowXTabletopEnv

APPROACH_HEIGHT = 0.07  # above the grasp point
POS_TOL = 0.006
DESCEND_TOL = 0.004
DESCEND_SPEED = 0.025  # m per step for the last part of the way down, so the TCP tracks closely
YAW_TOL = 0.05
CLOSE_STEPS = 3
OPEN_STEPS = 2


class PickPlaceExpert(PhaseExpert):
    """Phase machine: approach, descend, close, lift, carry, lower, open, retreat, hold."""

    PHASES = ("approach", "descend", "close", "lift", "carry", "lower", "open", "retreat", "hold")

    def __init__(self, env: WidowXTabletopEnv, noise: float = 0.0):
        self.limits = env.robot.spec
        super().__init__(env, noise)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.plan = None
        self.yaw = None

    def _grip_yaw(self, yaw: float) -> float:
        """The grasp yaw equivalent to ``yaw`` (the gripper is symmetric under a half turn) that
        is closest to the current gripper yaw, so the wrist never turns more than 90 degrees."""
        current = self._current_yaw()
        candidates = [yaw, yaw + np.pi]
        return min(candidates, key=lambda y: abs(angle_wrap(y - current)))

    def _current_yaw(self) -> float:
        r = self.env.controller.rot * self.env.top_down.inv()
        return float(r.as_euler("xyz")[2])

    def _toward(
        self, target: np.ndarray, yaw: float, gripper: float, speed: float | None = None
    ) -> np.ndarray:
        ctrl = self.env.controller
        max_pos, max_rot = self.limits.max_delta_pos, self.limits.max_delta_rot
        dpos = np.clip(target - ctrl.pos, -(speed or max_pos), speed or max_pos)
        desired = Rotation.from_euler("z", yaw) * self.env.top_down
        drot = (desired * ctrl.rot.inv()).as_euler("xyz")
        drot = np.clip(drot, -max_rot, max_rot)
        if self.noise > 0 and self.phase not in ("close", "open"):
            dpos = dpos + self.rng.normal(0.0, self.noise * np.linalg.norm(dpos), 3)
            drot = drot + self.rng.normal(0.0, self.noise * np.linalg.norm(drot), 3)
        dpos = np.clip(dpos, -max_pos, max_pos)
        drot = np.clip(drot, -max_rot, max_rot)
        return np.concatenate([dpos, drot, [gripper]]).astype(np.float32)

    def _reached(self, target: np.ndarray, tol: float) -> bool:
        ctrl = self.env.controller
        tcp, _ = self.env.robot.tcp_pose(self.env.data)
        yaw_ok = self.yaw is None or abs(angle_wrap(self._current_yaw() - self.yaw)) < YAW_TOL
        return (
            bool(np.linalg.norm(target - ctrl.pos) < tol and np.linalg.norm(target - tcp) < tol)
            and yaw_ok
        )

    def act(self, observation=None) -> np.ndarray:
        env = self.env
        if self.phase in ("approach", "descend"):
            self.plan = env.plan()
            if self.phase == "approach" or self.yaw is None:
                wanted = self.plan.grasp_yaw
                self.yaw = self._grip_yaw(self._current_yaw() if wanted is None else wanted)
        plan, yaw = self.plan, self.yaw
        above = plan.grasp_pos + np.array([0.0, 0.0, APPROACH_HEIGHT])
        carry = np.r_[plan.place_pos[:2], plan.carry_height]
        lifted = np.r_[plan.grasp_pos[:2], plan.carry_height]
        phase = self.phase
        if phase == "approach":
            if self._reached(above, POS_TOL):
                self.phase = "descend"
            return self._toward(above, yaw, 1.0)
        if phase == "descend":
            if self._reached(plan.grasp_pos, DESCEND_TOL):
                self.phase, self.counter = "close", 0
            return self._toward(plan.grasp_pos, yaw, 1.0, DESCEND_SPEED)
        if phase == "close":
            self.counter += 1
            if self.counter >= CLOSE_STEPS:
                self.phase = "lift"
            return self._toward(plan.grasp_pos, yaw, 0.0)
        if phase == "lift":
            if self._reached(lifted, 2 * POS_TOL):
                self.phase = "carry"
            return self._toward(lifted, yaw, 0.0)
        if phase == "carry":
            if self._reached(carry, 2 * POS_TOL):
                self.phase = "lower"
            return self._toward(carry, yaw, 0.0)
        if phase == "lower":
            if self._reached(plan.place_pos, POS_TOL):
                self.phase, self.counter = "open", 0
            return self._toward(plan.place_pos, yaw, 0.0, DESCEND_SPEED)
        if phase == "open":
            self.counter += 1
            if self.counter >= OPEN_STEPS:
                self.phase = "retreat"
            return self._toward(plan.place_pos, yaw, 1.0)
        retreat = np.r_[plan.place_pos[:2], plan.carry_height]
        if phase == "retreat" and self._reached(retreat, 2 * POS_TOL):
            self.phase = "hold"
        return self._toward(retreat, yaw, 1.0)
