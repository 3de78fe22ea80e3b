"""``CrossFormer/Kuka-PickPlace-v0``: "put the <object> in the bin" with a KUKA LBR iiwa."""

from __future__ import annotations

from itertools import combinations
from typing import Any

import mujoco
import numpy as np

from crossformer_bench.envs.kuka import robot as kr
from crossformer_bench.envs.tabletop import ArmTabletopEnv, PickPlaceTask, sample_positions
from crossformer_bench.envs.widowx.tabletop import PickPlacePlan
from crossformer_bench.spec import LANGUAGE_INSTRUCTION

# name -> (words in the instruction, resting centre height, grasp height above the centre,
# whether the grasp yaw follows the object's yaw (boxes) or is free (round objects)).
OBJECTS: dict[str, tuple[str, float, float, bool]] = {
    "block": ("red block", 0.022, 0.0, True),
    "can": ("green can", 0.04, 0.012, False),
    "sponge": ("yellow sponge", 0.02, 0.0, True),
    "ball": ("blue ball", 0.025, 0.0, False),
}
DEFAULT_OBJECT = "block"  # the spec row's instruction: "put the red block in the bin"
PARK = np.array([-3.0, 0.0, -0.7])
BIN_FLOOR_TOP = 0.01  # the bin's floor top above the table when it rests on it
BIN_INNER_HALF = 0.12  # m, half the inner width
BIN_CLEARANCE = 0.2  # an object's centre stays this far from the bin's centre
OBJECT_CLEARANCE = 0.09
RELEASE_DROP = 0.015  # the object's underside is this far above the bin floor at release
# Objects and the bin lie in this box, between these distances of the arm's base (the iiwa
# reaches the table top from 0.45 m to beyond 0.8 m with the gripper pointing down).
LAYOUT_LOW = np.array([0.4, -0.34])
LAYOUT_HIGH = np.array([0.74, 0.34])
REACH = (0.47, 0.78)


