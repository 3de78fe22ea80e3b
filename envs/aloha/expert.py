"""Scripted experts for the ALOHA tasks: per-arm end-effector waypoints, IK to joint targets.

Each arm has a commanded TCP position that moves toward its current waypoint at a bounded speed;
IK turns it (with the waypoint's orientation) into the six joint targets of that arm's half of
the 14-D action, as ACT's scripted policies do. ``noise`` adds Gaussian noise proportional to
each motion.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.aloha.bimanual import HOME_Q, SIDES, TOP_DOWN
from crossformer_bench.envs.expert import PhaseExpert

SPEED = 0.01  # m per control step (0.2 m/s at 20 Hz)
SLOW = 0.004
UP = np.array([0.0, 0.0, 1.0])
# Top-down with the fingers across the world x axis, for each arm (the right arm faces -x).
GRASP_ROT = {"left": TOP_DOWN, "right": Rotation.from_euler("z", np.pi) * TOP_DOWN}


def grasp_rot(side: str, yaw: float) -> Rotation:
    return Rotation.from_euler("z", yaw) * GRASP_ROT[side]


class BimanualExpert(PhaseExpert):
    """Shared mechanics: commanded TCPs per arm, bounded-speed moves, IK to the joint action."""

    CLOSE_STEPS = 8  # control steps the grippers get to close

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.cmd: dict[str, np.ndarray] = {}  # read from the arms at the first act
        self.q: dict[str, np.ndarray] = {}

    def move(self, targets: dict[str, np.ndarray], speed: float, noisy: bool = True) -> bool:
        """Step each arm's commanded TCP toward its target; whether all arms are there."""
        env = self.env
        if not self.cmd:
            for s in SIDES:
                self.cmd[s] = env.data.site_xpos[env.arms[s].tcp].copy()
                self.q[s] = env.data.qpos[env.arms[s].arm_qpos].copy()
        reached = True
        for s, target in targets.items():
            step = np.clip(target - self.cmd[s], -speed, speed)
            if self.noise > 0 and noisy:
                step = step + self.rng.normal(0.0, self.noise * np.linalg.norm(step), 3)
            self.cmd[s] = self.cmd[s] + step
            tcp = env.data.site_xpos[env.arms[s].tcp]
            reached &= bool(
                np.linalg.norm(target - self.cmd[s]) < 1e-3 and np.linalg.norm(target - tcp) < 0.006
            )
        return reached

    def joint_action(self, rots: dict[str, Rotation], grippers: dict[str, float]) -> np.ndarray:
        env = self.env
        action = []
        for s in SIDES:
            if s in rots:
                self.q[s] = env.arms[s].ik(self.q[s], self.cmd[s], rots[s])
            action += [*self.q[s], grippers.get(s, 1.0)]
        return np.clip(action, env.action_space.low, env.action_space.high).astype(np.float32)

    def advance(self, reached: bool, order: dict[str, str]) -> None:
        """Go to the next phase of ``order`` once there; the "close" phase lasts CLOSE_STEPS."""
        if self.phase == "close":
            self.counter += 1
            reached = self.counter >= self.CLOSE_STEPS
        if reached and self.phase in order:
            self.phase, self.counter = order[self.phase], 0


class UncapExpert(BimanualExpert):
    """Left arm grasps the barrel, right arm the cap; both lift, then the right arm pulls the cap
    off along the pen's axis while the left holds still."""

    PHASES = ("above", "descend", "close", "lift", "pull", "hold")
    PEN_GRASP = -0.02  # along the pen from its origin
    CAP_GRASP = 0.005  # along the pen from the cap's origin
    GRASP_DZ = 0.004  # TCP above the object's axis
    LIFT = 0.06
    PULL = 0.06

    def act(self, observation=None) -> np.ndarray:
        env = self.env
        if self.phase in ("above", "descend", "close"):
            self.yaw = env.body_yaw("pen")
            self.axis = np.array([np.cos(self.yaw), np.sin(self.yaw), 0.0])
            pen = env.body_pos("pen") + self.PEN_GRASP * self.axis + self.GRASP_DZ * UP
            cap = env.body_pos("cap") + self.CAP_GRASP * self.axis + self.GRASP_DZ * UP
            self.grasp = {"left": pen, "right": cap}
        if self.phase == "above":
            targets = {s: p + 0.056 * UP for s, p in self.grasp.items()}
        elif self.phase in ("descend", "close"):
            targets = self.grasp
        elif self.phase == "lift":
            targets = {s: p + self.LIFT * UP for s, p in self.grasp.items()}
        else:
            targets = {s: p + self.LIFT * UP for s, p in self.grasp.items()}
            targets["right"] = targets["right"] + self.PULL * self.axis
        slow = self.phase in ("descend", "pull")
        reached = self.move(targets, SLOW if slow else SPEED, noisy=self.phase != "close")
        self.advance(
            reached,
            {
                "above": "descend",
                "descend": "close",
                "close": "lift",
                "lift": "pull",
                "pull": "hold",
            },
        )
        closed = 0.0 if self.phase in ("close", "lift", "pull", "hold") else 1.0
        rots = {s: grasp_rot(s, self.yaw) for s in SIDES}
        return self.joint_action(rots, {s: closed for s in SIDES})


class CutSushiExpert(BimanualExpert):
    """Right arm: grasp the knife's handle from above, draw it straight up out of the block, turn
    the blade across the roll just above its middle (low, so the arm reaches the far side of
    the table), and bring it down to the board. The left arm stays at home."""

    PHASES = ("above", "descend", "close", "draw", "over", "cut", "hold")
    HANDLE_GRASP = 0.065  # TCP above the knife's origin
    DRAW = 0.16
    BLADE_TO_TCP = 0.12  # the blade's edge below the TCP when held
    OVER = 0.06  # the blade's edge this far above the board when it turns over the roll

    def act(self, observation=None) -> np.ndarray:
        from crossformer_bench.envs.aloha.cut_sushi import BOARD_TOP

        env = self.env
        if self.phase in ("above", "descend", "close"):
            self.grasp = env.body_pos("knife") + self.HANDLE_GRASP * UP
            self.knife_yaw = env.body_yaw("knife")
        a, b = env.body_pos("sushi_a"), env.body_pos("sushi_b")
        middle, along = (a + b) / 2, b - a
        cut_yaw = float(np.arctan2(along[1], along[0]))
        knife_yaw = self.knife_yaw
        if self.phase == "above":
            target, yaw = self.grasp + 0.08 * UP, knife_yaw
        elif self.phase in ("descend", "close"):
            target, yaw = self.grasp, knife_yaw
        elif self.phase == "draw":
            target, yaw = self.grasp + self.DRAW * UP, knife_yaw
        elif self.phase == "over":
            target = np.r_[middle[:2], BOARD_TOP + self.BLADE_TO_TCP + self.OVER]
            yaw = cut_yaw + np.pi / 2
        else:
            target = np.r_[middle[:2], BOARD_TOP + self.BLADE_TO_TCP - 0.002]
            yaw = cut_yaw + np.pi / 2
        slow = self.phase in ("descend", "cut")
        reached = self.move({"right": target}, SLOW if slow else SPEED, noisy=self.phase != "close")
        self.advance(
            reached,
            {
                "above": "descend",
                "descend": "close",
                "close": "draw",
                "draw": "over",
                "over": "cut",
                "cut": "hold",
            },
        )
        closed = 0.0 if self.phase not in ("above", "descend") else 1.0
        self.q.setdefault("left", HOME_Q.copy())
        return self.joint_action({"right": grasp_rot("right", yaw)}, {"right": closed, "left": 1.0})
