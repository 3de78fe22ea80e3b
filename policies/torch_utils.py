"""Small torch helpers shared by the learned policies and their trainer."""

from __future__ import annotations

from typing import Any

import torch


def to_device(x: Any, device: torch.device) -> Any:
    """``x`` with every tensor, in nested dicts, moved to ``device`` (other values unchanged)."""
    if isinstance(x, dict):
        return {k: to_device(v, device) for k, v in x.items()}
    return x.to(device, non_blocking=True) if isinstance(x, torch.Tensor) else x
