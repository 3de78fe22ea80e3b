"""Small torch helpers shared by the learned policies and their trainer."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn


def to_device(x: Any, device: torch.device) -> Any:
    """``x`` with every tensor, in nested dicts, moved to ``device`` (other values unchanged)."""
    if isinstance(x, dict):
        return {k: to_device(v, device) for k, v in x.items()}
    return x.to(device, non_blocking=True) if isinstance(x, torch.Tensor) else x


def layer_norm_mlp(
    n_in: int,
    n_out: int,
    width: int,
    layers: int,
    dropout: float = 0.0,
    activation: type[nn.Module] = nn.GELU,
) -> nn.Sequential:
    """``layers`` hidden layers of ``width`` (Linear, LayerNorm, ``activation``, Dropout), then a
    linear layer to ``n_out``: the heads of the MLP and conv BC policies."""
    parts: list[nn.Module] = []
    for i in range(layers):
        parts += [nn.Linear(n_in if i == 0 else width, width), nn.LayerNorm(width)]
        parts += [activation(), nn.Dropout(dropout)]
    parts.append(nn.Linear(width, n_out))
    return nn.Sequential(*parts)
