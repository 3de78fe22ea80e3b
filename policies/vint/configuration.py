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
from crossformer_bench.policies.config_checks import (
    PolicyConfig,
    check_execution,
    check_sizes,
)
from crossformer_bench.policies.crossformer.configuration import EncoderConfig

HEADS = ("nav",)
DEFAULT_EXECUTION = MappingProxyType({"nav": {"mode": "receding", "execute": 1}})


@dataclass(frozen=True)
class ViNTConfig(PolicyConfig):
    """The architecture. ``distance_weight`` weighs the distance loss (L1 on the distance over
    ``max_distance``, the farthest the data's distance targets lie) against the action loss."""

    WHAT = "ViNT"
    NESTED = {"encoder": EncoderConfig}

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
    execution: dict[str, dict[str, Any]] = field(
        default_factory=lambda: {h: dict(e) for h, e in DEFAULT_EXECUTION.items()}
    )

    def __post_init__(self):
        def bad(name, value, why):
            raise ValueError(f"ViNTConfig.{name} = {value!r}: {why}")

        sizes = ("image_size", "window", "token_dim", "layers", "attention_heads", "mlp_dim")
        check_sizes(self, sizes)
        if self.token_dim % self.attention_heads:
            bad("token_dim", self.token_dim, f"not divisible by {self.attention_heads} heads")
        if self.image_size % self.encoder.stride:
            bad(
                "image_size", self.image_size, f"not a multiple of the stride {self.encoder.stride}"
            )
        if not self.distance_weight >= 0.0:
            bad("distance_weight", self.distance_weight, "must be >= 0")
        if not isinstance(self.max_distance, int) or self.max_distance < 1:
            bad("max_distance", self.max_distance, "must be a positive integer")
        if tuple(self.heads) != HEADS:
            bad("heads", self.heads, f"the ViNT-like policy has the nav head only: {HEADS}")
        check_execution("ViNTConfig", self.heads, self.execution)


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
            encoder=EncoderConfig(widths=(8, 16), blocks=(1, 1), stem_width=8, groups=4),
        ),
    }
)


def get_config(name: str, **overrides: Any) -> ViNTConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return ViNTConfig.named(CONFIGS, name, **overrides)
