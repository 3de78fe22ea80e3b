"""``CrossFormer/LoCoBot-Cornering-v0``: follow the map around corridor corners."""

from __future__ import annotations

from crossformer_bench.envs.locobot.locobot import LoCoBotNavEnv
from crossformer_bench.envs.nav.layouts import LOCOBOT_LOCATIONS
from crossformer_bench.envs.nav.procedural import LayoutFamily


class LoCoBotCorneringEnv(LoCoBotNavEnv):
    """Cornering.

    ## Description
    Two locations: an office corridor with one left turn (12 m + 11 m) and a lab corridor with a
    right turn then a left turn (9 + 8 + 6 m), 1.8 m wide.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/LoCoBot-Cornering-v0"
    training_families = (LayoutFamily("cornering", 24, width=(1.6, 2.2)),)
    locations = LOCOBOT_LOCATIONS["cornering"]
