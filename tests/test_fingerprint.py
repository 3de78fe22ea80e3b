"""Protocol fingerprints: what changes them (an env's range, the protocol, the image size) and
what does not; run.json records them and a run refuses episodes of a changed env."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from toy_env import TOY_ID

from crossformer_bench import spec
from crossformer_bench.evaluation import fingerprint
from crossformer_bench.evaluation.fingerprint import env_description, row_fingerprint
from crossformer_bench.evaluation.machine import machine_info
from crossformer_bench.evaluation.runner import RunConfigMismatch

UNCAP = "CrossFormer/ALOHA-Uncap-v0"
SUSHI = "CrossFormer/ALOHA-CutSushi-v0"


@pytest.fixture
def fresh():
    fingerprint.clear_cache()
    yield
    fingerprint.clear_cache()


def test_every_row_has_its_own_stable_fingerprint(fresh):
    prints = {e: row_fingerprint("extended", e, 64) for e in spec.ENVS}
    assert len(set(prints.values())) == len(prints)
    assert all(len(p) == fingerprint.LENGTH for p in prints.values())
    fingerprint.clear_cache()
    assert prints == {e: row_fingerprint("extended", e, 64) for e in spec.ENVS}
    assert row_fingerprint("paper", UNCAP, 64) != prints[UNCAP]
    assert row_fingerprint("extended", UNCAP, 128) != prints[UNCAP]
    assert row_fingerprint("extended", UNCAP, 64, benchmark_version="9.9") != prints[UNCAP]
    with pytest.raises(ValueError, match="unknown env id"):
        row_fingerprint("extended", "CrossFormer/Nope-v0", 64)


def test_fingerprints_do_not_depend_on_the_cpus_blas_kernels(fresh):
    """A constant computed by BLAS or LAPACK (an inverse) takes its last bits from the CPU's
    kernels: OpenBLAS's AVX-512 ones round otherwise than its AVX2 ones, and the board's rows,
    recorded on AVX2, read stale there. OpenBLAS run on its AVX2 kernels and, where the CPU
    has them, its AVX-512 ones must give this process's fingerprints (the package pins the
    AVX2 ones: ``crossformer_bench.kernels``; this checks what an unpinned numpy would give)."""
    isa = machine_info()["isa"]
    if "avx2" not in isa:
        pytest.skip("OpenBLAS's AVX2 kernels need an AVX2 CPU")
    code = (
        "import json; from crossformer_bench import spec; "
        "from crossformer_bench.evaluation.fingerprint import row_fingerprint; "
        "print(json.dumps({e: row_fingerprint('extended', e, 64) for e in spec.ENVS}))"
    )
    here = {e: row_fingerprint("extended", e, 64) for e in spec.ENVS}
    for coretype in ["Haswell", *(["SkylakeX"] if "avx512f" in isa else [])]:
        env = {**os.environ, "OPENBLAS_CORETYPE": coretype}
        run = [sys.executable, "-c", code]
        out = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
        assert json.loads(out.stdout.splitlines()[-1]) == here, coretype


def test_the_description_holds_the_initial_state_ranges_not_the_experts(fresh):
    d = env_description(spec.ENVS[UNCAP])
    uncap = d["constants"]["crossformer_bench.envs.aloha.uncap"]
    assert "PEN_HIGH" in uncap and "PEN_YAW" in uncap
    assert "crossformer_bench.envs.aloha.cut_sushi" not in d["constants"]  # another row's
    assert not any(m.endswith("expert") for m in d["constants"])
    assert any(k.endswith("uncap.xml") for k in d["scenes"]["crossformer_bench.envs.aloha"])
    json.dumps(d)  # plain data


def test_a_changed_range_changes_that_rows_fingerprint_only(fresh, monkeypatch):
    from crossformer_bench.envs.aloha import uncap

    before = {e: row_fingerprint("extended", e, 64) for e in (UNCAP, SUSHI)}
    monkeypatch.setattr(uncap, "PEN_HIGH", np.asarray(uncap.PEN_HIGH) + 0.01)
    fingerprint.clear_cache()
    assert row_fingerprint("extended", UNCAP, 64) != before[UNCAP]
    assert row_fingerprint("extended", SUSHI, 64) == before[SUSHI]


def test_run_json_records_fingerprints_and_refuses_a_changed_env(run_toy, tmp_path, fresh):
    run_toy("scripted", trials=2, protocol="extended")
    path = tmp_path / "run" / "run.json"
    stored = json.loads(path.read_text())
    assert set(stored["fingerprints"]) == {TOY_ID}
    run_toy("scripted", trials=2, protocol="extended")  # same env: resumes
    stored["fingerprints"][TOY_ID] = "000000000000"
    path.write_text(json.dumps(stored))
    with pytest.raises(RunConfigMismatch, match="not today's"):
        run_toy("scripted", trials=2, protocol="extended")
    assert json.loads(path.read_text()) == stored  # nothing rewritten
