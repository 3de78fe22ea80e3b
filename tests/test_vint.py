"""The ViNT-like policy: shapes, masks, the windows' distance targets, the distance head ranking
a nearer goal closer on hand-built data, its localizer, and train-to-episode with it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from helpers import train_tiny

from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.data.mixture import get_mixture
from crossformer_bench.data.windows import (
    FUTURE_HORIZON,
    FUTURE_NEGATIVE_FRACTION,
    TrainingWindows,
)
from crossformer_bench.envs.nav.topomap import TopologicalMap
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.policies import make_policy
from crossformer_bench.policies.crossformer.modeling import example_batch
from crossformer_bench.policies.vint.configuration import ViNTConfig, get_config
from crossformer_bench.policies.vint.modeling import FUTURE, ViNTModel
from crossformer_bench.policies.vint.policy import ViNTLocalizer
from crossformer_bench.spec import ENVS

CORNERING = "CrossFormer/LoCoBot-Cornering-v0"


def _batch(model, b=3, seed=0):
    batch = example_batch(model.config, "LoCoBot", batch_size=b, seed=seed)
    s = model.config.image_size
    batch["task"][FUTURE] = torch.randint(0, 256, (b, s, s, 3), dtype=torch.uint8)
    batch["task"]["future_steps"] = torch.arange(b)
    batch["task"]["pad_mask_dict"][FUTURE] = torch.ones(b, dtype=torch.bool)
    return batch


def test_shapes_and_the_nav_head_only():
    torch.manual_seed(0)
    model = ViNTModel(get_config("tiny")).eval()
    batch = _batch(model)
    assert model.predict(batch)["nav"].shape == (3, 1, 4, 2)
    assert model.distance(batch, batch["task"][FUTURE]).shape == (3,)
    loss, metrics = model(batch)
    assert loss.ndim == 0 and "distance/nav" in metrics and "l1/nav" in metrics
    with pytest.raises(ValueError, match="nav head only"):
        ViNTConfig(heads=("nav", "single_arm"))
    with pytest.raises(ValueError, match=r"heads \('nav',\) only"):
        model.predict(batch, heads=["bimanual"])


def test_one_context_against_many_goals_equals_the_context_repeated():
    """The localizer encodes its frames once for all the map's nodes; that must score as if
    each node had its own copy of the context."""
    torch.manual_seed(0)
    model = ViNTModel(get_config("tiny")).eval()
    one = _batch(model, b=1)
    goals = torch.randint(0, 256, (5, *one["task"][FUTURE].shape[1:]), dtype=torch.uint8)
    obs = one["observation"]
    repeated = {
        "observation": {
            "image_nav": obs["image_nav"].expand(5, *obs["image_nav"].shape[1:]),
            "timestep_pad_mask": obs["timestep_pad_mask"].expand(5, -1),
            "pad_mask_dict": {"image_nav": obs["pad_mask_dict"]["image_nav"].expand(5, -1)},
        }
    }
    with torch.no_grad():
        once, each = model.distance(one, goals), model.distance(repeated, goals)
    assert once.shape == (5,)
    torch.testing.assert_close(once, each, rtol=1e-5, atol=1e-5)


def test_padded_context_frames_do_not_matter():
    torch.manual_seed(0)
    model = ViNTModel(get_config("tiny")).eval()
    batch = _batch(model)
    batch["observation"]["timestep_pad_mask"][:, 0] = False
    other = {**batch, "observation": dict(batch["observation"])}
    other["observation"]["image_nav"] = batch["observation"]["image_nav"].clone()
    other["observation"]["image_nav"][:, 0] = 0
    torch.testing.assert_close(model.predict(batch)["nav"], model.predict(other)["nav"])


@pytest.fixture(scope="module")
def nav_data(tmp_path_factory):
    """Two generated LoCoBot episodes at 16 px."""
    root = tmp_path_factory.mktemp("nav")
    generate(GenerateConfig("locobot_sim", 2, image_size=16), root / "locobot_sim")
    return root


def test_windows_give_a_future_frame_and_its_distance(nav_data):
    windows = TrainingWindows(
        {"locobot_sim": nav_data / "locobot_sim"}, get_mixture("single:locobot_sim"), window=2
    )
    seen, negatives = set(), 0
    for i in range(len(windows)):
        sample = windows[i]
        si, ei, t = windows.locate(i)
        steps = int(sample["task"]["future_steps"])
        assert 0 <= steps <= FUTURE_HORIZON and sample["task"]["pad_mask_dict"][FUTURE]
        if sample["task"]["future_negative"]:
            # A view of the other episode, labelled the farthest distance.
            negatives += 1
            assert steps == FUTURE_HORIZON
            views = windows.episode_group(si, 1 - ei)["obs"]["image_nav"][()]
            assert (views == sample["task"][FUTURE]).all(axis=(1, 2, 3)).any()
            continue
        frame = windows.episode_group(si, ei)["obs"]["image_nav"][t + steps]
        np.testing.assert_array_equal(sample["task"][FUTURE], frame)
        seen.add(steps)
    assert len(seen) > 3
    assert 0.2 * FUTURE_NEGATIVE_FRACTION < negatives / len(windows) < 3 * FUTURE_NEGATIVE_FRACTION


def _hand_built(n=12, size=16, seed=0):
    """A corridor of ``n`` views: each differs from the next by a little shift of a bar."""
    frames = np.zeros((n, size, size, 3), np.uint8)
    for i in range(n):
        frames[i, :, i : i + 3] = 255
        frames[i, :, :, 1] = 40 + 15 * i
    return frames


def test_the_distance_head_ranks_a_nearer_goal_closer_on_hand_built_data():
    """Trained on (context, future frame, steps) of a hand-built corridor, the distance head
    puts a goal 2 steps ahead nearer than one 8 steps ahead, for every start it saw."""
    torch.manual_seed(0)
    cfg = get_config("tiny", distance_weight=1.0)
    model = ViNTModel(cfg).train()
    frames = torch.from_numpy(_hand_built())
    w = cfg.window
    starts = range(w - 1, 4)

    def batch_of(pairs):
        obs = torch.stack([frames[t - w + 1 : t + 1] for t, _ in pairs])
        goals = torch.stack([frames[t + k] for t, k in pairs])
        b = len(pairs)
        return {
            "observation": {
                "image_nav": obs,
                "timestep_pad_mask": torch.ones(b, w, dtype=torch.bool),
                "pad_mask_dict": {"image_nav": torch.ones(b, w, dtype=torch.bool)},
            },
            "task": {
                "image_nav": goals,
                FUTURE: goals,
                "future_steps": torch.tensor([k for _, k in pairs]),
                "pad_mask_dict": {FUTURE: torch.ones(b, dtype=torch.bool)},
            },
            "action": torch.zeros(b, w, 4, 2),
            "action_pad_mask": torch.zeros(b, w, 4, 2, dtype=torch.bool),
            "head_mask": torch.tensor(
                [[h == "nav" for h in ("single_arm", "nav", "bimanual", "quadruped")]] * b
            ),
        }

    train_batch = batch_of([(t, k) for t in starts for k in range(0, 9)])
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(200):
        loss, _ = model(train_batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    with torch.no_grad():
        near = model.distance(batch_of([(t, 2) for t in starts]), frames[[t + 2 for t in starts]])
        far = model.distance(batch_of([(t, 8) for t in starts]), frames[[t + 8 for t in starts]])
    assert (near < far).all(), (near, far)
    localizer = ViNTLocalizer(model, back=2, ahead=20)
    topomap = TopologicalMap(np.c_[np.arange(12.0), np.zeros(12), np.zeros(12)], _hand_built())
    first = localizer.localize(_hand_built()[1], None, topomap, None)
    assert first <= 3  # the node where the robot stands, or one just ahead of it


def test_train_then_evaluate_with_the_policy_as_localizer(nav_data, tmp_path):
    # head:nav over the nav datasets present (the others renormalised away)
    ckpt = str(train_tiny(tmp_path / "run", nav_data, "vint", "head:nav"))
    env = gym.make(CORNERING, image_size=16)
    policy = make_policy("vint", env, checkpoint=ckpt)
    assert isinstance(policy.localizer(), ViNTLocalizer)
    env.close()
    run = RunConfig("vint", "paper", trials=1, checkpoint=ckpt, image_size=16, localizer="policy")
    (record,) = evaluate([ENVS[CORNERING]], run, tmp_path / "eval")
    assert record["steps"] > 0 and 0.0 <= record["score"] <= 1.0
    bad = RunConfig("random", "paper", trials=1, image_size=16, localizer="policy")
    with pytest.raises(Exception, match="has no localizer"):
        evaluate([ENVS[CORNERING]], bad, tmp_path / "bad")
