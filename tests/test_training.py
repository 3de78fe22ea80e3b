"""The shared trainer end to end (tiny model, tiny generated data), its batch samplers, and the
trained CrossFormer policy in the evaluation runner."""

from __future__ import annotations

import csv
import json
import re
import shutil

import gymnasium as gym
import numpy as np
import pytest
import torch

from crossformer_bench import spec
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.data.mixture import Mixture
from crossformer_bench.data.windows import TrainingWindows, split_episodes
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.policies.crossformer.policy import CrossFormerPolicy
from crossformer_bench.policies.language import LanguageEncoder
from crossformer_bench.spec import ENVS
from crossformer_bench.training import TrainConfig, train
from crossformer_bench.training.batching import (
    MixtureBatchSampler,
    TrainingBatches,
    augment_images,
)
from crossformer_bench.training.trainer import lr_lambda

CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
GO1 = "CrossFormer/Go1-Walk-v0"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """A tiny mixture folder: 6 WidowX episodes and 3 short Go1 ones, 16 px images."""
    root = tmp_path_factory.mktemp("data")
    generate(GenerateConfig("widowx_sim", 6, image_size=16), root / "widowx_sim")
    generate(GenerateConfig("go1_sim", 3, image_size=16), root / "go1_sim")
    return root


@pytest.fixture(scope="module")
def run(data, tmp_path_factory, tiny_train_config):
    out = tmp_path_factory.mktemp("run") / "tiny"
    cfg = tiny_train_config(out, data, steps=20, warmup=5, val_batches=2)
    train(cfg)
    return cfg


def test_training_writes_a_run_folder_and_picks_the_best_checkpoint(run):
    from pathlib import Path

    out = Path(run.out)
    for name in (
        "run.json",
        "metrics.csv",
        "learning_curve.png",
        "best/model.safetensors",
        "last/optimizer.safetensors",
    ):
        assert (out / name).exists(), name
    assert list((out / "tb").iterdir())
    assert b"\r" not in (out / "metrics.csv").read_bytes()  # LF, as every CSV the project writes
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    val = [r for r in rows if r["split"] == "val" and r["metric"] == "mse"]
    assert [int(r["step"]) for r in val] == [10, 20]
    heads = {r["metric"] for r in rows if r["split"] == "val" and r["metric"].startswith("mse/")}
    assert heads == {"mse/single_arm", "mse/quadruped"}  # every head validated, every time
    dims = {r["metric"] for r in rows if r["split"] == "val" and r["metric"].startswith("dim/")}
    assert {"dim/single_arm/x", "dim/single_arm/gripper", "dim/quadruped/FR_hip"} <= dims
    assert len(dims) == 7 + 12
    meta = json.loads((out / "best/config.json").read_text())
    best = min(val, key=lambda r: float(r["value"]))
    assert meta["step"] == int(best["step"]) and meta["image_size"] == 16
    assert set(meta["datasets"]) == {"widowx_sim", "go1_sim"}
    language = LanguageEncoder.load(out / "best/language.safetensors")
    assert "put the carrot on the plate" in language.cache


def test_resume_continues_and_refuses_another_run(run, capsys):
    from dataclasses import replace
    from pathlib import Path

    out = Path(run.out)
    with pytest.raises(FileExistsError, match="--resume"):
        train(run)
    with pytest.raises(ValueError, match="different run"):
        train(replace(run, lr=1e-3, steps=25), resume=True)
    with (out / "metrics.csv").open("a") as f:  # what a run killed after its last checkpoint logged
        f.write("23,99.0,train,loss,123\n")
    capsys.readouterr()
    train(replace(run, steps=25), resume=True)
    assert re.search(r"resuming .* at step \d+ from last/", capsys.readouterr().out)
    state = json.loads((out / "last/state.json").read_text())
    assert state["step"] == 25
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    steps = [int(r["step"]) for r in rows]
    assert max(steps) == 25 and steps.count(25) > 0
    assert steps == sorted(steps) and "123" not in {r["value"] for r in rows}


