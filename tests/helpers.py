"""Helpers several test modules share."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

from crossformer_bench.training import TrainConfig, train


def train_tiny(out: Path, data: Path, policy: str, mixture: str, steps: int = 4) -> Path:
    """Train ``policy``'s ``tiny`` config for a few steps (batch 2, in process) and return the
    ``best`` checkpoint folder."""
    cfg = TrainConfig(
        out=str(out),
        data=str(data),
        policy=policy,
        config="tiny",
        mixture=mixture,
        steps=steps,
        batch_size=2,
        warmup=1,
        val_every=steps,
        val_batches=1,
        log_every=2,
        workers=0,
    )
    train(cfg)
    return out / "best"


def load_script(relative: str) -> ModuleType:
    """The script at ``relative`` (from the project's root, e.g. ``bench/wheel_contents.py``) as
    a module: the bench and docs scripts are not a package."""
    path = Path(__file__).parents[1] / relative
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
