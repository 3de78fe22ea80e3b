"""The CLI: strict ids and policies with the valid lists, and a full evaluate on the toy env."""

import json

import pytest
from toy_env import TOY_ID, TOY_SPEC
from typer.testing import CliRunner

from crossformer_bench import cli, leaderboard
from crossformer_bench.evaluation import PROTOCOLS, pipeline
from crossformer_bench.spec import ENVS

runner = CliRunner()


def _run(*args):
    return runner.invoke(cli.app, list(args), env={"COLUMNS": "200", "TERMINAL_WIDTH": "200"})


def test_list_shows_every_env():
    result = _run("list")
    assert result.exit_code == 0
    for env_id in ENVS:
        assert env_id in result.output


def test_the_cli_and_a_scripted_evaluation_start_without_torch():
    import subprocess
    import sys

    code = (
        "import sys, gymnasium as gym, crossformer_bench.cli\n"
        "from crossformer_bench.policies import make_policy\n"
        "env = gym.make('CrossFormer/WidowX-CarrotOnPlate-v0', image_size=8)\n"
        "make_policy('scripted', env)\n"
        "print(sorted(m for m in ('torch', 'scipy.stats') if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"


def test_unknown_policy_lists_the_valid_ones():
    result = _run("evaluate", "--policy", "nope", "--suite", "paper")
    assert result.exit_code != 0
    assert "unknown policy 'nope'" in result.output
    assert all(name in result.output for name in cli.POLICIES)
    assert "Traceback" not in result.output


@pytest.mark.parametrize("suite", ["CrossFormer/Nope-v0", TOY_ID])
def test_unknown_env_id_lists_the_valid_ones(suite):
    result = _run("evaluate", "--policy", "scripted", "--suite", suite)
    assert result.exit_code != 0
    assert f"unknown env id '{suite}'" in result.output
    assert all(env_id in result.output for env_id in ENVS)


def test_a_bad_execute_names_the_head_and_the_range():
    result = _run("evaluate", "--policy", "random", "--execute", "single_arm=9")
    assert result.exit_code != 0 and "1..4 (the single_arm chunk)" in result.output
    assert "Traceback" not in result.output


def test_export_refuses_a_folder_that_is_no_checkpoint(tmp_path):
    result = _run("export", str(tmp_path), "--out", str(tmp_path / "copy"))
    assert result.exit_code != 0 and "not a checkpoint folder" in " ".join(result.output.split())
    assert not (tmp_path / "copy").exists()


def test_unknown_protocol_and_unbuilt_env():
    result = _run("evaluate", "--policy", "random", "--protocol", "long")
    assert result.exit_code != 0 and "paper" in result.output and "extended" in result.output
    unbuilt = [s.id for s in ENVS.values() if not s.registered]
    if unbuilt:
        result = _run("evaluate", "--policy", "random", "--suite", unbuilt[0])
        assert result.exit_code != 0 and "not built yet" in result.output


def test_evaluate_writes_every_output_and_resumes(monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "ENVS", {**ENVS, TOY_ID: TOY_SPEC})
    out = tmp_path / "out"
    args = ["evaluate", "--policy", "scripted", "--suite", TOY_ID, "--out", str(out)]
    result = _run(*args, "--image-size", "8")
    assert result.exit_code == 0, result.output
    assert "Reach the target" in result.output and "1.00 (4)" in result.output
    assert {p.name for p in out.iterdir()} == {
        "run.json",
        "machine.json",  # the CPU that recorded the episodes
        "episodes.jsonl",
        "results.md",
        "results.png",
        "submission.csv",
        ".lock",  # the run lock's file, free once the run ended
    }
    rows = leaderboard.validate(out / "submission.csv", pipeline.ENVS)
    assert [(r["submission"], r["env_id"], r["trials"], r["score"]) for r in rows] == [
        ("out", TOY_ID, 4, 1.0)
    ]
    from crossformer_bench.evaluation.machine import isa_label, machine_info

    assert {r["cpu"] for r in rows} == {isa_label(machine_info())}
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 4

    result = _run(*args, "--image-size", "16")
    assert result.exit_code == 1
    assert "image_size: 8 there, 16 now" in result.output
    assert json.loads((out / "run.json").read_text())["image_size"] == 8


def test_trials_below_the_protocol_write_no_submission(monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "ENVS", {**ENVS, TOY_ID: TOY_SPEC})
    out = tmp_path / "out"
    result = _run(
        "evaluate",
        "--policy",
        "random",
        "--suite",
        TOY_ID,
        "--out",
        str(out),
        "--trials",
        "2",
        "--image-size",
        "8",
    )
    assert result.exit_code == 0, result.output
    assert "submission.csv not written" in result.output
    assert not (out / "submission.csv").exists() and (out / "results.md").exists()


def test_a_dev_protocol_run_writes_no_submission(monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "ENVS", {**ENVS, TOY_ID: TOY_SPEC})
    out = tmp_path / "out"
    args = ["--suite", TOY_ID, "--out", str(out), "--protocol", "dev", "--image-size", "8"]
    result = _run("evaluate", "--policy", "scripted", *args)
    assert result.exit_code == 0, result.output
    assert "'dev' is a tuning protocol" in result.output
    assert not (out / "submission.csv").exists()
    seeds = [json.loads(line)["seed"] for line in (out / "episodes.jsonl").open()]
    assert sorted(seeds) == list(PROTOCOLS["dev"].seeds(TOY_SPEC))


def test_leaderboard_validate_command(tmp_path):
    good = tmp_path / "good.csv"
    row = "s,random,,CrossFormer/WidowX-SpoonOnCloth-v0,paper,success,12,0,,,128,0.1.0,2025-01-31,"
    optional = ("cpu", "latency", "fingerprint")
    header = ",".join(c for c in leaderboard.COLUMNS if c not in optional)
    good.write_text(header + "\n" + row + "\n")
    bad = tmp_path / "bad.csv"
    bad.write_text(good.read_text().replace(",12,", ",11,"))
    assert _run("leaderboard", "validate", str(good)).exit_code == 0
    result = _run("leaderboard", "validate", str(good), str(bad))
    assert result.exit_code == 1
    assert "bad.csv:2: trials must be exactly 12" in result.output


@pytest.mark.parametrize(
    "args",
    [
        ("--suite", "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/Nope-v0"),
        ("--suite", "CrossFormer/WidowX-SpoonOnCloth-v0,CrossFormer/Nope-v0"),
    ],
)
def test_suite_takes_several_ids_after_one_option(args):
    result = _run("evaluate", "--policy", "random", *args)
    assert result.exit_code != 0
    assert "unknown env id 'CrossFormer/Nope-v0'" in result.output


def test_evaluate_record_writes_a_rerun_recording_per_episode(monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "ENVS", {**ENVS, TOY_ID: TOY_SPEC})
    rec = tmp_path / "rrd"
    args = ["evaluate", "--policy", "scripted", "--suite", TOY_ID, "--out", str(tmp_path / "o")]
    result = _run(*args, "--image-size", "8", "--trials", "2", "--record", str(rec))
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in rec.iterdir()) == [
        f"{TOY_ID.split('/')[-1]}_seed{s}.rrd" for s in (0, 1)
    ]


