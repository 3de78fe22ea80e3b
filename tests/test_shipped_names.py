"""Shipped checkpoints by name: ``--checkpoint NAME`` next to a path (an existing path wins), a
learned policy's shipped default, and ``crossformer-bench checkpoints``."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from crossformer_bench import cli
from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.checkpoints import (
    FORMAT,
    CheckpointNotFound,
    board_scores,
    default_checkpoint,
    resolve_checkpoint,
    shipped_checkpoints,
)
from crossformer_bench.fileio import portable_path

runner = CliRunner()
ROW = "CrossFormer/WidowX-CarrotOnPlate-v0"


def _run(*args):
    return runner.invoke(cli.app, list(args), env={"COLUMNS": "200", "TERMINAL_WIDTH": "200"})


def test_the_format_tag_is_the_checkpoint_modules():
    from crossformer_bench.policies import checkpoint

    assert FORMAT == checkpoint.FORMAT


def test_every_checkpoint_folder_of_the_assets_is_shipped_by_name():
    expected = {
        p.parent.name
        for p in ASSETS_DIR.glob("*/config.json")
        if json.loads(p.read_text()).get("format") == FORMAT
    }
    shipped = shipped_checkpoints()
    assert set(shipped) == expected and {"crossformer_cpu", "act_cpu", "vint_cpu"} <= expected
    assert "go1_expert" not in shipped  # an RL expert's folder, not a checkpoint
    c = shipped["crossformer_cpu"]
    assert c.policy == "crossformer" and c.config == "cpu" and c.parameters() > 1_000_000


@pytest.mark.parametrize(
    "policy, name",
    [("crossformer", "crossformer_cpu"), ("act", "act_cpu"), ("vint", "vint_cpu"),
     ("aligned", "aligned_cpu"), ("mlp", None), ("scripted", None)],
)  # fmt: skip
def test_a_learned_policys_default_is_its_shipped_checkpoint(policy, name):
    found = default_checkpoint(policy)
    assert (found.name if found else None) == name
    assert resolve_checkpoint(None, policy) == (ASSETS_DIR / name if name else None)


def test_a_policy_with_several_shipped_and_no_cpu_one_has_no_default():
    with pytest.raises(CheckpointNotFound, match="convbc_aloha, convbc_franka, convbc_widowx"):
        default_checkpoint("convbc")


def test_a_name_is_a_shipped_checkpoint_and_an_existing_path_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_checkpoint("act_cpu") == ASSETS_DIR / "act_cpu"
    (tmp_path / "act_cpu").mkdir()
    assert resolve_checkpoint("act_cpu").resolve() == (tmp_path / "act_cpu").resolve()
    assert resolve_checkpoint(str(ASSETS_DIR / "vint_cpu")) == ASSETS_DIR / "vint_cpu"
    with pytest.raises(CheckpointNotFound, match="shipped: act_cpu, .*crossformer_cpu"):
        resolve_checkpoint("no_such_checkpoint")


def test_a_shipped_asset_is_named_the_same_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert portable_path(ASSETS_DIR / "crossformer_cpu") == "assets/crossformer_cpu"
    assert portable_path(tmp_path / "ckpt") == "ckpt"


def test_evaluate_refuses_an_unknown_name_and_an_ambiguous_default(tmp_path):
    out = str(tmp_path / "run")
    result = _run("evaluate", "--policy", "crossformer", "--checkpoint", "nope", "--out", out)
    assert result.exit_code != 0 and "neither an existing path" in result.output
    assert "crossformer_cpu" in result.output and "Traceback" not in result.output
    result = _run("evaluate", "--policy", "convbc", "--suite", ROW, "--out", out)
    assert result.exit_code != 0 and "ships several checkpoints" in result.output
    result = _run("evaluate", "--policy", "random", "--checkpoint", "act_cpu", "--out", out)
    assert result.exit_code != 0 and "takes no checkpoint" in result.output


@pytest.mark.parametrize("checkpoint", [None, "crossformer_cpu"])
def test_evaluate_runs_the_shipped_crossformer_by_default_and_by_name(
    checkpoint, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # another folder than the project's
    args = ["evaluate", "--policy", "crossformer", "--suite", ROW, "--trials", "1", "--out", "r"]
    result = _run(*args, *(["--checkpoint", checkpoint] if checkpoint else []))
    assert result.exit_code == 0, result.output
    run = json.loads((tmp_path / "r" / "run.json").read_text())
    assert run["checkpoint"] == str((ASSETS_DIR / "crossformer_cpu").resolve())
    assert run["image_size"] == 64
    assert "checkpoint `assets/crossformer_cpu`" in (tmp_path / "r" / "results.md").read_text()


def test_checkpoints_lists_every_shipped_one_with_its_board_scores(tmp_path):
    result = _run("checkpoints")
    assert result.exit_code == 0, result.output
    for name in shipped_checkpoints():
        assert name in result.output
    assert "crossformer (default)" in result.output and "5.54M" in result.output
    scores = board_scores()
    assert scores is not None and any(s.startswith("paper: ") for s in scores["crossformer_cpu"])
    assert "Board scores" in result.output


def test_checkpoints_without_a_board_says_so(tmp_path):
    assert board_scores(tmp_path) is None
    result = _run("checkpoints", "--board", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "No board scores: no" in result.output and "crossformer_cpu" in result.output
