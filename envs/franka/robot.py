"""Franka Emika Panda: XML names, action limits, poses and mesh resolution."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.envs import arm
from crossformer_bench.envs.arm import ArmSpec

MESH_DIR = ASSETS_DIR / "franka_panda" / "meshes"

# Per control step (15 Hz): largest commanded translation (m) and rotation (rad) per axis.
FRANKA = ArmSpec(
    joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
    actuators=tuple(f"panda_act{i}" for i in range(1, 8)),
    tcp_site="panda_tcp",
    gripper_actuator="panda_gripper",
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    finger_bodies=("panda_leftfinger", "panda_rightfinger"),
    pad_geoms=("panda_left_pad", "panda_right_pad"),
    gripper_open=0.04,
    max_delta_pos=0.02,
    max_delta_rot=0.12,
    workspace_low=(0.2, -0.45, 0.005),
    workspace_high=(0.8, 0.45, 0.6),
)

# The hand's approach axis (its z) pointing down, fingers along world y.
TOP_DOWN = Rotation.from_euler("x", np.pi)
HOME_POS = np.array([0.45, 0.0, 0.35])
# Franka's usual "ready" posture (the home pose's IK seed).
READY_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
# IK null-space target: the waist, upper-arm roll and forearm roll stay centred (no flipped
# wrist); the pitch joints and the hand roll are free to reach low and turn the hand horizontal.
POSTURE = np.array([0.0, np.nan, 0.0, np.nan, 0.0, np.nan, np.nan])


def resolve_meshes(spec: mujoco.MjSpec) -> None:
    """Point the Panda's mesh files at the shipped assets (XML names them by file name only)."""
    arm.resolve_meshes(spec, "panda_", MESH_DIR)
