"""The conv BC policy: shapes per head, what the task masks let through, overfitting a fixed
batch, the shared trainer and checkpoint round trip (act alone equals act among K), refusals."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch

from crossformer_bench import spec
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.policies import make_policy
from crossformer_bench.policies.base import act_batch
from crossformer_bench.policies.checkpoint import CheckpointError
from crossformer_bench.policies.convbc.configuration import GOAL_VIEWS, ConvBCConfig, get_config
from crossformer_bench.policies.convbc.modeling import ConvBCModel
from crossformer_bench.policies.convbc.policy import ConvBCPolicy
from crossformer_bench.policies.crossformer.configuration import get_config as crossformer_config
from crossformer_bench.policies.crossformer.modeling import example_batch
from crossformer_bench.training import TrainConfig, train

CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
MUSHROOM = "CrossFormer/WidowX-MushroomInPot-v0"


def _batch(embodiment: str, window: int = 2, seed: int = 0) -> dict:
    return example_batch(crossformer_config("tiny", window=window), embodiment, 4, seed)


def test_every_camera_head_predicts_its_whole_chunk():
    model = ConvBCModel(get_config("tiny")).eval()
    for emb in ("WidowX", "ALOHA", "LoCoBot"):
        head = spec.EMBODIMENTS[emb].head
        out = model.predict(_batch(emb))
        assert list(out) == [head]
        assert out[head].shape == (4, 1, spec.HEADS[head].chunk, spec.HEADS[head].action_dim)
    assert GOAL_VIEWS == {spec.IMAGE_PRIMARY, spec.IMAGE_NAV}


def test_masked_instructions_and_goals_are_not_read():
    """A masked goal image or instruction changes nothing, an unmasked one does; ALOHA, whose
    tasks never give a goal, reads its instruction whatever the windows' mask drop says."""
    model = ConvBCModel(get_config("tiny")).eval()
    batch = _batch("WidowX")
    task = batch["task"]
    with torch.no_grad():
        base = model.predict(batch)["single_arm"]
        task["pad_mask_dict"][spec.IMAGE_PRIMARY][:] = False
        no_goal = model.predict(batch)["single_arm"]
        task[spec.IMAGE_PRIMARY] = 255 - task[spec.IMAGE_PRIMARY]
        assert torch.equal(no_goal, model.predict(batch)["single_arm"])
        assert not torch.equal(base, no_goal)
        task["pad_mask_dict"][spec.LANGUAGE_INSTRUCTION][:] = False
        blind = model.predict(batch)["single_arm"]
        task["language_embedding"] = task["language_embedding"] + 1.0
        assert torch.equal(blind, model.predict(batch)["single_arm"])
        aloha = _batch("ALOHA")
        aloha["task"]["pad_mask_dict"][spec.LANGUAGE_INSTRUCTION][:] = False
        before = model.predict(aloha)["bimanual"]
        aloha["task"]["language_embedding"] = aloha["task"]["language_embedding"] + 1.0
        assert not torch.equal(before, model.predict(aloha)["bimanual"])


def test_a_tiny_convbc_overfits_a_fixed_batch():
    torch.manual_seed(0)
    model = ConvBCModel(get_config("tiny", heads=("single_arm",)))
    batch = _batch("WidowX")
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        loss, _ = model(batch)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.2 * first


def test_a_head_may_predict_fewer_steps_than_its_chunk_and_is_scored_on_those():
    model = ConvBCModel(get_config("tiny", heads=("bimanual",), chunks={"bimanual": 50}))
    batch = _batch("ALOHA")
    assert model.predict(batch)["bimanual"].shape == (4, 1, 50, 14)
    loss, _ = model(batch)
    batch["action"][:, :, 50:] += 100.0  # past the predicted steps: not scored
    assert torch.equal(loss, model(batch)[0])
    with pytest.raises(ValueError, match="chunks"):
        get_config("tiny", heads=("bimanual",), chunks={"bimanual": 101})


