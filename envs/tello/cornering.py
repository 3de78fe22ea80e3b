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
INERTIA = np.array([6.8e-5, 7.5e-5, 1.2e-4])  # kg m^2
ARM = 0.045  # m, each rotor hub's offset along x and along y
YAW_COEF = 0.006  # N m of reaction torque per N of thrust
ROTORS = ("rotor_fl", "rotor_fr", "rotor_rl", "rotor_rr")
ROTOR_XY = np.array([[ARM, ARM], [ARM, -ARM], [-ARM, ARM], [-ARM, -ARM]])
ROTOR_SPIN = np.array([1.0, -1.0, -1.0, 1.0])
# (thrust, roll torque, pitch torque, yaw torque) = MIXER @ rotor forces
MIXER = np.stack([np.ones(4), ROTOR_XY[:, 1], -ROTOR_XY[:, 0], YAW_COEF * ROTOR_SPIN])
MIXER_INV = np.linalg.inv(MIXER)
GRAVITY = 9.81


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (``np.cross`` costs ten times more at this size)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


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
        self._mat9 = np.zeros(9)

    def _drive(self, v: float, w: float) -> None:
        self._command = (v, w)

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        self.set_root(np.array([x, y, self.flight_height]), yaw)
        self._command = (0.0, 0.0)
        self._yaw_ref = yaw
        self.data.ctrl[self._rotors] = MASS * GRAVITY / 4

    def _after_substep(self) -> None:
        """The onboard flight controller: velocity and height loops, then attitude, then the
        rotor mixer; it sets the rotor thrusts for the next physics step."""
        d, dt = self.data, self.model.opt.timestep
        v_cmd, w_cmd = self._command
        self._yaw_ref = self._yaw_ref + w_cmd * dt
        q = d.qpos[self._root_q : self._root_q + 7]
        mujoco.mju_quat2Mat(self._mat9, q[3:7])
        R = self._mat9.reshape(3, 3)
        vel = d.qvel[self._root_v : self._root_v + 3]
        omega = d.qvel[self._root_v + 3 : self._root_v + 6]  # body frame for a free joint
        heading = np.array([math.cos(self._yaw_ref), math.sin(self._yaw_ref), 0.0])
        acc = self.k_vel * (v_cmd * heading - vel)
        acc[2] = self.k_z * (self.flight_height - q[2]) - self.d_z * vel[2]
        force = MASS * (acc + [0.0, 0.0, GRAVITY])
        z_d = force / np.linalg.norm(force)
        y_d = _cross(z_d, heading)
        y_d /= math.sqrt(y_d @ y_d)
        R_d = np.column_stack([_cross(y_d, z_d), y_d, z_d])
        e = R_d.T @ R - R.T @ R_d
        e_rot = 0.5 * np.array([e[2, 1], e[0, 2], e[1, 0]])
        w_ref = np.array([0.0, 0.0, w_cmd])
        torque = -INERTIA * (
            self.att_wn**2 * e_rot + 2 * self.att_zeta * self.att_wn * (omega - R.T @ R_d @ w_ref)
        ) + _cross(omega, INERTIA * omega)
        thrust = float(force @ R[:, 2])
        rotor = MIXER_INV @ np.r_[thrust, torque]
        d.ctrl[self._rotors] = np.clip(rotor, 0.0, 0.45)
