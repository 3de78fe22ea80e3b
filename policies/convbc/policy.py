"""The conv BC policy behind the ``Policy`` interface (``policies.learned.CheckpointPolicy``): the
embodiment's cameras, the task's instruction or goal image and its proprio in, a chunk out."""

from __future__ import annotations

from crossformer_bench.policies.convbc.configuration import GOAL_VIEWS, ConvBCConfig
from crossformer_bench.policies.convbc.modeling import ConvBCModel
from crossformer_bench.policies.learned import CheckpointPolicy


class ConvBCPolicy(CheckpointPolicy):
    """Conv BC from ``crossformer-bench train --policy convbc`` checkpoints."""

    name = "convbc"
    config_class = ConvBCConfig
    model_class = ConvBCModel
    goal_cameras = GOAL_VIEWS
