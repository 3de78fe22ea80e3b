"""The proprio MLP policy: shapes and masks, overfitting a hand-built batch, the shared trainer
and checkpoint round trip, and refusals (no proprio, no head, another policy's checkpoint)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.policies import make_policy
from crossformer_bench.policies.checkpoint import CheckpointError
from crossformer_bench.policies.crossformer.configuration import get_config as crossformer_config
from crossformer_bench.policies.crossformer.modeling import example_batch
from crossformer_bench.policies.mlp.configuration import MLPConfig, get_config
from crossformer_bench.policies.mlp.modeling import MLPModel
from crossformer_bench.policies.mlp.policy import MLPPolicy
from crossformer_bench.training import TrainConfig, train

GO1 = "CrossFormer/Go1-Walk-v0"


def _batch(embodiment: str, window: int, seed: int = 0) -> dict:
    return example_batch(crossformer_config("tiny", window=window), embodiment, 8, seed)


def test_shapes_per_head_and_padded_steps_do_not_count():
    model = MLPModel(get_config("tiny", window=2)).eval()
    for emb, head, shape in (("Go1", "quadruped", (8, 1, 1, 12)), ("ALOHA", "bimanual", None)):
        batch = _batch(emb, 2)
        out = model.predict(batch)
        assert list(out) == [head]
        assert out[head].shape == shape or out[head].shape[2:] == (100, 14)
    batch = _batch("Go1", 2)
    batch["observation"]["timestep_pad_mask"][:, 0] = False
    before = model.predict(batch)["quadruped"]
    batch["observation"]["proprio_quadruped"][:, 0] += 100.0
    assert torch.equal(before, model.predict(batch)["quadruped"])


def test_a_tiny_mlp_overfits_a_fixed_batch():
    torch.manual_seed(0)
    model = MLPModel(get_config("tiny"))
    batch = _batch("Go1", 1)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(400):
        loss, _ = model(batch)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.1 * first


def test_config_validates_and_round_trips():
    cfg = get_config("cpu")
    assert MLPConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="heads"):
        get_config("tiny", heads=("single_arm",))
    with pytest.raises(ValueError, match="unknown MLP config fields"):
        get_config("tiny", depth=3)
    with pytest.raises(ValueError, match="unknown fields"):
        MLPConfig.from_dict({**cfg.to_dict(), "extra": 1})


@pytest.fixture(scope="module")
def go1_run(tmp_path_factory, tiny_train_config):
    root = tmp_path_factory.mktemp("data")
    generate(GenerateConfig("go1_sim", 2, image_size=16), root / "go1_sim")
    generate(GenerateConfig("widowx_sim", 2, image_size=16), root / "widowx_sim")
    out = tmp_path_factory.mktemp("run") / "mlp"
    cfg = tiny_train_config(
        out, root, policy="mlp", mixture="single:go1_sim", batch_size=8, val_every=5
    )
    train(cfg)
    return cfg


def test_trained_mlp_acts_deterministically_from_its_checkpoint(go1_run):
    ckpt = f"{go1_run.out}/best"
    assert MLPPolicy.checkpoint_image_size(ckpt) == 16
    env = gym.make(GO1, max_episode_steps=5)
    a, b = make_policy("mlp", env, checkpoint=ckpt), MLPPolicy(env, ckpt)
    obs, info = env.reset(seed=0)
    for p in (a, b):
        p.reset(info["task"], seed=0)
    assert a.chunk_execution() == {"mode": "receding", "execute": 1}
    assert np.array_equal(a.act(obs), b.act(obs)) and a.act(obs).shape == (1, 12)
    bad = {**obs, "proprio_quadruped": np.full_like(obs["proprio_quadruped"], np.nan)}
    with pytest.raises(ValueError, match="non-finite"):
        a.act(bad)
    traces = []
    for _ in range(2):
        obs, info = env.reset(seed=3)
        a.reset(info["task"], seed=3)
        trace = []
        for _ in range(30):
            obs, *_ = env.step(a.act(obs)[0])
            trace.append(obs["proprio_quadruped"].copy())
        traces.append(np.stack(trace))
    assert np.array_equal(*traces)
    env.close()


def test_mlp_refuses_envs_without_proprio_other_checkpoints_and_other_heads(go1_run, tmp_path):
    ckpt = f"{go1_run.out}/best"
    env = gym.make("CrossFormer/WidowX-CarrotOnPlate-v0", image_size=16)
    with pytest.raises(ValueError, match="reads proprio only"):
        MLPPolicy(env, ckpt)
    env.close()
    from crossformer_bench.policies.crossformer.policy import CrossFormerPolicy

    env = gym.make(GO1, max_episode_steps=5)
    with pytest.raises(CheckpointError, match="policy 'mlp', not 'crossformer'"):
        CrossFormerPolicy(env, ckpt)
    env.close()
    bad = TrainConfig(**{**go1_run.__dict__, "out": str(tmp_path / "x"), "mixture": "uniform"})
    with pytest.raises(ValueError, match="no head for widowx_sim"):
        train(bad)


def test_statistics_come_from_the_row_then_the_heaviest_dataset_of_its_head():
    from pathlib import Path

    from crossformer_bench import spec
    from crossformer_bench.policies.checkpoint import Checkpoint
    from crossformer_bench.policies.learned import stats_dataset

    def ckpt(stats, weights):
        return Checkpoint(Path("x"), {"mixture_weights": weights}, {}, stats, None)

    go1, robust = spec.ENVS[GO1], spec.ENVS["CrossFormer/Go1-WalkRobust-v0"]
    only_robust = ckpt({"go1_robust_sim": {}}, {"go1_robust_sim": 1.0})
    assert stats_dataset(only_robust, go1) == stats_dataset(only_robust, robust) == "go1_robust_sim"
    both = ckpt({"go1_sim": {}, "go1_robust_sim": {}}, {})
    assert (stats_dataset(both, go1), stats_dataset(both, robust)) == ("go1_sim", "go1_robust_sim")
    nav = ckpt({"husky_sim": {}, "locobot_sim": {}}, {"husky_sim": 0.6, "locobot_sim": 0.4})
    assert stats_dataset(nav, spec.ENVS["CrossFormer/Tello-Cornering-v0"]) == "husky_sim"
    with pytest.raises(CheckpointError, match="no dataset of head 'nav'"):
        stats_dataset(only_robust, spec.ENVS["CrossFormer/Tello-Cornering-v0"])
