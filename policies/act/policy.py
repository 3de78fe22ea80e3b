"""ACT behind the ``Policy`` interface (``policies.learned.CheckpointPolicy``): the ALOHA envs'
three cameras and joints in, a chunk out (100 steps, or `ACTConfig.chunk`), temporally ensembled."""

from __future__ import annotations

from crossformer_bench.policies.act.configuration import ACTConfig
from crossformer_bench.policies.act.modeling import ACTModel
from crossformer_bench.policies.learned import CheckpointPolicy


class ACTPolicy(CheckpointPolicy):
    """ACT from ``crossformer-bench train --policy act`` checkpoints (bimanual head only)."""

    name = "act"
    config_class = ACTConfig
    model_class = ACTModel
