"""The navigation loop shared by the LoCoBot and Tello envs (the paper's and ViNT's protocol).

Each env lays its locations out in one model (``envs/nav/layouts.py``). The first time a location
is used, an expert traversal of its route records its topological map. At every step the
localizer names the closest node, the graph gives the shortest path to the goal node, and the
next node's image is the policy's goal (``goal_image_nav``). The episode is scored by the paper's
metric, the share of subgoals reached, from ground-truth localisation whatever localizer feeds the
policy its subgoals.
"""

from __future__ import annotations

import math
import zlib
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from crossformer_bench.envs.base import Evaluation, MujocoTaskEnv, quat_yaw
from crossformer_bench.envs.nav.arena import build_arena, location_origin
from crossformer_bench.envs.nav.layouts import Location
from crossformer_bench.envs.nav.procedural import LayoutFamily, along, clearance, training_layouts
from crossformer_bench.envs.nav.topomap import (
    GroundTruthLocalizer,
    Localizer,
    TopologicalMap,
    subgoal_fraction,
)
from crossformer_bench.spec import GOAL_IMAGE_NAV, IMAGE_NAV

GOAL_RADIUS = 0.4  # m: closest to the goal node and this near its pose ends the episode
ROBOT = "robot_"  # prefix of the attached robot's names
LAYOUT_SETS = ("evaluation", "training")
START_TRIES = 100  # draws of a start pose before falling back to the route itself
# Recorded maps, shared by every env instance of a process: (env id, layout set, location, image
# size).
_MAPS: dict[tuple[str, str, int, tuple[int, int]], TopologicalMap] = {}


def arc_command(waypoint: np.ndarray, period: float, v_max: float, w_max: float):
    """Forward speed and yaw rate of the circular arc that reaches ``waypoint`` (x ahead, y left,
    in the robot's frame) in ``period`` seconds, scaled down together (keeping the arc) to the
    robot's limits. A waypoint behind the robot is reached in reverse."""
    dx, dy = float(waypoint[0]), float(waypoint[1])
    rho = math.hypot(dx, dy)
    if rho < 1e-4:
        return 0.0, 0.0
    sign = 1.0
    if dx < 0:
        dx, dy, sign = -dx, dy, -1.0
    alpha = math.atan2(dy, dx)
    arc = rho if abs(alpha) < 1e-6 else rho * alpha / math.sin(alpha)
    v, w = sign * arc / period, 2.0 * alpha / period * sign
    scale = min(1.0, v_max / max(abs(v), 1e-9), w_max / max(abs(w), 1e-9))
    return v * scale, w * scale


