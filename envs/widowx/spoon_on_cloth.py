"""``CrossFormer/WidowX-SpoonOnCloth-v0``: "put the spoon on the cloth" (language task)."""

from __future__ import annotations

import numpy as np

from crossformer_bench.envs.widowx.tabletop import PickPlacePlan, WidowXTabletopEnv

CLOTH_HALF = 0.065
SPOON_GRASP_X = -0.02  # along the handle, from the spoon's origin
SPOON_Z = 0.007
CLOTH_Z = 0.003


class WidowXSpoonOnClothEnv(WidowXTabletopEnv):
    """Put the spoon on the cloth.

    ## Description
    A metal spoon (handle capsule and bowl) and a blue dish cloth lie on the counter at random
    positions and yaws, with distractors. The instruction is "put the spoon on the cloth".
    The shared tabletop docstring (``WidowXTabletopEnv``) documents spaces, rewards and info.

    ## Success
    Strict: the spoon's centre of mass lies over the cloth (inside its square, in the cloth's
    frame), the spoon touches the cloth (its tip may overhang the edge, as a real spoon on a dish
    cloth does), no finger touches the spoon and it is at rest. Partial success
    (``info["partial_success"]``): the spoon was grasped off the table.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/WidowX-SpoonOnCloth-v0"
    xml_file = "spoon_on_cloth.xml"
    object_body = "spoon"
    target_body = "cloth"
    object_clearance = 0.07
    target_clearance = 0.09
    object_z = SPOON_Z
    target_z = CLOTH_Z

    def plan(self) -> PickPlacePlan:
        return self.plan_across_long_axis(
            SPOON_GRASP_X, 0.013, CLOTH_Z + 0.006 + SPOON_Z + 0.013 + 0.01
        )

    def _solved_object_pose(self) -> tuple[np.ndarray, float]:
        return self.body_pos("cloth") + np.array([0.0, 0.0, 0.006 + SPOON_Z + 0.002]), 0.0

    def _placed(self) -> bool:
        com = self.body_frame_offset("cloth", self.body_pos("spoon"))
        over = bool(np.all(np.abs(com[:2]) < CLOTH_HALF))
        return over and self.touching("spoon", "cloth")