def test_config_validates_and_round_trips():
    cfg = get_config("cpu")
    assert ConvBCConfig.from_dict(cfg.to_dict()) == cfg
    assert get_config("tiny", widths=[8, 16]).widths == (8, 16)
    with pytest.raises(ValueError, match="heads"):
        get_config("tiny", heads=("quadruped",))
    with pytest.raises(ValueError, match="groups"):
        get_config("tiny", groups=3)
    with pytest.raises(ValueError, match="image_size"):
        get_config("tiny", image_size=18)
    with pytest.raises(ValueError, match="unknown ConvBC config fields"):
        get_config("tiny", depth=3)
    with pytest.raises(ValueError, match="unknown fields"):
        ConvBCConfig.from_dict({**cfg.to_dict(), "extra": 1})


@pytest.fixture(scope="module")
def widowx_run(tmp_path_factory, tiny_train_config):
    root = tmp_path_factory.mktemp("data")
    generate(GenerateConfig("widowx_sim", 4, image_size=16), root / "widowx_sim")
    out = tmp_path_factory.mktemp("run") / "convbc"
    cfg = tiny_train_config(
        out,
        root,
        policy="convbc",
        mixture="single:widowx_sim",
        batch_size=8,
        val_every=5,
        model_overrides=(("heads", ("single_arm",)),),
    )
    train(cfg)
    return cfg


def test_trained_convbc_acts_the_same_alone_and_among_k(widowx_run):
    """From its checkpoint: the whole 4-step chunk runs, a goal-image row is served, and K envs
    in one forward get the bits each gets alone (``batch_invariance``)."""
    ckpt = f"{widowx_run.out}/best"
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        envs = [gym.make(env_id, image_size=16) for env_id in (CARROT, CARROT, MUSHROOM)]
        alone = [make_policy("convbc", env, checkpoint=ckpt) for env in envs]
        batched = [ConvBCPolicy(env, ckpt) for env in envs]
        assert alone[0].chunk_execution() == {"mode": "receding", "execute": None}
        obs = []
        for i, (env, a, b) in enumerate(zip(envs, alone, batched, strict=True)):
            o, info = env.reset(seed=i)
            a.reset(info["task"], seed=i)
            b.reset(info["task"], seed=i)
            obs.append(o)
        assert spec.IMAGE_PRIMARY in info["task"]  # the mushroom row gives a goal image
        for _ in range(3):
            want = [p.act(o) for p, o in zip(alone, obs, strict=True)]
            got = act_batch(batched[:2], obs[:2]) + act_batch(batched[2:], obs[2:])
            for a, b in zip(want, got, strict=True):
                assert a.shape == (4, 7)
                np.testing.assert_array_equal(a, b)
            obs = [env.step(w[0])[0] for env, w in zip(envs, want, strict=True)]
    finally:
        torch.set_num_threads(threads)
        for env in envs:
            env.close()


def test_convbc_refuses_other_checkpoints_heads_and_image_sizes(widowx_run):
    ckpt = f"{widowx_run.out}/best"
    env = gym.make("CrossFormer/ALOHA-Uncap-v0", image_size=16)
    with pytest.raises(ValueError, match="no 'bimanual' head"):
        ConvBCPolicy(env, ckpt)
    env.close()
    env = gym.make(CARROT, image_size=32)
    with pytest.raises(ValueError, match="trained at 16 px"):
        ConvBCPolicy(env, ckpt)
    env.close()
    from crossformer_bench.policies.mlp.policy import MLPPolicy

    env = gym.make("CrossFormer/Go1-Walk-v0", max_episode_steps=5)
    with pytest.raises(CheckpointError, match="policy 'convbc', not 'mlp'"):
        MLPPolicy(env, ckpt)
    env.close()