class NavEnv(MujocoTaskEnv):
    """Goal-image navigation on a topological map; robots subclass it (see their docstrings).

    ## Action Space
    ``Box(2,)``, float32: the waypoint the robot should reach by the end of this control step
    (1/4 s), in metres in its own frame at the start of the step (x ahead, y to the left), bounded
    by what the robot covers in a step at full speed. A controller turns it into the forward speed
    and yaw rate of the arc through it (reverse when it lies behind), scaled to the robot's limits.
    A chunk of the nav head is 4 such waypoints, each for the step it is executed in.

    ## Observation Space
    ``image_nav``: the egocentric camera (uint8 HxWx3 at ``image_size``); ``goal_image_nav``: the
    image of the current subgoal node, updated every step. The reset ``info["task"]`` holds the
    first subgoal (``image_nav``) and the final goal image (``goal_image_nav``).

    ## Rewards
    ``reward_progress``: subgoals gained this step over the subgoals of the whole path, so an
    episode's rewards add up to its score.

    ## Metric and success
    ``score`` is the share of the subgoals between the start node and the goal reached, counted
    from the final closest node (the paper's metric). Success: the goal node is the closest node
    and the robot is within 0.4 m of it; the episode then terminates. ``info`` has
    ``closest_node``, ``subgoal_node``, ``nodes_to_goal``, ``path_nodes``, ``location`` and the
    robot's ``pose``; ``partial_success`` is ``score >= 0.5``.

    ## Arguments
    ``image_size``, ``render_mode`` ("rgb_array", a chase view), ``render_size``,
    ``localizer``: names the closest node from the image and pose (default: ground truth), and
    ``layouts``: ``"evaluation"`` (default: the env's own locations, the ones the protocols
    score) or ``"training"``: the procedural layouts of ``training_families`` (``procedural.py``),
    the only places the data generators record. ``reset(options={"location": k})`` or
    ``{"variant": name}`` picks a location; otherwise seed ``s`` uses location
    ``s % n_locations``, so the paper protocol's seeds 0..n-1 visit every location once.

    ## Starting State
    Seeds also draw the start pose, on the evaluation and the training layouts alike: a point of
    the route's first ``start_share`` of its length (uniform in arc length), moved sideways off
    the route by up to ``start_lateral`` (uniform), facing up to ``start_heading`` either way from
    the route's direction there (uniform). A draw closer than ``start_clearance`` (0.3 m) to a
    wall or an obstacle is redrawn. By default (the Husky and the racecar) that is the map's
    start, up to 0.15 m to either side and 0.25 rad; the LoCoBot and the Tello widen it (their
    docstrings), so that open-loop replays and driving straight ahead earn little: the policy
    must see where on the map it stands. The start node is the closest node to the start pose,
    and the score counts the subgoals from there.
    """

    locations: tuple[Location, ...] = ()
    training_families: tuple[LayoutFamily, ...] = ()  # none: zero-shot, never recorded
    robot_xml: Path
    physics_dt = 0.005  # s
    node_spacing = 0.5  # m of travel between two recorded nodes
    v_max = 0.5  # m/s
    w_max = 1.5  # rad/s
    expert_speed = 0.4  # m/s
    # The start pose's ranges (the class docstring's Starting State): share of the route, m, rad,
    # and the clearance (m) it keeps from walls and obstacles.
    start_share = 0.0
    start_lateral = 0.15
    start_heading = 0.25
    start_clearance = 0.3

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
        localizer: Localizer | None = None,
        layouts: str = "evaluation",
    ):
        if layouts not in LAYOUT_SETS:
            raise ValueError(f"layouts must be one of {LAYOUT_SETS}, got {layouts!r}")
        if layouts == "training":
            if not self.training_families:
                raise ValueError(
                    f"{self.env_id} has no training layouts: its embodiment is zero-shot"
                )
            self.locations = training_layouts(
                self.training_families, zlib.crc32(self.env_id.encode())
            )
        if not self.locations:
            raise ValueError(f"{type(self).__name__} has no locations")
        self.layouts = layouts
        spec = build_arena(self.locations)
        spec.option.timestep = self.physics_dt
        robot = mujoco.MjSpec.from_file(str(self.robot_xml))
        spec.attach(robot, prefix=ROBOT, frame=spec.worldbody.add_frame(name="robot_mount"))
        model = spec.compile()
        self.localizer: Localizer = localizer or GroundTruthLocalizer()
        self._truth = GroundTruthLocalizer()
        self._seed: int | None = None
        super().__init__(model, image_size, render_mode, render_size)
        self._root_q, self._root_v = self._free_adr()
        self.location = 0

    # ----- robot hooks -------------------------------------------------------------------------
    def _drive(self, v: float, w: float) -> None:
        """Command forward speed ``v`` (m/s) and yaw rate ``w`` (rad/s) for the coming step."""
        raise NotImplementedError

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at rest at (x, y) facing ``yaw``, on the floor or at flight height."""
        raise NotImplementedError

    # ----- spaces ------------------------------------------------------------------------------
    def camera_names(self) -> dict[str, str]:
        return {IMAGE_NAV: ROBOT + "nav_cam"}

    def _extra_observation_spaces(self) -> dict[str, spaces.Space]:
        h, w = self.image_size
        return {GOAL_IMAGE_NAV: spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)}

    @property
    def step_length(self) -> float:
        """The farthest a waypoint may lie along each axis: full speed for one control step."""
        return self.v_max / self.task_spec.control_hz

    def _make_action_space(self) -> spaces.Box:
        s = self.step_length
        return spaces.Box(-s, s, shape=(2,), dtype=np.float32)

    # ----- pose --------------------------------------------------------------------------------
    def _free_adr(self) -> tuple[int, int]:
        jnt = self.model.body(ROBOT + "base").jntadr[0]
        return int(self.model.jnt_qposadr[jnt]), int(self.model.jnt_dofadr[jnt])

    def robot_pose(self) -> np.ndarray:
        """The robot's (x, y, yaw) in the world."""
        q = self.data.qpos[self._root_q : self._root_q + 7]
        return np.array([q[0], q[1], quat_yaw(q[3:7])])

    def set_root(self, pos: np.ndarray, yaw: float) -> None:
        self.data.qpos[self._root_q : self._root_q + 3] = pos
        self.data.qpos[self._root_q + 3 : self._root_q + 7] = [
            math.cos(yaw / 2),
            0.0,
            0.0,
            math.sin(yaw / 2),
        ]
        self.data.qvel[self._root_v : self._root_v + 6] = 0.0

    def route(self, location: int | None = None) -> np.ndarray:
        """The expert's route through ``location`` (default: the current one), world x, y."""
        k = self.location if location is None else location
        return np.asarray(self.locations[k].route, dtype=float) + location_origin(k)

    def world_waypoint(self, waypoint: np.ndarray) -> np.ndarray:
        """A robot-frame waypoint in world coordinates."""
        x, y, yaw = self.robot_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array(
            [x + c * waypoint[0] - s * waypoint[1], y + s * waypoint[0] + c * waypoint[1]]
        )

    # ----- the map -----------------------------------------------------------------------------
    def topomap(self, location: int | None = None) -> TopologicalMap:
        """The location's topological map, recorded by an expert traversal on first use (and
        shared with the process's other instances of this env at this image size)."""
        k = self.location if location is None else location
        key = (self.env_id, self.layouts, k, self.image_size)
        if key not in _MAPS:
            _MAPS[key] = self._record_map(k)
        return _MAPS[key]

    def _record_map(self, k: int) -> TopologicalMap:
        from crossformer_bench.envs.nav.expert import PathFollowingExpert

        saved = self.location
        self.location = k
        mujoco.mj_resetData(self.model, self.data)
        route = self.route(k)
        d = route[1] - route[0]
        self._place_robot(route[0][0], route[0][1], math.atan2(d[1], d[0]))
        mujoco.mj_forward(self.model, self.data)
        expert = PathFollowingExpert(self, path=route)
        poses, images = [self.robot_pose()], [self.render_camera(ROBOT + "nav_cam")]
        travelled, last = 0.0, self.robot_pose()[:2]
        limit = 4 * int(self._route_length(route) / self.expert_speed * self.task_spec.control_hz)
        for _ in range(limit):
            self._apply_action(expert.act(None))
            for _ in range(self.n_substeps):
                mujoco.mj_step(self.model, self.data)
                self._after_substep()
            pose = self.robot_pose()
            travelled += float(np.linalg.norm(pose[:2] - last))
            last = pose[:2]
            done = np.linalg.norm(pose[:2] - route[-1]) < 0.15
            if travelled >= self.node_spacing or done:
                poses.append(pose)
                images.append(self.render_camera(ROBOT + "nav_cam"))
                travelled = 0.0
            if done:
                break
        else:
            raise RuntimeError(f"{self.env_id}: the expert did not finish location {k}'s route")
        self.location = saved
        return TopologicalMap(np.asarray(poses), np.asarray(images))

    @staticmethod
    def _route_length(route: np.ndarray) -> float:
        return float(np.linalg.norm(np.diff(route, axis=0), axis=1).sum())

    # ----- episode -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._seed = seed
        self._options = options or {}
        obs, info = super().reset(seed=seed, options=options)
        # The first subgoal is the localizer's, as in every later observation.
        info["task"][IMAGE_NAV] = obs[GOAL_IMAGE_NAV].copy()
        return obs, info

    def variants(self) -> tuple[str, ...]:
        """The locations, by name."""
        return tuple(loc.name for loc in self.locations)

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        n = len(self.locations)
        k = self._options.get("location")
        if self.requested_variant is not None:
            k = self.variants().index(self.requested_variant)
        if k is None:
            k = self._seed % n if self._seed is not None else int(rng.integers(n))
        if not isinstance(k, int | np.integer) or not 0 <= k < n:
            raise ValueError(f"location must be an int in [0, {n}), got {k!r}")
        topomap = self.topomap(int(k))
        mujoco.mj_resetData(self.model, self.data)
        self.location = int(k)
        self.variant = self.locations[self.location].name
        self._place_robot(*self._draw_start(rng))
        mujoco.mj_forward(self.model, self.data)
        self._start_node = self._truth.localize(None, self.robot_pose(), topomap, None)
        self._closest = self._start_node
        self._path_nodes = topomap.hops(self._start_node)
        self._last_hops = self._path_nodes
        self._policy_node: int | None = None
        self._frame: np.ndarray | None = None
        self._subgoal = topomap.subgoal(self._start_node)
        return {GOAL_IMAGE_NAV: topomap.images[-1].copy()}  # reset adds the first subgoal

    def _draw_start(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """The start pose (x, y, yaw in the world): a point of the route's first ``start_share``
        (by length), moved up to ``start_lateral`` to either side, redrawn until it keeps
        ``start_clearance`` from the walls and obstacles (the route's own point if no draw does),
        facing up to ``start_heading`` off the route's direction there."""
        loc = self.locations[self.location]
        route = np.asarray(loc.route, dtype=float)
        length = self._route_length(route)
        for _ in range(START_TRIES):
            s = rng.uniform(0.0, self.start_share * length)
            (point,), (normal,) = along(route, np.array([s]))
            xy = point + rng.uniform(-self.start_lateral, self.start_lateral) * normal
            if clearance(loc, xy) >= self.start_clearance:
                break
        else:
            xy = point
        direction = math.atan2(-normal[0], normal[1])  # the route's, its left normal turned right
        yaw = direction + rng.uniform(-self.start_heading, self.start_heading)
        x, y = xy + location_origin(self.location)
        return float(x), float(y), float(yaw)

    def _apply_action(self, action: np.ndarray) -> None:
        self._drive(*arc_command(action, 1.0 / self.task_spec.control_hz, self.v_max, self.w_max))

    def _localize(self) -> None:
        """Render the camera, let the localizer name the closest node, and pick the subgoal."""
        topomap = self.topomap()
        self._frame = self.render_camera(ROBOT + "nav_cam")
        self._policy_node = self.localizer.localize(
            self._frame, self.robot_pose(), topomap, self._policy_node
        )
        self._subgoal = topomap.subgoal(self._policy_node)

    def _get_obs(self) -> dict[str, Any]:
        if self._frame is None:  # at reset; a step localised in _evaluate
            self._localize()
        image, self._frame = self._frame, None
        return {IMAGE_NAV: image, GOAL_IMAGE_NAV: self.topomap().images[self._subgoal].copy()}

    def _evaluate(self) -> Evaluation:
        self._localize()
        topomap = self.topomap()
        pose = self.robot_pose()
        self._closest = self._truth.localize(None, pose, topomap, self._closest)
        hops = topomap.hops(self._closest)
        total = self._path_nodes
        progress = (self._last_hops - hops) / max(total, 1)
        self._last_hops = hops
        score = subgoal_fraction(topomap, self._start_node, self._closest)
        near_goal = np.linalg.norm(pose[:2] - topomap.poses[-1, :2]) < GOAL_RADIUS
        success = hops == 0 and bool(near_goal)
        return Evaluation(
            success=success,
            score=score,
            reward_terms={"progress": float(progress)},
            metrics={
                "partial_success": bool(score >= 0.5),
                "nodes_to_goal": int(hops),
                "path_nodes": total,
                "episode_metrics": {
                    "location": self.location,
                    "location_name": self.locations[self.location].name,
                    "subgoals_reached": max(0, total - int(hops)),
                    "path_nodes": total,
                    "map_nodes": len(topomap),
                },
            },
        )

    def _step_info(self) -> dict[str, Any]:
        return {
            "location": self.location,
            "closest_node": int(self._closest),
            "subgoal_node": int(self._subgoal),
            "pose": self.robot_pose(),
        }

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.nav.expert import PathFollowingExpert

        return PathFollowingExpert(self, noise=noise)

    def render(self):
        """The chase view behind the robot (the ``image_nav`` camera is the observation)."""
        if self.render_mode != "rgb_array":
            return None
        return self.render_camera(ROBOT + "chase_cam", self.render_size)
