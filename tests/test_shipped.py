"""The shipped learned checkpoints (every ``assets/*/config.json`` in the checkpoint format: the
CrossFormer and the baselines): each is what it says it is, the best of its run, and acts on
every evaluated row of the heads its data trained, each through its own head, from the installed
package."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.data.mixture import get_mixture, paper_mixture
from crossformer_bench.policies import ChunkExecutor, make_policy
from crossformer_bench.policies.checkpoint import FORMAT
from crossformer_bench.spec import EMBODIMENTS, ENVS


def _shipped() -> dict[str, dict]:
    found = {}
    for path in sorted(ASSETS_DIR.glob("*/config.json")):
        meta = json.loads(path.read_text())
        if meta.get("format") == FORMAT:
            found[path.parent.name] = meta
    return found


SHIPPED = _shipped()
TRAINED_HEADS = {
    name: {get_dataset(d).head for d in meta["datasets"]} for name, meta in SHIPPED.items()
}
ROWS = [
    (name, s.id)
    for name in SHIPPED
    for s in ENVS.values()
    if not s.data_only and EMBODIMENTS[s.embodiment].head in TRAINED_HEADS[name]
]


def test_the_crossformer_checkpoint_ships_on_the_paper_mixture():
    """Every dataset of the paper's mixture in its batches: the paper's weights, or (a cooldown,
    a later stage of training) those weights with some datasets' scaled, none dropped."""
    meta = SHIPPED["crossformer_cpu"]
    assert meta["policy"] == "crossformer" and meta["policy_config"] == "cpu"
    assert meta["layout"] == "per_head"
    mixture = meta["mixture"]
    assert mixture == "crossformer_paper" or mixture.startswith("scaled:")
    assert dict(meta["mixture_weights"]) == pytest.approx(dict(get_mixture(mixture).weights))
    assert set(meta["datasets"]) == set(paper_mixture().weights)
    assert all(w > 0 for w in meta["mixture_weights"].values())


# Shipped in float32: its float16 export scored FlipPot 0.12, the run's weights 0.19 (LEARNERS).
FULL_PRECISION = {"convbc_franka": "float32"}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_a_shipped_checkpoint_is_the_best_of_its_run(name):
    meta, folder = SHIPPED[name], ASSETS_DIR / name
    val = [
        r
        for r in csv.DictReader((folder / "metrics.csv").open())
        if r["split"] == "val" and r["metric"] == "mse"
    ]
    if "selected_by" in meta:  # chosen by dev success: the best mean of its selection.csv
        scores: dict[int, list[float]] = {}
        for r in csv.DictReader((folder / "selection.csv").open()):
            scores.setdefault(int(r["step"]), []).append(float(r["score"]))
        means = {step: sum(v) / len(v) for step, v in scores.items()}
        assert meta["step"] == max(means, key=lambda step: (means[step], step))
        assert meta["selected_by"]["score"] == pytest.approx(means[meta["step"]], abs=1e-4)
        best = next(r for r in val if int(r["step"]) == meta["step"])
    else:
        best = min(val, key=lambda r: float(r["value"]))
    assert int(best["step"]) == meta["step"]
    assert float(best["value"]) == pytest.approx(meta["val_mse"], abs=1e-5)
    assert (folder / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"
    assert meta["weights_dtype"] == FULL_PRECISION.get(name, "float16")


@pytest.mark.parametrize("name,env_id", ROWS)
def test_a_shipped_checkpoint_acts_on_every_row_its_data_trained(name, env_id):
    meta, spec = SHIPPED[name], ENVS[env_id]
    env = gym.make(env_id, image_size=meta["image_size"])
    try:
        policy = make_policy(meta["policy"], env, checkpoint=str(ASSETS_DIR / name))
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


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_a_shipped_checkpoint_carries_only_the_heads_its_data_trained(name):
    """No untrained head ships (nor the tokenizers only its embodiments read): the parameter
    counts docs/training/index.md gives are of weights that trained."""
    assert set(SHIPPED[name]["heads"]) == TRAINED_HEADS[name]
