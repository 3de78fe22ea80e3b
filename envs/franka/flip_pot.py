"""``CrossFormer/Franka-FlipPot-v0``: "flip the pot upright" (language task)."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.base import Evaluation
from crossformer_bench.envs.franka.tabletop import FrankaTabletopEnv

POT_APOTHEM = 0.06  # axis to the middle of a wall segment (m)
POT_WALL = 0.004  # half thickness of the wall
POT_HALF_HEIGHT = 0.05  # the wall runs 0..0.10 m along the pot's axis
POT_SEGMENTS = 12
LYING_Z = POT_APOTHEM + POT_WALL  # height of the axis when the pot lies on a wall segment
UPRIGHT_COS = np.cos(np.deg2rad(15.0))  # the axis within 15 degrees of vertical
TIPPED_COS = np.cos(np.deg2rad(45.0))
OPENING_TURN_DEG = (10.0, 25.0)  # the opening faces the robot, turned this much to either side


def lying_rotation(yaw: float) -> Rotation:
    """Orientation of the pot lying on wall segment 0, its opening facing ``yaw``."""
    u = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    v = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return Rotation.from_matrix(np.column_stack([[0.0, 0.0, -1.0], v, u]))


class FrankaFlipPotEnv(FrankaTabletopEnv):
    """Flip the pot upright.

    ## Description
    A 12-sided cooking pot (20 cm across, 10 cm deep, open top) lies on its side on the desk, its
    opening facing the robot, at a seeded random position and heading. The instruction is "flip
    the pot upright". The shared Franka docstring (``FrankaTabletopEnv``) documents the spaces.

    ## Success
    Strict: the pot's axis is within 15 degrees of vertical with the opening up, the pot is at
    rest and no finger touches it. Partial success: the pot has been tipped past 45 degrees.

    ## Starting State
    Arm at its home pose, gripper open; the pot at x in [0.58, 0.68] m, y in [-0.1, 0.1] m,
    the opening facing the robot, turned 10 to 25 degrees to either side, settled for 0.3 s.

    ## Episode End
    Terminates on success; truncates at the time limit (300 steps, 20 s) or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Franka-FlipPot-v0"
    xml_file = "flip_pot.xml"

    def _build_spec(self) -> mujoco.MjSpec:
        spec = super()._build_spec()
        self.add_ring(
            spec,
            "pot",
            "pot_wall",
            POT_APOTHEM,
            POT_HALF_HEIGHT,
            POT_HALF_HEIGHT,
            (0.72, 0.16, 0.12, 1.0),
            segments=POT_SEGMENTS,
            thickness=POT_WALL,
            mass=0.02,
        )
        return spec

    def variants(self) -> tuple[str, ...]:
        """Which way the pot's opening is turned from facing the robot."""
        return ("opening turned left", "opening turned right")

    def _layout(self, rng: np.random.Generator) -> None:
        pos = np.array([rng.uniform(0.58, 0.68), rng.uniform(-0.1, 0.1), LYING_Z])
        if self.requested_variant is None:
            side = rng.choice([-1.0, 1.0])
        else:
            side = 1.0 if self.requested_variant == "opening turned left" else -1.0
        self.variant = "opening turned left" if side > 0 else "opening turned right"
        yaw = np.pi + side * np.deg2rad(rng.uniform(*OPENING_TURN_DEG))
        self.set_body_pose("pot", pos, rot=lying_rotation(yaw))

    def _reset_task(self) -> None:
        self._tipped_ever = False

    def pot_axis(self) -> np.ndarray:
        return self.body_rot("pot").as_matrix()[:, 2]

    def _evaluate(self) -> Evaluation:
        up = float(self.pot_axis()[2])
        self._tipped_ever |= bool(up > TIPPED_COS)
        success = up > UPRIGHT_COS and self.at_rest("pot") and self.released("pot")
        return self.success_evaluation(success, pot_up_cos=up, partial_success=self._tipped_ever)

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.franka.experts import FlipPotExpert

        return FlipPotExpert(self, noise=noise)
