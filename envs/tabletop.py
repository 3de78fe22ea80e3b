"""What every single-arm tabletop env shares (WidowX, Franka, Kuka, xArm): the arm and its
controller, scene queries (poses, contacts, rest), settling, the reset sequence and the task dict.

A family base (``envs/widowx/tabletop.py``, ``envs/franka/tabletop.py``) names its XML folder,
arm and poses; a task lays out its objects, says what a solved scene is and decides success.
``PickPlaceTask`` is the success rule and expert of the pick-and-place tasks, and
``sample_positions`` the layout sampler they share.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from scipy.spatial.transform import Rotation

from crossformer_bench.envs.arm import Arm, ArmSpec, EndEffectorController
from crossformer_bench.envs.base import Evaluation, MujocoTaskEnv
from crossformer_bench.envs.scene import SceneQueries
from crossformer_bench.spec import (
    GOAL_IMAGE,
    IMAGE_PRIMARY,
    LANGUAGE,
    LANGUAGE_INSTRUCTION,
)

PRIMARY_CAMERA = "over_shoulder"


def sample_positions(
    rng: np.random.Generator,
    n: int,
    low: np.ndarray,
    high: np.ndarray,
    reach: tuple[float, float],
    gap: Callable[[int, int], float],
) -> list[np.ndarray]:
    """Rejection-sample ``n`` xy positions in the box [low, high] whose distance from the robot's
    base lies in ``reach`` (min, max), with at least ``gap(i, j)`` between positions i and j.
    ``low``/``high`` are one box for all (shape (2,)) or one per position (shape (n, 2))."""
    low, high = np.broadcast_to(low, (n, 2)), np.broadcast_to(high, (n, 2))
    for _ in range(1000):
        pts = [rng.uniform(low[i], high[i]) for i in range(n)]
        ok = all(reach[0] <= np.linalg.norm(p) <= reach[1] for p in pts) and all(
            np.linalg.norm(pts[i] - pts[j]) >= gap(i, j) for i in range(n) for j in range(i)
        )
        if ok:
            return pts
    raise RuntimeError(f"could not place {n} objects apart")


class PickPlaceTask:
    """Mixin (before ``ArmTabletopEnv`` in the bases) for the tasks the pick-and-place expert
    solves: ``object_body`` goes somewhere; ``_placed()`` says it is there, ``plan()`` gives the
    expert its grasp and release poses. Success: placed, released and at rest; partial success:
    the object was grasped at some point."""

    object_body: str = ""
    _grasped_ever = False

    def _reset_task(self) -> None:
        self._grasped_ever = False

    def _placed(self) -> bool:
        """The object lies on/in its goal (geometry only; release and rest are checked in
        ``_evaluate``)."""
        raise NotImplementedError

    def _evaluate(self) -> Evaluation:
        obj = self.object_body
        grasped = self.grasped(obj)
        self._grasped_ever |= grasped
        placed = self._placed()
        success = placed and self.released(obj) and self.at_rest(obj)
        return self.success_evaluation(
            success, grasped=grasped, partial_success=self._grasped_ever, placed=placed
        )

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.widowx.expert import PickPlaceExpert

        return PickPlaceExpert(self, noise=noise)


class ArmTabletopEnv(SceneQueries, MujocoTaskEnv):
    """Base of the single-arm tabletop envs; see the family bases for spaces and rewards."""

    xml_dir: Path = Path()
    xml_file: str = ""
    arm_spec: ArmSpec
    top_down: Rotation
    home_pos: np.ndarray
    home_q_guess: np.ndarray
    posture: np.ndarray | None = None
    settle_s: float = 0.3

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
    ):
        model = self._build_spec().compile()
        super().__init__(model, image_size, render_mode, render_size)
        self.robot = Arm(model, self.arm_spec)
        self.controller = EndEffectorController(self.robot, posture=self.posture)
        self._home_q = self.robot.ik(
            self.home_q_guess, self.home_pos, self.top_down, iters=300, posture=self.posture
        )
        self._finger_geoms = set(
            np.flatnonzero(np.isin(model.geom_bodyid, self.robot.finger_bodies)).tolist()
        )
        self._pad_geoms = [int(g) for g in self.robot.pad_geoms]

    # ----- scene construction ----------------------------------------------------------------
    def _build_spec(self) -> mujoco.MjSpec:
        """The task's MJCF as a spec; tasks may add generated geometry here."""
        return mujoco.MjSpec.from_file(str(self.xml_dir / self.xml_file))

    def camera_names(self) -> dict[str, str]:
        return {IMAGE_PRIMARY: PRIMARY_CAMERA}

    def _make_action_space(self) -> spaces.Box:
        return self.arm_spec.action_space()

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
        mass: float = 0.01,
    ) -> None:
        """Add a ring wall of ``segments`` boxes (a pot wall, a plate rim) around ``body``'s z
        axis, segment 0 facing its +x."""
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
                mass=mass,
            )

    # ----- gripper and table ---------------------------------------------------------------
    def released(self, body: str) -> bool:
        """No finger of the gripper touches ``body``."""
        return not self.contacting(self.geoms_of(body), self._finger_geoms)

    def grasped(self, body: str) -> bool:
        """Both pads touch ``body`` and it is off the table."""
        geoms = self.geoms_of(body)
        return all(self.contacting(geoms, {p}) for p in self._pad_geoms) and not self.on_table(body)

    # ----- reset -----------------------------------------------------------------------------
    def _settle(self, seconds: float | None = None) -> None:
        """Step physics with the arm holding still and the gripper open."""
        self.data.ctrl[self.robot.arm_act] = self.data.qpos[self.robot.arm_qpos]
        self.data.ctrl[self.robot.gripper_act] = self.arm_spec.gripper_open
        n = round((self.settle_s if seconds is None else seconds) / self.model.opt.timestep)
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)

    def _layout(self, rng: np.random.Generator) -> None:
        """Place the task's objects from ``rng``."""
        raise NotImplementedError

    def _solved_scene(self) -> None:
        """Put the scene in its solved state (for the goal image)."""
        raise NotImplementedError

    def _reset_task(self) -> None:
        """Reset per-episode task bookkeeping; nothing by default."""

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        self.data.qpos[self.robot.arm_qpos] = self._home_q
        self.data.qpos[self.robot.finger_qpos] = self.arm_spec.gripper_open
        self._layout(rng)
        mujoco.mj_forward(self.model, self.data)
        self._settle()
        self.data.time = 0.0
        self.controller.reset(self.data)
        self._reset_task()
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
        self._solved_scene()
        mujoco.mj_forward(self.model, self.data)
        self._settle(0.5)
        image = self.render_camera(PRIMARY_CAMERA)
        mujoco.mj_setState(self.model, self.data, saved, kind)
        mujoco.mj_forward(self.model, self.data)
        return image

    # ----- control ---------------------------------------------------------------------------
    def _apply_action(self, action: np.ndarray) -> None:
        self.controller.apply(self.data, action)

    def idle_action(self, last: np.ndarray) -> np.ndarray:
        """No new command: no motion (the six deltas zero), the gripper where it was told."""
        idle = np.zeros_like(last)
        idle[6:] = last[6:]
        return idle

    def _step_info(self) -> dict[str, Any]:
        return {
            "tcp_pos": self.robot.tcp_pos(self.data),
            "gripper_opening": self.robot.gripper_opening(self.data),
        }
