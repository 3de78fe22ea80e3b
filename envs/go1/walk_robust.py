"""``CrossFormer/Go1-WalkRobust-v0``: the Go1 walk under pushes, friction and payload variation, on
gently uneven ground (a harder row beside the paper's flat one)."""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import mujoco
import numpy as np

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.envs.go1 import robot
from crossformer_bench.envs.go1.walk import XML_PATH, Go1WalkEnv

# Terrain: a sum of plane waves, periodic over TERRAIN_PERIOD in x and y, on a height field that
# covers +-TERRAIN_HALF around its centre; the field follows the robot in whole periods.
TERRAIN_PERIOD = 4.0  # m
TERRAIN_HALF = 8.0  # m
TERRAIN_CELL = 0.05  # m between height samples (TERRAIN_PERIOD is a whole number of them)
TERRAIN_AMPLITUDE = 0.025  # m: the ground lies within +-2.5 cm of z = 0
# Wave vectors (cycles per period in x, y): wavelengths 1.0 to 4.0 m; fixed phases.
TERRAIN_WAVES = ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (3, 1), (-1, 3), (4, 0), (0, 4))
TERRAIN_PHASE_SEED = 2024
FRICTION = (0.5, 1.0)  # ground and foot friction coefficient
PAYLOAD_KG = (-0.5, 1.0)  # added to the trunk's 5.2 kg
PAYLOAD_COM_M = 0.015  # the payload shifts the trunk's centre of mass up to this far in x and y
PUSH_EVERY = 100  # control steps (5 s) between pushes, on average
PUSH_JITTER = 30  # +- steps around each push's nominal time
# m/s: the largest horizontal velocity change of a push. At 0.4 the robust expert fell in 3 of
# the extended protocol's 10 runs (a score of 0.89); at 0.3 in none of them, while the flat-data
# MLP still falls in every run (docs/results/headroom.md, "The Go1 rows").
PUSH_SPEED = 0.3


def _wave_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wave numbers (rad/m), phases and amplitudes, scaled so heights span +-TERRAIN_AMPLITUDE."""
    k = 2.0 * math.pi / TERRAIN_PERIOD * np.asarray(TERRAIN_WAVES, dtype=np.float64)
    rng = np.random.default_rng(TERRAIN_PHASE_SEED)
    phase = rng.uniform(0.0, 2.0 * math.pi, len(k))
    amp = 1.0 / np.linalg.norm(k, axis=1)  # longer waves are taller: no steep short ripples
    n = round(TERRAIN_PERIOD / TERRAIN_CELL)
    g = np.arange(n) * TERRAIN_CELL
    xx, yy = np.meshgrid(g, g)
    h = np.tensordot(
        amp, np.sin(k[:, :1, None] * xx + k[:, 1:, None] * yy + phase[:, None, None]), 1
    )
    scale = TERRAIN_AMPLITUDE / np.abs(h).max()
    return k, phase, amp * scale


WAVE_K, WAVE_PHASE, WAVE_AMP = _wave_table()


def terrain_height(x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray | float:
    """The periodic terrain's height at (x, y) in its own frame (m)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    arg = WAVE_K[:, 0] * x[..., None] + WAVE_K[:, 1] * y[..., None] + WAVE_PHASE
    return np.sin(arg) @ WAVE_AMP


