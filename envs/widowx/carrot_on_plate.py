"""``CrossFormer/WidowX-CarrotOnPlate-v0``: "put the carrot on the plate" (language task)."""

from __future__ import annotations

import mujoco
import numpy as np

from crossformer_bench.envs.widowx.tabletop import PickPlacePlan, WidowXTabletopEnv

CARROT_Z = 0.012  # carrot body radius: its origin's height when lying on the counter
CARROT_GRASP_X = -0.008  # along the carrot, from its origin
PLATE_TOP = 0.008
PLATE_RADIUS = 0.08
ON_PLATE_RADIUS = 0.065  # the carrot's centre must lie this close to the plate's centre


class WidowXCarrotOnPlateEnv(WidowXTabletopEnv):
    """Put the carrot on the plate.

    ## Description
    A toy carrot and a white plate with a low rim lie on the counter at random positions and yaws,
    with distractors. The instruction is "put the carrot on the plate". The shared tabletop
    docstring (``WidowXTabletopEnv``) documents spaces, rewards and info.

    ## Success
    Strict: the carrot's origin lies within 6.5 cm of the plate's centre (the plate is 16 cm
    across), it touches the plate and not the counter, no finger touches it and it is at rest.
    Partial success: the carrot was grasped off the table.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/WidowX-CarrotOnPlate-v0"
    xml_file = "carrot_on_plate.xml"
    object_body = "carrot"
    target_body = "plate"
    object_clearance = 0.07
    target_clearance = 0.1
    object_z = CARROT_Z
    target_z = 0.004

    def _build_spec(self) -> mujoco.MjSpec:
        spec = super()._build_spec()
        self.add_ring(
            spec, "plate", "plate_rim", PLATE_RADIUS - 0.004, 0.0045, 0.0065, (0.85, 0.85, 0.9, 1.0)
        )
        return spec

    def plan(self) -> PickPlacePlan:
        return self.plan_across_long_axis(
            CARROT_GRASP_X, 0.012, PLATE_TOP + CARROT_Z + 0.012 + 0.01
        )

    def _solved_object_pose(self) -> tuple[np.ndarray, float]:
        pos = self.body_pos("plate")
        return np.r_[pos[:2], PLATE_TOP + CARROT_Z + 0.003], self.body_yaw("plate")

    def _placed(self) -> bool:
        d = np.linalg.norm(self.body_pos("carrot")[:2] - self.body_pos("plate")[:2])
        return bool(
            d < ON_PLATE_RADIUS and self.touching("carrot", "plate") and not self.on_table("carrot")
        )
