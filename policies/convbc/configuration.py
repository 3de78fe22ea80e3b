"""The conv BC policy's typed config and its named sizes (``cpu``, ``tiny``).

Each camera view has its own conv encoder: ``len(widths)`` stride-2 3x3 convolutions with
GroupNorm, FiLM-conditioned on the instruction embedding where the view's spec says so
(``crossformer.configuration.VIEWS``), over the view's last ``window`` frames stacked on the
channels, and the task's goal image stacked beside them on ``GOAL_VIEWS``. The last
feature map is flattened and projected to ``view_dim``. A head's MLP reads its embodiments' views,
the language features and the proprio window, and writes the head's whole action chunk.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from crossformer_bench import spec
from crossformer_bench.policies.config_checks import PolicyConfig, execution_field

# The heads of embodiments with at least one camera: what a conv policy can control.
CAMERA_HEADS = tuple(
    h for h in spec.HEADS if any(e.head == h and e.cameras for e in spec.EMBODIMENTS.values())
)
# The views whose goal image some evaluated task gives the policy: the goal-image rows' cameras
# and the per-step goals of the topological map. A view of no such task (ALOHA's) reads no goal
# channels: its windows' hindsight goals are future frames evaluation never has.
GOAL_VIEWS = frozenset(
    {
        cam
        for row in spec.ENVS.values()
        if row.modality == spec.GOAL_IMAGE
        for cam in spec.EMBODIMENTS[row.embodiment].cameras
    }
    | set(spec.STEP_GOALS)
)
# Arms run each 4-step chunk whole (replanning every step scored 0/24 on WidowX: the expert
# pauses while the gripper closes, which two frames cannot show); ALOHA's 100-step chunks are
# temporally ensembled, as ACT runs them; navigation replans every step.
DEFAULT_EXECUTION = MappingProxyType(
    {
        "single_arm": {"mode": "receding", "execute": None},
        "nav": {"mode": "receding", "execute": 1},
        "bimanual": {"mode": "ensemble", "execute": None},
    }
)


@dataclass(frozen=True)
class ConvBCConfig(PolicyConfig):
    """The architecture (see the module docstring). ``widths`` are the conv stages' channels
    (each halves the image), ``groups`` GroupNorm's groups, ``film_dim`` the language features'
    size, ``hidden`` and ``mlp_layers`` each head's MLP, ``proprio_dim`` the proprio window's
    projection."""

    WHAT = "ConvBC"
    TUPLES = ("heads", "widths")
    SIZES = (
        "image_size",
        "window",
        "groups",
        "view_dim",
        "film_dim",
        "proprio_dim",
        "hidden",
        "mlp_layers",
    )
    ALLOWED_HEADS = CAMERA_HEADS
    ADDED = {"chunks": {}}  # added after the first checkpoints: the heads' own chunks

    name: str = "cpu"
    image_size: int = 64
    window: int = 2
    widths: tuple[int, ...] = (32, 64, 128, 128)
    groups: int = 8
    view_dim: int = 256
    film_dim: int = 64
    proprio_dim: int = 64
    hidden: int = 256
    mlp_layers: int = 2
    dropout: float = 0.0
    heads: tuple[str, ...] = CAMERA_HEADS
    # Steps a head predicts, where fewer than its chunk (``spec.HEADS``): ALOHA's temporal
    # ensemble then averages the last ``chunks[h]`` predictions of a step, not the last 100.
    chunks: dict[str, int] = field(default_factory=dict)
    execution: dict[str, dict[str, Any]] = execution_field(DEFAULT_EXECUTION)

    def __post_init__(self):
        super().__post_init__()
        if not self.widths or any(not isinstance(w, int) or w < 1 for w in self.widths):
            self.invalid("widths", "must be a non-empty tuple of positive integers")
        if any(w % self.groups for w in self.widths):
            self.invalid("groups", f"must divide every width of {self.widths}")
        if self.image_size % 2 ** len(self.widths):
            self.invalid("image_size", f"not a multiple of 2**{len(self.widths)}")
        for h, n in self.chunks.items():
            if h not in self.heads or not isinstance(n, int) or not 1 <= n <= spec.HEADS[h].chunk:
                self.invalid("chunks", f"a head of {self.heads} to 1..its chunk")

    def chunk(self, head: str) -> int:
        """The steps ``head`` predicts."""
        return self.chunks.get(head, spec.HEADS[head].chunk)

    @property
    def cells(self) -> int:
        """Cells of an encoder's last feature map."""
        return (self.image_size // 2 ** len(self.widths)) ** 2


CONFIGS = MappingProxyType(
    {
        "cpu": lambda: ConvBCConfig(),
        "tiny": lambda: ConvBCConfig(
            name="tiny",
            image_size=16,
            widths=(8, 16),
            groups=4,
            view_dim=32,
            film_dim=16,
            proprio_dim=16,
            hidden=32,
            mlp_layers=1,
        ),
    }
)


def get_config(name: str, **overrides: Any) -> ConvBCConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return ConvBCConfig.named(CONFIGS, name, **overrides)
