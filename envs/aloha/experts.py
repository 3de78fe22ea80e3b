"""Scripted experts for the ALOHA tasks: per-arm end-effector waypoints, IK to joint targets.

Each arm has a commanded TCP position that moves toward its current waypoint at a bounded speed;
IK turns it into the six joint targets of that arm's half of the 14-D action (ACT's scripted
policies work the same way). ``noise`` adds Gaussian noise proportional to each motion.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.aloha.bimanual import SIDES, TOP_DOWN

if TYPE_CHECKING:
    from crossformer_bench.envs.aloha.uncap import AlohaUncapEnv

SPEED = 0.01  # m per control step (0.2 m/s at 20 Hz)
SLOW = 0.004
# Top-down with the fingers across the pen, for each arm (the right arm faces the other way).
GRASP_ROT = {"left": TOP_DOWN, "right": Rotation.from_euler("z", np.pi) * TOP_DOWN}


class UncapExpert:
    """Left arm grasps the barrel, right arm the cap; both lift, then the right arm pulls the cap
    off along the pen's axis while the left holds still."""

    PHASES = ("above", "descend", "close", "lift", "pull", "hold")
    PEN_GRASP = -0.02  # along the pen from its origin
    CAP_GRASP = 0.005  # along the pen from the cap's origin
    GRASP_DZ = 0.004  # TCP above the object's axis
    LIFT = 0.06
    PULL = 0.06

    def __init__(self, env: AlohaUncapEnv, noise: float = 0.0):
        if noise < 0:
            raise ValueError(f"noise must be >= 0, got {noise}")
        self.env = env
        self.noise = float(noise)
        self.reset(seed=None)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.phase = "above"
        self.counter = 0
        self.cmd: dict[str, np.ndarray] = {}  # read from the arms at the first act
        self.q: dict[str, np.ndarray] = {}

    def _targets(self) -> dict[str, np.ndarray]:
        env = self.env
        yaw = env.body_yaw("pen")
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        pen = env.body_pos("pen") + self.PEN_GRASP * axis
        cap = env.body_pos("cap") + self.CAP_GRASP * axis
        up = np.array([0.0, 0.0, 1.0])
        if self.phase == "above":
            return {"left": pen + 0.06 * up, "right": cap + 0.06 * up}, yaw
        if self.phase in ("descend", "close"):
            return {"left": pen + self.GRASP_DZ * up, "right": cap + self.GRASP_DZ * up}, yaw
        lifted = self.lift_from
        if self.phase == "lift":
            return {s: lifted[s] + self.LIFT * up for s in SIDES}, yaw
        return {
            "left": lifted["left"] + self.LIFT * up,
            "right": lifted["right"] + self.LIFT * up + self.PULL * self.pull_axis,
        }, yaw

    def act(self, observation=None) -> np.ndarray:
        env = self.env
        if not self.cmd:
            for s in SIDES:
                self.cmd[s] = env.data.site_xpos[env.arms[s].tcp].copy()
                self.q[s] = env.data.qpos[env.arms[s].arm_qpos].copy()
        targets, yaw = self._targets()
        speed = SLOW if self.phase in ("descend", "pull") else SPEED
        reached = True
        for s in SIDES:
            step = np.clip(targets[s] - self.cmd[s], -speed, speed)
            if self.noise > 0 and self.phase not in ("close",):
                step = step + self.rng.normal(0.0, self.noise * np.linalg.norm(step), 3)
            self.cmd[s] = self.cmd[s] + step
            tcp = env.arms[s].tcp_pose(env.data)[0]
            reached &= bool(
                np.linalg.norm(targets[s] - self.cmd[s]) < 1e-3
                and np.linalg.norm(targets[s] - tcp) < 0.006
            )
        gripper = 1.0 if self.phase in ("above", "descend") else 0.0
        if self.phase == "close":
            self.counter += 1
            if self.counter >= 8:
                self.phase = "lift"
                self.lift_from = dict(self.cmd)
                self.pull_axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        elif reached and self.phase != "hold":
            nxt = {"above": "descend", "descend": "close", "lift": "pull", "pull": "hold"}
            self.phase = nxt[self.phase]
        action = []
        for s in SIDES:
            rot = Rotation.from_euler("z", yaw) * GRASP_ROT[s]
            self.q[s] = env.arms[s].ik(self.q[s], self.cmd[s], rot)
            action += [*self.q[s], gripper]
        return np.clip(action, env.action_space.low, env.action_space.high).astype(np.float32)
