"""The shipped CrossFormer checkpoint (``assets/crossformer_cpu``): what it says it is, and that it
acts on every evaluated row, each through its own head, from the installed package."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.policies import ChunkExecutor, make_policy
from crossformer_bench.spec import EMBODIMENTS, ENVS

SHIPPED = ASSETS_DIR / "crossformer_cpu"


def test_the_shipped_checkpoint_is_the_best_of_its_run_on_the_paper_mixture():
    meta = json.loads((SHIPPED / "config.json").read_text())
    assert meta["policy"] == "crossformer" and meta["policy_config"] == "cpu"
    assert meta["mixture"] == "crossformer_paper" and meta["layout"] == "per_head"
    val = [
        r
        for r in csv.DictReader((SHIPPED / "metrics.csv").open())
        if r["split"] == "val" and r["metric"] == "mse"
    ]
    best = min(val, key=lambda r: float(r["value"]))
    assert int(best["step"]) == meta["step"]
    assert float(best["value"]) == pytest.approx(meta["val_mse"], abs=1e-5)
    assert (SHIPPED / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("env_id", [s.id for s in ENVS.values() if s.evaluated])
def test_the_shipped_checkpoint_acts_on_every_evaluated_row(env_id):
    spec = ENVS[env_id]
    env = gym.make(env_id, image_size=64)
    try:
        policy = make_policy("crossformer", env, checkpoint=str(SHIPPED))
        executor = ChunkExecutor(policy, **policy.chunk_execution())
        obs, info = env.reset(seed=0)
        executor.reset(info["task"], seed=0)
        for _ in range(3):
            action = executor(obs)
            assert action.shape == env.action_space.shape and np.isfinite(action).all()
            obs, *_ = env.step(action)
        assert policy.head == EMBODIMENTS[spec.embodiment].head
    finally:
        env.close()
