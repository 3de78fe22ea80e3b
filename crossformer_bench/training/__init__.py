"""The trainer shared by every learned policy (loop, schedule, checkpoints, logs, validation)."""

from crossformer_bench.training.trainer import TrainConfig, train

__all__ = ["TrainConfig", "train"]
