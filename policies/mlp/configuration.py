"""The MLP policy's typed config and its named sizes (``cpu``, ``tiny``).

The model sees only the proprio of the last ``window`` steps, so it serves the heads of
embodiments with proprio (``spec.EMBODIMENTS[...].proprio``): bimanual and quadruped. It is the
kind of small policy the headroom issue calibrated the Go1 row with (a 0.56M MLP).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from crossformer_bench import spec
from crossformer_bench.policies.config_checks import PolicyConfig, execution_field


def proprio_key(head: str) -> str:
    """The proprio observation of the embodiments controlled through ``head``."""
    keys = {e.proprio for e in spec.EMBODIMENTS.values() if e.head == head and e.proprio}
    if len(keys) != 1:
        raise ValueError(f"head {head!r} has no single proprio observation (found {sorted(keys)})")
    return keys.pop()


PROPRIO_HEADS = tuple(
    h for h in spec.HEADS if any(e.head == h and e.proprio for e in spec.EMBODIMENTS.values())
)
DEFAULT_EXECUTION = MappingProxyType(
    {
        "bimanual": {"mode": "ensemble", "execute": None},
        "quadruped": {"mode": "receding", "execute": 1},
    }
)


@dataclass(frozen=True)
class MLPConfig(PolicyConfig):
    """``layers`` hidden layers of ``width`` units (GELU, LayerNorm) per head, on the flattened
    normalised proprio of ``window`` steps. ``image_size`` is the data's (evaluation renders
    the envs at it; the model reads no image)."""

    WHAT = "MLP"
    SIZES = ("image_size", "window", "width", "layers")
    ALLOWED_HEADS = PROPRIO_HEADS

    name: str = "cpu"
    image_size: int = 64
    window: int = 1
    width: int = 512
    layers: int = 3
    dropout: float = 0.0
    heads: tuple[str, ...] = PROPRIO_HEADS
    execution: dict[str, dict[str, Any]] = execution_field(DEFAULT_EXECUTION)


CONFIGS = MappingProxyType(
    {
        "cpu": lambda: MLPConfig(),
        "tiny": lambda: MLPConfig(name="tiny", image_size=16, width=32, layers=1),
    }
)


def get_config(name: str, **overrides: Any) -> MLPConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return MLPConfig.named(CONFIGS, name, **overrides)
