"""The aligned-action policy behind the ``Policy`` interface (a ``CheckpointPolicy`` of the
single-arm and nav heads, whose model reads both through one slot and one head)."""

from __future__ import annotations

from crossformer_bench.policies.aligned.modeling import AlignedModel
from crossformer_bench.policies.crossformer.configuration import CrossFormerConfig
from crossformer_bench.policies.crossformer.policy import CrossFormerPolicy


class AlignedPolicy(CrossFormerPolicy):
    """After Yang et al. 2024, from ``crossformer-bench train --policy aligned`` checkpoints."""

    name = "aligned"
    config_class = CrossFormerConfig
    model_class = AlignedModel
