"""``CrossFormer/Racecar-Navigation-v0``: an Ackermann-steered MIT racecar follows the map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from crossformer_bench.envs.nav.layouts import RACECAR_LOCATIONS, RACECAR_TURN_RADIUS
from crossformer_bench.envs.nav.nav_env import ROBOT, NavEnv
from crossformer_bench.envs.nav.procedural import LayoutFamily

XML_DIR = Path(__file__).parent / "xmls"
WHEEL_RADIUS = 0.05  # m
WHEELBASE = 0.325  # m
TRACK = 0.2  # m
MAX_STEER = 0.34  # rad, the steering servo's travel (inner wheel of the tightest turn)
# The tightest turn: the rear axle's centre on this radius, the inner front wheel at MAX_STEER.
MIN_TURN_RADIUS = WHEELBASE / math.tan(MAX_STEER) + TRACK / 2
CAMERA_HEIGHT = 0.2  # m


def ackermann(v: float, w: float, previous: float = 0.0) -> tuple[float, float, float, float]:
    """Rear wheel speeds (rad/s, left and right) and front steering angles (rad, left and right)
    for forward speed ``v`` and yaw rate ``w``: the curvature ``w / v`` clipped to the car's
    minimum turning radius. At (near) standstill the steering holds its ``previous`` curvature
    (a car cannot turn on the spot)."""
    kappa_max = 1.0 / MIN_TURN_RADIUS
    kappa = previous if abs(v) < 1e-3 else float(np.clip(w / v, -kappa_max, kappa_max))
    if abs(kappa) < 1e-9:
        return v / WHEEL_RADIUS, v / WHEEL_RADIUS, 0.0, 0.0
    r = 1.0 / kappa  # signed: positive turns left
    left = math.atan(WHEELBASE / (r - TRACK / 2))
    right = math.atan(WHEELBASE / (r + TRACK / 2))
    v_left, v_right = v * (r - TRACK / 2) / r, v * (r + TRACK / 2) / r
    return v_left / WHEEL_RADIUS, v_right / WHEEL_RADIUS, left, right


class RacecarNavigationEnv(NavEnv):
    """MIT racecar topological-map navigation on a track and a corridor (data only).

    ## Description
    Stands in for the GNM navigation data (the paper's GNM mix includes the 1/10-scale racecar
    recordings of the Seattle and Berkeley datasets). Two locations, 3 m wide between 0.6 m
    walls: an indoor track with a left turn and a basement corridor with an S-bend; their routes
    turn on 2 m arcs, more than twice the car's minimum turning radius. The env is not part of
    the paper's evaluation table (``data_only=True``): it exists so the data generators can
    record a racecar dataset. The shared ``NavEnv`` docstring documents the map, metric, options
    and info.

    ## Robot
    The MIT racecar (dimensions of pybullet_data's ``racecar.urdf``): 0.325 m wheelbase, 0.2 m
    track, 0.1 m wheels, about 4.8 kg, rear-wheel drive with Ackermann steering (each front wheel
    on its own kingpin, +-0.34 rad). The arc controller's yaw rate becomes a curvature ``w / v``,
    clipped to the minimum turning radius of about 1.0 m (rear axle centre), then the two
    steering angles and the rear wheel speeds (forward speed at most 1.0 m/s). At standstill the
    steering holds. The ``image_nav`` camera is 0.2 m above the ground at the front, tilted 5
    degrees down, 75 degrees vertical field of view.

    ## Expert
    ``make_expert`` returns a pure-pursuit expert on arcs the car can drive (``expert.py``): it
    keeps rolling through turns at the steering lock, perturbs curvature and speed when noisy,
    and backs up in a three-point turn if it ends up facing away from the path.

    ## Action Space
    ``Box(-0.25, 0.25, (2,), float32)``: the waypoint (x ahead, y left, metres in the robot's
    frame) to reach by the end of the 4 Hz step; 0.25 m is full speed for one step. A waypoint
    that needs a tighter turn than the car can make is reached as far as the steering allows.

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
    At the map's start, up to 0.15 m to either side of the route and 0.25 rad off its direction,
    wheels straight, at rest; seed ``s`` uses location ``s % 2``.

    ## Episode End
    Terminates on success (the goal node reached); truncates at the time limit (170 steps, 42.5 s)
    or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Racecar-Navigation-v0"
    locations = RACECAR_LOCATIONS
    training_families = (
        LayoutFamily(
            "cornering",
            24,
            (2.8, 3.4),
            wall_height=0.6,
            turn_radius=RACECAR_TURN_RADIUS,
            robot_radius=0.3,
        ),
    )
    robot_xml = XML_DIR / "racecar.xml"
    physics_dt = 0.005
    v_max = 1.0
    w_max = 2.0
    expert_speed = 0.9

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        act = self.model.actuator
        self._drive_act = np.array(
            [act(ROBOT + n).id for n in ("rear_left_wheel", "rear_right_wheel")]
        )
        self._steer_act = np.array([act(ROBOT + n).id for n in ("left_steering", "right_steering")])
        self._curvature = 0.0

    def _drive(self, v: float, w: float) -> None:
        wl, wr, sl, sr = ackermann(v, w, self._curvature)
        if abs(v) >= 1e-3:
            self._curvature = float(np.clip(w / v, -1 / MIN_TURN_RADIUS, 1 / MIN_TURN_RADIUS))
        self.data.ctrl[self._drive_act] = [wl, wr]
        self.data.ctrl[self._steer_act] = [sl, sr]

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        self.set_root(np.array([x, y, 0.0005]), yaw)
        self._curvature = 0.0
        self.data.ctrl[self._drive_act] = 0.0
        self.data.ctrl[self._steer_act] = 0.0

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.racecar.expert import CarPathFollowingExpert

        return CarPathFollowingExpert(self, noise=noise)
