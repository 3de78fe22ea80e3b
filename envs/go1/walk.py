"""``CrossFormer/Go1-Walk-v0``: a Go1-size quadruped walks forward on flat ground (proprio only)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from crossformer_bench.envs.base import Evaluation, MujocoTaskEnv, angle_wrap, quat_yaw
from crossformer_bench.envs.go1 import robot
from crossformer_bench.envs.go1.expert import EXPERT_DIR
from crossformer_bench.spec import LANGUAGE_INSTRUCTION, PROPRIO_QUADRUPED

XML_PATH = Path(__file__).parent / "xmls" / "go1.xml"

COMMAND_SPEED = 0.5  # commanded forward speed (m/s)
GAIT_HZ = 2.0  # frequency of the trot clock (Hz)
TARGET_HEIGHT = 0.27  # base height the reward asks for (m)
FALL_HEIGHT = 0.15  # trunk centre below this: a fall (m)
FALL_TILT = 0.8  # trunk tilted beyond this from upright: a fall (rad, about 46 degrees)
SETTLE_S = 0.25  # the robot settles on its feet this long before the episode starts (s)
# Geoms whose contact with the floor is a fall (feet and calves may touch it).
FALL_GEOMS = ("trunk", "head") + tuple(
    f"{leg}_{part}" for leg in robot.LEGS for part in ("hip", "thigh")
)
# Trot: diagonal pairs FR+RL and FL+RR alternate; +1 = stance in the clock's first half cycle.
TROT_SIGN = np.array([1.0, -1.0, -1.0, 1.0])

# Weights of the reward terms, per control step (see the class docstring).
REWARD_WEIGHTS = {
    "tracking_lin_vel": 1.5,
    "tracking_heading": 0.5,
    "tracking_path": 0.5,
    "gait": 0.8,
    "alive": 0.1,
    "orientation": -3.0,
    "base_height": -30.0,
    "lin_vel_z": -1.0,
    "ang_vel_xy": -0.05,
    "hip_abduction": -1.0,
    "action_rate": -0.05,
    "joint_acc": -5e-7,
    "torque": -2e-4,
    "fall": -5.0,
}
TRACKING_SIGMA = 0.1  # (m/s)^2, of the velocity-tracking kernel
HEADING_SIGMA = 0.002  # rad^2, of the heading-tracking kernel
PATH_SIGMA = 0.01  # (m/s)^2, of the kernel on the velocity across the commanded path
REWARD_VERSION = 3  # bump when the reward changes: shipped expert references depend on it

# Layout of ``proprio_quadruped`` (59): name -> slice. The class docstring lists every entry.
PROPRIO_LAYOUT = {
    "base_quat": slice(0, 4),
    "base_ang_vel": slice(4, 7),
    "projected_gravity": slice(7, 10),
    "base_lin_vel": slice(10, 13),
    "heading_error_sin_cos": slice(13, 15),
    "joint_pos": slice(15, 27),
    "joint_vel": slice(27, 39),
    "prev_action": slice(39, 51),
    "foot_contact": slice(51, 55),
    "base_height": slice(55, 56),
    "command_speed": slice(56, 57),
    "gait_phase_sin_cos": slice(57, 59),
}
PROPRIO_DIM = 59
# Bounds of each entry, generous (joint readings may pass their limits a little, MuJoCo's limits
# being soft); an observation is clipped into them, which only a blown-up state reaches.
_BOUNDS = {
    "base_quat": (-1.0, 1.0),
    "base_ang_vel": (-100.0, 100.0),
    "projected_gravity": (-1.0, 1.0),
    "base_lin_vel": (-50.0, 50.0),
    "heading_error_sin_cos": (-1.0, 1.0),
    "joint_pos": (robot.JOINT_LOW - 0.5, robot.JOINT_HIGH + 0.5),
    "joint_vel": (-1000.0, 1000.0),
    "prev_action": (robot.JOINT_LOW, robot.JOINT_HIGH),
    "foot_contact": (0.0, 1.0),
    "base_height": (-1.0, 10.0),
    "command_speed": (0.0, 2.0),
    "gait_phase_sin_cos": (-1.0, 1.0),
}
PROPRIO_LOW = np.empty(PROPRIO_DIM, dtype=np.float32)
PROPRIO_HIGH = np.empty(PROPRIO_DIM, dtype=np.float32)
for _name, (_lo, _hi) in _BOUNDS.items():
    PROPRIO_LOW[PROPRIO_LAYOUT[_name]] = _lo
    PROPRIO_HIGH[PROPRIO_LAYOUT[_name]] = _hi


def normalized_score(reward: float, expert_reward: float) -> float:
    """The task metric: the episode's accumulated reward over the expert's on the same seed."""
    if not expert_reward > 0:
        raise ValueError(f"the expert's reference reward must be positive, got {expert_reward}")
    return float(reward) / float(expert_reward)


class Go1WalkEnv(MujocoTaskEnv):
    """Walk forward at a commanded speed and heading with a Go1-size quadruped.

    ## Description
    A 12-joint quadruped with the Unitree Go1's dimensions and masses (box trunk 0.3762 x 0.0935 x
    0.114 m, hips at +-0.1881 m / +-0.04675 m, 0.08 m thigh offset, 0.213 m thighs and calves,
    12.7 kg; ``robot.py`` holds the numbers) stands on a flat textured floor and must walk
    forward along its start heading at 0.5 m/s, level and straight, for 25 simulated minutes.
    Physics steps at 5 ms (10 substeps a 20 Hz control step). Position actuators (kp 40 N m/rad,
    joint damping 1 N m s/rad, Go1 torque limits) track the commanded joint angles. There is no
    camera observation (the paper's Go1 policy is proprio-only); ``render()`` draws the tracking
    camera ``track``.

    ## Action Space
    ``Box(12,)`` float32: absolute joint-position targets at 20 Hz (no chunking), bounded by the
    real joint ranges. Legs in Unitree's order FR, FL, RR, RL.

    | index | action | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0 | FR hip (abduction) target | -0.863 | 0.863 | rad |
    | 1 | FR thigh target | -0.686 | 4.501 | rad |
    | 2 | FR calf (knee) target | -2.818 | -0.888 | rad |
    | 3 | FL hip target | -0.863 | 0.863 | rad |
    | 4 | FL thigh target | -0.686 | 4.501 | rad |
    | 5 | FL calf target | -2.818 | -0.888 | rad |
    | 6 | RR hip target | -0.863 | 0.863 | rad |
    | 7 | RR thigh target | -0.686 | 4.501 | rad |
    | 8 | RR calf target | -2.818 | -0.888 | rad |
    | 9 | RL hip target | -0.863 | 0.863 | rad |
    | 10 | RL thigh target | -0.686 | 4.501 | rad |
    | 11 | RL calf target | -2.818 | -0.888 | rad |

    The standing pose is (0, 0.9, -1.8) per leg.

    ## Observation Space
    A dict with one entry, ``proprio_quadruped``: ``Box(59,)`` float32, with generous bounds
    per entry (``PROPRIO_LOW``/``PROPRIO_HIGH``: e.g. joint velocities +-1000 rad/s, joint
    angles their range +-0.5 rad) that only a blown-up state reaches (values are clipped).
    "Body frame" is the trunk's frame (x forward, y left, z up); the heading is the commanded
    walking direction (the start yaw).

    | index | observation | unit |
    | --- | --- | --- |
    | 0 | base orientation quaternion w (world frame) | - |
    | 1 | base orientation quaternion x | - |
    | 2 | base orientation quaternion y | - |
    | 3 | base orientation quaternion z | - |
    | 4 | base angular velocity x (roll rate), body frame | rad/s |
    | 5 | base angular velocity y (pitch rate), body frame | rad/s |
    | 6 | base angular velocity z (yaw rate), body frame | rad/s |
    | 7 | projected gravity x (unit gravity vector in the body frame) | - |
    | 8 | projected gravity y | - |
    | 9 | projected gravity z (-1 when level) | - |
    | 10 | base linear velocity x (forward), body frame | m/s |
    | 11 | base linear velocity y (left), body frame | m/s |
    | 12 | base linear velocity z (up), body frame | m/s |
    | 13 | sin of the heading error (yaw - commanded heading) | - |
    | 14 | cos of the heading error | - |
    | 15 | FR hip joint angle | rad |
    | 16 | FR thigh joint angle | rad |
    | 17 | FR calf joint angle | rad |
    | 18 | FL hip joint angle | rad |
    | 19 | FL thigh joint angle | rad |
    | 20 | FL calf joint angle | rad |
    | 21 | RR hip joint angle | rad |
    | 22 | RR thigh joint angle | rad |
    | 23 | RR calf joint angle | rad |
    | 24 | RL hip joint angle | rad |
    | 25 | RL thigh joint angle | rad |
    | 26 | RL calf joint angle | rad |
    | 27 | FR hip joint velocity | rad/s |
    | 28 | FR thigh joint velocity | rad/s |
    | 29 | FR calf joint velocity | rad/s |
    | 30 | FL hip joint velocity | rad/s |
    | 31 | FL thigh joint velocity | rad/s |
    | 32 | FL calf joint velocity | rad/s |
    | 33 | RR hip joint velocity | rad/s |
    | 34 | RR thigh joint velocity | rad/s |
    | 35 | RR calf joint velocity | rad/s |
    | 36 | RL hip joint velocity | rad/s |
    | 37 | RL thigh joint velocity | rad/s |
    | 38 | RL calf joint velocity | rad/s |
    | 39 | previous action: FR hip target | rad |
    | 40 | previous action: FR thigh target | rad |
    | 41 | previous action: FR calf target | rad |
    | 42 | previous action: FL hip target | rad |
    | 43 | previous action: FL thigh target | rad |
    | 44 | previous action: FL calf target | rad |
    | 45 | previous action: RR hip target | rad |
    | 46 | previous action: RR thigh target | rad |
    | 47 | previous action: RR calf target | rad |
    | 48 | previous action: RL hip target | rad |
    | 49 | previous action: RL thigh target | rad |
    | 50 | previous action: RL calf target | rad |
    | 51 | FR foot in contact with the floor (0 or 1) | - |
    | 52 | FL foot contact | - |
    | 53 | RR foot contact | - |
    | 54 | RL foot contact | - |
    | 55 | base (trunk centre) height above the floor | m |
    | 56 | commanded forward speed (0.5) | m/s |
    | 57 | sin of the gait clock phase (2 Hz trot clock, 0 at the start) | - |
    | 58 | cos of the gait clock phase | - |

    The previous action is the standing pose on the first step. The task (``info["task"]``) is
    the instruction "walk forward"; the command (speed, heading) is in the observation.

    ## Rewards
    Legged-gym style, summed each control step; each term is in ``info["reward_<term>"]``
    (weights in ``REWARD_WEIGHTS``): ``tracking_lin_vel`` 1.5 exp(-((vx - 0.5)^2 + vy^2) / 0.1)
    (body-frame velocity); ``tracking_heading`` 0.5 exp(-heading_error^2 / 0.002);
    ``tracking_path`` 0.5 exp(-v_across^2 / 0.01) (world-frame velocity across the commanded
    path: no crabbing or drifting sideways); ``gait`` 0.8 x
    the fraction of feet whose contact matches the trot clock (diagonal pairs alternate);
    ``alive`` 0.1; penalties ``orientation`` -3 |projected gravity xy|^2, ``base_height`` -30
    (h - 0.27)^2, ``lin_vel_z`` -vz^2, ``ang_vel_xy`` -0.05 |w_xy|^2, ``hip_abduction`` -|hip
    angles|^2, ``action_rate`` -0.05 |a - a_prev|^2, ``joint_acc`` -5e-7 |qdd|^2, ``torque``
    -2e-4 |tau|^2. As legged gym's ``only_positive_rewards``, ``positive_clip`` lifts a
    negative sum of these terms to 0 (so falling early never pays); then ``fall`` adds -5 on
    the step the robot falls.

    ## Metric
    ``info["score"]`` is the normalised reward: the episode's accumulated reward divided by the
    RL expert's accumulated reward from the same start (same seed) over the same number of steps,
    so the expert scores exactly 1.0. A fall at step k ends the run, and the steps left earn
    nothing: the score is then the episode's reward per step of the whole run (30000 steps) over
    the expert's reward per step on the same k steps, R_k / (R_ref(k) 30000 / k). The expert's
    cumulative reward curve ships for the paper seed 0 (``assets/go1_expert/reference.json``);
    for another seed the expert is rolled out in a private env alongside the episode, as far as
    the episode has got (about doubling its cost), and the curve is cached in memory. The final
    step's ``info["episode_metrics"]`` (every step carries the running one) holds ``reward``,
    ``expert_reward``, ``forward_speed`` (mean along the heading, m/s), ``distance_m`` (along
    the heading), ``fell`` and ``sim_seconds``. ``info["is_success"]``: the robot has not
    fallen; ``info["partial_success"]`` (a plain bool): the running score is at least 0.5.

    ## Starting State
    The standing pose with joint noise U(-0.05, 0.05) rad, the commanded heading U(-pi, pi) and
    the start yaw that heading plus U(-0.1, 0.1) rad, trunk at 0.29 m; the robot then settles on
    its feet for 0.25 s under the standing targets. All drawn from the reset seed.

    ## Episode End
    Terminates when the robot falls: trunk centre below 0.15 m, trunk tilted more than 0.8 rad
    from upright, or the trunk, a hip or a thigh touching the floor. The run then ends and the
    accumulated reward stands (there is no reset within an episode). Truncates at the time limit
    of 30000 steps (25 simulated minutes at 20 Hz) or on divergence.

    ## Arguments
    ``image_size`` (size of rendered frames when ``render_size`` is not given), ``render_mode``
    ("rgb_array"), ``render_size``, ``expert_reference`` (False skips the normalised score, as
    RL training does: ``info["score"]`` is then NaN).

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Go1-Walk-v0"
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
        expert_reference: bool = True,
    ):
        model = self._build_model()
        m = model
        self._qpos_idx = np.array([m.jnt_qposadr[m.joint(j).id] for j in robot.JOINT_NAMES])
        self._qvel_idx = np.array([m.jnt_dofadr[m.joint(j).id] for j in robot.JOINT_NAMES])
        self._act_idx = np.array([m.actuator(a).id for a in robot.ACTUATOR_NAMES])
        self._trunk = m.body("trunk").id
        self._foot_geoms = np.array([m.geom(g).id for g in robot.FOOT_GEOMS])
        # Geom-id lookups for the contact tests (``np.isin`` on a few contacts cost a quarter of
        # the control step): ground geoms, fall geoms, and a scratch mask of geoms on the ground.
        self._is_ground = np.zeros(m.ngeom, dtype=bool)
        self._is_ground[[m.geom(g).id for g in self.ground_geoms]] = True
        self._is_fall = np.zeros(m.ngeom, dtype=bool)
        self._is_fall[[m.geom(g).id for g in FALL_GEOMS]] = True
        self._on_ground = np.zeros(m.ngeom, dtype=bool)
        self._gyro = slice(m.sensor_adr[m.sensor("gyro").id], m.sensor_adr[m.sensor("gyro").id] + 3)
        vel = m.sensor_adr[m.sensor("velocimeter").id]
        self._velocimeter = slice(vel, vel + 3)
        self.expert_reference = bool(expert_reference)
        self._reference = None
        self._seed: int | None = None
        super().__init__(model, image_size, render_mode, render_size)

    ground_geoms: tuple[str, ...] = ("floor",)  # what the feet stand on and a fall touches
    expert_dir: Path = EXPERT_DIR  # the RL expert's weights and reference rewards

    def _build_model(self) -> mujoco.MjModel:
        return mujoco.MjModel.from_xml_path(str(XML_PATH))

    def ground_height(self, x: float, y: float) -> float:
        """Height of the ground under (x, y): flat here."""
        return 0.0

    def base_height(self) -> float:
        """The trunk centre's height above the ground under it (m)."""
        q = self.data.qpos
        return float(q[2] - self.ground_height(q[0], q[1]))

    # ----- spaces ----------------------------------------------------------------------------
    def camera_names(self) -> dict[str, str]:
        return {}  # proprio only, as the Go1 embodiment of the spec

    def _extra_observation_spaces(self) -> dict[str, spaces.Space]:
        return {PROPRIO_QUADRUPED: spaces.Box(PROPRIO_LOW, PROPRIO_HIGH, dtype=np.float32)}

    def _make_action_space(self) -> spaces.Box:
        return spaces.Box(robot.JOINT_LOW.copy(), robot.JOINT_HIGH.copy(), dtype=np.float32)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.render_camera("track", self.render_size)

    # ----- episode ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._seed = None if seed is None else int(seed)
        obs, info = super().reset(seed=seed, options=options)
        self._reference = None
        self.start_snapshot = self.snapshot()
        return obs, info

    @property
    def episode_seed(self) -> int | None:
        """The seed the current episode was reset with (``None`` when none was given)."""
        return self._seed

    def snapshot(self) -> dict[str, Any]:
        """The full simulation and command state, with its digest (see ``restore_snapshot``)."""
        kind = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, kind))
        mujoco.mj_getState(self.model, self.data, state, kind)
        return {
            "state": state,
            "heading": self.heading,
            "prev_action": self._prev_action.copy(),
            "action": self._action.copy(),
            "prev_qvel": self._prev_qvel.copy(),
            "start_pos": self._start_pos.copy(),
            "steps": self._steps,
            "digest": self.state_digest(),
        }

    def restore_snapshot(self, snap: dict[str, Any]) -> dict[str, Any]:
        """Put the env back into ``snap``'s state (same episode from there); return the obs."""
        kind = mujoco.mjtState.mjSTATE_INTEGRATION
        mujoco.mj_setState(self.model, self.data, snap["state"], kind)
        mujoco.mj_forward(self.model, self.data)
        self.heading = snap["heading"]
        self._prev_action = snap["prev_action"].copy()
        self._action = snap["action"].copy()
        self._prev_qvel = snap["prev_qvel"].copy()
        self._start_pos = snap["start_pos"].copy()
        self._steps = snap["steps"]
        self._cum_reward, self._fell = 0.0, False
        return self._get_obs()

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        d = self.data
        self.heading = float(rng.uniform(-math.pi, math.pi))
        yaw = self.heading + float(rng.uniform(-0.1, 0.1))
        q = robot.STANDING_POSE + rng.uniform(-0.05, 0.05, size=12)
        d.qpos[:3] = (0.0, 0.0, robot.STANDING_HEIGHT + 0.02 + self.ground_height(0.0, 0.0))
        d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        d.qpos[self._qpos_idx] = q
        d.ctrl[self._act_idx] = robot.STANDING_POSE
        for _ in range(round(SETTLE_S / self.model.opt.timestep)):
            mujoco.mj_step(self.model, d)
        d.time = 0.0
        mujoco.mj_forward(self.model, d)
        self._prev_action = robot.STANDING_POSE.astype(np.float64).copy()
        self._action = self._prev_action.copy()
        self._prev_qvel = d.qvel[self._qvel_idx].copy()
        self._start_pos = d.qpos[:2].copy()
        self._cum_reward = 0.0
        self._fell = False
        self._last_score = float("nan")
        return {LANGUAGE_INSTRUCTION: self.task_spec.task}

    def state_digest(self) -> str:
        """A digest of the full simulation and command state: equal digests, equal episodes."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        h = hashlib.sha256(state.tobytes())
        h.update(np.array([self.heading, self._steps], dtype=np.float64).tobytes())
        h.update(self._prev_action.tobytes())
        return h.hexdigest()[:16]

    def _apply_action(self, action: np.ndarray) -> None:
        self._prev_action = self._action
        self._action = action.astype(np.float64)
        self.data.ctrl[self._act_idx] = self._action

    # ----- state queries ---------------------------------------------------------------------
    def base_rotation(self) -> np.ndarray:
        return self.data.xmat[self._trunk].reshape(3, 3)

    def projected_gravity(self) -> np.ndarray:
        return -self.base_rotation()[2].copy()

    def heading_error(self) -> float:
        return angle_wrap(quat_yaw(self.data.qpos[3:7]) - self.heading)

    def gait_phase(self) -> float:
        return 2.0 * math.pi * GAIT_HZ * self._steps * self.dt

    def foot_contacts(self) -> np.ndarray:
        """1.0 for each foot (FR, FL, RR, RL) touching the ground."""
        pairs = self.data.contact.geom[: self.data.ncon]
        ground = self._is_ground[pairs]
        other = np.where(ground[:, 0], pairs[:, 1], pairs[:, 0])
        mask = self._on_ground
        mask[:] = False
        mask[other[ground.any(axis=1)]] = True
        return mask[self._foot_geoms].astype(np.float64)

    def _fall_contact(self) -> bool:
        pairs = self.data.contact.geom[: self.data.ncon]
        with_ground = self._is_ground[pairs].any(axis=1)
        return bool(self._is_fall[pairs[with_ground]].any())

    def fallen(self) -> bool:
        g = self.projected_gravity()
        tilt = math.acos(max(-1.0, min(1.0, -g[2])))
        return self.base_height() < FALL_HEIGHT or tilt > FALL_TILT or self._fall_contact()

    def forward_progress(self) -> float:
        """Distance travelled along the commanded heading since the start (m)."""
        delta = self.data.qpos[:2] - self._start_pos
        return float(delta[0] * math.cos(self.heading) + delta[1] * math.sin(self.heading))

    def proprio(self) -> np.ndarray:
        d = self.data
        herr = self.heading_error()
        phase = self.gait_phase()
        p = np.concatenate(
            [
                d.qpos[3:7],
                d.sensordata[self._gyro],
                self.projected_gravity(),
                d.sensordata[self._velocimeter],
                (math.sin(herr), math.cos(herr)),
                d.qpos[self._qpos_idx],
                d.qvel[self._qvel_idx],
                self._action,
                self.foot_contacts(),
                (self.base_height(), COMMAND_SPEED, math.sin(phase), math.cos(phase)),
            ]
        )
        return np.clip(p, PROPRIO_LOW, PROPRIO_HIGH).astype(np.float32)

    def _observe_extra(self) -> dict[str, Any]:
        return {PROPRIO_QUADRUPED: self.proprio()}

    # ----- reward, metric --------------------------------------------------------------------
    def reward_terms(self) -> dict[str, float]:
        d = self.data
        vx, vy, vz = d.sensordata[self._velocimeter]
        wx, wy, _ = d.sensordata[self._gyro]
        g = self.projected_gravity()
        herr = self.heading_error()
        # World-frame velocity across the commanded path (crabbing or drifting sideways).
        v_across = -d.qvel[0] * math.sin(self.heading) + d.qvel[1] * math.cos(self.heading)
        qvel = d.qvel[self._qvel_idx]
        qacc = (qvel - self._prev_qvel) / self.dt
        self._prev_qvel = qvel.copy()
        tau = d.actuator_force[self._act_idx]
        # The clock of the step just simulated: stance wanted where sign * sin(phase) >= 0.
        phase = 2.0 * math.pi * GAIT_HZ * (self._steps - 0.5) * self.dt
        want = (TROT_SIGN * math.sin(phase) >= 0).astype(np.float64)
        raw = {
            "tracking_lin_vel": math.exp(-((vx - COMMAND_SPEED) ** 2 + vy**2) / TRACKING_SIGMA),
            "tracking_heading": math.exp(-(herr**2) / HEADING_SIGMA),
            "tracking_path": math.exp(-(v_across**2) / PATH_SIGMA),
            "gait": float(np.mean(self.foot_contacts() == want)),
            "alive": 1.0,
            "orientation": float(g[0] ** 2 + g[1] ** 2),
            "base_height": float((self.base_height() - TARGET_HEIGHT) ** 2),
            "lin_vel_z": float(vz**2),
            "ang_vel_xy": float(wx**2 + wy**2),
            "hip_abduction": float(np.sum(d.qpos[self._qpos_idx[0::3]] ** 2)),
            "action_rate": float(np.sum((self._action - self._prev_action) ** 2)),
            "joint_acc": float(np.sum(qacc**2)),
            "torque": float(np.sum(tau**2)),
            "fall": float(self._fell),
        }
        terms = {k: REWARD_WEIGHTS[k] * v for k, v in raw.items()}
        # legged gym's ``only_positive_rewards``: the step's reward before the fall term is
        # clipped at 0, so that ending the episode early never pays.
        total = sum(v for k, v in terms.items() if k != "fall")
        terms["positive_clip"] = max(0.0, -total)
        return terms

    def _evaluate(self) -> Evaluation:
        self._fell = self.fallen()
        terms = self.reward_terms()
        self._cum_reward += float(sum(terms.values()))
        score = self._score() if self.expert_reference else float("nan")
        self._last_score = score
        metrics: dict[str, Any] = {
            "partial_success": bool(score >= 0.5),
            "fell": self._fell,
            "forward_progress": self.forward_progress(),
        }
        # The running summary, every step: whichever step ends the episode (a fall, the time
        # limit of whatever TimeLimit wraps the env) carries the run's summary.
        metrics["episode_metrics"] = self.episode_metrics()
        return Evaluation(success=not self._fell, score=score, reward_terms=terms, metrics=metrics)

    def _score(self) -> float:
        if self._reference is None:
            from crossformer_bench.envs.go1.reference import reference_for

            self._reference = reference_for(self)
        return normalized_score(self._cum_reward, self.expert_reward())

    def expert_reward(self) -> float:
        """The expert's reward the score is measured against: its accumulated reward over the
        same steps from the same start; after a fall at step k, that extended at the expert's
        rate to the whole run (H = 30000 steps): R_ref(k) H / k."""
        if self._reference is None:
            return float("nan")
        k = self._steps
        ref = self._reference.cumulative(k)
        if self._fell:
            ref *= max(self.task_spec.max_episode_steps, k) / k
        return ref

    def episode_metrics(self) -> dict[str, Any]:
        """The run's summary, as the final step's ``info["episode_metrics"]``."""
        sim_seconds = self._steps * self.dt
        distance = self.forward_progress()
        return {
            "reward": self._cum_reward,
            "expert_reward": self.expert_reward(),
            "forward_speed": distance / sim_seconds if sim_seconds > 0 else 0.0,
            "distance_m": distance,
            "fell": bool(self._fell),
            "sim_seconds": sim_seconds,
        }

    def step(self, action: Any):
        obs, reward, _, truncated, info = super().step(action)
        if "diverged" in info:
            return obs, reward, False, truncated, info
        return obs, reward, bool(self._fell), truncated, info

    def _step_info(self) -> dict[str, Any]:
        """``base_pose``: the trunk's position (m) and yaw (rad), tracing the robot."""
        q = self.data.qpos
        return {"base_pose": np.array([q[0], q[1], q[2], quat_yaw(q[3:7])])}

    # ----- expert ----------------------------------------------------------------------------
    def make_expert(self, noise: float = 0.0):
        """The shipped PPO expert (``assets/go1_expert``), mapping observations to joint targets."""
        from crossformer_bench.envs.go1.expert import Go1Expert

        return Go1Expert(self, noise=noise, weights_dir=self.expert_dir)
