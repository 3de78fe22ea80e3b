"""The ViNT-like policy's typed config and its named sizes (``cpu``, ``tiny``).

The nav head only: ``window`` frames of the navigation camera (ViNT's context of 5) and the
goal image, each frame one token from a shared ResNet-style encoder, the goal one token from an
encoder of the current frame and the goal stacked on its channels (ViNT's goal fusion), through
a transformer; heads for the waypoint chunk and for the temporal distance to the goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from crossformer_bench.data.windows import FUTURE_HORIZON
from crossformer_bench.policies.config_checks import PolicyConfig, execution_field
from crossformer_bench.policies.crossformer.configuration import TINY_ENCODER, EncoderConfig

HEADS = ("nav",)
DEFAULT_EXECUTION = MappingProxyType({"nav": {"mode": "receding", "execute": 1}})


@dataclass(frozen=True)
class ViNTConfig(PolicyConfig):
    """The architecture. ``distance_weight`` weighs the distance loss (L1 on the distance over
    ``max_distance``, the farthest the data's distance targets lie) against the action loss."""

    WHAT = "ViNT"
    NESTED = {"encoder": EncoderConfig}
    SIZES = (
        "image_size",
        "window",
        "token_dim",
        "layers",
        "attention_heads",
        "mlp_dim",
        "max_distance",
    )
    ALLOWED_HEADS = HEADS
    ATTENTION = "token_dim"

    name: str = "cpu"
    image_size: int = 64
    window: int = 5
    token_dim: int = 128
    layers: int = 4
    attention_heads: int = 4
    mlp_dim: int = 512
    dropout: float = 0.0
    distance_weight: float = 0.5
    max_distance: int = FUTURE_HORIZON
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    heads: tuple[str, ...] = HEADS
    execution: dict[str, dict[str, Any]] = execution_field(DEFAULT_EXECUTION)

    def __post_init__(self):
        super().__post_init__()
        if not self.distance_weight >= 0.0:
            self.invalid("distance_weight", "must be >= 0")


CONFIGS = MappingProxyType(
    {
        "cpu": lambda: ViNTConfig(),
        "tiny": lambda: ViNTConfig(
            name="tiny",
            image_size=16,
            window=2,
            token_dim=32,
            layers=1,
            attention_heads=2,
            mlp_dim=64,
            encoder=TINY_ENCODER,
        ),
    }
)


def get_config(name: str, **overrides: Any) -> ViNTConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return ViNTConfig.named(CONFIGS, name, **overrides)
