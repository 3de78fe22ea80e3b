"""``CrossFormer/XArm-MoveNear-v0``: "move the <object> near the <object>" with an xArm 6."""

from __future__ import annotations

from itertools import combinations, permutations
from typing import Any

import mujoco
import numpy as np

from crossformer_bench.envs.base import Evaluation
from crossformer_bench.envs.tabletop import ArmTabletopEnv, PickPlaceTask, sample_positions
from crossformer_bench.envs.widowx.tabletop import PickPlacePlan
from crossformer_bench.envs.xarm import robot as xr
from crossformer_bench.spec import LANGUAGE_INSTRUCTION

# name -> (words in the instruction, resting centre height, footprint radius, whether the grasp
# yaw follows the object's yaw (boxes) or is free (round objects)).
OBJECTS: dict[str, tuple[str, float, float, bool]] = {
    "coke_can": ("coke can", 0.055, 0.03, False),
    "apple": ("green apple", 0.032, 0.032, False),
    "sponge": ("blue sponge", 0.02, 0.045, True),
    "orange": ("orange", 0.033, 0.033, False),
}
DEFAULT_PAIR = ("coke_can", "apple")  # the spec row's "move the coke can near the green apple"
PARK = np.array([-3.0, 0.0, -0.7])
CLEARANCE = 0.16  # between the centres of two objects at the start
NEAR = 0.13  # success: the object's centre is within this distance of the target's (xy)
PLACE_GAP = 0.015  # the expert releases the object this far from touching the target
RELEASE_DROP = 0.01  # the object's underside is this far above the counter at release
LAYOUT_LOW = np.array([0.28, -0.3])
LAYOUT_HIGH = np.array([0.62, 0.3])
REACH = (0.3, 0.64)  # m from the base: the xArm reaches the counter top top-down here