def test_data_commands_list_info_and_errors(tmp_path):
    result = _run("data", "list")
    assert result.exit_code == 0 and "crossformer_paper" in result.output
    assert "Zero-shot, never in a mixture: Tello" in result.output
    result = _run("data", "info", str(tmp_path))
    assert result.exit_code == 1 and "no dataset" in result.output
    result = _run("generate", "nope", "--episodes", "1", "--out", str(tmp_path / "x"))
    assert result.exit_code != 0 and "unknown dataset 'nope'" in result.output
    assert "Traceback" not in result.output


def test_configs_prints_parameter_counts():
    result = _run("configs")
    assert result.exit_code == 0, result.output
    import torch

    from crossformer_bench.policies import get_learned

    pairs = [("crossformer", "paper"), ("crossformer", "cpu"), ("mlp", "cpu"), ("act", "cpu")]
    pairs += [("vint", "cpu"), ("aligned", "cpu"), ("convbc", "cpu")]
    for policy, config in pairs:
        learned = get_learned(policy)
        with torch.device("meta"):
            model = learned.build_model(learned.get_config(config))
        n = sum(p.numel() for p in model.parameters())
        assert f"{n / 1e6:.2f}M" in result.output, (policy, config, n)


def test_references_refuses_an_unknown_policy_and_suite(tmp_path):
    board = str(tmp_path / "board")
    result = _run("references", "--policy", "crossformer", "--board", board)
    assert result.exit_code != 0 and "not reference policies: crossformer" in result.output
    assert "mean-action" in result.output and "Traceback" not in result.output
    result = _run("references", "--suite", "husky", "--board", board)
    assert result.exit_code != 0 and "unknown suite 'husky'" in result.output
    assert "go1" in result.output


