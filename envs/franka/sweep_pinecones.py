"""``CrossFormer/Franka-SweepPinecones-v0``: "sweep the pinecones into the dustpan" (language)."""

from __future__ import annotations

import numpy as np

from crossformer_bench.envs.base import Evaluation
from crossformer_bench.envs.franka.tabletop import FrankaTabletopEnv

PINECONES = tuple(f"pinecone_{i}" for i in range(5))
REQUIRED_IN_PAN = 4  # of 5: the success share (80%)
PAN_HALF = np.array([0.071, 0.061])  # inside the walls, in the dustpan's frame
PAN_MAX_Z = 0.03
PINECONE_Z = 0.007
SPONGE_Z = 0.016  # the sponge's origin height when lying on the desk
PAN_OFFSET_Y = 0.17  # the dustpan's distance from the desk's centre line, to one side


class FrankaSweepPineconesEnv(FrankaTabletopEnv):
    """Sweep the pinecones into the dustpan, with the sponge as the broom.

    ## Description
    Five pinecones lie in a loose cluster on the desk. A dustpan (a 15 x 13 cm floor whose edge
    stands 0.8 mm proud of the desk, walls on three sides, held in place) waits to one side with
    its open edge toward them; a sponge lies on the other side. The robot has to pick up the
    sponge and use it as a tool to push the pinecones over the dustpan's lip. Which side the
    dustpan is on, and every position, are drawn from the seed. The instruction is "sweep the
    pinecones into the dustpan". The shared Franka docstring (``FrankaTabletopEnv``) documents
    the spaces.

    ## Success
    At least 4 of the 5 pinecones (80%) lie inside the dustpan (within its walls, on its floor)
    and every pinecone is at rest. ``info["pinecones_in_pan"]`` counts them each step. Partial
    success: the sponge has been lifted off the desk in the gripper.

    ## Episode End
    Terminates on success; truncates at the time limit (450 steps, 30 s) or on divergence.

    ## Version History
    - v0: initial version.
    """

    env_id = "CrossFormer/Franka-SweepPinecones-v0"
    xml_file = "sweep_pinecones.xml"

    def variants(self) -> tuple[str, ...]:
        """Which side of the desk the dustpan waits on (the sponge lies on the other)."""
        return ("pan left", "pan right")

    def _layout(self, rng: np.random.Generator) -> None:
        if self.requested_variant is None:
            side = float(rng.choice([-1.0, 1.0]))
        else:
            side = 1.0 if self.requested_variant == "pan left" else -1.0
        self.variant = "pan left" if side > 0 else "pan right"
        x_pan = rng.uniform(0.5, 0.6)
        self.side = side
        self.set_mocap_pose(
            "dustpan",
            np.array([x_pan, side * PAN_OFFSET_Y + rng.uniform(-0.01, 0.01), 0.0]),
            0.0 if side > 0 else np.pi,
        )
        centre = np.array(
            [x_pan + rng.uniform(-0.01, 0.01), -side * 0.02 + rng.uniform(-0.02, 0.02)]
        )
        for _ in range(1000):
            placed = centre + rng.uniform(-0.03, 0.03, (len(PINECONES), 2))
            gaps = np.linalg.norm(placed[:, None] - placed[None], axis=-1)
            if np.all(gaps[np.triu_indices(len(PINECONES), 1)] > 0.022):
                break
        else:
            raise RuntimeError("could not lay out the pinecones without overlap")
        for name, p in zip(PINECONES, placed, strict=True):
            self.set_body_pose(name, np.r_[p, PINECONE_Z], rng.uniform(-np.pi, np.pi))
        sponge = np.array(
            [rng.uniform(0.42, 0.5), -side * 0.2 + rng.uniform(-0.03, 0.03), SPONGE_Z]
        )
        self.set_body_pose("sponge", sponge, rng.uniform(-np.pi / 6, np.pi / 6))

    def _reset_task(self) -> None:
        self._lifted_ever = False

    def pinecones_in_pan(self) -> int:
        count = 0
        for name in PINECONES:
            local = self.body_frame_offset("dustpan", self.body_pos(name))
            count += bool(np.all(np.abs(local[:2]) < PAN_HALF) and local[2] < PAN_MAX_Z)
        return count

    def _evaluate(self) -> Evaluation:
        self._lifted_ever |= bool(self.grasped("sponge"))
        n = self.pinecones_in_pan()
        success = n >= REQUIRED_IN_PAN and all(self.at_rest(p) for p in PINECONES)
        return self.success_evaluation(
            success, pinecones_in_pan=n, partial_success=self._lifted_ever
        )

    def make_expert(self, noise: float = 0.0):
        from crossformer_bench.envs.franka.expert import SweepExpert

        return SweepExpert(self, noise=noise)
