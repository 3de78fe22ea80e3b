"""The CrossFormer policy behind the ``Policy`` interface, from a checkpoint folder (the
shared inference wrapper: ``policies.learned.CheckpointPolicy``)."""

from __future__ import annotations

from pathlib import Path

from crossformer_bench.policies.checkpoint import Checkpoint
from crossformer_bench.policies.crossformer.configuration import VIEWS, CrossFormerConfig
from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
from crossformer_bench.policies.learned import CheckpointPolicy

POLICY = "crossformer"


class CrossFormerPolicy(CheckpointPolicy):
    """The CrossFormer policy (paper section 3) from ``crossformer-bench train`` checkpoints."""

    name = POLICY
    config_class = CrossFormerConfig
    model_class = CrossFormerModel
    goal_cameras = frozenset(k for k, v in VIEWS.items() if v.goal)


def load_model(path: str | Path, device: str = "cpu") -> tuple[Checkpoint, CrossFormerModel]:
    """A CrossFormer checkpoint and its model in eval mode (cached per process)."""
    return CrossFormerPolicy.load_model(path, device)
