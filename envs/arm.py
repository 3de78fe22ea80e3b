"""Single-arm plumbing shared by every ``single_arm`` embodiment: readouts, IK, the EE controller.

An ``ArmSpec`` names the arm's joints, actuators, TCP site, gripper and per-step action limits;
``Arm`` indexes them in a compiled model and solves IK; ``EndEffectorController`` turns the
``single_arm`` head's 7-D delta end-effector action into joint targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from gymnasium import spaces
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.rotations import compose_euler, quat_matrix, rotation, rotvec_of_matrix


def resolve_meshes(spec: mujoco.MjSpec, prefix: str, mesh_dir: Path) -> None:
    """Point the meshes named ``prefix*`` at the shipped files in ``mesh_dir`` (a converted
    robot's XML names its mesh files by file name only)."""
    for mesh in spec.meshes:
        if mesh.name.startswith(prefix):
            mesh.file = str(mesh_dir / Path(mesh.file).name)


@dataclass(frozen=True)
class ArmSpec:
    """XML names and limits of one arm (``gripper_open`` is the gripper actuator's open target)."""

    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    tcp_site: str
    gripper_actuator: str
    finger_joints: tuple[str, ...]
    finger_bodies: tuple[str, ...]
    pad_geoms: tuple[str, ...]
    gripper_open: float
    max_delta_pos: float
    max_delta_rot: float
    workspace_low: tuple[float, float, float]
    workspace_high: tuple[float, float, float]

    def action_space(self) -> spaces.Box:
        """The ``single_arm`` head's action space with this arm's per-step limits."""
        dp, dr = self.max_delta_pos, self.max_delta_rot
        low = np.array([-dp] * 3 + [-dr] * 3 + [0.0], dtype=np.float32)
        high = np.array([dp] * 3 + [dr] * 3 + [1.0], dtype=np.float32)
        return spaces.Box(low=low, high=high)


class Arm:
    """Indexes an arm in a compiled model and solves its inverse kinematics.

    ``ik`` runs damped least squares on a private ``MjData`` (kinematics only), from the given
    joint angles, so it never disturbs the simulation. For a redundant arm, ``posture`` pulls the
    null space toward a preferred configuration so the elbow does not drift over an episode (NaN
    entries leave those joints free).
    """

    def __init__(self, model: mujoco.MjModel, spec: ArmSpec):
        self.model = model
        self.spec = spec
        joint_ids = [model.joint(j).id for j in spec.joints]
        self.arm_qpos = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.arm_dof = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self.finger_qpos = np.array([model.joint(j).qposadr[0] for j in spec.finger_joints])
        self.arm_act = np.array([model.actuator(a).id for a in spec.actuators])
        self.gripper_act = model.actuator(spec.gripper_actuator).id
        self.tcp = model.site(spec.tcp_site).id
        self.lower = model.jnt_range[joint_ids, 0].copy()
        self.upper = model.jnt_range[joint_ids, 1].copy()
        self._mid = (self.upper + self.lower) / 2
        self._half = (self.upper - self.lower) / 2
        self.pad_geoms = np.array([model.geom(g).id for g in spec.pad_geoms])
        self.finger_bodies = np.array([model.body(b).id for b in spec.finger_bodies])
        finger_joint = model.joint(spec.finger_joints[0]).id
        self.finger_max = float(model.jnt_range[finger_joint, 1])
        self._scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def tcp_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, Rotation]:
        return self.tcp_pos(data), Rotation.from_matrix(data.site_xmat[self.tcp].reshape(3, 3))

    def tcp_pos(self, data: mujoco.MjData) -> np.ndarray:
        """The TCP's position alone (no ``Rotation``, which costs about 0.1 ms to build)."""
        return data.site_xpos[self.tcp].copy()

    def gripper_opening(self, data: mujoco.MjData) -> float:
        """Current opening as a fraction of the full travel (0 closed, 1 open)."""
        return float(data.qpos[self.finger_qpos].mean() / self.finger_max)

    def ik(
        self,
        q_init: np.ndarray,
        pos: np.ndarray,
        rot: Rotation | np.ndarray,
        iters: int = 30,
        damping: float = 1e-3,
        rot_weight: float = 0.3,
        posture: np.ndarray | None = None,
        posture_gain: float = 0.05,
    ) -> np.ndarray:
        """Joint angles that put the TCP at ``pos`` with orientation ``rot`` (a ``Rotation`` or
        its 3x3 matrix), best effort within joint limits."""
        d = self._scratch
        q = np.clip(np.asarray(q_init, dtype=np.float64), self.lower, self.upper)
        target_R = rot.as_matrix() if isinstance(rot, Rotation) else rot
        n = len(q)
        damped, eye_n = damping * np.eye(6), np.eye(n)
        for _ in range(iters):
            d.qpos[self.arm_qpos] = q
            mujoco.mj_kinematics(self.model, d)
            mujoco.mj_comPos(self.model, d)
            err_p = pos - d.site_xpos[self.tcp]
            cur_R = d.site_xmat[self.tcp].reshape(3, 3)
            err_r = rotvec_of_matrix(target_R @ cur_R.T)
            # ``np.linalg.norm`` of a vector is ``sqrt(x.dot(x))``: the same bits, without its
            # argument checks.
            if math.sqrt(err_p.dot(err_p)) < 1e-4 and math.sqrt(err_r.dot(err_r)) < 1e-3:
                break
            mujoco.mj_jacSite(self.model, d, self._jacp, self._jacr, self.tcp)
            J = np.vstack([self._jacp[:, self.arm_dof], rot_weight * self._jacr[:, self.arm_dof]])
            e = np.concatenate([err_p, rot_weight * err_r])
            J_pinv = J.T @ np.linalg.inv(J @ J.T + damped)
            dq = J_pinv @ e
            if n > 6:
                # Null space (redundant arms): toward the posture where one is given, and away
                # from any joint in the outer fifth of its range.
                x = (q - self._mid) / self._half
                pull = -np.where(np.abs(x) > 0.8, x - np.sign(x) * 0.8, 0.0) * self._half
                if posture is not None:
                    pull = pull + np.where(np.isnan(posture), 0.0, posture - q)
                dq += (eye_n - J_pinv @ J) @ (posture_gain * pull)
            q = np.clip(q + dq, self.lower, self.upper)
        return q


