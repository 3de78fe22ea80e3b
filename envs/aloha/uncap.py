"""``CrossFormer/ALOHA-Uncap-v0``: "uncap the pen" (language task, both arms)."""

from __future__ import annotations

import numpy as np

from crossformer_bench.envs.aloha.bimanual import AlohaBimanualEnv, sample_poses
from crossformer_bench.envs.base import Evaluation

CAP_FIT_OFFSET = 0.05  # the cap's origin on the pen's axis when fitted
FIT_RELEASE = 0.003  # pulled this far along the pen, the friction fit lets go (m)
SEPARATED = 0.03  # success: the cap this far beyond its fitted place (m)
PEN_Z = 0.006
# The pen's origin (the middle of its barrel) is drawn in this box (m), its heading in PEN_YAW
# (rad, 0: the cap toward the right arm): where both arms reach it top-down.
PEN_LOW = np.array([-0.12, -0.16])
PEN_HIGH = np.array([0.08, 0.16])
PEN_YAW = np.array([-0.7, 0.7])


class AlohaUncapEnv(AlohaBimanualEnv):
    """Uncap the pen.

    ## Description
    A pen lies on the table between the arms, roughly along the line joining them, its cap on
    the tip toward the right arm. One arm must hold the pen while the other pulls the cap off:
    the cap sits on a friction fit (a weld that lets go once the cap has been pulled 3 mm along
    the pen; the fit holds against the pen's own weight and against pushes). The pen's position
    and heading are drawn from the seed (see Starting State). The instruction is "uncap the
    pen". The shared ``AlohaBimanualEnv`` docstring documents the spaces.

    ## Success
    The fit has let go, the cap's centre is at least 3 cm beyond its fitted place along the pen,
    and the pen is held by the left gripper off the table. Stages in ``info``: ``pen_grasped``,
    ``cap_grasped``, ``cap_off``; ``partial_success`` is ``cap_off``.

    ## Starting State
    Both arms at home, grippers open; the pen's centre uniform at x in [-0.12, 0.08] m, y in
    [-0.16, 0.16] m (table frame: origin midway between the arm bases, +x toward the right arm),
    its heading uniform in [-0.7, 0.7] rad (0: the cap points at the right arm): the region
    where both arms reach the pen top-down; settled for 0.3 s.

    ## Episode End
    Terminates on success; truncates at the time limit (400 steps, 20 s) or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/ALOHA-Uncap-v0"
    xml_file = "uncap.xml"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._fit = self.model.eq("cap_fit").id

    def _layout(self, rng: np.random.Generator) -> None:
        ((xy, yaw),) = sample_poses(rng, PEN_LOW, PEN_HIGH, PEN_YAW)
        pos = np.r_[xy, PEN_Z]
        self.set_body_pose("pen", pos, yaw)
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        self.set_body_pose("cap", pos + CAP_FIT_OFFSET * axis, yaw)

    def _reset_task(self) -> None:
        self._stages = {"pen_grasped": False, "cap_grasped": False, "cap_off": False}

    def cap_travel(self) -> float:
        """How far the cap is from its fitted place, along the pen's axis (m)."""
        return float(self.body_frame_offset("pen", self.body_pos("cap"))[0] - CAP_FIT_OFFSET)

    def _after_substep(self) -> None:
        if self.data.eq_active[self._fit] and self.cap_travel() > FIT_RELEASE:
            self.data.eq_active[self._fit] = 0

    def _evaluate(self) -> Evaluation:
        pen_held = self.held_by("left", "pen") and not self.on_table("pen")
        st = self._stages
        st["pen_grasped"] |= bool(pen_held)
        st["cap_grasped"] |= bool(self.held_by("right", "cap"))
        st["cap_off"] |= not bool(self.data.eq_active[self._fit])
        success = st["cap_off"] and self.cap_travel() > SEPARATED and pen_held
        return self.success_evaluation(
            success, **st, partial_success=st["cap_off"], cap_travel=self.cap_travel()
        )

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.aloha.expert import UncapExpert

        return UncapExpert(self, noise=noise)
