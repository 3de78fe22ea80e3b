"""``CrossFormer/LoCoBot-SharpCornering-v0``: follow the map through turns sharper than 90
degrees."""

from __future__ import annotations

from crossformer_bench.envs.locobot.locobot import LoCoBotNavEnv
from crossformer_bench.envs.nav.layouts import LOCOBOT_LOCATIONS
from crossformer_bench.envs.nav.procedural import LayoutFamily


class LoCoBotSharpCorneringEnv(LoCoBotNavEnv):
    """Sharp cornering.

    ## Description
    Two locations, 1.5 m wide corridors: a hairpin (11 m out, a 2.4 m U-turn, 10 m back beside
    the way out, behind a wall) and a zig-zag with two 143-degree turns.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/LoCoBot-SharpCornering-v0"
    training_families = (LayoutFamily("sharp cornering", 24, width=(1.5, 1.8)),)
    locations = LOCOBOT_LOCATIONS["sharp cornering"]
