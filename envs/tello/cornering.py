"""``CrossFormer/Tello-Cornering-v0``: a Tello quadcopter follows the map around corners at a
fixed height, through the same nav head as the ground robots (zero-shot in the paper)."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from crossformer_bench.envs.nav.layouts import TELLO_LOCATIONS
from crossformer_bench.envs.nav.nav_env import ROBOT, NavEnv

XML_DIR = Path(__file__).parent / "xmls"
MASS = 0.08  # kg
IX, IY, IZ = 6.8e-5, 7.5e-5, 1.2e-4  # kg m^2, principal inertia
MAX_THRUST = 0.45  # N a rotor (the actuators' ctrlrange)
ARM = 0.045  # m, each rotor hub's offset along x and along y
YAW_COEF = 0.006  # N m of reaction torque per N of thrust
ROTORS = ("rotor_fl", "rotor_fr", "rotor_rl", "rotor_rr")
ROTOR_XY = np.array([[ARM, ARM], [ARM, -ARM], [-ARM, ARM], [-ARM, -ARM]])
ROTOR_SPIN = np.array([1.0, -1.0, -1.0, 1.0])
# (thrust, roll torque, pitch torque, yaw torque) = MIXER @ rotor forces
MIXER = np.stack([np.ones(4), ROTOR_XY[:, 1], -ROTOR_XY[:, 0], YAW_COEF * ROTOR_SPIN])
# MIXER's inverse as LAPACK's LU gives it with OpenBLAS's AVX2 kernels (its last bits are those
# kernels' rounding), written out: the AVX-512 kernels round otherwise, and the rows' episodes and
# fingerprints are to be one on every CPU. ``tests/test_nav.py`` checks it inverts MIXER.
MIXER_INV = np.array(
    [
        [0.25, 5.555555555555556, -5.555555555555556, 41.66666666666665],
        [0.24999999999999997, -5.555555555555555, -5.5555555555555545, -41.66666666666666],
        [0.24999999999999997, 5.5555555555555545, 5.555555555555555, -41.66666666666666],
        [0.25, -5.555555555555555, 5.555555555555555, 41.666666666666664],
    ]
)
GRAVITY = 9.81


class TelloCorneringEnv(NavEnv):
    """Cornering with a Tello quadcopter at a fixed flight height.

    ## Description
    Three locations, 2.4 to 2.6 m wide halls with 2.6 m walls: a left turn, a right turn, and a
    corridor with two turns. No Tello data enters the training mixture (the spec marks the
    embodiment ``zero_shot``): the policy must transfer from the ground robots' nav head. The
    shared ``NavEnv`` docstring has the spaces, metric and options.

    ## Robot
    Rigid-body quadrotor dynamics: an 80 g body with four thrust actuators (up to 0.45 N each)
    whose reaction torques turn it. Like the real Tello's flight controller, an onboard controller
    (a geometric attitude controller under velocity and height loops, run every physics step)
    tracks the arc controller's forward speed (at most 0.5 m/s) and yaw rate (at most 1.5 rad/s)
    while holding the flight height of 1.0 m, so the 2-D waypoints of the nav head apply
    unchanged. The ``image_nav`` camera looks ahead, 5 degrees down, 70 degrees vertical field of
    view.

    ## Starting State
    Hovering at rest at a seeded place of the route's first 35 % (by length), up to 0.5 m to
    either side of it and at least 0.3 m from the walls, facing any way (uniform over the full
    turn), as the LoCoBot starts.

    ## Episode End
    Terminates on success (the goal node reached); truncates at the time limit (400 steps, 100 s)
    or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Tello-Cornering-v0"
    locations = TELLO_LOCATIONS
    robot_xml = XML_DIR / "tello.xml"
    start_share, start_lateral, start_heading = 0.35, 0.5, math.pi
    physics_dt = 0.0025
    flight_height = 1.0  # m
    # Loop gains: horizontal velocity and height (1/s, 1/s^2), attitude (natural frequency rad/s).
    k_vel, k_z, d_z = 2.5, 16.0, 8.0
    att_wn, att_zeta = 25.0, 0.9

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._rotors = np.array([self.model.actuator(ROBOT + n).id for n in ROTORS])
        self._body = self.model.body(ROBOT + "base").id
        self._command = (0.0, 0.0)
        self._yaw_ref = 0.0
        if self._rotors.tolist() != list(range(self._rotors[0], self._rotors[0] + 4)):
            raise ValueError(f"{self.robot_xml.name}: the rotor actuators must be consecutive")
        self._rotor_slice = slice(int(self._rotors[0]), int(self._rotors[0]) + 4)
        self._dt = self.model.opt.timestep
        self._att_gains = (self.att_wn**2, 2 * self.att_zeta * self.att_wn)
        self._mat9 = np.zeros(9)
        R = self._mat9.reshape(3, 3)  # a view: mju_quat2Mat fills it in place
        A = np.zeros((3, 4))  # [desired attitude | force to apply]
        r, v = self._root_q, self._root_v  # views into MjData, made once: it is never replaced
        self._views = (
            self.data.qpos[r : r + 3],
            self.data.qpos[r + 3 : r + 7],
            self.data.qvel[v : v + 6],  # linear (world), angular (body frame) velocity
            R.T,
            A,
            A[:, 3],
            np.zeros(3),  # desired body y before normalising
            np.zeros(4),  # thrust and body torques
        )
        self._RtA, self._rotor = np.zeros((3, 4)), np.zeros(4)
        self._rotor_ctrl = self.data.ctrl[self._rotor_slice]

    def _drive(self, v: float, w: float) -> None:
        self._command = (v, w)

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        self.set_root(np.array([x, y, self.flight_height]), yaw)
        self._command = (0.0, 0.0)
        self._yaw_ref = yaw
        self.data.ctrl[self._rotors] = MASS * GRAVITY / 4

    def _after_substep(self) -> None:
        """The onboard flight controller: velocity and height loops, then attitude, then the
        rotor mixer; it sets the rotor thrusts for the next physics step.

        It runs every physics step (100 a control step), so it is written on Python floats, with
        numpy (BLAS) only for the dot and matrix products, which use fused multiply-adds that
        plain Python cannot repeat: the arithmetic, and so every episode, is bit for bit that of
        the plain numpy form (``tests/test_nav.py`` holds that form and checks the two agree)."""
        pos, quat, qvel, Rt, A, f, y, u = self._views
        v_cmd, w_cmd = self._command
        self._yaw_ref = yaw = self._yaw_ref + w_cmd * self._dt
        mujoco.mju_quat2Mat(self._mat9, quat)
        vx, vy, vz, ox, oy, oz = qvel.tolist()
        hx, hy = math.cos(yaw), math.sin(yaw)  # the heading to fly, level
        # Velocity and height loops: the force to apply (world frame), A's last column.
        kv = self.k_vel
        A[0, 3] = fx = MASS * (kv * (v_cmd * hx - vx) + 0.0)
        A[1, 3] = fy = MASS * (kv * (v_cmd * hy - vy) + 0.0)
        A[2, 3] = fz = MASS * (
            self.k_z * (self.flight_height - float(pos[2])) - self.d_z * vz + GRAVITY
        )
        n = math.sqrt(f.dot(f))
        zx, zy, zz = fx / n, fy / n, fz / n  # desired body z: along the force
        y[0], y[1], y[2] = yx, yy, yz = zy * 0.0 - zz * hy, zz * hx - zx * 0.0, zx * hy - zy * hx
        n = math.sqrt(y.dot(y))
        yx, yy, yz = yx / n, yy / n, yz / n  # desired body y: z x heading, normalised
        # The desired attitude R_d (A's first three columns); then R^T A = [P | R^T f] with
        # P = R^T R_d, whose transpose is R_d^T R, so the rotation error's vee comes from
        # e = R_d^T R - R^T R_d = P^T - P, and the collective thrust is (R^T f)_z.
        A[0, 0], A[0, 1], A[0, 2] = yy * zz - yz * zy, yx, zx
        A[1, 0], A[1, 1], A[1, 2] = yz * zx - yx * zz, yy, zy
        A[2, 0], A[2, 1], A[2, 2] = yx * zy - yy * zx, yz, zz
        (_, p01, p02, _), (p10, _, p12, _), (p20, p21, p22, thrust) = Rt.dot(
            A, out=self._RtA
        ).tolist()
        a, b = self._att_gains
        iox, ioy, ioz = IX * ox, IY * oy, IZ * oz
        u[0] = thrust
        u[1] = -IX * (a * (0.5 * (p12 - p21)) + b * (ox - p02 * w_cmd)) + (oy * ioz - oz * ioy)
        u[2] = -IY * (a * (0.5 * (p20 - p02)) + b * (oy - p12 * w_cmd)) + (oz * iox - ox * ioz)
        u[3] = -IZ * (a * (0.5 * (p01 - p10)) + b * (oz - p22 * w_cmd)) + (ox * ioy - oy * iox)
        ctrl = self._rotor_ctrl
        t0, t1, t2, t3 = MIXER_INV.dot(u, out=self._rotor).tolist()  # the rotor forces, clipped:
        ctrl[0] = 0.0 if t0 <= 0.0 else (MAX_THRUST if t0 >= MAX_THRUST else t0)
        ctrl[1] = 0.0 if t1 <= 0.0 else (MAX_THRUST if t1 >= MAX_THRUST else t1)
        ctrl[2] = 0.0 if t2 <= 0.0 else (MAX_THRUST if t2 >= MAX_THRUST else t2)
        ctrl[3] = 0.0 if t3 <= 0.0 else (MAX_THRUST if t3 >= MAX_THRUST else t3)
