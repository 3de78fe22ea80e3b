"""``CrossFormer/ALOHA-CutSushi-v0``: "use the knife to cut the sushi" (language task)."""

from __future__ import annotations

import math

import numpy as np

from crossformer_bench.envs.aloha.bimanual import AlohaBimanualEnv, sample_poses
from crossformer_bench.envs.base import Evaluation

HALF = 0.0175  # each half's half length along the roll
SUSHI_Z = 0.012 + 0.018  # resting on the board
BOARD_TOP = 0.012
KNIFE_Z = 0.055  # the knife's origin when its blade stands on the desk in the block
BLADE_HALF = np.array([0.03, 0.001, 0.035])
BLADE_POS = np.array([0.0, 0.0, -0.02])  # blade centre in the knife's frame
CUT_PLANE_TOL = 0.008  # the blade within 8 mm of the roll's middle plane
CUT_ANGLE_COS = np.cos(np.deg2rad(25.0))  # and within 25 degrees of parallel to it
CUT_DEPTH = 0.004  # its edge down to within 4 mm of the board
# The blade's edge lies at most this far below the knife's origin, however it is turned (its
# centre's offset plus its half extents; 1e-6 m covers the rotation's round-off): a knife whose
# origin is higher than this above the cutting height cannot cut.
BLADE_REACH = float(np.linalg.norm(BLADE_POS) + BLADE_HALF.sum()) + 1e-6
# MuJoCo's rotation matrix and scipy's orthonormalised one differ by about 1e-16 an entry, which
# moves the cut test's quantities by far less than this.
CUT_TEST_MARGIN = 1e-9
_BLADE_POS, _BLADE_HALF = BLADE_POS.tolist(), BLADE_HALF.tolist()  # for the Python-float screen
_CUT_ANGLE_COS = float(CUT_ANGLE_COS)
_ACROSS_MAX, _EDGE_MAX = float(BLADE_HALF[0] - 0.01), BOARD_TOP + CUT_DEPTH
BOARD_Z = 0.006
# Drawn per episode (m, rad; table frame, origin midway between the arms): the board's centre
# and heading, the knife block's (nearer the right arm), and the roll's place on the board (its
# centre from the board's, in the board's frame) and heading relative to the board.
BOARD_LOW, BOARD_HIGH, BOARD_YAW = np.array([-0.03, -0.02]), np.array([0.07, 0.12]), (-0.4, 0.4)
BLOCK_LOW, BLOCK_HIGH, BLOCK_YAW = np.array([0.12, -0.2]), np.array([0.26, -0.04]), (-0.5, 0.5)
SUSHI_ON_BOARD = np.array([0.04, 0.025])  # +- this from the board's centre
SUSHI_YAW = (-0.5, 0.5)
BOARD_BLOCK_GAP = 0.21  # centre to centre


