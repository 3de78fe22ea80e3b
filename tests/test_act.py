"""ACT: shapes, the CVAE's KL term, the masks, learning a tiny batch, and the whole path from
``train --policy act`` to an ALOHA episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from helpers import train_tiny

from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.policies import ChunkExecutor, make_policy
from crossformer_bench.policies.act.configuration import ACTConfig, get_config
from crossformer_bench.policies.act.modeling import ACTModel, kl_to_standard_normal
from crossformer_bench.policies.crossformer.modeling import example_batch
from crossformer_bench.spec import ENVS

UNCAP = "CrossFormer/ALOHA-Uncap-v0"


def _model(seed=0, **overrides):
    torch.manual_seed(seed)
    return ACTModel(get_config("tiny", **overrides))


def test_predicts_a_100_step_bimanual_chunk_and_refuses_other_heads():
    model = _model().eval()
    batch = example_batch(model.config, "ALOHA", batch_size=3)
    out = model.predict(batch)
    assert set(out) == {"bimanual"} and out["bimanual"].shape == (3, 1, 100, 14)
    with pytest.raises(ValueError, match=r"heads \('bimanual',\) only, asked for \['nav'\]"):
        model.predict(batch, heads=["nav"])
    with pytest.raises(ValueError, match="bimanual head only"):
        ACTConfig(heads=("bimanual", "nav"))
    with pytest.raises(ValueError, match="current frame only"):
        ACTConfig(window=2)


def test_a_shorter_chunk_predicts_and_scores_its_first_steps_only():
    model = _model(chunk=50).eval()
    batch = example_batch(model.config, "ALOHA", batch_size=2)
    assert model.predict(batch)["bimanual"].shape == (2, 1, 50, 14)
    _, before = model(batch)
    batch["action"][:, :, 50:] += 100.0  # the steps past the chunk are not scored
    _, after = model(batch)
    assert after["l1/bimanual"] == pytest.approx(before["l1/bimanual"])
    old = {k: v for k, v in get_config("tiny").to_dict().items() if k != "chunk"}
    assert ACTConfig.from_dict(old).chunk == 100  # act_cpu's config.json has no chunk
    for bad in (0, 101, 2.5):
        with pytest.raises(ValueError, match="chunk"):
            get_config("tiny", chunk=bad)


def test_the_kl_term_is_zero_when_the_posterior_is_the_prior_and_positive_otherwise():
    zero = torch.zeros(4, 8)
    assert kl_to_standard_normal(zero, zero).item() == 0.0
    assert kl_to_standard_normal(zero + 0.5, zero).item() == pytest.approx(8 * 0.125)
    assert kl_to_standard_normal(zero, zero - 1.0).item() > 0.0


def test_training_adds_the_weighted_kl_and_evaluation_uses_the_prior_mean():
    model = _model(kl_weight=3.0).train()
    batch = example_batch(model.config, "ALOHA", batch_size=2)
    torch.manual_seed(1)
    loss, metrics = model(batch)
    assert metrics["kl"] > 0.0
    assert loss.item() == pytest.approx(metrics["l1/bimanual"] + 3.0 * metrics["kl"], rel=1e-5)
    model.eval()
    a, m = model(batch)
    b, _ = model(batch)
    assert "kl" not in m and a.item() == b.item()  # no sampling: z is the prior's mean
    np.testing.assert_allclose(
        model.predict(batch)["bimanual"].detach(), model.predict(batch)["bimanual"].detach()
    )


def test_padded_actions_touch_neither_the_loss_nor_the_posterior():
    model = _model().train()
    batch = example_batch(model.config, "ALOHA", batch_size=2)
    batch["action_pad_mask"][:, :, 60:] = False  # the episode ended 60 steps into the chunk
    other = {**batch, "action": batch["action"].clone()}
    other["action"][:, :, 60:] = 100.0
    torch.manual_seed(3)
    loss_a, _ = model(batch)
    torch.manual_seed(3)
    loss_b, _ = model(other)
    assert loss_a.item() == pytest.approx(loss_b.item(), rel=1e-6)
    batch["observation"]["pad_mask_dict"]["image_left_wrist"][:] = False
    changed = {**batch, "observation": dict(batch["observation"])}
    changed["observation"]["image_left_wrist"] = torch.zeros_like(
        batch["observation"]["image_left_wrist"]
    )
    model.eval()
    np.testing.assert_allclose(
        model.predict(batch)["bimanual"].detach(), model.predict(changed)["bimanual"].detach()
    )


def test_a_tiny_act_fits_a_tiny_batch():
    model = _model(dropout=0.0).train()
    batch = example_batch(model.config, "ALOHA", batch_size=4, seed=5)
    t, d = torch.arange(100.0)[:, None], torch.arange(14.0)
    smooth = torch.stack([torch.sin(0.05 * t + b + 0.3 * d) for b in range(4)])  # (4, 100, 14)
    batch["action"] = smooth[:, None]  # joint trajectories are smooth, not noise
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        loss, metrics = model(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        first = first if first is not None else metrics["l1/bimanual"]
    model.eval()
    _, metrics = model(batch)
    assert metrics["l1/bimanual"] < 0.25 * first, (metrics, first)


def test_train_then_evaluate_an_aloha_episode(tmp_path):
    data = tmp_path / "data"
    generate(GenerateConfig("aloha_sim", 3, image_size=16), data / "aloha_sim")
    ckpt = train_tiny(tmp_path / "run", data, "act", "single:aloha_sim")
    env = gym.make(UNCAP, image_size=16)
    policy = make_policy("act", env, checkpoint=str(ckpt))
    assert policy.chunk_execution() == {"mode": "ensemble", "execute": None}
    obs, info = env.reset(seed=0)
    executor = ChunkExecutor(policy, **policy.chunk_execution())
    executor.reset(info["task"], seed=0)
    assert executor(obs).shape == (14,)
    env.close()
    run = RunConfig("act", "paper", trials=1, checkpoint=str(ckpt), image_size=16)
    (record,) = evaluate([ENVS[UNCAP]], run, tmp_path / "eval")
    assert record["steps"] > 0 and record["policy"] == "act"
