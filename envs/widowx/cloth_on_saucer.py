"""``CrossFormer/WidowX-ClothOnSaucer-v0``: put the cloth on the saucer (goal-image task)."""

from __future__ import annotations

import numpy as np

from crossformer_bench.envs.widowx.tabletop import PickPlacePlan, WidowXTabletopEnv

CLOTH_Z = 0.003  # sheet half thickness: the cloth's origin height when lying on the counter
FOLD_Z = 0.009  # fold axis above the cloth's origin
SAUCER_TOP = 0.012
ON_SAUCER_RADIUS = 0.03


class WidowXClothOnSaucerEnv(WidowXTabletopEnv):
    """Put the cloth on the saucer (task given as a goal image).

    ## Description
    A dish cloth with a bunched fold and a saucer lie on the counter at random positions and yaws,
    with distractors. The task is a goal image of the same scene with the cloth on the saucer,
    rendered at reset (``info["task"]["image_primary"]``). The cloth is one rigid body (a
    stand-in for a deformable cloth), grasped by its fold. The shared tabletop docstring
    (``WidowXTabletopEnv``) documents spaces, rewards and info.

    ## Success
    Strict: the cloth's centre lies within 3 cm of the saucer's centre, the cloth touches the
    saucer and not the counter (an off-centre cloth tips onto the counter and fails), no finger
    touches it and it is at rest. Partial success: the cloth was grasped off the table.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/WidowX-ClothOnSaucer-v0"
    xml_file = "cloth_on_saucer.xml"
    object_body = "cloth"
    target_body = "saucer"
    object_clearance = 0.1
    target_clearance = 0.08
    object_z = CLOTH_Z
    target_z = 0.006

    def plan(self) -> PickPlacePlan:
        grasp = self.body_pos("cloth") + np.array([0.0, 0.0, FOLD_Z + 0.014])
        place = np.r_[self.body_pos("saucer")[:2], SAUCER_TOP + CLOTH_Z + FOLD_Z + 0.014 + 0.01]
        yaw = self.body_yaw("cloth") - np.pi / 2
        return PickPlacePlan(grasp_pos=grasp, grasp_yaw=yaw, place_pos=place)

    def _solved_object_pose(self) -> tuple[np.ndarray, float]:
        return np.r_[self.body_pos("saucer")[:2], SAUCER_TOP + CLOTH_Z + 0.001], 0.0

    def _placed(self) -> bool:
        d = np.linalg.norm(self.body_pos("cloth")[:2] - self.body_pos("saucer")[:2])
        return bool(
            d < ON_SAUCER_RADIUS and self.touching("cloth", "saucer") and not self.on_table("cloth")
        )