def test_a_new_machine_continues_from_the_committed_state_without_a_gap(
    data, tmp_path, tiny_train_config
):
    import shutil
    from dataclasses import replace
    from pathlib import Path

    from crossformer_bench.training.trainer import CONTINUE_DIR

    first = tiny_train_config(tmp_path / "here", data, steps=15, warmup=5, val_batches=2)
    train(first)
    committed = tmp_path / "committed"  # what the repository keeps of the run: continue/
    shutil.copytree(Path(first.out) / CONTINUE_DIR, committed)
    size = sum(p.stat().st_size for p in committed.iterdir())
    assert size < 2 * (Path(first.out) / "last/model.safetensors").stat().st_size
    before = list(csv.DictReader((committed / "metrics.csv").open()))
    shutil.rmtree(first.out)  # the other machine has none of the run folder
    there = replace(first, out=str(tmp_path / "there"), steps=25, continue_from=str(committed))
    train(there)
    rows = list(csv.DictReader((Path(there.out) / "metrics.csv").open()))
    assert rows[: len(before)] == before  # the curve goes on where it was
    losses = [int(r["step"]) for r in rows if r["split"] == "train" and r["metric"] == "loss"]
    assert losses == [5, 10, 15, 20, 25]  # no gap, no repeat
    lr = {int(r["step"]): float(r["value"]) for r in rows if r["metric"] == "lr"}
    assert lr[20] == pytest.approx(3e-4 * lr_lambda(5)(20), rel=1e-5)  # went on, not anew
    assert json.loads((Path(there.out) / "last/state.json").read_text())["step"] == 25
    record = json.loads((Path(there.out) / "run.json").read_text())
    assert record["continued_from"] == {"path": str(committed), "step": 15}
    with pytest.raises(ValueError, match="different run"):
        train(replace(there, out=str(tmp_path / "other"), lr=1e-3))
    manifest = json.loads((data / "widowx_sim/manifest.json").read_text())
    moved = tmp_path / "moved"
    shutil.copytree(data, moved)
    manifest["generator"]["args"]["noise"] = 0.5
    (moved / "widowx_sim/manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="another recipe"):
        train(replace(there, out=str(tmp_path / "recipe"), data=str(moved)))
    with pytest.raises(ValueError, match="--resume continues"):
        train(replace(there, out=str(tmp_path / "both")), resume=True)


def test_batches_depend_on_seed_and_step_only_and_per_head_batches_hold_one_head(data):
    roots = {n: data / n for n in ("widowx_sim", "go1_sim")}
    mix = Mixture("t", {"widowx_sim": 0.5, "go1_sim": 0.5})
    w = TrainingWindows(roots, mix, window=2, split="train")
    a = MixtureBatchSampler(w, 8, "per_head", seed=3, start=0, stop=40)
    b = MixtureBatchSampler(w, 8, "per_head", seed=3, start=25, stop=40)
    assert list(a)[25:] == list(b)
    heads = [{w.head_of(i) for i in batch} for batch in a]
    assert all(len(h) == 1 for h in heads) and {h.pop() for h in heads} == {
        "single_arm",
        "quadruped",
    }
    padded = [
        {w.head_of(i) for i in batch} for batch in MixtureBatchSampler(w, 16, "padded", 3, 0, 20)
    ]
    assert any(len(h) == 2 for h in padded)


def test_augmented_batches_are_the_same_from_any_start_and_any_number_of_workers(data):
    roots = {n: data / n for n in ("widowx_sim", "go1_sim")}
    w = TrainingWindows(roots, Mixture("t", {"widowx_sim": 0.5, "go1_sim": 0.5}), window=2)

    def images(start, workers, seed=5):
        batches = TrainingBatches(w, MixtureBatchSampler(w, 4, "per_head", 3, start, 8), seed)
        loader = torch.utils.data.DataLoader(batches, batch_size=None, num_workers=workers)
        return [b["observation"].get("image_primary") for b in loader]

    whole, resumed, in_workers = images(0, 0), images(5, 0), images(0, 2)
    arm = [i for i, x in enumerate(whole) if x is not None and x.any()]  # WidowX batches
    assert arm and whole[arm[0]].dtype == torch.float32  # augmented: floats in [0, 1]
    for i in arm:
        assert torch.equal(whole[i], in_workers[i])
        if i >= 5:
            assert torch.equal(whole[i], resumed[i - 5])
    other = images(0, 0, seed=6)
    assert not any(torch.equal(whole[i], other[i]) for i in arm)
    plain = TrainingBatches(w, MixtureBatchSampler(w, 4, "per_head", 3, 0, 8), None)
    assert plain[arm[0]]["observation"]["image_primary"].dtype == torch.uint8


def test_validation_split_is_disjoint_fixed_and_covers_every_episode():
    for n in (1, 2, 7, 40, 400):
        train_eps = split_episodes("widowx_sim", n, "train", 0.05)
        val_eps = split_episodes("widowx_sim", n, "val", 0.05)
        assert sorted(train_eps + val_eps) == list(range(n))
        assert len(val_eps) == (0 if n < 2 else max(1, round(0.05 * n)))
        assert val_eps == split_episodes("widowx_sim", n, "val", 0.05)


def test_lr_schedule_warms_up_then_decays_as_rsqrt():
    f = lr_lambda(100)
    assert f(0) == pytest.approx(0.01) and f(98) == pytest.approx(0.99)
    assert f(99) == pytest.approx(1.0) and f(399) == pytest.approx(0.5)
    flat = lr_lambda(100, "constant")
    assert flat(49) == pytest.approx(0.5) and flat(99) == flat(10_000) == 1.0
    down = lr_lambda(100, "linear", 1100)
    assert down(49) == pytest.approx(0.5) and down(99) == pytest.approx(1.0)
    assert down(599) == pytest.approx(0.5, abs=1e-3) and 0 < down(1099) < 2e-3
    assert down(1100) == 0.0
    with pytest.raises(ValueError, match="schedule"):
        TrainConfig(out="x", data="y", schedule="cosine")
    with pytest.raises(ValueError, match="past the warmup"):
        TrainConfig(out="x", data="y", schedule="linear", steps=100, warmup=100)
    with pytest.raises(ValueError, match="task_conditioning"):
        TrainConfig(out="x", data="y", task_conditioning="oracle")
    with pytest.raises(ValueError, match="weight_decay"):
        TrainConfig(out="x", data="y", weight_decay=-0.1)


def test_a_linear_run_resumes_only_to_the_steps_its_decay_ends_at():
    from dataclasses import replace

    from crossformer_bench.training.trainer import identity_diff

    linear = TrainConfig(out="x", data="y", schedule="linear", steps=4000, warmup=200)
    longer = TrainConfig(out="x", data="y", schedule="linear", steps=6000, warmup=200)
    assert identity_diff(linear.identity(), longer.identity()) == ["steps: 4000 there, 6000 now"]
    old_record = {k: v for k, v in linear.identity().items() if k != "steps"}
    assert identity_diff(old_record, longer.identity()) == []
    flat = TrainConfig(out="x", data="y", schedule="constant", steps=4000)
    assert "steps" not in flat.identity()
    assert identity_diff(flat.identity(), replace(flat, steps=9).identity()) == []


def test_augmentation_keeps_shapes_and_range_and_treats_time_alike():
    g = torch.Generator().manual_seed(0)
    frame = torch.randint(0, 256, (2, 1, 16, 16, 3), dtype=torch.uint8)
    batch = {
        "observation": {"image_primary": frame.repeat(1, 3, 1, 1, 1)},
        "task": {"image_primary": frame[:, 0]},
    }
    augment_images(batch, g)
    x = batch["observation"]["image_primary"]
    assert x.shape == (2, 3, 16, 16, 3) and 0 <= x.min() and x.max() <= 1
    assert torch.allclose(x[:, 0], x[:, 2]) and torch.allclose(
        x[:, 0], batch["task"]["image_primary"]
    )
    assert not torch.allclose(x[:, 0], frame[:, 0].float() / 255)


def test_shift_augmentation_moves_whole_pixels_alike_in_every_frame_and_goal():
    g = torch.Generator().manual_seed(1)
    frame = torch.randint(0, 256, (6, 1, 16, 16, 3), dtype=torch.uint8)
    batch = {
        "observation": {"image_primary": frame.repeat(1, 2, 1, 1, 1)},
        "task": {"image_primary": frame[:, 0]},
    }
    augment_images(batch, g, mode="shift")
    x = batch["observation"]["image_primary"]
    assert torch.equal(x[:, 0], x[:, 1]) and torch.equal(x[:, 0], batch["task"]["image_primary"])
    src = frame[:, 0].float() / 255
    moved = 0
    for i in range(6):  # each image is its source translated by (dy, dx), edges replicated
        found = [
            (dy, dx)
            for dy in range(-4, 5)
            for dx in range(-4, 5)
            if torch.allclose(
                x[i, 0, 4:-4, 4:-4], src[i, 4 + dy : 12 + dy, 4 + dx : 12 + dx], atol=1e-5
            )
        ]
        assert len(found) == 1, i
        moved += found[0] != (0, 0)
    assert moved >= 4


def test_trained_policy_runs_in_the_evaluation_runner(run, tmp_path):
    ckpt = f"{run.out}/best"
    assert CrossFormerPolicy.checkpoint_image_size(ckpt) == 16
    cfg = RunConfig(
        policy="crossformer", protocol="paper", trials=2, checkpoint=ckpt, image_size=16
    )
    episodes = evaluate([ENVS[CARROT]], cfg, tmp_path / "eval")
    assert len(episodes) == 2 and all(e["steps"] > 0 for e in episodes)
    again = evaluate([ENVS[CARROT]], cfg, tmp_path / "eval2")
    assert [e["score"] for e in episodes] == [e["score"] for e in again]


def test_execute_overrides_how_a_heads_chunks_run_and_is_part_of_the_run(run, tmp_path):
    from dataclasses import replace

    from crossformer_bench.evaluation.runner import Job, RunConfigMismatch, _slot
    from crossformer_bench.policies.config_checks import execution_text, parse_execution

    ckpt = f"{run.out}/best"
    cfg = RunConfig(
        policy="crossformer", protocol="paper", trials=1, checkpoint=ckpt, image_size=16
    )
    default = _slot(Job(ENVS[CARROT], 0, cfg), 0, {})[1]
    assert (default.mode, default.execute) == ("receding", 4)  # the cpu/tiny config's
    text = execution_text(parse_execution("single_arm=1, nav=all,bimanual=ensemble"))
    assert text == "bimanual=ensemble,nav=all,single_arm=1"
    over = _slot(Job(ENVS[CARROT], 0, replace(cfg, execution=text)), 0, {})[1]
    assert (over.mode, over.execute) == ("receding", 1)
    evaluate([ENVS[CARROT]], cfg, tmp_path / "eval")
    with pytest.raises(RunConfigMismatch, match="execution"):
        evaluate([ENVS[CARROT]], replace(cfg, execution=text), tmp_path / "eval")
    for bad, match in (("arm=2", "HEAD one of"), ("single_arm=5", "1..4"), ("nav", "HEAD=")):
        with pytest.raises(ValueError, match=match):
            parse_execution(bad)


def test_policy_refuses_another_image_size_a_missing_head_and_nan_proprio(run):
    ckpt = f"{run.out}/best"
    env = gym.make(CARROT, image_size=32)
    with pytest.raises(ValueError, match="trained at 16 px"):
        CrossFormerPolicy(env, ckpt)
    env.close()
    env = gym.make(GO1, max_episode_steps=5)
    policy = CrossFormerPolicy(env, ckpt)
    assert policy.chunk_execution() == {"mode": "receding", "execute": 1}
    obs, info = env.reset(seed=0)
    policy.reset(info["task"], seed=0)
    assert policy.act(obs).shape == (1, 12)
    obs["proprio_quadruped"] = np.full_like(obs["proprio_quadruped"], np.nan)
    with pytest.raises(ValueError, match="non-finite"):
        policy.act(obs)
    env.close()


def test_validation_batches_cover_every_head_equally(data):
    from crossformer_bench.training.batching import validation_batches

    roots = {n: data / n for n in ("widowx_sim", "go1_sim")}
    w = TrainingWindows(roots, Mixture("t", {"widowx_sim": 0.95, "go1_sim": 0.05}), window=2)
    batches = validation_batches(w, 4, 3, seed=0)
    heads = [{w.head_of(i) for i in b} for b in batches]
    assert [h.pop() for h in heads] == ["single_arm"] * 3 + ["quadruped"] * 3
    assert batches == validation_batches(w, 4, 3, seed=0)


def test_sigterm_saves_the_training_state_and_resume_continues(data, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    out = tmp_path / "run"
    cli = str(Path(sys.executable).with_name("crossformer-bench"))
    args = [cli, "train", "--data", str(data), "--out", str(out), "--config", "tiny",
            "--steps", "100000", "--batch-size", "2", "--warmup", "5", "--val-every", "100000",
            "--workers", "1", "--checkpoint-minutes", "60"]  # fmt: skip
    proc = subprocess.Popen(
        args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    metrics = out / "metrics.csv"
    deadline = time.time() + 180
    while time.time() < deadline and not (metrics.exists() and metrics.read_text().count("\n") > 2):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGTERM)  # as a scheduler does: the loader worker gets it too
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in stderr, stderr[-2000:]  # interrupted
    state = json.loads((out / "last/state.json").read_text())
    assert state["step"] >= 50, state
    steps = args.index("--steps") + 1
    args[steps] = str(state["step"] + 5)
    done = subprocess.run(
        [*args, "--resume"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads((out / "last/state.json").read_text())["step"] == state["step"] + 5


def test_init_from_starts_at_a_checkpoints_weights_and_refuses_another_config(run, tmp_path):
    from dataclasses import replace

    from crossformer_bench.policies.checkpoint import load_checkpoint, training_wall_s
    from crossformer_bench.policies.crossformer.configuration import get_config
    from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
    from crossformer_bench.training.trainer import init_weights

    best = f"{run.out}/best"
    model = CrossFormerModel(get_config("tiny"))
    info = init_weights(model, best, "crossformer", get_config("tiny").to_dict())
    ckpt = load_checkpoint(best)
    assert info["step"] == ckpt.meta["step"] and info["path"] == best
    assert all(torch.equal(v, ckpt.state_dict[k]) for k, v in model.state_dict().items())
    with pytest.raises(ValueError, match="another model config.*layers"):
        init_weights(model, best, "crossformer", get_config("tiny", layers=1).to_dict())
    with pytest.raises(ValueError, match="mlp"):
        init_weights(model, best, "mlp", get_config("tiny").to_dict())
    out = tmp_path / "continued"
    train(replace(run, out=str(out), steps=2, val_every=2, init_from=best))
    meta = json.loads((out / "best" / "config.json").read_text())
    assert meta["init_from"]["step"] == ckpt.meta["step"]
    assert json.loads((out / "run.json").read_text())["init_from"]["path"] == best
    # Its training time counts the checkpoint's it went on from, and that one's in turn.
    assert meta["init_from"]["train_wall_s"] == pytest.approx(ckpt.meta["train_wall_s"], abs=0.1)
    assert training_wall_s(meta) == pytest.approx(meta["train_wall_s"] + ckpt.meta["train_wall_s"])
    again = tmp_path / "again"
    train(replace(run, out=str(again), steps=2, val_every=2, init_from=f"{out}/best"))
    twice = json.loads((again / "best" / "config.json").read_text())
    assert twice["init_from"]["train_wall_s"] == pytest.approx(training_wall_s(meta), abs=0.1)
    # A continue/ bundle counts as its run's time so far, old bundles (time in the state) too.
    bundle = out / "continue"
    state = json.loads((bundle / "continue.json").read_text())["state"]
    assert json.loads((bundle / "config.json").read_text())["train_wall_s"] == pytest.approx(
        state["wall_s"], abs=0.1
    )
    old = tmp_path / "old_bundle"
    shutil.copytree(bundle, old)
    old_meta = json.loads((old / "config.json").read_text())
    del old_meta["train_wall_s"]
    (old / "config.json").write_text(json.dumps(old_meta))
    for folder in (bundle, old):
        info = init_weights(model, str(folder), "crossformer", get_config("tiny").to_dict())
        since_init = state["wall_s"] + meta["init_from"]["train_wall_s"]
        assert info["train_wall_s"] == pytest.approx(since_init, abs=0.2)
    # An old bundle's record that is not one is named, not a KeyError.
    for text, match in (("{", "not JSON"), ('{"state": {"step": 2}}', "not a continuation")):
        (old / "continue.json").write_text(text)
        with pytest.raises(ValueError, match=match):
            init_weights(model, str(old), "crossformer", get_config("tiny").to_dict())


def test_a_time_budget_stops_the_run_validated_and_is_not_part_of_its_identity(data, tmp_path):
    cfg = TrainConfig(
        out=str(tmp_path / "budget"),
        data=str(data),
        config="tiny",
        steps=1000,
        batch_size=2,
        warmup=1,
        val_every=1000,
        val_batches=1,
        workers=0,
        max_minutes=1e-6,
    )
    train(cfg)
    state = json.loads((tmp_path / "budget" / "last" / "state.json").read_text())
    assert state["step"] == 1 and state["best_step"] == 1
    assert (tmp_path / "budget" / "best" / "config.json").exists()
    assert TrainConfig(**{**cfg.__dict__, "max_minutes": None}).identity() == cfg.identity()
    with pytest.raises(ValueError, match="max_minutes"):
        TrainConfig(out="x", data="y", max_minutes=0)


def test_first_action_mse_names_each_dimension_and_skips_the_padded():
    """Per dimension, the first action of the last readout step only, masked."""
    from crossformer_bench.policies.losses import HEAD_NAMES, first_action_mse

    action = torch.zeros(2, 1, 4, 14)
    pred = torch.zeros(2, 1, 4, 7)
    pred[:, 0, 0, 0] = 1.0  # x off by 1 on both rows
    pred[0, 0, 0, 6] = 2.0  # the gripper off by 2 on row 0, whose gripper target is padded
    pred[:, 0, 1:, :] = 5.0  # later chunk steps do not count
    mask = torch.ones(2, 1, 4, 14, dtype=torch.bool)
    mask[0, 0, 0, 6] = False
    heads = torch.tensor([[h == "single_arm" for h in HEAD_NAMES]] * 2)
    batch = {"action": action, "action_pad_mask": mask, "head_mask": heads}
    out = first_action_mse({"single_arm": pred}, batch)
    assert set(out) == {f"dim/single_arm/{n}" for n in spec.HEADS["single_arm"].action_names}
    assert out["dim/single_arm/x"] == 1.0 and out["dim/single_arm/y"] == 0.0
    assert out["dim/single_arm/gripper"] == 0.0  # row 0's error is padded away
    with pytest.raises(ValueError, match="action names"):
        spec.HeadSpec("bad", "", 3, 1, ("x",))


def test_sigterm_interrupts_the_end_of_run_selection_and_the_handler_comes_back():
    import os
    import signal

    from crossformer_bench.training.trainer import _sigterm_interrupts

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"), _sigterm_interrupts():
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):  # the handler runs between bytecodes, not inside os.kill
            pass
    assert signal.getsignal(signal.SIGTERM) is before


def test_the_policy_wrapper_acts_as_the_training_path_on_recorded_frames(run):
    """Fed an episode's recorded frames, the evaluation wrapper gives the chunk the trainer's
    batch gives, though it builds only its embodiment's inputs (the mixture's other cameras and
    proprio are absent, not zeros with their masks off) and keeps its own history."""
    from crossformer_bench.data.windows import collate_windows
    from crossformer_bench.training.batching import to_model_batch
    from crossformer_bench.training.trainer import mixture_roots

    best = f"{run.out}/best"
    ckpt, model = CrossFormerPolicy.load_model(best)
    roots, mixture = mixture_roots(run.data, run.mixture)
    windows = TrainingWindows(
        roots, mixture, window=model.config.data_window, seed=1, verify=False,
        task_conditioning="protocol",
    )  # fmt: skip
    si = [s.name for s in windows.sources].index("widowx_sim")
    frames = [i for i in range(len(windows)) if windows.locate(i)[:2] == (si, 0)]
    env_id = windows.env_id_of(frames[0])
    env = gym.make(env_id, image_size=model.config.image_size)
    policy = CrossFormerPolicy(env, best)
    assert "proprio_quadruped" in windows[frames[0]]["observation"]  # the Go1's, masked off
    group = windows.episode_group(si, 0)
    for t in (0, 1, 3, len(frames) - 1):
        sample = windows[frames[t]]
        assert windows.locate(frames[t])[2] == t
        batch = to_model_batch(collate_windows([sample]), ckpt.language, torch.device("cpu"))
        with torch.no_grad():
            want = model.predict(batch, heads=["single_arm"])["single_arm"][0, -1]
        mask = sample["task"]["pad_mask_dict"]
        task = {spec.LANGUAGE_INSTRUCTION: sample["task"][spec.LANGUAGE_INSTRUCTION]}
        task |= {cam: sample["task"][cam] for cam in policy.cameras if mask[cam]}
        policy.reset(task, seed=0)
        for f in range(t + 1):
            policy.observe({cam: group["obs"][cam][f] for cam in policy.cameras})
        wrapped = policy._batch()
        assert set(wrapped["observation"]) == {
            "image_primary",
            "pad_mask_dict",
            "timestep_pad_mask",
        }
        with torch.no_grad():
            got = model.predict(wrapped, heads=["single_arm"])["single_arm"][0, -1]
        torch.testing.assert_close(got, want[: got.shape[0]], rtol=0, atol=1e-6)
    env.close()
