"""The aligned-action policy's named sizes: CrossFormer configs over the single-arm and nav
heads (the architecture is the CrossFormer's, fed and read out as ``modeling`` says)."""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType
from typing import Any

from crossformer_bench.policies.config_checks import named_config
from crossformer_bench.policies.crossformer.configuration import CONFIGS as CROSSFORMER_CONFIGS
from crossformer_bench.policies.crossformer.configuration import CrossFormerConfig

# The shared head is the single-arm one (7-D, chunk 4); navigation's 2-D waypoints are its
# first two dimensions, the end effector's x and y.
SHARED_HEAD = "single_arm"
HEADS = (SHARED_HEAD, "nav")


def _aligned(name: str) -> CrossFormerConfig:
    base = CROSSFORMER_CONFIGS[name]()
    return replace(
        base,
        heads=HEADS,
        readout_steps={h: k for h, k in base.readout_steps.items() if h in HEADS},
        execution={h: dict(base.execution[h]) for h in HEADS},
    )


CONFIGS = MappingProxyType({"cpu": lambda: _aligned("cpu"), "tiny": lambda: _aligned("tiny")})


def get_config(name: str, **overrides: Any) -> CrossFormerConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    config = named_config(CONFIGS, "aligned", name, **overrides)
    if tuple(config.heads) != HEADS:
        raise ValueError(f"the aligned policy's heads are {HEADS}, got {config.heads}")
    return config
