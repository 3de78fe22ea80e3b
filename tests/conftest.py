"""Shared fixtures: the test-only env spec and a helper that runs it through the runner."""

from __future__ import annotations

import os

import pytest
from toy_env import TOY_SPEC

from crossformer_bench.evaluation import RunConfig, evaluate

if os.environ.get("PYTEST_XDIST_WORKER"):
    # Two workers on two cores: one torch intra-op thread each (torch reads this at import), or
    # each worker's two threads oversubscribe the cores (the overfit test: 46 s at two threads
    # beside other work, 13 s at one).
    os.environ.setdefault("OMP_NUM_THREADS", "1")


# The training tests' tiny run: a policy's ``tiny`` config for a few in-process steps.
TINY_TRAINING = {
    "config": "tiny",
    "steps": 10,
    "batch_size": 4,
    "warmup": 2,
    "val_every": 10,
    "val_batches": 1,
    "log_every": 5,
    "workers": 0,
}


@pytest.fixture(scope="session")
def tiny_train_config():
    """``make(out, data, **overrides)``: the ``TrainConfig`` of a tiny training run."""
    from crossformer_bench.training import TrainConfig

    def make(out, data, **overrides):
        return TrainConfig(out=str(out), data=str(data), **{**TINY_TRAINING, **overrides})

    return make


@pytest.fixture
def run_toy(tmp_path):
    """Run the toy env (``policy``, ``protocol``, ...) into ``tmp_path / "run"``."""

    def run(policy="scripted", protocol="paper", workers=1, out=None, **config):
        cfg = RunConfig(policy=policy, protocol=protocol, image_size=8, **config)
        return evaluate([TOY_SPEC], cfg, out or tmp_path / "run", workers=workers)

    return run
