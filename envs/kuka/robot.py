"""KUKA LBR iiwa with a parallel-jaw gripper: XML names, action limits, poses, model assembly."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.envs.arm import ArmSpec, resolve_meshes

XML_DIR = Path(__file__).parent / "xmls"
MESH_DIR = ASSETS_DIR / "kuka_iiwa" / "meshes"
GRIPPER = "gripper_"  # prefix of the attached gripper's names

# Per control step (10 Hz): largest commanded translation (m) and rotation (rad) per axis; the
# commanded TCP stays in the workspace box (robot base frame, metres).
KUKA = ArmSpec(
    joints=tuple(f"iiwa_joint_{i}" for i in range(1, 8)),
    actuators=tuple(f"iiwa_act{i}" for i in range(1, 8)),
    tcp_site=GRIPPER + "tcp",
    gripper_actuator=GRIPPER + "gripper",
    finger_joints=(GRIPPER + "left_finger", GRIPPER + "right_finger"),
    finger_bodies=(GRIPPER + "left_finger", GRIPPER + "right_finger"),
    pad_geoms=(GRIPPER + "left_pad", GRIPPER + "right_pad"),
    gripper_open=0.04,  # one finger's travel from the centre (m)
    max_delta_pos=0.03,
    max_delta_rot=0.2,
    workspace_low=(0.25, -0.5, 0.005),
    workspace_high=(0.85, 0.5, 0.6),
)

# The gripper's approach axis (its z) pointing down, fingers closing along world y.
TOP_DOWN = Rotation.from_euler("y", np.pi)
HOME_POS = np.array([0.5, 0.0, 0.32])
HOME_Q_GUESS = np.array([0.0, 0.6, 0.0, -1.5, 0.0, 1.0, 0.0])
# IK null-space target: the waist, upper-arm roll and forearm roll stay centred (elbow up, no
# flipped wrist); the pitch joints and the flange roll are free.
POSTURE = np.array([0.0, np.nan, 0.0, np.nan, 0.0, np.nan, np.nan])


def build_spec(xml_file: str) -> mujoco.MjSpec:
    """The task's scene with the iiwa's mesh paths resolved and the gripper on its flange."""
    spec = mujoco.MjSpec.from_file(str(XML_DIR / xml_file))
    resolve_meshes(spec, "iiwa_", MESH_DIR)
    gripper = mujoco.MjSpec.from_file(str(XML_DIR / "gripper.xml"))
    spec.attach(gripper, prefix=GRIPPER, site=spec.site("iiwa_flange"))
    return spec
