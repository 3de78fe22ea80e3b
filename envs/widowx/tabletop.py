"""The WidowX toy-kitchen tabletop: what all four WidowX tasks share.

A task subclass names its XML, the object to move and the target, samples a layout, says what a
solved scene looks like and decides success. The expert (``expert.py``) reads the same
``PickPlacePlan`` the task describes, so a task states its geometry once.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np

from crossformer_bench.envs.tabletop import ArmTabletopEnv, PickPlaceTask, sample_positions
from crossformer_bench.envs.widowx import robot as wx

XML_DIR = Path(__file__).parent / "xmls"
DISTRACTORS = ("distractor_can", "distractor_block", "distractor_sponge", "distractor_ball")
DISTRACTOR_RADIUS = 0.035
PARK = np.array([-3.0, 0.0, -0.7])
# Objects are laid out in this box, within REACH of the base: the WidowX reaches about 0.47 m
# with the gripper pointing down at the carry height.
LAYOUT_LOW = np.array([0.2, -0.2])
LAYOUT_HIGH = np.array([0.44, 0.2])
REACH = 0.44
CARRY_CLEARANCE = 0.10


@dataclass(frozen=True)
class PickPlacePlan:
    """Where the expert grasps and releases, in world coordinates (what a task knows of itself).

    ``grasp_pos``/``grasp_yaw``: TCP position and gripper yaw for the grasp (``None``: any yaw,
    for round objects). ``place_pos``: TCP position at release.
    """

    grasp_pos: np.ndarray
    grasp_yaw: float | None
    place_pos: np.ndarray

    @property
    def carry_height(self) -> float:
        """TCP height while transporting: the held object's underside (it was grasped resting on
        the counter) then clears the tallest distractor (7 cm) by 3 cm."""
        return float(max(self.place_pos[2], self.grasp_pos[2] + CARRY_CLEARANCE))


class WidowXTabletopEnv(PickPlaceTask, ArmTabletopEnv):
    """WidowX 250 S in a Bridge-like toy kitchen (see each task's docstring for the task itself).

    ## Action Space
    ``Box(7,)``, float32, Bridge's delta end-effector action at 5 Hz (one step = 0.2 s):

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0-2 | TCP translation dx, dy, dz (robot base frame) | -0.05 | 0.05 | m |
    | 3-5 | TCP rotation droll, dpitch, dyaw (base frame, extrinsic) | -0.25 | 0.25 | rad |
    | 6 | gripper opening, absolute (0 closed, 1 open) | 0 | 1 | fraction |

    The commanded TCP stays in the box ``robot.WIDOWX.workspace_low``..``workspace_high``; joint
    targets come from damped-least-squares IK and drive position actuators (gravity compensated).

    ## Observation Space
    ``Dict(image_primary=Box(0, 255, (H, W, 3), uint8))``: the over-the-shoulder camera, at
    ``image_size`` (default 128x128). The task is not in the observation: ``reset`` returns it as
    ``info["task"]`` (``language_instruction`` for language tasks, ``image_primary`` goal image of
    the solved scene for goal-image tasks), because a Text observation is garbled by
    ``AsyncVectorEnv``'s shared memory.

    ## Rewards
    Sparse: ``reward_success`` = 1 on the step the task is solved (the episode then terminates).

    ## Starting State
    Arm at its home pose above the counter with the gripper open; the task objects and one or two
    distractors (can, block, sponge, ball; the variant names them) at seeded random positions and
    yaws, settled for 0.3 s. Positions are uniform in ``LAYOUT_LOW``..``LAYOUT_HIGH`` (x in
    [0.2, 0.44] m, y in [-0.2, 0.2] m), within ``REACH`` (0.44 m) of the base and each two apart
    by at least the sum of their clearance radii (``sample_positions``); yaws are uniform in
    [-pi, pi].

    ## Episode End
    Terminates on success; truncates at the time limit (60 steps, 12 s) or when physics diverges
    (``info["diverged"]``).

    ## Info
    ``is_success`` (strict success, see the task), ``score`` (1.0 once successful), ``grasped``
    (the object is held by both pads off the table now), ``partial_success`` (it has been grasped
    during the episode), ``tcp_pos``, ``gripper_opening``.

    ## Arguments
    ``image_size`` (int or (h, w)), ``render_mode`` ("rgb_array"), ``render_size``,
    ``num_distractors`` ((min, max) distractors per episode).
    """

    xml_dir = XML_DIR
    arm_spec = wx.WIDOWX
    top_down = wx.TOP_DOWN
    home_pos = wx.HOME_POS
    home_q_guess = wx.HOME_Q_GUESS
    object_body: str = ""
    target_body: str = ""
    object_clearance: float = 0.06  # min distance of the object's centre from other things
    target_clearance: float = 0.08
    object_z: float = 0.02  # origin heights when resting on the counter
    target_z: float = 0.01

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
        num_distractors: tuple[int, int] = (1, 2),
    ):
        lo, hi = num_distractors
        if not 0 <= lo <= hi <= len(DISTRACTORS):
            raise ValueError(
                f"num_distractors must be (min, max) with 0 <= min <= max <= {len(DISTRACTORS)}, "
                f"got {num_distractors!r}"
            )
        self.num_distractors = (int(lo), int(hi))
        super().__init__(image_size, render_mode, render_size)

    # ----- layout ----------------------------------------------------------------------------
    def variants(self) -> tuple[str, ...]:
        """The distractor sets an episode can draw, e.g. ``"distractor_can+distractor_ball"``
        (``"none"`` for an empty one)."""
        lo, hi = self.num_distractors
        sets = (c for n in range(lo, hi + 1) for c in combinations(DISTRACTORS, n))
        return tuple("+".join(c) or "none" for c in sets)

    def _layout(self, rng: np.random.Generator) -> None:
        """Place object, target and distractors (task subclasses set their z and yaw ranges)."""
        if self.requested_variant is None:
            n = int(rng.integers(self.num_distractors[0], self.num_distractors[1] + 1))
            chosen = rng.choice(len(DISTRACTORS), size=n, replace=False)
        else:
            names = [] if self.requested_variant == "none" else self.requested_variant.split("+")
            chosen = np.array([DISTRACTORS.index(d) for d in names], dtype=int)
            n = len(chosen)
        self.variant = "+".join(DISTRACTORS[i] for i in sorted(chosen)) or "none"
        radii = [self.object_clearance, self.target_clearance] + [DISTRACTOR_RADIUS] * n
        pts = sample_positions(
            rng, len(radii), LAYOUT_LOW, LAYOUT_HIGH, (0.0, REACH), lambda i, j: radii[i] + radii[j]
        )
        self.set_body_pose(
            self.object_body, np.r_[pts[0], self.object_z], rng.uniform(-np.pi, np.pi)
        )
        self.set_body_pose(
            self.target_body, np.r_[pts[1], self.target_z], rng.uniform(-np.pi, np.pi)
        )
        for i, name in enumerate(DISTRACTORS):
            if i in chosen:
                k = 2 + int(np.flatnonzero(chosen == i)[0])
                self.set_body_pose(name, np.r_[pts[k], 0.04], rng.uniform(-np.pi, np.pi))
            else:
                self.set_body_pose(name, PARK + np.array([0.0, 0.5 * i, 0.0]))

    def _solved_scene(self) -> None:
        pos, yaw = self._solved_object_pose()
        self.set_body_pose(self.object_body, pos, yaw)

    # ----- task hooks ------------------------------------------------------------------------
    def _solved_object_pose(self) -> tuple[np.ndarray, float]:
        """Where the object rests in the solved scene (for the goal image)."""
        raise NotImplementedError

    def plan(self) -> PickPlacePlan:
        """The grasp and release poses for the current state (read by the expert)."""
        raise NotImplementedError

    def plan_across_long_axis(
        self, grasp_offset: float, grasp_height: float, place_z: float
    ) -> PickPlacePlan:
        """Plan for a long object (its x axis): grasp across it ``grasp_offset`` along the axis
        from its origin and ``grasp_height`` above it; release with its origin over the target."""
        yaw = self.body_yaw(self.object_body)
        offset = grasp_offset * np.array([np.cos(yaw), np.sin(yaw), 0.0])
        grasp = self.body_pos(self.object_body) + offset + np.array([0.0, 0.0, grasp_height])
        place = np.r_[(self.body_pos(self.target_body) + offset)[:2], place_z]
        return PickPlacePlan(grasp_pos=grasp, grasp_yaw=yaw, place_pos=place)
