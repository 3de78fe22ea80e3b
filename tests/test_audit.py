"""``audit``: re-running a sample of a recorded run's episodes here, exact matches counted and a
paired test of the scores; the machine that recorded a run; refusals of what is not a run."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from toy_env import TOY_ID, TOY_SPEC
from typer.testing import CliRunner

from crossformer_bench.cli import app
from crossformer_bench.cli.report import kernels_hint
from crossformer_bench.evaluation.audit import audit_run, paired_p, sample_episodes
from crossformer_bench.evaluation.machine import (
    CAP_VARS,
    MACHINE_FILE,
    caps_command,
    isa_label,
    machine_info,
    record_machine,
    run_isa,
)
from crossformer_bench.kernels import BLAS_CORETYPE, BLAS_VAR, runs_haswell_kernels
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


AVX512 = {"vendor": "AuthenticAMD", "isa": ["avx2", "fma", "avx512f"]}


def test_the_cpu_kind_is_the_kernels_instruction_set_not_the_cpus_widest():
    assert isa_label(AVX512) == "amd-avx512"  # a record from before kernels were kept
    assert isa_label({**AVX512, "kernels": "avx512"}) == "amd-avx512"
    assert isa_label({**AVX512, "kernels": "avx2"}) == "amd-avx2"
    assert isa_label({**AVX512, "kernels": "default"}) == "amd-other"
    assert isa_label({"vendor": "GenuineIntel", "isa": ["avx2"], "kernels": "avx2"}) == "intel-avx2"
    assert caps_command("avx2").split() == [
        "ATEN_CPU_CAPABILITY=avx2",
        "MKL_ENABLE_INSTRUCTIONS=AVX2",
        "ONEDNN_MAX_CPU_ISA=AVX2",
    ]
    here = {**AVX512, "kernels": "avx512"}
    hint = kernels_hint({"recorded_on": [{**AVX512, "kernels": "avx2"}], "audited_on": here})
    assert hint.startswith("Recorded on amd-avx2 kernels, re-run here on amd-avx512.")
    assert caps_command("avx2") + " crossformer-bench audit" in hint
    assert not kernels_hint({"recorded_on": [here], "audited_on": here})  # the same kernels
    assert not kernels_hint({"recorded_on": [], "audited_on": here})


def test_a_capped_process_records_the_kernels_it_ran_and_its_caps():
    """ATen reads its cap once, at start-up: a child process started with it runs, and records,
    the portable kernels on every x86 CPU."""
    env = {k: v for k, v in os.environ.items() if k not in CAP_VARS}
    code = "import json; from crossformer_bench.evaluation.machine import machine_info as m; "
    code += "print(json.dumps(m()))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        env={**env, "ATEN_CPU_CAPABILITY": "default"},
        capture_output=True,
        text=True,
        check=True,
    )
    info = json.loads(out.stdout)
    assert info["kernels"] == "default"
    assert info["kernel_caps"] == {"ATEN_CPU_CAPABILITY": "default"}
    assert isa_label(info).endswith("-other")
    assert "kernel_caps" not in machine_info() or any(v in os.environ for v in CAP_VARS)


def test_the_package_pins_numpys_blas_kernels_to_haswells_unless_told_otherwise():
    """OpenBLAS picks its kernels by CPU model (SkylakeX's AVX-512 ones on a Zen 4 EPYC), and the
    arms' IK rounds with them: importing the package before numpy runs Haswell's on every CPU
    with AVX2, and the record names them. A core type the user set is theirs."""
    if not runs_haswell_kernels():
        pytest.skip("Haswell's kernels need AVX2 and FMA")
    env = {k: v for k, v in os.environ.items() if k != BLAS_VAR}
    code = "import os, crossformer_bench; from crossformer_bench.evaluation.machine import "
    code += f"machine_info as m; print(os.environ.get('{BLAS_VAR}'), m()['blas'])"

    def child(**extra):
        run = [sys.executable, "-c", code]
        out = subprocess.run(run, env={**env, **extra}, capture_output=True, text=True, check=True)
        return out.stdout.split()

    assert child() == [BLAS_CORETYPE, BLAS_CORETYPE]
    if "avx512f" in machine_info()["isa"]:
        assert child(**{BLAS_VAR: "SkylakeX"}) == ["SkylakeX", "SkylakeX"]
        # numpy loaded first, on other kernels: the package cannot pin them, and says so.
        late = f"import os; os.environ['{BLAS_VAR}'] = 'SkylakeX'; import numpy; "
        late += f"del os.environ['{BLAS_VAR}']; import crossformer_bench"
        run = [sys.executable, "-W", "error", "-c", late]
        out = subprocess.run(run, env=env, capture_output=True, text=True)
        assert out.returncode != 0 and "numpy was imported before crossformer_bench" in out.stderr
        assert "SkylakeX's kernels" in out.stderr


def test_haswells_kernels_need_avx2_and_fma():
    assert runs_haswell_kernels("processor : 0\nflags : fpu sse2 avx avx2 fma bmi2\n")
    assert not runs_haswell_kernels("flags : fpu sse2 avx fma\n")
    assert not runs_haswell_kernels("processor : 0\n")


def test_a_machine_listed_before_blas_was_kept_is_not_listed_again(tmp_path):
    old = {k: v for k, v in machine_info().items() if k != "blas"}
    (tmp_path / MACHINE_FILE).write_text(json.dumps({"machines": [old]}))
    record_machine(tmp_path)
    assert json.loads((tmp_path / MACHINE_FILE).read_text())["machines"] == [old]
    other = {**old, "cpu": "another CPU"}
    (tmp_path / MACHINE_FILE).write_text(json.dumps({"machines": [other]}))
    record_machine(tmp_path)
    assert json.loads((tmp_path / MACHINE_FILE).read_text())["machines"] == [other, machine_info()]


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
