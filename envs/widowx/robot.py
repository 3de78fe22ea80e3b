"""WidowX 250 S: XML names, action limits and poses; tasks read the robot through this module."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.arm import ArmSpec

# Per control step (5 Hz): largest commanded translation (m) and rotation (rad) per axis; the
# commanded TCP stays in the workspace box (robot base frame, metres).
WIDOWX = ArmSpec(
    joints=("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate"),
    actuators=("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate"),
    tcp_site="tcp",
    gripper_actuator="gripper",
    finger_joints=("left_finger", "right_finger"),
    finger_bodies=("wx_left_finger_link", "wx_right_finger_link"),
    pad_geoms=("left_pad", "right_pad"),
    gripper_open=0.022,  # one pad's travel from the centre (m)
    max_delta_pos=0.05,
    max_delta_rot=0.25,
    workspace_low=(0.10, -0.32, 0.005),
    workspace_high=(0.55, 0.32, 0.40),
)

# Top-down grasp orientation: the gripper's approach axis (its x) points down, fingers along y.
TOP_DOWN = Rotation.from_euler("y", np.pi / 2)
HOME_POS = np.array([0.25, 0.0, 0.22])
HOME_Q_GUESS = np.array([0.0, -0.2, 0.2, 0.0, 1.6, 0.0])
