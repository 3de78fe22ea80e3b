"""The WidowX toy-kitchen tabletop: what all four WidowX tasks share.

A task subclass names its XML, the object to move and the target, samples a layout, says what a
solved scene looks like and decides success. The expert (``expert.py``) reads the same
``PickPlacePlan`` the task describes, so a task states its geometry once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from crossformer_bench.envs.arm import Arm, EndEffectorController
from crossformer_bench.envs.base import Evaluation, MujocoTaskEnv
from crossformer_bench.envs.widowx import robot as wx
from crossformer_bench.spec import GOAL_IMAGE, IMAGE_PRIMARY, LANGUAGE, LANGUAGE_INSTRUCTION

XML_DIR = Path(__file__).parent / "xmls"
PRIMARY_CAMERA = "over_shoulder"
DISTRACTORS = ("distractor_can", "distractor_block", "distractor_sponge", "distractor_ball")
DISTRACTOR_RADIUS = 0.035
PARK = np.array([-3.0, 0.0, -0.7])
TABLE_GEOM = "table"
SETTLE_S = 0.3
REST_LIN_VEL = 0.03  # m/s: an object moving slower than this is at rest
REST_ANG_VEL = 0.5  # rad/s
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
    for round objects). ``place_pos``: TCP
    position at release.
    """

    grasp_pos: np.ndarray
    grasp_yaw: float | None
    place_pos: np.ndarray

    @property
    def carry_height(self) -> float:
        """TCP height while transporting: the held object's underside (it was grasped resting on
        the counter) then clears the tallest distractor (7 cm) by 3 cm."""
        return float(max(self.place_pos[2], self.grasp_pos[2] + CARRY_CLEARANCE))


