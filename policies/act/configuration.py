"""ACT's typed config and its named sizes (``cpu``, ``tiny``).

ACT controls the bimanual head only (ALOHA): the three camera views through one shared
ResNet-style encoder, the 14 joint values, and a latent style variable; chunk 100, temporally
ensembled at evaluation, as the ACT paper runs it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from crossformer_bench import spec
from crossformer_bench.policies.config_checks import PolicyConfig, execution_field
from crossformer_bench.policies.crossformer.configuration import TINY_ENCODER, EncoderConfig

HEADS = ("bimanual",)
HEAD_CHUNK = spec.HEADS["bimanual"].chunk  # ACT's chunk, 100
DEFAULT_EXECUTION = MappingProxyType({"bimanual": {"mode": "ensemble", "execute": None}})


@dataclass(frozen=True)
class ACTConfig(PolicyConfig):
    """The architecture. ``hidden`` is the transformer width; ``encoder_layers`` and
    ``decoder_layers`` the policy's transformer encoder (over image, proprio and latent tokens)
    and decoder (the chunk's queries); ``cvae_layers`` the CVAE encoder's (over the action chunk
    and proprio, training only); ``latent_dim`` the style variable's size and ``kl_weight`` its
    KL term's weight in the loss (ACT: 10). ``window`` is 1: ACT sees the current frame.
    ``chunk`` is the steps it predicts (ACT: 100, the head's chunk); fewer makes the temporal
    ensemble average the last ``chunk`` predictions of a step (the conv BC's 50 beat 100 on
    Uncap: docs/LEARNERS.md)."""

    WHAT = "ACT"
    NESTED = {"encoder": EncoderConfig}
    SIZES = (
        "image_size",
        "window",
        "hidden",
        "attention_heads",
        "mlp_dim",
        "encoder_layers",
        "decoder_layers",
        "cvae_layers",
        "latent_dim",
    )
    ALLOWED_HEADS = HEADS
    ATTENTION = "hidden"
    ADDED = {"chunk": HEAD_CHUNK}  # added after act_cpu shipped

    name: str = "cpu"
    image_size: int = 64
    window: int = 1
    hidden: int = 128
    attention_heads: int = 4
    mlp_dim: int = 512
    encoder_layers: int = 2
    decoder_layers: int = 2
    cvae_layers: int = 2
    latent_dim: int = 32
    kl_weight: float = 10.0
    chunk: int = HEAD_CHUNK
    dropout: float = 0.1
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    heads: tuple[str, ...] = HEADS
    execution: dict[str, dict[str, Any]] = execution_field(DEFAULT_EXECUTION)

    def __post_init__(self):
        super().__post_init__()
        if self.window != 1:
            self.invalid("window", "ACT reads the current frame only: 1")
        if not isinstance(self.chunk, int) or not 1 <= self.chunk <= HEAD_CHUNK:
            self.invalid("chunk", f"1..{HEAD_CHUNK}, the bimanual head's chunk")
        if not self.kl_weight >= 0.0:
            self.invalid("kl_weight", "must be >= 0")

    @property
    def tokens_per_image(self) -> int:
        return self.encoder.cells(self.image_size)


CONFIGS = MappingProxyType(
    {
        "cpu": lambda: ACTConfig(),
        "tiny": lambda: ACTConfig(
            name="tiny",
            image_size=16,
            hidden=32,
            attention_heads=2,
            mlp_dim=64,
            encoder_layers=1,
            decoder_layers=1,
            cvae_layers=1,
            latent_dim=8,
            encoder=TINY_ENCODER,
        ),
    }
)


def get_config(name: str, **overrides: Any) -> ACTConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return ACTConfig.named(CONFIGS, name, **overrides)