class KukaPickPlaceEnv(PickPlaceTask, ArmTabletopEnv):
    """Put the named object in the bin with a KUKA LBR iiwa (data only).

    ## Description
    Stands in for the paper's "Kuka" training data (QT-Opt's bin grasping with KUKA LBR iiwa
    arms). A grey tray (the bin), the red block and one or two distractors (a green can, a
    yellow sponge, a blue ball) lie on a work table at seeded random positions and yaws. The
    instruction (``info["task"]`` ``language_instruction``) is the spec row's, "put the red
    block in the bin"; with ``random_task=True`` the object is drawn per seed from all four and
    named in the instruction, "put the <colour> <object> in the bin", for more varied data.
    The env is not part of the paper's evaluation
    table (``data_only=True``): it exists so the data generators can record a Kuka dataset.

    ## Robot
    The iiwa 14 (kinematics, limits and masses converted once from pybullet_data's
    ``kuka_iiwa/model.urdf``, meshes in ``assets/kuka_iiwa``) with a simple parallel-jaw
    gripper (8 cm stroke, rubber pads), gravity-compensated position actuators driven by
    damped-least-squares IK.

    ## Action Space
    ``Box(7,)``, float32, delta end-effector action at 10 Hz (one step = 0.1 s), the same
    semantics as the WidowX and Franka envs:

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0-2 | TCP translation dx, dy, dz (robot base frame) | -0.03 | 0.03 | m |
    | 3-5 | TCP rotation droll, dpitch, dyaw (base frame, extrinsic) | -0.2 | 0.2 | rad |
    | 6 | gripper opening, absolute (0 closed, 1 open) | 0 | 1 | fraction |

    The commanded TCP stays in the box ``robot.KUKA.workspace_low``..``workspace_high``.

    ## Observation Space
    ``Dict(image_primary=Box(0, 255, (H, W, 3), uint8))``: a high camera over the robot's right
    shoulder looking down at the table, at ``image_size`` (default 128x128). The task travels
    in the reset ``info["task"]``, not in the observation.

    ## Rewards
    Sparse: ``reward_success`` = 1 on the step the task is solved (the episode then terminates).

    ## Success
    Strict: the named object's centre lies inside the bin's inner footprint, it touches the bin
    and not the table, no finger touches it and it is at rest. Partial success: it was grasped
    off the table.

    ## Starting State
    Arm at its home pose above the table, gripper open; bin and objects at seeded random
    positions (rejection-sampled apart, all within reach) and yaws, settled for 0.3 s.

    ## Episode End
    Terminates on success; truncates at the time limit (80 steps, 8 s) or when physics
    diverges (``info["diverged"]``).

    ## Info
    ``is_success``, ``score`` (1.0 once successful), ``grasped``, ``partial_success``,
    ``placed``, ``object`` (the named object's body), ``tcp_pos``, ``gripper_opening``.

    ## Arguments
    ``image_size`` (int or (h, w)), ``render_mode`` ("rgb_array"), ``render_size``,
    ``random_task`` (draw the object, and so the instruction, per seed).

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Kuka-PickPlace-v0"
    xml_file = "scene.xml"
    arm_spec = kr.KUKA
    top_down = kr.TOP_DOWN
    home_pos = kr.HOME_POS
    home_q_guess = kr.HOME_Q_GUESS
    posture = kr.POSTURE

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
        random_task: bool = False,
    ):
        self.random_task = bool(random_task)
        super().__init__(image_size, render_mode, render_size)
        self.object_body = DEFAULT_OBJECT

    def _build_spec(self) -> mujoco.MjSpec:
        return kr.build_spec(self.xml_file)

    # ----- layout ----------------------------------------------------------------------------
    def variants(self) -> tuple[str, ...]:
        """``"object:distractor+distractor"``: the object to move (any of the four with
        ``random_task``, else the spec's) and the set of one or two distractors beside it."""
        objects = list(OBJECTS) if self.random_task else [DEFAULT_OBJECT]
        return tuple(
            f"{obj}:{'+'.join(c)}"
            for obj in objects
            for n in (1, 2)
            for c in combinations([o for o in OBJECTS if o != obj], n)
        )

    def _layout(self, rng: np.random.Generator) -> None:
        names = list(OBJECTS)
        if self.requested_variant is None:
            self.object_body = (
                names[int(rng.integers(len(names)))] if self.random_task else DEFAULT_OBJECT
            )
            others = [n for n in names if n != self.object_body]
            n_distractors = int(rng.integers(1, 3))
            picks = rng.choice(len(others), size=n_distractors, replace=False)
            chosen = [others[i] for i in picks]
        else:
            self.object_body, rest = self.requested_variant.split(":")
            chosen = rest.split("+")
        self.variant = f"{self.object_body}:{'+'.join(sorted(chosen, key=names.index))}"
        placed = [self.object_body, *chosen]
        radii = [BIN_CLEARANCE] + [OBJECT_CLEARANCE] * len(placed)
        pts = sample_positions(
            rng, len(radii), LAYOUT_LOW, LAYOUT_HIGH, REACH, lambda i, j: max(radii[i], radii[j])
        )
        self.set_body_pose("bin", np.r_[pts[0], 0.005], rng.uniform(-np.pi, np.pi))
        for i, name in enumerate(names):
            if name in placed:
                xy = pts[1 + placed.index(name)]
                self.set_body_pose(name, np.r_[xy, OBJECTS[name][1]], rng.uniform(-np.pi, np.pi))
            else:
                self.set_body_pose(name, PARK + np.array([0.0, 0.5 * i, 0.0]))

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        task = super()._reset_scene(rng)
        task[LANGUAGE_INSTRUCTION] = f"put the {OBJECTS[self.object_body][0]} in the bin"
        return task

    def _solved_scene(self) -> None:
        words, z, _, _ = OBJECTS[self.object_body]
        self.set_body_pose(
            self.object_body, np.r_[self.body_pos("bin")[:2], BIN_FLOOR_TOP + z + 0.002]
        )

    # ----- the expert's plan -----------------------------------------------------------------
    def plan(self) -> PickPlacePlan:
        """Grasp the object at its centre (across a box's short side), release it over the bin's
        centre just above the floor."""
        _, z, grasp_dz, follows_yaw = OBJECTS[self.object_body]
        grasp = self.body_pos(self.object_body) + np.array([0.0, 0.0, grasp_dz])
        place = np.r_[self.body_pos("bin")[:2], BIN_FLOOR_TOP + z + grasp_dz + RELEASE_DROP]
        yaw = self.body_yaw(self.object_body) if follows_yaw else None
        return PickPlacePlan(grasp_pos=grasp, grasp_yaw=yaw, place_pos=place)

    # ----- evaluation ------------------------------------------------------------------------
    def _placed(self) -> bool:
        obj = self.object_body
        local = self.body_frame_offset("bin", self.body_pos(obj))
        inside = bool(np.all(np.abs(local[:2]) < BIN_INNER_HALF) and local[2] < 0.08)
        return inside and self.touching(obj, "bin") and not self.on_table(obj)

    def _step_info(self) -> dict[str, Any]:
        return {**super()._step_info(), "object": self.object_body}