class WidowXTabletopEnv(MujocoTaskEnv):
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
    distractors (can, block, sponge, ball) at seeded random positions and yaws, settled for 0.3 s.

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

    xml_file: str = ""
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
        model = self._build_spec().compile()
        n_substeps = round(1.0 / (5.0 * model.opt.timestep))
        super().__init__(model, n_substeps, image_size, render_mode, render_size)
        self.robot = Arm(model, wx.WIDOWX)
        self.controller = EndEffectorController(self.robot)
        self.top_down = wx.TOP_DOWN
        self._home_q = self.robot.ik(wx.HOME_Q_GUESS, wx.HOME_POS, wx.TOP_DOWN, iters=200)
        self._body_geoms = {
            b: set(np.flatnonzero(model.geom_bodyid == model.body(b).id).tolist())
            for b in (self.object_body, self.target_body, *DISTRACTORS)
        }
        self._finger_geoms = set(
            np.flatnonzero(np.isin(model.geom_bodyid, self.robot.finger_bodies)).tolist()
        )
        self._pad_geoms = [int(g) for g in self.robot.pad_geoms]
        self._table_geom = model.geom(TABLE_GEOM).id
        self._grasped_ever = False

    # ----- scene construction ----------------------------------------------------------------
    def _build_spec(self) -> mujoco.MjSpec:
        """The task's MJCF as a spec; tasks may add generated geometry here."""
        return mujoco.MjSpec.from_file(str(XML_DIR / self.xml_file))

    def camera_names(self) -> dict[str, str]:
        return {IMAGE_PRIMARY: PRIMARY_CAMERA}

    @staticmethod
    def add_ring(
        spec: mujoco.MjSpec,
        body: str,
        prefix: str,
        radius: float,
        half_height: float,
        z: float,
        rgba: tuple[float, float, float, float],
        segments: int = 16,
        thickness: float = 0.004,
    ) -> None:
        """Add a ring wall of ``segments`` boxes (a pot wall, a plate rim) to ``body``."""
        parent = spec.body(body)
        half_len = radius * np.tan(np.pi / segments) + thickness
        for i in range(segments):
            a = 2 * np.pi * i / segments
            parent.add_geom(
                spec.find_default("prop"),
                name=f"{prefix}_{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[thickness, half_len, half_height],
                pos=[radius * np.cos(a), radius * np.sin(a), z],
                quat=[np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)],
                rgba=list(rgba),
                mass=0.01,
            )

    def _make_action_space(self) -> spaces.Box:
        return wx.WIDOWX.action_space()

    # ----- free-body helpers -----------------------------------------------------------------
    def _free_adr(self, body: str) -> tuple[int, int]:
        jnt = self.model.body(body).jntadr[0]
        return int(self.model.jnt_qposadr[jnt]), int(self.model.jnt_dofadr[jnt])

    def set_body_pose(self, body: str, pos: np.ndarray, yaw: float = 0.0) -> None:
        qa, va = self._free_adr(body)
        self.data.qpos[qa : qa + 3] = pos
        self.data.qpos[qa + 3 : qa + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        self.data.qvel[va : va + 6] = 0.0

    def body_pos(self, body: str) -> np.ndarray:
        return self.data.xpos[self.model.body(body).id].copy()

    def body_yaw(self, body: str) -> float:
        m = self.data.xmat[self.model.body(body).id].reshape(3, 3)
        return float(np.arctan2(m[1, 0], m[0, 0]))

    def body_frame_offset(self, body: str, point: np.ndarray) -> np.ndarray:
        """``point`` (world) in the body's frame."""
        bid = self.model.body(body).id
        return self.data.xmat[bid].reshape(3, 3).T @ (point - self.data.xpos[bid])

    def at_rest(self, body: str) -> bool:
        _, va = self._free_adr(body)
        v = self.data.qvel[va : va + 6]
        return bool(np.linalg.norm(v[:3]) < REST_LIN_VEL and np.linalg.norm(v[3:]) < REST_ANG_VEL)

    def contacting(self, geoms_a: set[int], geoms_b: set[int]) -> bool:
        for c in self.data.contact[: self.data.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b):
                return True
        return False

    def touching(self, body_a: str, body_b: str) -> bool:
        return self.contacting(self._body_geoms[body_a], self._body_geoms[body_b])

    def on_table(self, body: str) -> bool:
        return self.contacting(self._body_geoms[body], {self._table_geom})

    def released(self, body: str) -> bool:
        """No finger of the gripper touches ``body``."""
        return not self.contacting(self._body_geoms[body], self._finger_geoms)

    def grasped(self, body: str) -> bool:
        """Both pads touch ``body`` and it is off the table."""
        geoms = self._body_geoms[body]
        return all(self.contacting(geoms, {p}) for p in self._pad_geoms) and not self.on_table(body)

    # ----- layout ----------------------------------------------------------------------------
    def _sample_positions(
        self, rng: np.random.Generator, radii: list[float], low: np.ndarray, high: np.ndarray
    ) -> list[np.ndarray]:
        """Rejection-sample xy positions in the box [low, high], within ``REACH`` of the base,
        with pairwise clearance."""
        for _ in range(1000):
            pts = [rng.uniform(low, high) for _ in radii]
            ok = all(np.linalg.norm(p) <= REACH for p in pts) and all(
                np.linalg.norm(pts[i] - pts[j]) >= radii[i] + radii[j]
                for i in range(len(pts))
                for j in range(i)
            )
            if ok:
                return pts
        raise RuntimeError(f"could not place {len(radii)} objects without overlap")

    def _layout(self, rng: np.random.Generator) -> None:
        """Place object, target and distractors (task subclasses set their z and yaw ranges)."""
        n = int(rng.integers(self.num_distractors[0], self.num_distractors[1] + 1))
        chosen = rng.choice(len(DISTRACTORS), size=n, replace=False)
        radii = [self.object_clearance, self.target_clearance] + [DISTRACTOR_RADIUS] * n
        pts = self._sample_positions(rng, radii, LAYOUT_LOW, LAYOUT_HIGH)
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

    def _settle(self, seconds: float = SETTLE_S) -> None:
        self.data.ctrl[self.robot.arm_act] = self.data.qpos[self.robot.arm_qpos]
        self.data.ctrl[self.robot.gripper_act] = wx.WIDOWX.gripper_open
        for _ in range(round(seconds / self.model.opt.timestep)):
            mujoco.mj_step(self.model, self.data)

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        self.data.qpos[self.robot.arm_qpos] = self._home_q
        self.data.qpos[self.robot.finger_qpos] = wx.WIDOWX.gripper_open
        self._layout(rng)
        mujoco.mj_forward(self.model, self.data)
        self._settle()
        self.data.time = 0.0
        self.controller.reset(self.data)
        self._grasped_ever = False
        spec = self.task_spec
        if spec.modality == LANGUAGE:
            return {LANGUAGE_INSTRUCTION: spec.task}
        if spec.modality == GOAL_IMAGE:
            return {IMAGE_PRIMARY: self._goal_image()}
        raise ValueError(f"unsupported task modality {spec.modality!r} for {spec.id}")

    def _goal_image(self) -> np.ndarray:
        """Render the solved scene for this episode's layout, then restore the episode's state."""
        kind = mujoco.mjtState.mjSTATE_INTEGRATION
        saved = np.empty(mujoco.mj_stateSize(self.model, kind))
        mujoco.mj_getState(self.model, self.data, saved, kind)
        pos, yaw = self._solved_object_pose()
        self.set_body_pose(self.object_body, pos, yaw)
        mujoco.mj_forward(self.model, self.data)
        self._settle(0.5)
        image = self.render_camera(PRIMARY_CAMERA)
        mujoco.mj_setState(self.model, self.data, saved, kind)
        mujoco.mj_forward(self.model, self.data)
        return image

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

    def _placed(self) -> bool:
        """The object lies on/in the target (geometry test; release and rest are checked here
        in ``_evaluate``)."""
        raise NotImplementedError

    # ----- control and evaluation ------------------------------------------------------------
    def _apply_action(self, action: np.ndarray) -> None:
        self.controller.apply(self.data, action)

    def _evaluate(self) -> Evaluation:
        obj = self.object_body
        grasped = self.grasped(obj)
        self._grasped_ever |= grasped
        placed = self._placed()
        success = placed and self.released(obj) and self.at_rest(obj)
        return Evaluation(
            success=success,
            score=float(success or self._success_ever),
            reward_terms={"success": float(success)},
            metrics={
                "grasped": grasped,
                "partial_success": self._grasped_ever,
                "placed": placed,
            },
        )

    def _step_info(self) -> dict[str, Any]:
        pos, _ = self.robot.tcp_pose(self.data)
        return {"tcp_pos": pos, "gripper_opening": self.robot.gripper_opening(self.data)}

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.widowx.expert import PickPlaceExpert

        return PickPlaceExpert(self, noise=noise)
