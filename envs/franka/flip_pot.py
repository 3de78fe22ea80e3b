"""``CrossFormer/Franka-FlipPot-v0``: "flip the pot upright" (language task)."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.base import Evaluation
from crossformer_bench.envs.franka.tabletop import FrankaTabletopEnv
from crossformer_bench.envs.tabletop import sample_positions

POT_APOTHEM = 0.06  # axis to the middle of a wall segment (m)
POT_WALL = 0.004  # half thickness of the wall
POT_HALF_HEIGHT = 0.08  # the wall runs 0..0.16 m along the pot's axis
POT_SEGMENTS = 12
LYING_Z = POT_APOTHEM + POT_WALL  # height of the axis when the pot lies on a wall segment
UPRIGHT_COS = np.cos(np.deg2rad(15.0))  # the axis within 15 degrees of vertical
TIPPED_COS = np.cos(np.deg2rad(45.0))
POT_DESK_FRICTION = [0.4, 0.4, 0.01, 0.0005, 0.0005]  # pot on desk: sliding, torsional, rolling
# The pot's centre is drawn in this box, POT_REACH (m) from the robot's base; its opening faces
# sideways, OPENING_TURN_DEG to the left or right of the direction away from the base.
POT_LOW = np.array([0.38, -0.25])
POT_HIGH = np.array([0.62, 0.25])
POT_REACH = (0.45, 0.62)
OPENING_TURN_DEG = (90.0, 120.0)


def lying_rotation(yaw: float) -> Rotation:
    """Orientation of the pot lying on wall segment 0, its opening facing ``yaw``."""
    u = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    v = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return Rotation.from_matrix(np.column_stack([[0.0, 0.0, -1.0], v, u]))


class FrankaFlipPotEnv(FrankaTabletopEnv):
    """Flip the pot upright.

    ## Description
    A 12-sided metal cooking pot (20 cm across, 16 cm deep, open top, 0.5 kg) lies on its side on
    the desk, its opening facing sideways, at a seeded random position and heading (see Starting
    State). The instruction is "flip the pot upright". The pot slides on the desk (friction 0.4):
    a blind sweep of the arm pushes it away rather than tipping it up, so the hand must enter the
    opening where it faces. The shared Franka docstring (``FrankaTabletopEnv``) documents the
    spaces.

    ## Success
    Strict: the pot's axis is within 15 degrees of vertical with the opening up, the pot is at
    rest and no finger touches it. Partial success: the pot has been tipped past 45 degrees.

    ## Starting State
    Arm at its home pose, gripper open; the pot's centre uniform at x in [0.38, 0.62] m, y in
    [-0.25, 0.25] m and 0.45 to 0.62 m from the robot's base (where the Panda enters the opening
    with a horizontal hand and swings the pot up within its workspace); the opening faces 90 to
    120 degrees to the left or right (the variant says which) of the direction away from the
    base, so it faces across the desk, a little toward the robot; settled for 0.3 s.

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
            mass=0.032,
        )
        # Metal on the desk slides more easily than the shared props (friction 1); an explicit
        # pair overrides only the pot-desk contacts, so the fingers still grip as before.
        for geom in spec.body("pot").geoms:
            spec.add_pair(
                geomname1=geom.name, geomname2="table", condim=4, friction=POT_DESK_FRICTION
            )
        return spec

    def variants(self) -> tuple[str, ...]:
        """Which way, seen from the robot, the pot's opening faces."""
        return ("opening facing left", "opening facing right")

    def _layout(self, rng: np.random.Generator) -> None:
        (xy,) = sample_positions(rng, 1, POT_LOW, POT_HIGH, POT_REACH, lambda i, j: 0.0)
        if self.requested_variant is None:
            side = rng.choice([-1.0, 1.0])
        else:
            side = 1.0 if self.requested_variant == "opening facing left" else -1.0
        self.variant = "opening facing left" if side > 0 else "opening facing right"
        yaw = np.arctan2(xy[1], xy[0]) + side * np.deg2rad(rng.uniform(*OPENING_TURN_DEG))
        self.set_body_pose("pot", np.r_[xy, LYING_Z], rot=lying_rotation(yaw))

    def _reset_task(self) -> None:
        self._tipped_ever = False

    def pot_axis(self) -> np.ndarray:
        """The pot's axis in the world, read off MuJoCo's rotation matrix (a ``Rotation`` built
        each step cost about 6% of the control step)."""
        return self.data.xmat[self.model.body("pot").id].reshape(3, 3)[:, 2].copy()

    def _evaluate(self) -> Evaluation:
        up = float(self.pot_axis()[2])
        self._tipped_ever |= bool(up > TIPPED_COS)
        success = up > UPRIGHT_COS and self.at_rest("pot") and self.released("pot")
        return self.success_evaluation(success, pot_up_cos=up, partial_success=self._tipped_ever)

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.franka.expert import FlipPotExpert

        return FlipPotExpert(self, noise=noise)
