"""UFACTORY xArm 6 with the xArm gripper: XML names, action limits, poses and mesh paths."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.envs.arm import ArmSpec, resolve_meshes

XML_DIR = Path(__file__).parent / "xmls"
MESH_DIR = ASSETS_DIR / "xarm6" / "meshes"

# Per control step (3 Hz, Fractal's rate): largest commanded translation (m) and rotation (rad)
# per axis; the commanded TCP stays in the workspace box (robot base frame, metres). The gripper
# "finger joint" is the linkage's drive joint, whose value is the opening (0.85 rad open).
XARM = ArmSpec(
    joints=tuple(f"xarm_joint{i}" for i in range(1, 7)),
    actuators=tuple(f"xarm_act{i}" for i in range(1, 7)),
    tcp_site="xarm_tcp",
    gripper_actuator="xarm_gripper",
    finger_joints=("xarm_drive_joint",),
    finger_bodies=("xarm_left_finger", "xarm_right_finger"),
    pad_geoms=("xarm_left_pad", "xarm_right_pad"),
    gripper_open=0.85,
    max_delta_pos=0.06,
    max_delta_rot=0.3,
    workspace_low=(0.2, -0.4, 0.005),
    workspace_high=(0.7, 0.4, 0.5),
)

# The gripper's approach axis (its z) pointing down, fingers closing along world y.
TOP_DOWN = Rotation.from_euler("x", np.pi)
HOME_POS = np.array([0.4, 0.0, 0.3])
HOME_Q_GUESS = np.array([0.0, -0.3, -0.9, 0.0, 1.2, 0.0])


def build_spec(xml_file: str) -> mujoco.MjSpec:
    """The task's scene with the xArm's mesh paths resolved (the XML names files only)."""
    spec = mujoco.MjSpec.from_file(str(XML_DIR / xml_file))
    resolve_meshes(spec, "xarm_", MESH_DIR)
    return spec