def test_references_stale_reruns_only_the_stale_reference_rows(tmp_path, monkeypatch):
    from crossformer_bench.cli import leaderboard as board_cli

    spoon, uncap = "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/ALOHA-Uncap-v0"
    board = tmp_path / "board"
    board.mkdir()
    header = ",".join(leaderboard.COLUMNS)

    def row(sub, policy, env, fingerprint):
        cells = dict(
            submission=sub, policy=policy, env_id=env, protocol="paper", metric="success",
            trials="12" if env == spoon else "10", score="0", image_size="128",
            benchmark_version="0.1.0", date="2026-12-16", fingerprint=fingerprint,
        )  # fmt: skip
        return ",".join(cells.get(c, "") for c in leaderboard.COLUMNS)

    today = {e: leaderboard.current_fingerprint(
        {"protocol": "paper", "env_id": e, "image_size": 128, "benchmark_version": "0.1.0"}
    ) for e in (spoon, uncap)}  # fmt: skip
    rows = [
        row("random-paper-paper", "random", spoon, today[spoon]),
        row("random-paper-paper", "random", uncap, "0" * 12),
        row("mine", "scripted", uncap, "0" * 12),  # stale, but not a reference's
    ]
    (board / "board.csv").write_text("\n".join([header, *rows]) + "\n")
    calls = []
    monkeypatch.setattr(board_cli, "evaluate_and_print", lambda *a, **kw: calls.append((a, kw)))
    monkeypatch.setattr(board_cli, "add_to_board", lambda *a, **kw: 1)
    monkeypatch.chdir(tmp_path)
    result = _run("references", "--stale", "--board", str(board))
    assert result.exit_code == 0, result.output
    assert [(a, kw["protocol"], kw["name"]) for a, kw in calls] == [
        (("random", [uncap]), "paper", "random-paper-paper")
    ]
    (board / "board.csv").write_text("\n".join([header, rows[0]]) + "\n")
    result = _run("references", "--stale", "--board", str(board))
    assert result.exit_code == 0 and "no stale reference rows" in result.output


def test_mlp_needs_a_checkpoint_and_crossformer_refuses_a_foreign_one(tmp_path):
    result = _run("evaluate", "--policy", "mlp", "--suite", "paper")  # it ships no checkpoint
    assert result.exit_code != 0 and "needs a --checkpoint" in result.output
    foreign = tmp_path / "ckpt"
    foreign.mkdir()
    (foreign / "config.json").write_text('{"format": "octo"}')
    result = _run("evaluate", "--policy", "crossformer", "--checkpoint", str(foreign))
    assert result.exit_code != 0 and "foreign" in result.output
    assert "Traceback" not in result.output


def test_evaluate_refuses_another_image_size_than_the_checkpoint(tmp_path):
    from crossformer_bench.policies.checkpoint import save_checkpoint
    from crossformer_bench.policies.crossformer.configuration import get_config
    from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
    from crossformer_bench.policies.language import LanguageEncoder

    model = CrossFormerModel(get_config("tiny"))
    path = save_checkpoint(
        tmp_path / "ckpt",
        policy="crossformer",
        model_config=model.config.to_dict(),
        state_dict=model.state_dict(),
        stats={"widowx_sim": {"actions": {"mean": [0.0] * 7, "std": [1.0] * 7}}},
        language=LanguageEncoder(),
    )
    args = ["evaluate", "--policy", "crossformer", "--checkpoint", str(path)]
    result = _run(*args, "--image-size", "64")
    assert result.exit_code != 0 and "trained at 16 px" in result.output


def test_train_set_overrides_a_nested_config_field_and_names_a_bad_one(tmp_path):
    from crossformer_bench.cli.train import _config_override
    from crossformer_bench.policies.crossformer.configuration import get_config

    assert _config_override("encoder.tokens=grid") == ("encoder.tokens", "grid")
    assert _config_override("layers=3") == ("layers", 3)
    cfg = get_config("small", **dict([_config_override("encoder.tokens=grid")]))
    assert cfg.encoder.tokens == "grid" and get_config("small").encoder.tokens == "projected"
    with pytest.raises(ValueError, match=r"encoder\.token'\]"):
        get_config("small", **{"encoder.token": "grid"})
    out = str(tmp_path / "r")
    for bad, match in (("layers", "KEY=VALUE"), ("encoder.tokens=patches", "tokens")):
        result = _run("train", "--data", str(tmp_path), "--out", out, "--set", bad)
        assert result.exit_code != 0 and match in result.output, result.output
        assert "Traceback" not in result.output


def test_train_reports_bad_input_without_a_traceback(tmp_path):
    result = _run("train", "--data", str(tmp_path), "--out", str(tmp_path / "run"))
    assert result.exit_code != 0 and "no dataset" in result.output.lower()
    assert "Traceback" not in result.output
    result = _run("train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--config", "xl")
    assert result.exit_code != 0