class XArmMoveNearEnv(PickPlaceTask, ArmTabletopEnv):
    """Move one object near another with an xArm 6 (data only).

    ## Description
    Stands in for the paper's "Fractal" training data (RT-1's Google Robot demonstrations, 17% of
    the paper's mixture; "move X near Y" is one of its skills) with a different arm, since the
    Google Robot's description is not available offline. A coke can, a green apple and one or
    two distractors (a blue sponge, an orange) stand on an office counter at seeded random
    positions and yaws. The instruction (``info["task"]`` ``language_instruction``) is the spec
    row's, "move the coke can near the green apple"; with ``random_task=True`` the object and the
    target are drawn per seed from all four, "move the <object> near the <target>". The env is
    not part of the paper's evaluation table (``data_only=True``): it exists so the data
    generators can record a Fractal-like dataset.

    ## Robot
    The xArm 6 with the xArm gripper (kinematics, limits and masses converted once from
    pybullet_data's ``xarm/xarm6_with_gripper.urdf``, meshes in ``assets/xarm6``; the gripper's
    linkage joints are coupled by equality constraints as its URDF mimic tags say), driven by
    gravity-compensated position actuators through damped-least-squares IK.

    ## Action Space
    ``Box(7,)``, float32, delta end-effector action at 3 Hz (Fractal's rate, one step = 1/3 s),
    the same semantics as the WidowX and Franka envs:

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0-2 | TCP translation dx, dy, dz (robot base frame) | -0.06 | 0.06 | m |
    | 3-5 | TCP rotation droll, dpitch, dyaw (base frame, extrinsic) | -0.3 | 0.3 | rad |
    | 6 | gripper opening, absolute (0 closed, 1 open) | 0 | 1 | fraction |

    The commanded TCP stays in the box ``robot.XARM.workspace_low``..``workspace_high``.

    ## Observation Space
    ``Dict(image_primary=Box(0, 255, (H, W, 3), uint8))``: a camera at the height of the Google
    robot's head, behind the arm, looking down at the counter, at ``image_size`` (default
    128x128). The task travels in the reset ``info["task"]``, not in the observation.

    ## Rewards
    Sparse: ``reward_success`` = 1 on the step the task is solved (the episode then terminates).

    ## Success
    Strict: the object's centre is within 13 cm of the target's (xy), it stands on the counter
    (touching it, not resting on the target), no finger touches it and it is at rest. Partial
    success: it was grasped off the counter.

    ## Starting State
    Arm at its home pose above the counter, gripper open; the objects at seeded random positions
    (at least 16 cm apart, all within reach) and yaws, settled for 0.3 s.

    ## Episode End
    Terminates on success; truncates at the time limit (50 steps, about 17 s) or when physics
    diverges (``info["diverged"]``).

    ## Info
    ``is_success``, ``score`` (1.0 once successful), ``grasped``, ``partial_success``, ``near``,
    ``object`` and ``target`` (their bodies), ``tcp_pos``, ``gripper_opening``.

    ## Arguments
    ``image_size`` (int or (h, w)), ``render_mode`` ("rgb_array"), ``render_size``,
    ``random_task`` (draw the object and the target, and so the instruction, per seed).

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/XArm-MoveNear-v0"
    xml_file = "scene.xml"
    arm_spec = xr.XARM
    top_down = xr.TOP_DOWN
    home_pos = xr.HOME_POS
    home_q_guess = xr.HOME_Q_GUESS

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
        random_task: bool = False,
    ):
        self.random_task = bool(random_task)
        super().__init__(image_size, render_mode, render_size)
        self.object_body, self.target_body = DEFAULT_PAIR

    def _build_spec(self) -> mujoco.MjSpec:
        return xr.build_spec(self.xml_file)

    # ----- layout ----------------------------------------------------------------------------
    def variants(self) -> tuple[str, ...]:
        """``"object>target:distractor+..."``: the pair (any ordered pair with ``random_task``,
        else the spec's) and the set of distractors placed beside it (one or more)."""
        names = list(OBJECTS)
        pairs = permutations(names, 2) if self.random_task else [DEFAULT_PAIR]
        out = []
        for obj, target in pairs:
            rest = [n for n in names if n not in (obj, target)]
            for n in range(1, len(rest) + 1):
                out += [f"{obj}>{target}:{'+'.join(c)}" for c in combinations(rest, n)]
        return tuple(out)

    def _layout(self, rng: np.random.Generator) -> None:
        names = list(OBJECTS)
        if self.requested_variant is not None:
            pair, rest = self.requested_variant.split(":")
            placed = [*pair.split(">"), *rest.split("+")]
        else:
            if self.random_task:
                order = [names[i] for i in rng.permutation(len(names))]
            else:  # the spec's pair first, then the distractors in a seeded order
                rest = [n for n in names if n not in DEFAULT_PAIR]
                order = [*DEFAULT_PAIR, *(rest[i] for i in rng.permutation(len(rest)))]
            placed = order[: int(rng.integers(3, len(names) + 1))]
        distractors = sorted(placed[2:], key=names.index)
        self.variant = f"{placed[0]}>{placed[1]}:{'+'.join(distractors)}"
        self.object_body, self.target_body = placed[0], placed[1]
        pts = sample_positions(
            rng, len(placed), LAYOUT_LOW, LAYOUT_HIGH, REACH, lambda i, j: CLEARANCE
        )
        for i, name in enumerate(names):
            if name in placed:
                xy = pts[placed.index(name)]
                self.set_body_pose(name, np.r_[xy, OBJECTS[name][1]], rng.uniform(-np.pi, np.pi))
            else:
                self.set_body_pose(name, PARK + np.array([0.0, 0.5 * i, 0.0]))

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        task = super()._reset_scene(rng)
        obj, target = OBJECTS[self.object_body][0], OBJECTS[self.target_body][0]
        task[LANGUAGE_INSTRUCTION] = f"move the {obj} near the {target}"
        return task

    def _place_xy(self) -> np.ndarray:
        """Where the object goes: beside the target, on the side facing the object's start."""
        target = self.body_pos(self.target_body)[:2]
        away = self.body_pos(self.object_body)[:2] - target
        away /= max(np.linalg.norm(away), 1e-9)
        gap = OBJECTS[self.object_body][2] + OBJECTS[self.target_body][2] + PLACE_GAP
        return target + gap * away

    def _solved_scene(self) -> None:
        z = OBJECTS[self.object_body][1]
        self.set_body_pose(self.object_body, np.r_[self._place_xy(), z + 0.002])

    # ----- the expert's plan -----------------------------------------------------------------
    def plan(self) -> PickPlacePlan:
        """Grasp the object at its centre (across a box's short side); release it beside the
        target, just above the counter."""
        _, z, _, follows_yaw = OBJECTS[self.object_body]
        grasp = self.body_pos(self.object_body)
        place = np.r_[self._place_xy(), z + RELEASE_DROP]
        yaw = self.body_yaw(self.object_body) if follows_yaw else None
        return PickPlacePlan(grasp_pos=grasp, grasp_yaw=yaw, place_pos=place)

    # ----- evaluation ------------------------------------------------------------------------
    def _near(self) -> bool:
        d = np.linalg.norm(
            self.body_pos(self.object_body)[:2] - self.body_pos(self.target_body)[:2]
        )
        return bool(d < NEAR)

    def _evaluate(self) -> Evaluation:
        obj = self.object_body
        grasped = self.grasped(obj)
        self._grasped_ever |= grasped
        near = self._near()
        standing = self.on_table(obj) and not self.touching(obj, self.target_body)
        success = near and standing and self.released(obj) and self.at_rest(obj)
        return self.success_evaluation(
            success, grasped=grasped, partial_success=self._grasped_ever, near=near
        )

    def _step_info(self) -> dict[str, Any]:
        return {**super()._step_info(), "object": self.object_body, "target": self.target_body}
