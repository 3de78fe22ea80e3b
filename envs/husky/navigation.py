"""``CrossFormer/Husky-Navigation-v0``: a Clearpath Husky follows the map along outdoor paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crossformer_bench.envs.nav.layouts import HUSKY_LOCATIONS
from crossformer_bench.envs.nav.nav_env import ROBOT, NavEnv
from crossformer_bench.envs.nav.procedural import LayoutFamily

XML_DIR = Path(__file__).parent / "xmls"
WHEEL_RADIUS = 0.165  # m
TRACK = 0.555  # m between the left and right wheels' centres
# Skid steering slips: the wheel speed difference that turns the robot at ``w`` is larger than
# a differential drive's (the Husky's ROS controller uses a wheel separation multiplier too).
SKID_MULTIPLIER = 1.5
WHEELS = ("front_left_wheel", "rear_left_wheel", "front_right_wheel", "rear_right_wheel")
CAMERA_HEIGHT = 0.7  # m


class HuskyNavigationEnv(NavEnv):
    """Husky topological-map navigation along wide outdoor-ish paths (data only).

    ## Description
    Stands in for the GNM navigation data (the paper's GNM mix includes Husky recordings from
    RECON and SCAND). Two locations, 3.2 to 3.6 m wide paths between low hedges: a park path
    that weaves past a rock and a crate, and a farm track with two bends. The env is not part
    of the paper's evaluation table (``data_only=True``): it exists so the data generators can
    record a Husky dataset for the training mixture. The shared ``NavEnv`` docstring documents
    the map, metric, options and info.

    ## Robot
    A Clearpath Husky A200 from its datasheet: 0.99 x 0.67 m chassis, four 0.33 m wheels on a
    0.512 m wheelbase and 0.555 m track, about 50 kg, skid-steered by wheel-velocity actuators
    (each side's wheels share a speed). The arc controller's forward speed (at most 1.0 m/s, the
    Husky's top speed) and yaw rate (at most 2.0 rad/s) become side speeds, the yaw term scaled
    by a skid multiplier of 1.5 and corrected every physics step by an onboard yaw-rate loop on
    the measured body rate (the wheels slip sideways as a skid-steered robot turns, so open-loop
    wheel speeds turn it far less than asked); forward speed changes are ramped within the Husky
    velocity controller's acceleration limit (3 m/s^2). The ``image_nav`` camera is 0.7 m above
    the ground on a mast, tilted 10 degrees down, 75 degrees vertical field of view.

    ## Action Space
    ``Box(-0.25, 0.25, (2,), float32)``: the waypoint (x ahead, y left, metres in the robot's
    frame) to reach by the end of the 4 Hz step; 0.25 m is full speed for one step.

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0 | waypoint x (ahead) | -0.25 | 0.25 | m |
    | 1 | waypoint y (left) | -0.25 | 0.25 | m |

    ## Observation Space
    ``image_nav`` (the egocentric camera) and ``goal_image_nav`` (the current subgoal's image),
    uint8 HxWx3 at ``image_size``.

    ## Rewards
    ``reward_progress``: subgoals gained this step over the path's subgoals (they sum to the
    score).

    ## Starting State
    At the map's start, up to 0.15 m to either side of the route and 0.25 rad off its
    direction, at rest; seed ``s`` uses location ``s % 2``.

    ## Episode End
    Terminates on success (the goal node reached); truncates at the time limit (220 steps, 55 s)
    or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Husky-Navigation-v0"
    locations = HUSKY_LOCATIONS
    training_families = (
        LayoutFamily("obstacle avoidance", 20, (3.2, 3.8), wall_height=0.9, robot_radius=0.6),
        LayoutFamily("cornering", 20, (3.0, 3.8), wall_height=0.9, robot_radius=0.6),
    )
    robot_xml = XML_DIR / "husky.xml"
    v_max = 1.0
    w_max = 2.0
    expert_speed = 0.9

    # Onboard yaw-rate loop (IMU feedback, run every physics step): proportional and integral
    # gains on the yaw-rate error, added to the commanded yaw rate before the wheel mixing.
    k_yaw, ki_yaw = 2.0, 6.0
    # Forward acceleration limit of the Husky's velocity controller (husky_control's default).
    max_lin_acc = 3.0  # m/s^2

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._wheels = np.array([self.model.actuator(ROBOT + n).id for n in WHEELS])
        self._command = (0.0, 0.0)
        self._ramped = 0.0  # forward speed, ramped
        self._yaw_int = 0.0

    def _drive(self, v: float, w: float) -> None:
        self._command = (v, w)

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        self.set_root(np.array([x, y, 0.0005]), yaw)
        self._command = (0.0, 0.0)
        self._ramped = 0.0
        self._yaw_int = 0.0
        self.data.ctrl[self._wheels] = 0.0

    def _after_substep(self) -> None:
        """Wheel speeds for the next physics step: the commanded forward speed, ramped within
        the acceleration limit, and the yaw rate corrected by the yaw-rate loop (a skid-steered
        robot's wheels slip as it turns)."""
        dt = self.model.opt.timestep
        (v_cmd, w), v = self._command, self._ramped
        v += float(np.clip(v_cmd - v, -self.max_lin_acc * dt, self.max_lin_acc * dt))
        self._ramped = v
        error = w - float(self.data.qvel[self._root_v + 5])
        self._yaw_int = float(np.clip(self._yaw_int + error * dt, -1.0, 1.0))
        w_eff = w + self.k_yaw * error + self.ki_yaw * self._yaw_int
        half = SKID_MULTIPLIER * TRACK / 2
        left, right = (v - w_eff * half) / WHEEL_RADIUS, (v + w_eff * half) / WHEEL_RADIUS
        self.data.ctrl[self._wheels] = [left, left, right, right]
