"""The ALOHA-like bimanual station: two ViperX 300 S arms, three cameras, 14-D joint actions."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.arm import Arm, ArmSpec
from crossformer_bench.envs.base import MujocoTaskEnv
from crossformer_bench.envs.scene import SceneQueries
from crossformer_bench.envs.tabletop import sample_positions
from crossformer_bench.spec import (
    IMAGE_HIGH,
    IMAGE_LEFT_WRIST,
    IMAGE_RIGHT_WRIST,
    LANGUAGE_INSTRUCTION,
    PROPRIO_BIMANUAL,
)

XML_DIR = Path(__file__).parent / "xmls"
SIDES = ("left", "right")
ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")
FINGER_TRAVEL = 0.036  # one pad's opening (m)
# Gripper pointing down with its fingers across the world x axis, in each arm's base frame.
TOP_DOWN = Rotation.from_euler("y", np.pi / 2)
HOME_Q = np.array([0.0, -0.6, 0.9, 0.0, 0.9, 0.0])


def sample_poses(
    rng: np.random.Generator,
    low: np.ndarray,
    high: np.ndarray,
    yaw: np.ndarray,
    gap: Callable[[int, int], float] = lambda i, j: 0.0,
) -> list[tuple[np.ndarray, float]]:
    """One (xy, yaw) pose per row of ``low``/``high``/``yaw`` (an object each): the position in
    its box [low, high] on the table (origin midway between the arms), ``gap(i, j)`` apart, by
    the shared ``sample_positions``; the heading uniform in [yaw[0], yaw[1]] (rad)."""
    low, high, yaw = np.atleast_2d(low), np.atleast_2d(high), np.atleast_2d(yaw)
    pts = sample_positions(rng, len(low), low, high, (0.0, np.inf), gap)
    return [(p, float(rng.uniform(*y))) for p, y in zip(pts, yaw, strict=True)]


def arm_spec(side: str) -> ArmSpec:
    """Names of one attached arm (the scene prefixes ``left_`` / ``right_``)."""
    p = f"{side}_"
    return ArmSpec(
        joints=tuple(p + j for j in ARM_JOINTS),
        actuators=tuple(p + j for j in ARM_JOINTS),
        tcp_site=p + "tcp",
        gripper_actuator=p + "gripper",
        finger_joints=(p + "left_finger", p + "right_finger"),
        finger_bodies=(p + "left_finger_link", p + "right_finger_link"),
        pad_geoms=(p + "left_pad", p + "right_pad"),
        gripper_open=FINGER_TRAVEL,
        max_delta_pos=0.0,
        max_delta_rot=0.0,
        workspace_low=(-1.0, -1.0, 0.0),
        workspace_high=(1.0, 1.0, 1.0),
    )


class AlohaBimanualEnv(SceneQueries, MujocoTaskEnv):
    """Two ViperX 300 S arms facing each other across a table, ALOHA-like.

    ## Action Space
    ``Box(14,)``, float32, absolute joint-position targets at 20 Hz, for the left arm then the
    right: waist, shoulder, elbow, forearm_roll, wrist_angle, wrist_rotate (rad, bounded by each
    joint's real range: waist, forearm_roll and wrist_rotate +-3.14158, shoulder -1.85005..1.25664,
    elbow -1.76278..1.6057, wrist_angle -1.8675..2.23402) and the gripper opening (0 closed, 1
    open, 72 mm between the pads).

    ## Observation Space
    ``image_high`` (overhead), ``image_left_wrist``, ``image_right_wrist`` (uint8 HxWx3 at
    ``image_size``) and ``proprio_bimanual`` (14: the six joint angles and the gripper opening of
    each arm, in the action's order and units). The task travels in the reset ``info["task"]``.

    ## Rewards
    Sparse: ``reward_success`` = 1 on the step the task is solved (the episode then terminates).

    ## Arguments
    ``image_size`` (int or (h, w)), ``render_mode`` ("rgb_array"), ``render_size``.
    """

    xml_file: str = ""

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
    ):
        model = self._build_spec().compile()
        self.arms = {side: Arm(model, arm_spec(side)) for side in SIDES}
        super().__init__(model, image_size, render_mode, render_size)

    def _build_spec(self) -> mujoco.MjSpec:
        spec = mujoco.MjSpec.from_file(str(XML_DIR / self.xml_file))
        for side in SIDES:
            arm = mujoco.MjSpec.from_file(str(XML_DIR / "vx300s.xml"))
            spec.attach(arm, prefix=f"{side}_", frame=spec.frame(f"{side}_mount"))
        return spec

    def camera_names(self) -> dict[str, str]:
        return {
            IMAGE_HIGH: "cam_high",
            IMAGE_LEFT_WRIST: "left_wrist_cam",
            IMAGE_RIGHT_WRIST: "right_wrist_cam",
        }

    def _extra_observation_spaces(self) -> dict[str, spaces.Space]:
        # Readings may pass the limits a little (MuJoCo's joint limits are soft): 0.1 rad for the
        # joints and 15% of the travel for the grippers.
        low, high = self._joint_bounds()
        margin = np.tile([0.1] * 6 + [0.15], 2).astype(np.float32)
        return {PROPRIO_BIMANUAL: spaces.Box(low - margin, high + margin, dtype=np.float32)}

    def _joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        low, high = [], []
        for side in SIDES:
            arm = self.arms[side]
            low += [*arm.lower, 0.0]
            high += [*arm.upper, 1.0]
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def _make_action_space(self) -> spaces.Box:
        low, high = self._joint_bounds()
        return spaces.Box(low, high, dtype=np.float32)

    def joint_state(self) -> np.ndarray:
        """The 14 proprio values: each arm's joint angles and gripper opening."""
        out = []
        for side in SIDES:
            arm = self.arms[side]
            out += [*self.data.qpos[arm.arm_qpos], arm.gripper_opening(self.data)]
        return np.array(out, dtype=np.float32)

    def _observe_extra(self) -> dict[str, Any]:
        return {PROPRIO_BIMANUAL: self.joint_state()}

    def _apply_action(self, action: np.ndarray) -> None:
        for i, side in enumerate(SIDES):
            arm = self.arms[side]
            a = action[7 * i : 7 * i + 7]
            self.data.ctrl[arm.arm_act] = a[:6]
            self.data.ctrl[arm.gripper_act] = a[6] * FINGER_TRAVEL

    def home_action(self) -> np.ndarray:
        return np.r_[HOME_Q, 1.0, HOME_Q, 1.0].astype(np.float32)

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        for side in SIDES:
            arm = self.arms[side]
            self.data.qpos[arm.arm_qpos] = HOME_Q
            self.data.qpos[arm.finger_qpos] = FINGER_TRAVEL
        self._layout(rng)
        mujoco.mj_forward(self.model, self.data)
        self._apply_action(self.home_action())
        for _ in range(round(0.3 / self.model.opt.timestep)):
            mujoco.mj_step(self.model, self.data)
        self.data.time = 0.0
        self._reset_task()
        return {LANGUAGE_INSTRUCTION: self.task_spec.task}

    def _layout(self, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def _reset_task(self) -> None:
        """Reset per-episode task bookkeeping; nothing by default."""

    def held_by(self, side: str, body: str) -> bool:
        """Both pads of ``side``'s gripper touch ``body``."""
        geoms = self.geoms_of(body)
        return all(self.contacting(geoms, {int(p)}) for p in self.arms[side].pad_geoms)

    def _step_info(self) -> dict[str, Any]:
        return {f"{side}_tcp_pos": self.arms[side].tcp_pos(self.data) for side in SIDES}
