"""The MLP policy behind the ``Policy`` interface (``policies.learned.CheckpointPolicy``): it
reads the proprio of the env's embodiment and no camera."""

from __future__ import annotations

import gymnasium as gym

from crossformer_bench import spec
from crossformer_bench.policies.learned import CheckpointPolicy
from crossformer_bench.policies.mlp.configuration import MLPConfig
from crossformer_bench.policies.mlp.modeling import MLPModel


class MLPPolicy(CheckpointPolicy):
    """A proprio MLP from ``crossformer-bench train --policy mlp`` checkpoints."""

    name = "mlp"
    config_class = MLPConfig
    model_class = MLPModel
    reads_cameras = False

    def __init__(self, env: gym.Env, checkpoint, device: str = "cpu"):
        u = env.unwrapped
        row = spec.env_spec(u.spec.id) if getattr(u, "spec", None) else u.task_spec
        if not spec.EMBODIMENTS[row.embodiment].proprio:
            raise ValueError(
                f"{row.id}: the mlp policy reads proprio only, and {row.embodiment} has none"
            )
        super().__init__(env, checkpoint, device)
