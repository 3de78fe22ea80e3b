"""The aligned-action policy: one view slot, one head for navigation and manipulation, and the
path from training to episodes on both."""

from __future__ import annotations

import torch
from helpers import train_tiny

from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.policies.aligned.configuration import get_config
from crossformer_bench.policies.aligned.modeling import AlignedModel, merge_views
from crossformer_bench.policies.crossformer.modeling import example_batch
from crossformer_bench.spec import ENVS

CARROT, CORNERING = "CrossFormer/WidowX-CarrotOnPlate-v0", "CrossFormer/LoCoBot-Cornering-v0"


def _model():
    torch.manual_seed(0)
    return AlignedModel(get_config("tiny")).eval()


def test_navigation_reads_through_the_manipulation_slot_and_head():
    model = _model()
    nav = example_batch(model.config, "LoCoBot", batch_size=2)
    merged = merge_views(nav)
    assert "image_nav" not in merged["observation"]
    assert torch.equal(merged["observation"]["image_primary"], nav["observation"]["image_nav"])
    assert torch.equal(merged["task"]["image_primary"], nav["task"]["image_nav"])
    out = model.predict(nav)
    assert set(out) == {"nav"} and out["nav"].shape[-2:] == (4, 2)
    both = model.predict(nav, heads=["single_arm", "nav"])
    torch.testing.assert_close(both["nav"], both["single_arm"][..., :2])  # one head, sliced
    # The same image in the manipulation slot gives the same chunk: one view slot for both.
    arm = example_batch(model.config, "WidowX", batch_size=2)
    for part in ("observation", "task"):
        arm[part]["image_primary"] = nav[part]["image_nav"]
    arm["task"]["pad_mask_dict"] = nav["task"]["pad_mask_dict"] | {
        "image_primary": nav["task"]["pad_mask_dict"]["image_nav"]
    }
    arm["task"]["language_embedding"] = nav["task"]["language_embedding"]
    torch.testing.assert_close(model.predict(arm)["single_arm"][..., :2], out["nav"])


def test_stacked_frames_and_the_arm_window_read_both_settings():
    # The cpu config stacks two workspace frames and gives the arm head one timestep; a
    # navigation row, read through that slot and head, gets the same.
    torch.manual_seed(0)
    config = get_config("tiny", stack={"workspace": 2}, head_window={"single_arm": 1})
    model = AlignedModel(config).eval()
    nav = example_batch(config, "LoCoBot", batch_size=2)
    arm = example_batch(config, "WidowX", batch_size=2)
    assert model.predict(nav)["nav"].shape == (2, 1, 4, 2)
    assert model.predict(arm)["single_arm"].shape == (2, 1, 4, 7)
    # Only the last two frames count: earlier ones leave the chunks as they are.
    old = {**nav, "observation": {**nav["observation"]}}
    old["observation"]["image_nav"] = nav["observation"]["image_nav"].clone()
    old["observation"]["image_nav"][:, :-2] = 0
    torch.testing.assert_close(model.predict(old)["nav"], model.predict(nav)["nav"])
    old["observation"]["image_nav"][:, -2] = 0
    assert not torch.allclose(model.predict(old)["nav"], model.predict(nav)["nav"])


def test_trains_on_both_heads_and_runs_an_episode(tmp_path):
    data = tmp_path / "data"
    generate(GenerateConfig("widowx_sim", 2, image_size=16), data / "widowx_sim")
    generate(GenerateConfig("locobot_sim", 2, image_size=16), data / "locobot_sim")
    ckpt = train_tiny(tmp_path / "run", data, "aligned", "head:single_arm,nav")
    run = RunConfig("aligned", "paper", trials=1, checkpoint=str(ckpt), image_size=16)
    (record,) = evaluate([ENVS[CARROT]], run, tmp_path / "eval")  # nav: the slot test above
    assert record["steps"] > 0