class EndEffectorController:
    """Delta end-effector control: the 7-D ``single_arm`` action moves a commanded TCP pose.

    ``action = [dx, dy, dz, droll, dpitch, dyaw, gripper]``: the translation is added to the
    commanded position (base frame, clipped to the workspace box), the rotation is applied in the
    base frame (extrinsic roll-pitch-yaw), ``gripper`` is the absolute opening (1 open, 0 closed).
    Joint targets come from IK on the commanded pose and go to the position actuators. The
    commanded orientation is kept as scipy's stored quaternion and composed by the kernels of
    ``rotations`` (a ``Rotation`` a step cost a fifth of the control step); ``rot`` gives it as
    a ``Rotation``.
    """

    def __init__(self, arm: Arm, posture: np.ndarray | None = None):
        self.arm = arm
        self.posture = posture
        self.low = np.asarray(arm.spec.workspace_low)
        self.high = np.asarray(arm.spec.workspace_high)
        self.pos = np.zeros(3)
        self._quat = Rotation.identity().as_quat()
        self._rot: Rotation | None = None
        self.q_target = np.zeros(len(arm.spec.joints))

    @property
    def rot(self) -> Rotation:
        """The commanded orientation (what the experts read)."""
        if self._rot is None:
            self._rot = rotation(self._quat)
        return self._rot

    def reset(self, data: mujoco.MjData) -> None:
        self.pos, rot = self.arm.tcp_pose(data)
        self._quat, self._rot = rot.as_quat(), None
        self.q_target = data.qpos[self.arm.arm_qpos].copy()

    def apply(self, data: mujoco.MjData, action: np.ndarray) -> None:
        self.pos = np.clip(self.pos + action[:3], self.low, self.high)
        self._quat, self._rot = compose_euler(action[3:6], self._quat), None
        target = quat_matrix(self._quat)
        self.q_target = self.arm.ik(self.q_target, self.pos, target, posture=self.posture)
        data.ctrl[self.arm.arm_act] = self.q_target
        data.ctrl[self.arm.gripper_act] = float(action[6]) * self.arm.spec.gripper_open
