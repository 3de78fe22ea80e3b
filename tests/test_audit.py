"""``audit``: re-running a sample of a recorded run's episodes here, exact matches counted and a
paired test of the scores; the machine that recorded a run; refusals of what is not a run."""

from __future__ import annotations

import json

import pytest
from toy_env import TOY_ID, TOY_SPEC
from typer.testing import CliRunner

from crossformer_bench.cli import app
from crossformer_bench.evaluation.audit import audit_run, paired_p, sample_episodes
from crossformer_bench.evaluation.machine import MACHINE_FILE, isa_label, machine_info, run_isa
from crossformer_bench.spec import SUBGOAL_FRACTION, SUCCESS

SPECS = {TOY_ID: TOY_SPEC}


def test_a_rerun_here_matches_the_record_and_a_tampered_record_is_caught(run_toy, tmp_path):
    run_toy("scripted", protocol="extended", trials=6)
    run = tmp_path / "run"
    machines = json.loads((run / MACHINE_FILE).read_text())["machines"]
    assert machines == [machine_info()] and run_isa(run) == isa_label(machine_info())
    report = audit_run(run, episodes=4, specs=SPECS)
    assert report["episodes"] == 4 and report["exact"] == 4 and report["consistent"]
    assert [e["seed"] for e in map(json.loads, (run / "audit/episodes.jsonl").open())] == [
        1_000_000,
        1_000_001,
        1_000_003,
        1_000_004,
    ]
    # A record that claims other outcomes than the episodes give: every success turned failure.
    lines = [json.loads(line) for line in (run / "episodes.jsonl").open()]
    assert all(e["success"] for e in lines)
    forged = [{**e, "success": False, "score": 0.0, "steps": e["steps"] + 1} for e in lines]
    (run / "episodes.jsonl").write_text("".join(json.dumps(e) + "\n" for e in forged))
    report = audit_run(run, episodes=6, specs=SPECS)
    assert report["exact"] == 0 and not report["consistent"]
    assert report["fields_differ"] == {"score": 6, "steps": 6, "success": 6}
    (row,) = report["rows"]
    assert (row["recorded"], row["rerun"]) == (0.0, 1.0) and row["p_value"] < 0.05


def test_paired_tests_and_the_sample():
    assert paired_p(SUCCESS, [1, 0, 1], [1, 0, 1]) == 1.0
    assert paired_p(SUCCESS, [0] * 8, [1] * 8) < 0.01
    assert paired_p(SUCCESS, [0, 1] * 4, [1, 0] * 4) == 1.0  # as many gained as lost
    assert paired_p(SUBGOAL_FRACTION, [0.1, 0.2] * 5, [0.9, 0.8] * 5) < 0.01
    episodes = [{"env_id": e, "seed": s} for e in ("a", "b") for s in range(10)]
    picked = sample_episodes(episodes, 5)
    assert [(e["env_id"], e["seed"]) for e in picked] == [
        ("a", 0),
        ("a", 3),
        ("a", 6),
        ("b", 0),
        ("b", 5),
    ]
    assert len(sample_episodes(episodes, 100)) == 20


def _audit(*args):
    result = CliRunner().invoke(app, ["audit", *args])
    return result.exit_code, " ".join(result.output.split())


def test_audit_refuses_what_is_not_a_run(tmp_path):
    code, out = _audit(str(tmp_path))
    assert code == 1 and "run.json" in out
    (tmp_path / "run.json").write_text("{not json")
    code, out = _audit(str(tmp_path))
    assert code == 1 and "not JSON" in out
    (tmp_path / "run.json").write_text(json.dumps({"policy": "scripted", "protocol": "paper"}))
    code, out = _audit(str(tmp_path))
    assert code == 1 and "no recorded episode" in out
    cut = json.dumps({"env_id": TOY_ID, "seed": 0}) + '\n{"env_id": "Z'  # a killed run's
    (tmp_path / "episodes.jsonl").write_text(cut)
    with pytest.raises(ValueError, match=r"no recorded episodes of \['Z/Z-v0'\]"):
        audit_run(tmp_path, specs=SPECS, envs=["Z/Z-v0"])
    assert (tmp_path / "episodes.jsonl").read_text() == cut  # the record is read, never written
    with pytest.raises(ValueError, match="does not have"):
        (tmp_path / "episodes.jsonl").write_text(json.dumps({"env_id": "X/Y-v0", "seed": 0}) + "\n")
        audit_run(tmp_path)
