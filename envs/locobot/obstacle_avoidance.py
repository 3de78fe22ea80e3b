"""``CrossFormer/LoCoBot-ObstacleAvoidance-v0``: follow the map around obstacles in the way."""

from __future__ import annotations

from crossformer_bench.envs.locobot.locobot import LoCoBotNavEnv
from crossformer_bench.envs.nav.layouts import LOCOBOT_LOCATIONS
from crossformer_bench.envs.nav.procedural import LayoutFamily


class LoCoBotObstacleAvoidanceEnv(LoCoBotNavEnv):
    """Obstacle avoidance.

    ## Description
    Two locations: a 24 m hallway with a chair, a bin and a crate standing in the robot's way,
    and a bending lobby with a bench, a bin and a chair. The map was recorded by a traversal that
    weaves around them, so following the subgoals means avoiding the obstacles.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/LoCoBot-ObstacleAvoidance-v0"
    training_families = (LayoutFamily("obstacle avoidance", 24, width=(2.2, 3.0)),)
    locations = LOCOBOT_LOCATIONS["obstacle avoidance"]