class Go1WalkRobustEnv(Go1WalkEnv):
    """Walk forward at 0.5 m/s, as in ``Go1WalkEnv``, through the perturbations a real Go1 meets.

    ## Description
    The robot, command, observation, action, reward and metric are ``Go1WalkEnv``'s (its
    docstring has the tables), with four perturbations, all drawn from the reset seed:

    - **Uneven ground**: a smooth height field within +-2.5 cm of level (ten plane waves of
      1 to 4 m wavelength, slopes under about 10 degrees), periodic over 4 m so it extends without
      end (the 16 m field follows the robot in whole periods). The seed shifts the terrain by
      U(0, 4) m in x and y. Observation entry 55 and the height reward measure the trunk's height
      above the ground under it.
    - **Friction**: the ground's and the feet's friction coefficient U(0.5, 1.0) (flat row: 1.0).
    - **Payload**: U(-0.5, 1.0) kg added to the trunk (inertia scaled with it), the trunk's
      centre of mass shifted by U(-1.5, 1.5) cm in x and in y.
    - **Pushes**: about every 5 s (100 steps +- 30), the trunk's horizontal velocity changes by
      a vector of random direction and a length up to 0.3 m/s (uniform over that disc).

    The expert (``assets/go1_robust_expert``) is the flat row's PPO expert trained further under
    these perturbations (``crossformer-bench train-expert go1-robust``); the score is normalised
    by its reward from the same start, pushes and terrain included.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Go1-WalkRobust-v0"
    ground_geoms = ("floor", "terrain")
    expert_dir = ASSETS_DIR / "go1_robust_expert"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        m = self.model
        self._terrain_mocap = m.body_mocapid[m.body("terrain").id]
        self._friction_geoms = [m.geom(g).id for g in ("floor", "terrain", *robot.FOOT_GEOMS)]
        self._nominal_friction = m.geom_friction[self._friction_geoms].copy()
        self._nominal_mass = float(m.body_mass[self._trunk])
        self._nominal_ipos = m.body_ipos[self._trunk].copy()
        self._nominal_inertia = m.body_inertia[self._trunk].copy()
        self.params: dict[str, Any] = {}

    def _build_model(self) -> mujoco.MjModel:
        spec = mujoco.MjSpec.from_file(str(XML_PATH))
        n = round(2 * TERRAIN_HALF / TERRAIN_CELL) + 1
        g = np.linspace(-TERRAIN_HALF, TERRAIN_HALF, n)
        xx, yy = np.meshgrid(g, g)  # rows along y, columns along x, as MuJoCo stores them
        h = terrain_height(xx, yy)
        elevation = 2.0 * TERRAIN_AMPLITUDE
        spec.add_hfield(
            name="terrain",
            size=[TERRAIN_HALF, TERRAIN_HALF, elevation, 0.1],
            nrow=n,
            ncol=n,
            userdata=((h + TERRAIN_AMPLITUDE) / elevation).ravel().tolist(),
        )
        body = spec.worldbody.add_body(name="terrain", mocap=True, pos=[0, 0, -TERRAIN_AMPLITUDE])
        body.add_geom(
            name="terrain",
            type=mujoco.mjtGeom.mjGEOM_HFIELD,
            hfieldname="terrain",
            material="floor",
            contype=1,
            conaffinity=1,
            condim=3,
            friction=[1.0, 0.02, 0.01],
        )
        floor = spec.geom("floor")
        floor.pos = [0.0, 0.0, -TERRAIN_AMPLITUDE - 0.01]  # under the field, seen beyond it
        return spec.compile()

    def ground_height(self, x: float, y: float) -> float:
        c = self.data.mocap_pos[self._terrain_mocap]
        return float(terrain_height(x - c[0], y - c[1]))

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        mu = float(rng.uniform(*FRICTION))
        payload = float(rng.uniform(*PAYLOAD_KG))
        com = rng.uniform(-PAYLOAD_COM_M, PAYLOAD_COM_M, 2)
        offset = rng.uniform(0.0, TERRAIN_PERIOD, 2)
        self.params = {
            "friction": mu,
            "payload_kg": payload,
            "payload_com_m": com.tolist(),
            "terrain_offset_m": offset.tolist(),
            "push_seed": int(rng.integers(2**31)),
        }
        self._apply_params()
        self.data.mocap_pos[self._terrain_mocap] = (*offset, -TERRAIN_AMPLITUDE)
        task = super()._reset_scene(rng)  # spawns the robot above the ground under it
        self._next_push = self._push(0)
        return task

    def _apply_params(self) -> None:
        m, p = self.model, self.params
        m.geom_friction[self._friction_geoms] = self._nominal_friction
        m.geom_friction[self._friction_geoms, 0] = p["friction"]
        mass = self._nominal_mass + p["payload_kg"]
        m.body_mass[self._trunk] = mass
        m.body_ipos[self._trunk] = self._nominal_ipos
        m.body_ipos[self._trunk, :2] += p["payload_com_m"]
        m.body_inertia[self._trunk] = self._nominal_inertia * mass / self._nominal_mass
        mujoco.mj_setConst(m, self.data)

    def _push(self, i: int) -> tuple[int, int, np.ndarray]:
        """The ``i``-th push: ``i``, the step it comes at, its velocity change (world xy, m/s)."""
        rng = np.random.default_rng([self.params["push_seed"], i])
        step = PUSH_EVERY * (i + 1) + int(rng.integers(-PUSH_JITTER, PUSH_JITTER + 1))
        angle = rng.uniform(-math.pi, math.pi)
        speed = PUSH_SPEED * math.sqrt(rng.uniform())
        return i, step, speed * np.array([math.cos(angle), math.sin(angle)])

    def _apply_action(self, action: np.ndarray) -> None:
        super()._apply_action(action)
        i, step, dv = self._next_push
        if self._steps == step:
            self.data.qvel[:2] += dv
            self._next_push = self._push(i + 1)
        self._follow_robot()

    def _follow_robot(self) -> None:
        """Move the height field by whole periods to keep the robot near its middle."""
        c = self.data.mocap_pos[self._terrain_mocap]
        shift = np.round((self.data.qpos[:2] - c[:2]) / TERRAIN_PERIOD)
        if shift.any():
            c[:2] += TERRAIN_PERIOD * shift

    def state_digest(self) -> str:
        """The flat row's digest, with the perturbations drawn and their ranges mixed in: a
        reference recorded under other pushes or ranges never matches (the start state alone
        would, as the first push comes after it)."""
        h = hashlib.sha256(super().state_digest().encode())
        ranges = (*FRICTION, *PAYLOAD_KG, PAYLOAD_COM_M, PUSH_EVERY, PUSH_JITTER, PUSH_SPEED)
        h.update(json.dumps([self.params, ranges, TERRAIN_AMPLITUDE], sort_keys=True).encode())
        return h.hexdigest()[:16]

    def snapshot(self) -> dict[str, Any]:
        return {**super().snapshot(), "params": dict(self.params), "next_push": self._next_push}

    def restore_snapshot(self, snap: dict[str, Any]) -> dict[str, Any]:
        self.params = dict(snap["params"])
        self._apply_params()
        self._next_push = snap["next_push"]
        return super().restore_snapshot(snap)

    def episode_metrics(self) -> dict[str, Any]:
        return {**super().episode_metrics(), "perturbation": dict(self.params)}
