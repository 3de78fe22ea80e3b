"""The Go1's dimensions, joint layout and standing pose as data (the MJCF in ``xmls/go1.xml``
is built from the same numbers; tests check that they agree).

Numbers follow Unitree's published Go1 model: trunk 0.3762 x 0.0935 x 0.114 m, hip joints at
+-0.1881 m (x) and +-0.04675 m (y) from the trunk centre, the thigh 0.08 m outboard of the hip,
thigh and calf 0.213 m each, about 12.7 kg in all.
"""

from __future__ import annotations

import numpy as np

LEGS = ("FR", "FL", "RR", "RL")  # Unitree's leg order: front right, front left, rear right, ...
JOINTS_PER_LEG = ("hip", "thigh", "calf")
JOINT_NAMES = tuple(f"{leg}_{j}_joint" for leg in LEGS for j in JOINTS_PER_LEG)
ACTUATOR_NAMES = tuple(f"{leg}_{j}" for leg in LEGS for j in JOINTS_PER_LEG)
FOOT_GEOMS = tuple(f"{leg}_foot" for leg in LEGS)

TRUNK_SIZE = (0.3762, 0.0935, 0.114)  # full box dimensions (m)
HIP_OFFSET = (0.1881, 0.04675)  # |x|, |y| of the hip joints from the trunk centre (m)
THIGH_OFFSET = 0.08  # lateral offset of the thigh joint from the hip joint (m)
THIGH_LENGTH = 0.213
CALF_LENGTH = 0.213
FOOT_RADIUS = 0.02
TOTAL_MASS = 12.744  # kg, the MJCF's sum of body masses

# Joint ranges (rad), per leg: hip abduction, thigh, calf (knee).
HIP_RANGE = (-0.863, 0.863)
THIGH_RANGE = (-0.686, 4.501)
CALF_RANGE = (-2.818, -0.888)
JOINT_LOW = np.tile([HIP_RANGE[0], THIGH_RANGE[0], CALF_RANGE[0]], 4).astype(np.float32)
JOINT_HIGH = np.tile([HIP_RANGE[1], THIGH_RANGE[1], CALF_RANGE[1]], 4).astype(np.float32)
TORQUE_LIMIT = np.tile([23.7, 23.7, 35.55], 4)  # N m

KP = 40.0  # position-actuator stiffness (N m / rad); joint damping 1 N m s / rad
STANDING_POSE = np.tile([0.0, 0.9, -1.8], 4)  # joint targets of the standing pose (rad)
STANDING_HEIGHT = 0.27  # trunk height the stance is started at (m)
