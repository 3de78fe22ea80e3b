"""``CrossFormer/WidowX-MushroomInPot-v0``: put the mushroom in the pot (goal-image task)."""

from __future__ import annotations

import mujoco
import numpy as np

from crossformer_bench.envs.widowx.tabletop import PickPlacePlan, WidowXTabletopEnv

POT_RADIUS = 0.068
POT_WALL_HALF_HEIGHT = 0.03
POT_RIM = 0.003 + 2 * POT_WALL_HALF_HEIGHT  # rim height above the counter
POT_FLOOR = 0.006
IN_POT_RADIUS = 0.055
MUSHROOM_Z = 0.012  # stem half height: the origin's height when standing
CAP_CENTRE = 0.019  # centre of the cap's gripping band above the mushroom's origin


class WidowXMushroomInPotEnv(WidowXTabletopEnv):
    """Put the mushroom in the pot (task given as a goal image).

    ## Description
    A toy mushroom (stem and cap) stands on the counter and a metal pot with two handles sits
    elsewhere, both at random positions, with distractors. The task is a goal image: the same
    scene with the mushroom in the pot, rendered at reset (``info["task"]["image_primary"]``).
    The shared tabletop docstring (``WidowXTabletopEnv``) documents spaces, rewards and info.

    ## Success
    Strict: the mushroom's origin lies within 5.5 cm of the pot's axis (the pot is 6.8 cm in
    radius) and below its rim, it touches the pot and not the counter, no finger touches it and
    it is at rest. Partial success: the mushroom was grasped off the table.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/WidowX-MushroomInPot-v0"
    xml_file = "mushroom_in_pot.xml"
    object_body = "mushroom"
    target_body = "pot"
    object_clearance = 0.06
    target_clearance = 0.115
    object_z = MUSHROOM_Z
    target_z = 0.003

    def _build_spec(self) -> mujoco.MjSpec:
        spec = super()._build_spec()
        self.add_ring(
            spec,
            "pot",
            "pot_wall",
            POT_RADIUS,
            POT_WALL_HALF_HEIGHT,
            POT_WALL_HALF_HEIGHT,
            (0.6, 0.62, 0.66, 1.0),
        )
        return spec

    def plan(self) -> PickPlacePlan:
        pos = self.body_pos("mushroom")
        grasp = pos + np.array([0.0, 0.0, CAP_CENTRE + 0.012])
        place = np.r_[self.body_pos("pot")[:2], POT_RIM + CAP_CENTRE + 0.012 + MUSHROOM_Z + 0.015]
        return PickPlacePlan(grasp_pos=grasp, grasp_yaw=None, place_pos=place)

    def _solved_object_pose(self) -> tuple[np.ndarray, float]:
        return np.r_[self.body_pos("pot")[:2], POT_FLOOR + MUSHROOM_Z + 0.002], 0.0

    def _placed(self) -> bool:
        m, p = self.body_pos("mushroom"), self.body_pos("pot")
        inside = np.linalg.norm(m[:2] - p[:2]) < IN_POT_RADIUS and m[2] < POT_RIM
        return bool(inside and self.touching("mushroom", "pot") and not self.on_table("mushroom"))
