"""The LoCoBot: a Kobuki differential-drive base with its camera at the real height."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from crossformer_bench.envs.nav.nav_env import ROBOT, NavEnv

XML_DIR = Path(__file__).parent / "xmls"
WHEEL_RADIUS = 0.035  # m (Kobuki)
WHEEL_SEPARATION = 0.230  # m


class LoCoBotNavEnv(NavEnv):
    """LoCoBot topological-map navigation (the shared ``NavEnv`` docstring has the spaces).

    ## Robot
    A Kobuki base (354 mm, 70 mm wheels 230 mm apart, two casters, about 6 kg with the LoCoBot
    mast) driven by wheel-velocity actuators; the arc controller's forward speed (at most 0.5 m/s)
    and yaw rate (at most 1.5 rad/s) become wheel speeds. The ``image_nav`` camera is 0.55 m above
    the floor, tilted 15 degrees down, 75 degrees vertical field of view. Waypoints are bounded
    by +-0.125 m (full speed for one 4 Hz step).

    ## Starting State
    At rest at a seeded place of the route's first 35 % (by length), up to 0.5 m to either side
    of it and at least 0.3 m from the walls and obstacles, facing any way (uniform over the full
    turn): the policy has to find the route from what it sees, as driving straight ahead or
    replaying another episode's actions does not.

    ## Episode End
    Terminates on success (the goal node reached); truncates at the time limit (400 steps, 100 s)
    or on divergence.
    """

    robot_xml = XML_DIR / "locobot.xml"
    start_share, start_lateral, start_heading = 0.35, 0.5, math.pi

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._wheels = np.array(
            [self.model.actuator(ROBOT + n).id for n in ("left_wheel", "right_wheel")]
        )

    def _drive(self, v: float, w: float) -> None:
        half = WHEEL_SEPARATION / 2
        self.data.ctrl[self._wheels] = np.array([v - w * half, v + w * half]) / WHEEL_RADIUS

    def _place_robot(self, x: float, y: float, yaw: float) -> None:
        self.set_root(np.array([x, y, 0.0005]), yaw)
        self.data.ctrl[self._wheels] = 0.0