class AlohaCutSushiEnv(AlohaBimanualEnv):
    """Use the knife to cut the sushi.

    ## Description
    A sushi roll piece (rice and nori, 3.5 cm long) lies on a cutting board between the arms;
    a knife stands blade-down in a knife block nearer the right arm. The robot has to draw the
    knife, turn its blade across the roll and bring it down through the roll to the board. The
    roll is two halves held together until the cut; a cut is decided geometrically, as the blade
    does not collide with the roll: the blade's plane within 8 mm of the roll's middle and within
    25 degrees of parallel to it, across the roll, and its edge down to within 4 mm of the board.
    A blade brought down beside the roll (a near miss) does not cut. Positions and headings are
    drawn from the seed (see Starting State). The instruction is "use the knife to cut the
    sushi". The shared ``AlohaBimanualEnv`` docstring documents the spaces.

    ## Success
    The roll is cut (its halves are released from each other) and the knife is still held.
    Stages in ``info``: ``knife_grasped``, ``knife_drawn`` (lifted out of the block), ``cut``;
    ``partial_success`` is ``knife_drawn``.

    ## Starting State
    Both arms at home, grippers open. Uniform draws (table frame: origin midway between the arm
    bases, +x toward the right arm): the board's centre at x in [-0.03, 0.07] m, y in
    [-0.02, 0.12] m, heading in [-0.4, 0.4] rad; the roll's centre within +-4 cm along and
    +-2.5 cm across the board from its centre, heading within +-0.5 rad of the board's; the knife
    block's centre at x in [0.12, 0.26] m, y in [-0.2, -0.04] m, heading in [-0.5, 0.5] rad, at
    least 21 cm from the board's centre. The roll stays where the right arm reaches over it
    (x >= -0.09 m); settled for 0.3 s.

    ## Episode End
    Terminates on success; truncates at the time limit (400 steps, 20 s) or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/ALOHA-CutSushi-v0"
    xml_file = "cut_sushi.xml"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._whole = self.model.eq("sushi_whole").id
        self._knife = self.model.body("knife").id
        self._sushi_a, self._sushi_b = self.model.body("sushi_a").id, self.model.body("sushi_b").id

    def _layout(self, rng: np.random.Generator) -> None:
        (board, board_yaw), (block, block_yaw), (offset, sushi_yaw) = sample_poses(
            rng,
            np.array([BOARD_LOW, BLOCK_LOW, -SUSHI_ON_BOARD]),
            np.array([BOARD_HIGH, BLOCK_HIGH, SUSHI_ON_BOARD]),
            np.array([BOARD_YAW, BLOCK_YAW, SUSHI_YAW]),
            gap=lambda i, j: BOARD_BLOCK_GAP if {i, j} == {0, 1} else 0.0,
        )
        self.set_mocap_pose("board", np.r_[board, BOARD_Z], board_yaw)
        c, s = np.cos(board_yaw), np.sin(board_yaw)
        centre = np.r_[board + np.array([[c, -s], [s, c]]) @ offset, SUSHI_Z]
        yaw = board_yaw + sushi_yaw
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        self.set_body_pose("sushi_a", centre - HALF * axis, yaw)
        self.set_body_pose("sushi_b", centre + HALF * axis, yaw)
        self.set_mocap_pose("knife_block", np.r_[block, 0.03], block_yaw)
        self.set_body_pose("knife", np.r_[block, KNIFE_Z], block_yaw)

    def _reset_task(self) -> None:
        self._stages = {"knife_grasped": False, "knife_drawn": False, "cut": False}

    def blade_cuts(self) -> bool:
        """Whether the blade, where it is now, cuts through the roll's middle plane.

        The test is on the knife's rotation as scipy's ``Rotation`` gives it (orthonormalised).
        It runs every physics step, so it is first decided on MuJoCo's own matrix, which differs
        from that in the last bits only: where every tested quantity is farther than
        ``CUT_TEST_MARGIN`` from its threshold the two agree, and only nearer is the rotation
        built. A knife held high cannot cut and answers at once."""
        if self.data.xpos[self._knife, 2] - BLADE_REACH >= BOARD_TOP + CUT_DEPTH:
            return False
        cuts, margin = self._cut_screen()
        if margin > CUT_TEST_MARGIN:
            return cuts
        return self._cut_test(self.body_rot("knife").as_matrix())[0]

    def _cut_screen(self) -> tuple[bool, float]:
        """``_cut_test`` on MuJoCo's matrix, written on Python floats (numpy's calls on 3-vectors
        cost 40 us a physics step): its quantities differ from numpy's in the last bits only,
        far below ``CUT_TEST_MARGIN``, so where its margin clears that, so does the exact test."""
        d = self.data
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = d.xmat[self._knife].tolist()
        kx, ky, kz = d.xpos[self._knife].tolist()
        ax, ay, az = d.xpos[self._sushi_a].tolist()
        bx, by, bz = d.xpos[self._sushi_b].tolist()
        px, py, pz = _BLADE_POS
        hx, hy, hz = _BLADE_HALF
        cx = kx + r00 * px + r01 * py + r02 * pz  # the blade's centre
        cy = ky + r10 * px + r11 * py + r12 * pz
        cz = kz + r20 * px + r21 * py + r22 * pz
        edge_z = cz - (abs(r20) * hx + abs(r21) * hy + abs(r22) * hz)
        n = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
        ux, uy, uz = (bx - ax) / n, (by - ay) / n, (bz - az) / n  # the roll's axis
        vx, vy, vz = cx - (ax + bx) / 2, cy - (ay + by) / 2, cz - (az + bz) / 2
        along_xy = vx * ux + vy * uy
        across = math.hypot(vx - ux * along_xy, vy - uy * along_xy)
        tests = (  # (quantity, threshold, whether it must be below), as in ``_cut_test``
            (abs(vx * ux + vy * uy + vz * uz), CUT_PLANE_TOL, True),
            (abs(r01 * ux + r11 * uy + r21 * uz), _CUT_ANGLE_COS, False),
            (across, _ACROSS_MAX, True),
            (edge_z, _EDGE_MAX, True),
        )
        cuts = all(q < t if below else q > t for q, t, below in tests)
        return cuts, min(abs(q - t) for q, t, _ in tests)

    def _cut_test(self, knife: np.ndarray) -> tuple[bool, float]:
        """The cut test for the knife's rotation matrix ``knife``, and how near the nearest of
        its four quantities lies to its threshold."""
        d = self.data
        blade_centre = d.xpos[self._knife] + knife @ BLADE_POS
        edge_z = blade_centre[2] - np.abs(knife[2]) @ BLADE_HALF
        a, b = d.xpos[self._sushi_a], d.xpos[self._sushi_b]
        middle, axis = (a + b) / 2, (b - a) / np.linalg.norm(b - a)
        normal = knife[:, 1]  # the blade is thin along the knife's y
        across = np.linalg.norm(
            (blade_centre - middle)[:2] - axis[:2] * ((blade_centre - middle)[:2] @ axis[:2])
        )
        tests = (  # (quantity, threshold, whether it must be below)
            (abs((blade_centre - middle) @ axis), CUT_PLANE_TOL, True),
            (abs(normal @ axis), CUT_ANGLE_COS, False),
            (across, BLADE_HALF[0] - 0.01, True),
            (edge_z, BOARD_TOP + CUT_DEPTH, True),
        )
        cuts = all(q < t if below else q > t for q, t, below in tests)
        return bool(cuts), float(min(abs(q - t) for q, t, _ in tests))

    def _after_substep(self) -> None:
        if self.data.eq_active[self._whole] and self.blade_cuts():
            self.data.eq_active[self._whole] = 0

    def _evaluate(self) -> Evaluation:
        st = self._stages
        held = self.held_by("right", "knife")
        st["knife_grasped"] |= bool(held)
        st["knife_drawn"] |= bool(held and self.body_pos("knife")[2] > KNIFE_Z + 0.07)
        st["cut"] |= not bool(self.data.eq_active[self._whole])
        success = st["cut"] and held
        return self.success_evaluation(success, **st, partial_success=st["knife_drawn"])

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.aloha.expert import CutSushiExpert

        return CutSushiExpert(self, noise=noise)
