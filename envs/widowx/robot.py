"""WidowX 250 S readouts and its end-effector controller (the Bridge action interface).

XML names live here as constants; tasks read the robot only through this module.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")
FINGER_JOINTS = ("left_finger", "right_finger")
ARM_ACTUATORS = ARM_JOINTS
GRIPPER_ACTUATOR = "gripper"
TCP_SITE = "tcp"
PAD_GEOMS = ("left_pad", "right_pad")
FINGER_BODIES = ("wx_left_finger_link", "wx_right_finger_link")
GRIPPER_OPENING_MAX = 0.022  # one pad's travel from the centre (m)

# Per control step (5 Hz): largest commanded translation (m) and rotation (rad) per axis.
MAX_DELTA_POS = 0.05
MAX_DELTA_ROT = 0.25
# The commanded end-effector position stays inside this box (robot base frame, metres).
WORKSPACE_LOW = np.array([0.10, -0.32, 0.005])
WORKSPACE_HIGH = np.array([0.55, 0.32, 0.40])

# Top-down grasp orientation: the gripper's approach axis (its x) points down, fingers along y.
TOP_DOWN = Rotation.from_euler("y", np.pi / 2)
HOME_POS = np.array([0.25, 0.0, 0.22])


class WidowX:
    """Indexes the WidowX in a compiled model and solves its inverse kinematics.

    ``ik(pos, rot)`` runs damped least squares on a private ``MjData`` (kinematics only), starting
    from the current joint angles, so it never disturbs the simulation.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.arm_qpos = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self.arm_dof = np.array([model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self.finger_qpos = np.array([model.joint(j).qposadr[0] for j in FINGER_JOINTS])
        self.arm_act = np.array([model.actuator(a).id for a in ARM_ACTUATORS])
        self.gripper_act = model.actuator(GRIPPER_ACTUATOR).id
        self.tcp = model.site(TCP_SITE).id
        self.lower = model.jnt_range[[model.joint(j).id for j in ARM_JOINTS], 0].copy()
        self.upper = model.jnt_range[[model.joint(j).id for j in ARM_JOINTS], 1].copy()
        self.pad_geoms = np.array([model.geom(g).id for g in PAD_GEOMS])
        self.finger_bodies = np.array([model.body(b).id for b in FINGER_BODIES])
        self._scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def tcp_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, Rotation]:
        return data.site_xpos[self.tcp].copy(), Rotation.from_matrix(
            data.site_xmat[self.tcp].reshape(3, 3)
        )

    def gripper_opening(self, data: mujoco.MjData) -> float:
        """Current opening as a fraction of the full travel (0 closed, 1 open)."""
        return float(data.qpos[self.finger_qpos].mean() / GRIPPER_OPENING_MAX)

    def ik(
        self,
        q_init: np.ndarray,
        pos: np.ndarray,
        rot: Rotation,
        iters: int = 30,
        damping: float = 1e-3,
        rot_weight: float = 0.3,
    ) -> np.ndarray:
        """Arm joint angles that put the TCP at ``pos`` with orientation ``rot`` (best effort
        within joint limits)."""
        d = self._scratch
        q = np.clip(np.asarray(q_init, dtype=np.float64), self.lower, self.upper)
        target_R = rot.as_matrix()
        for _ in range(iters):
            d.qpos[self.arm_qpos] = q
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            err_p = pos - d.site_xpos[self.tcp]
            cur_R = d.site_xmat[self.tcp].reshape(3, 3)
            err_r = Rotation.from_matrix(target_R @ cur_R.T).as_rotvec()
            if np.linalg.norm(err_p) < 1e-4 and np.linalg.norm(err_r) < 1e-3:
                break
            mujoco.mj_jacSite(self.model, d, self._jacp, self._jacr, self.tcp)
            J = np.vstack([self._jacp[:, self.arm_dof], rot_weight * self._jacr[:, self.arm_dof]])
            e = np.concatenate([err_p, rot_weight * err_r])
            dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), e)
            q = np.clip(q + dq, self.lower, self.upper)
        return q


class EndEffectorController:
    """Bridge-style delta end-effector control: the 7-D action moves a commanded TCP pose.

    ``action = [dx, dy, dz, droll, dpitch, dyaw, gripper]``: the translation is added to the
    commanded position (base frame, clipped to the workspace box), the rotation is applied in the
    base frame (extrinsic roll-pitch-yaw), ``gripper`` is the absolute opening (1 open, 0 closed).
    Joint targets come from IK on the commanded pose and go to the position actuators.
    """

    def __init__(self, robot: WidowX):
        self.robot = robot
        self.pos = HOME_POS.copy()
        self.rot = TOP_DOWN
        self.q_target = np.zeros(len(ARM_JOINTS))

    def reset(self, data: mujoco.MjData) -> None:
        self.pos, self.rot = self.robot.tcp_pose(data)
        self.q_target = data.qpos[self.robot.arm_qpos].copy()

    def apply(self, data: mujoco.MjData, action: np.ndarray) -> None:
        self.pos = np.clip(self.pos + action[:3], WORKSPACE_LOW, WORKSPACE_HIGH)
        self.rot = Rotation.from_euler("xyz", action[3:6]) * self.rot
        self.q_target = self.robot.ik(self.q_target, self.pos, self.rot)
        data.ctrl[self.robot.arm_act] = self.q_target
        data.ctrl[self.robot.gripper_act] = float(action[6]) * GRIPPER_OPENING_MAX