def test_select_trials_ships_the_checkpoint_of_the_best_dev_success(widowx_run, tmp_path):
    """With ``select_trials`` every validation keeps a checkpoint, each is scored on the dev
    protocol's seeds over the dataset's WidowX rows (less ``select_skip``'s), and ``best/`` is
    the winner, saying so; ``select`` reruns the choice from the kept episodes."""
    import csv

    from crossformer_bench.policies.checkpoint import load_checkpoint
    from crossformer_bench.training.selection import dataset_rows, kept_checkpoints

    spoon = ["CrossFormer/WidowX-SpoonOnCloth-v0"]
    base = {**widowx_run.__dict__, "steps": 4, "val_every": 2, "select_trials": 2}
    go1 = TrainConfig(**base | {"out": str(tmp_path / "go1"), "select_skip": ("Go1-Walk",)})
    with pytest.raises(ValueError, match="does not score: Go1-Walk"):
        train(go1)  # refused before training, nothing written
    assert not (tmp_path / "go1" / "run.json").exists()
    run = train(TrainConfig(**base | {"out": str(tmp_path / "run"), "select_skip": tuple(spoon)}))
    assert [p.name for p in kept_checkpoints(run)] == ["step_000002", "step_000004"]
    rows = dataset_rows(["widowx_sim"])
    assert len(rows) == 4 and {r.embodiment for r in rows} == {"WidowX"}
    assert [r.id for r in dataset_rows(["widowx_sim", "aloha_sim"], spoon)] == spoon
    assert load_checkpoint(run / "best").meta["env_ids"] is None
    with (run / "selection.csv").open() as f:
        table = list(csv.DictReader(f))
    assert len(table) == 2 * 3 and {r["trials"] for r in table} == {"2"}
    assert spoon[0] not in {r["env_id"] for r in table}
    means = {s: sum(float(r["score"]) for r in table if r["step"] == s) / 3 for s in ("2", "4")}
    chosen = load_checkpoint(run / "best").meta
    assert chosen["selected_by"]["protocol"] == "dev"
    assert chosen["selected_by"]["skipped"] == spoon
    assert chosen["step"] == max((m, int(s)) for s, m in means.items())[1]
    episodes = (run / "selection" / "step_000002" / "episodes.jsonl").read_text().splitlines()
    seeds = sorted({json.loads(e)["seed"] for e in episodes})
    assert seeds == [2_000_000, 2_000_001]
    from typer.testing import CliRunner

    from crossformer_bench.cli import app

    result = CliRunner().invoke(app, ["select", str(run), "--trials", "2"])
    assert result.exit_code == 0, result.output
    assert "best/: step" in result.output
    chosen = load_checkpoint(run / "best").meta["selected_by"]
    assert chosen["skipped"] == [] and len(chosen["rows"]) == 4
    result = CliRunner().invoke(app, ["select", str(run), "--trials", "2", "--skip", spoon[0]])
    assert result.exit_code == 0, result.output
    chosen = load_checkpoint(run / "best").meta["selected_by"]
    assert chosen["skipped"] == spoon and len(chosen["rows"]) == 3
    assert spoon[0] not in chosen["rows"]
    result = CliRunner().invoke(app, ["select", str(run), "--trials", "2", "--since", "3"])
    assert result.exit_code == 0, result.output
    chosen = load_checkpoint(run / "best").meta
    assert chosen["step"] == 4 and chosen["selected_by"]["candidates"] == 1
    assert chosen["selected_by"]["since"] == 3
    result = CliRunner().invoke(app, ["select", str(run), "--since", "5"])
    assert result.exit_code == 1 and "no kept checkpoint at or after step 5" in result.output
    result = CliRunner().invoke(app, ["select", str(run), "--skip", "CrossFormer/Go1-Walk-v0"])
    assert result.exit_code == 1 and "does not score: CrossFormer/Go1-Walk-v0" in result.output
    empty = tmp_path / "empty"
    empty.mkdir()
    result = CliRunner().invoke(app, ["select", str(empty)])
    assert result.exit_code == 1 and "no kept checkpoints" in " ".join(result.output.split())
