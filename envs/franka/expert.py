"""Scripted experts for the Franka tasks: end-effector waypoints from privileged sim state."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.expert import PhaseExpert

HALF_TURN = Rotation.from_euler("z", np.pi)


class WaypointExpert(PhaseExpert):
    """Franka experts: phases move toward a pose, with optional noise proportional to each motion
    (it fades as the TCP converges)."""

    def move(self, pos, rot, gripper, speed=1.0, noisy=True) -> np.ndarray:
        a = self.env.pose_action(pos, rot, gripper, speed)
        if self.noise > 0 and noisy:
            for sl in (slice(0, 3), slice(3, 6)):
                a[sl] += self.rng.normal(0.0, self.noise * np.linalg.norm(a[sl]), 3)
        space = self.env.action_space
        return np.clip(a, space.low, space.high).astype(np.float32)


class FlipPotExpert(WaypointExpert):
    """Flip a lying pot: enter its opening horizontally, pinch the top wall near the rim, then
    swing the pot up about the bottom edge of its base, the gripper turning with it, and let go.

    The arc keeps the grasp point's distance to the pivot, so the pot rotates instead of sliding;
    at the end the gripper points straight down and lifts off the rim. Where the arc stalls (the
    pot slid or turned in the pinch, and the next arc pose is one the pot blocks), the expert
    lets go, backs off above the pot, waits for it to settle and starts again from the pose it
    has then: upright, it is done; lying, a new grasp.
    """

    PHASES = (
        "orient", "pregrasp", "enter", "close", "flip", "release", "settle", "clear", "open",
        "retreat", "hold",
    )  # fmt: skip
    RIM_GAP = 0.012  # grasp point this far inside the rim, along the pot's axis
    ARC_STEP = 0.07  # rad of pot rotation per control step
    STALL_STEPS = 15  # control steps without arc progress before the expert lets go
    SETTLE_STEPS = 15
    UPRIGHT_UP = 0.97  # the pot's axis this close to vertical: flipped (the env's test is 15 deg)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.theta = 0.0
        self.plan = None
        self.half_turn: bool | None = None
        self.stalled = 0

    def _plan(self):
        from crossformer_bench.envs.franka.flip_pot import LYING_Z, POT_APOTHEM, POT_HALF_HEIGHT

        env = self.env
        r = env.body_rot("pot").as_matrix()
        p0 = env.body_pos("pot")
        u, v = r[:, 2], r[:, 1]  # pot axis (toward the opening), horizontal side direction
        up = np.array([0.0, 0.0, 1.0])
        # Pinch the top wall near the rim: approach along -u (into the opening), fingers vertical,
        # one inside the pot under the wall and one above it.
        grasp = p0 + (2 * POT_HALF_HEIGHT - self.RIM_GAP) * u + POT_APOTHEM * up
        z_axis, y_axis = -u, up
        rot = Rotation.from_matrix(np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis]))
        plan = {"grasp": grasp, "pivot": p0 - LYING_Z * up, "v": v, "u": u}
        # The gripper is symmetric under a half turn about its approach axis; which of the two
        # grasps the Panda follows through without running a joint into its limit depends on the
        # layout, so rehearse both once and keep the better.
        if self.half_turn is None:
            errors = [self._rehearse({**plan, "rot": r}) for r in (rot * HALF_TURN, rot)]
            self.half_turn = bool(errors[0] < errors[1])
        plan["rot"] = rot * HALF_TURN if self.half_turn else rot
        return plan

    def _waypoints(self, plan):
        """The poses the TCP passes through, in order: above, before and in the opening, the arc
        and the lift off the rim."""
        lift, rise = plan["grasp"] + 0.08 * plan["u"], np.array([0.0, 0.0, 0.1])
        poses = [(lift + rise, plan["rot"]), (lift, plan["rot"]), (plan["grasp"], plan["rot"])]
        for theta in [*np.arange(self.ARC_STEP, np.pi / 2, self.ARC_STEP), np.pi / 2]:
            poses.append(self._arc_pose(theta, plan))
        end, end_rot = poses[-1]
        return [*poses, (end + np.array([0.0, 0.0, 0.12]), end_rot)]

    def _rehearse(self, plan) -> float:
        """Run the controller's IK (no physics) through the plan's waypoints from where the arm
        is commanded now; the worst distance (m, plus 0.1 m per rad) the TCP stays from one."""
        env = self.env
        ctrl, arm, model = env.controller, env.robot, env.model
        dp, dr = env.arm_spec.max_delta_pos, env.arm_spec.max_delta_rot
        scratch = mujoco.MjData(model)
        pos, rot, q = ctrl.pos.copy(), ctrl.rot, ctrl.q_target.copy()
        worst = 0.0
        for target, target_rot in self._waypoints(plan):
            for _ in range(30):
                dpos = np.clip(target - pos, -dp, dp)
                drot = np.clip((target_rot * rot.inv()).as_euler("xyz"), -dr, dr)
                pos = np.clip(pos + dpos, ctrl.low, ctrl.high)
                rot = Rotation.from_euler("xyz", drot) * rot
                q = arm.ik(q, pos, rot, posture=ctrl.posture)
                if np.abs(dpos).max() < 1e-4 and np.abs(drot).max() < 1e-3:
                    break
            scratch.qpos[arm.arm_qpos] = q
            mujoco.mj_kinematics(model, scratch)
            tcp = scratch.site_xpos[arm.tcp]
            tcp_rot = Rotation.from_matrix(scratch.site_xmat[arm.tcp].reshape(3, 3))
            err = np.linalg.norm(target - tcp) + 0.1 * (target_rot * tcp_rot.inv()).magnitude()
            worst = max(worst, float(err))
        return worst

    def _retry(self, p) -> np.ndarray:
        """Let go and back off upward (``release``), wait for the pot to come to rest
        (``settle``), then go on from its pose: upright, stay clear of it (``clear``); else a new
        grasp from ``orient``."""
        env = self.env
        self.counter += 1
        if self.phase == "release":
            if self.counter >= 5 and env.pose_reached(self.backoff, p["rot"], 0.02, 0.2):
                self.phase, self.counter = "settle", 0
            return self.move(self.backoff, p["rot"], 1.0, speed=0.6, noisy=False)
        if self.phase == "settle" and self.counter >= self.SETTLE_STEPS and env.at_rest("pot"):
            if float(env.pot_axis()[2]) > self.UPRIGHT_UP:
                self.phase = "clear"
            else:
                self.phase, self.theta, self.stalled, self.half_turn = "orient", 0.0, 0, None
        return self.move(self.backoff, p["rot"], 1.0, noisy=False)

    def _arc_pose(self, theta: float, plan=None):
        p = self.plan if plan is None else plan
        turn = Rotation.from_rotvec(-theta * p["v"])
        return p["pivot"] + turn.apply(p["grasp"] - p["pivot"]), turn * p["rot"]

    def act(self, observation=None) -> np.ndarray:
        env = self.env
        if self.phase in ("orient", "pregrasp", "enter"):
            self.plan = self._plan()
        p = self.plan
        if self.phase == "orient":
            # Turn the hand horizontal high above the pot first: turning it while moving down
            # sweeps the wrist through the desk.
            target = p["grasp"] + 0.08 * p["u"] + np.array([0.0, 0.0, 0.1])
            if env.pose_reached(target, p["rot"], 0.02, 0.05):
                self.phase = "pregrasp"
            return self.move(target, p["rot"], 1.0)
        if self.phase == "pregrasp":
            target = p["grasp"] + 0.08 * p["u"]
            if env.pose_reached(target, p["rot"], 0.01, 0.05):
                self.phase = "enter"
            return self.move(target, p["rot"], 1.0)
        if self.phase == "enter":
            if env.pose_reached(p["grasp"], p["rot"], 0.004, 0.03):
                self.phase, self.counter = "close", 0
            return self.move(p["grasp"], p["rot"], 1.0, speed=0.6)
        if self.phase == "close":
            self.counter += 1
            if self.counter >= 6:
                self.phase = "flip"
            return self.move(p["grasp"], p["rot"], 0.0, noisy=False)
        if self.phase == "flip":
            pos, rot = self._arc_pose(self.theta)
            if self.theta >= np.pi / 2 and env.pose_reached(pos, rot, 0.006, 0.04):
                self.phase, self.counter = "open", 0
            elif env.pose_reached(pos, rot, 0.01, 0.08):
                self.theta = min(np.pi / 2, self.theta + self.ARC_STEP)
                pos, rot = self._arc_pose(self.theta)
                self.stalled = 0
            else:
                self.stalled += 1
                if self.stalled >= self.STALL_STEPS:
                    self.phase, self.counter = "release", 0
                    self.backoff = env.robot.tcp_pos(env.data) + np.array([0.0, 0.0, 0.12])
            return self.move(pos, rot, 0.0)
        if self.phase in ("release", "settle", "clear"):
            return self._retry(p)
        pos, rot = self._arc_pose(np.pi / 2)
        if self.phase == "open":
            self.counter += 1
            if self.counter >= 5:
                self.phase = "retreat"
            return self.move(pos, rot, 1.0, noisy=False)
        up = pos + np.array([0.0, 0.0, 0.12])
        if self.phase == "retreat" and env.pose_reached(up, rot, 0.01, 0.05):
            self.phase = "hold"
        return self.move(up, rot, 1.0)


class SweepExpert(WaypointExpert):
    """Sweep with the sponge: pick it up across its short side, turn it broadside to the sweep,
    and push it along the desk (4 mm above it) from behind the pinecones into the dustpan, three
    passes side by side so stragglers at the cluster's edges are caught."""

    PHASES = ("above", "descend", "close", "lift", "start_high", "start_low", "sweep", "up", "hold")
    PASS_OFFSETS = (0.0, -0.03, 0.03)  # along x, across the sweep direction
    GRASP_DZ = 0.0  # TCP at the sponge's centre when grasping (pads low, so it cannot tip)
    SWEEP_Z = 0.0185  # TCP height while sweeping: the sponge's underside 2.5 mm above the desk
    HIGH = 0.1

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.pass_index = 0

    def _pose(self, pos, yaw):
        from scipy.spatial.transform import Rotation as R

        return pos, R.from_euler("z", yaw) * self.env.top_down

    def act(self, observation=None) -> np.ndarray:
        from crossformer_bench.envs.franka.sweep_pinecones import PINECONES

        env = self.env
        side = env.side
        sponge = env.body_pos("sponge")
        if self.phase in ("above", "descend"):
            self.grasp_yaw = env.body_yaw("sponge")
        grasp = sponge + np.array([0.0, 0.0, self.GRASP_DZ])
        if self.phase == "above":
            pos, rot = self._pose(grasp + np.array([0.0, 0.0, 0.08]), self.grasp_yaw)
            if env.pose_reached(pos, rot, 0.008, 0.05):
                self.phase = "descend"
            return self.move(pos, rot, 1.0)
        if self.phase == "descend":
            pos, rot = self._pose(grasp, self.grasp_yaw)
            if env.pose_reached(pos, rot, 0.004, 0.04):
                self.phase, self.counter = "close", 0
            return self.move(pos, rot, 1.0, speed=0.6)
        if self.phase == "close":
            self.counter += 1
            if self.counter >= 6:
                self.phase, self.lift_from = "lift", env.controller.pos.copy()
            return self.move(env.controller.pos, env.controller.rot, 0.0, noisy=False)
        if self.phase == "lift":
            pos, rot = self._pose(np.r_[self.lift_from[:2], self.HIGH], self.grasp_yaw)
            if env.pose_reached(pos, rot, 0.01, 0.05):
                self.phase = "start_high"
                cones = np.array([env.body_pos(p)[:2] for p in PINECONES])
                self.cluster = cones.mean(axis=0)
                self.pan = env.body_pos("dustpan")[:2]
            return self.move(pos, rot, 0.0)
        # Broadside: the sponge's long side (its x) across the sweep (along y), so the hand turns
        # to yaw 0; the sponge's yaw in the hand stays what it was at the grasp.
        x = self.cluster[0] + self.PASS_OFFSETS[self.pass_index]
        start = np.array([x, self.cluster[1] - side * 0.1])
        end = np.array([x, self.pan[1] - side * 0.03])
        _, rot = self._pose(np.zeros(3), 0.0)
        if self.phase == "start_high":
            pos = np.r_[start, self.HIGH]
            if env.pose_reached(pos, rot, 0.01, 0.05):
                self.phase = "start_low"
            return self.move(pos, rot, 0.0)
        if self.phase == "start_low":
            pos = np.r_[start, self.SWEEP_Z]
            if env.pose_reached(pos, rot, 0.004, 0.04):
                self.phase, self.counter = "sweep", 0
            return self.move(pos, rot, 0.0, speed=0.6)
        if self.phase == "sweep":
            pos = np.r_[end, self.SWEEP_Z]
            self.counter += 1
            # Done when there, or when pinecones piled against the back wall stop the sponge.
            stalled = self.counter > 10 and np.linalg.norm(pos - env.controller.pos) < 1e-3
            if env.pose_reached(pos, rot, 0.006, 0.05) or stalled:
                self.phase = "up"
            return self.move(pos, rot, 0.0, speed=0.35, noisy=False)
        pos = np.r_[end, self.HIGH]
        if self.phase == "up" and env.pose_reached(pos, rot, 0.01, 0.05):
            if self.pass_index + 1 < len(self.PASS_OFFSETS):
                self.pass_index += 1
                self.phase = "start_high"
            else:
                self.phase = "hold"
        return self.move(pos, rot, 0.0)
