"""The Franka DROID-like tabletop: what the Franka tasks share (arm, scene, action interface)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.franka import robot as fr
from crossformer_bench.envs.tabletop import ArmTabletopEnv

XML_DIR = Path(__file__).parent / "xmls"


class FrankaTabletopEnv(ArmTabletopEnv):
    """Franka Emika Panda at a desk, DROID-like (see each task's docstring for the task itself).

    ## Action Space
    ``Box(7,)``, float32, delta end-effector action at 15 Hz (one step = 1/15 s):

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0-2 | TCP translation dx, dy, dz (robot base frame) | -0.02 | 0.02 | m |
    | 3-5 | TCP rotation droll, dpitch, dyaw (base frame, extrinsic) | -0.12 | 0.12 | rad |
    | 6 | gripper opening, absolute (0 closed, 1 open) | 0 | 1 | fraction |

    The commanded TCP stays in the box ``robot.FRANKA.workspace_low``..``workspace_high``; joint
    targets come from damped-least-squares IK (null space pulled toward the ready posture) and
    drive gravity-compensated position actuators.

    ## Observation Space
    ``Dict(image_primary=Box(0, 255, (H, W, 3), uint8))``: the over-the-shoulder camera at
    ``image_size`` (default 128x128). The task travels in the reset ``info["task"]``
    (``language_instruction``), not in the observation.

    ## Rewards
    Sparse: ``reward_success`` = 1 on the step the task is solved (the episode then terminates).

    ## Info
    ``is_success``, ``score`` (1.0 once successful), ``partial_success`` (the task's first stage,
    see the task), ``tcp_pos``, ``gripper_opening``.

    ## Arguments
    ``image_size`` (int or (h, w)), ``render_mode`` ("rgb_array"), ``render_size``.
    """

    xml_dir = XML_DIR
    arm_spec = fr.FRANKA
    top_down = fr.TOP_DOWN
    home_pos = fr.HOME_POS
    home_q_guess = fr.READY_Q
    posture = fr.POSTURE

    def _build_spec(self) -> mujoco.MjSpec:
        spec = super()._build_spec()
        fr.resolve_meshes(spec)
        return spec

    def pose_action(self, pos: np.ndarray, rot: Rotation, gripper: float, speed: float = 1.0):
        """The action that moves the commanded TCP toward (``pos``, ``rot``), at most ``speed``
        times the per-step limits (what the experts emit)."""
        ctrl, spec = self.controller, self.arm_spec
        dp, dr = speed * spec.max_delta_pos, speed * spec.max_delta_rot
        dpos = np.clip(pos - ctrl.pos, -dp, dp)
        drot = np.clip((rot * ctrl.rot.inv()).as_euler("xyz"), -dr, dr)
        return np.concatenate([dpos, drot, [gripper]]).astype(np.float32)

    def pose_reached(self, pos: np.ndarray, rot: Rotation, tol: float, rot_tol: float) -> bool:
        """Both the commanded and the measured TCP are within ``tol`` (m) and ``rot_tol`` (rad)."""
        tcp, tcp_rot = self.robot.tcp_pose(self.data)
        ctrl = self.controller
        return bool(
            np.linalg.norm(pos - ctrl.pos) < tol
            and np.linalg.norm(pos - tcp) < tol
            and (rot * ctrl.rot.inv()).magnitude() < rot_tol
            and (rot * tcp_rot.inv()).magnitude() < 2 * rot_tol
        )
