"""The built wheel, installed in a fresh venv with the CPU build of torch and run from another
folder: ``list``, ``checkpoints``, ``evaluate`` of a shipped checkpoint by name on one row, and
``serve`` of it evaluated through ``--policy remote``. Slow (it installs every dependency): run
with ``pytest -m slow tests/test_wheel.py``; skipped where pip has no local torch wheel."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from helpers import load_script

ROOT = Path(__file__).parents[1]
TORCH = "2.13.0"  # the version the Makefile installs: a CPU wheel in pip's find-links here
ROW = "CrossFormer/WidowX-CarrotOnPlate-v0"

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]


def _sh(*cmd, cwd=None, env=None, timeout=900) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, f"{cmd}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv holding CPU torch and the wheel built from a copy of the sources."""
    tmp = tmp_path_factory.mktemp("wheel")
    venv = tmp / "venv"
    _sh(sys.executable, "-m", "venv", venv)
    pip = [venv / "bin" / "python", "-m", "pip", "--quiet"]
    # The local CPU wheel or nothing, never PyPI's CUDA build; its dependencies come with ours.
    got = subprocess.run(
        [*map(str, pip), "install", "--no-index", "--no-deps", f"torch=={TORCH}+cpu"],
        capture_output=True,
    )
    if got.returncode != 0:
        pytest.skip(f"no local torch {TORCH}+cpu wheel in pip's find-links")
    wheel = load_script("bench/wheel_contents.py").build(tmp)  # from a clean copy of the sources
    pins = tmp / "constraints.txt"
    pins.write_text(f"torch=={TORCH}+cpu\n")  # never swap the CPU torch
    _sh(*pip, "install", wheel, "-c", pins)
    _sh(*pip, "check")
    _sh(venv / "bin" / "python", "-c", "import torch; assert torch.__version__.endswith('+cpu')")
    return venv, wheel


def _env() -> dict[str, str]:
    """This environment without what would point Python at the working tree or its venv."""
    drop = ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    return env | {"OMP_NUM_THREADS": "1", "MUJOCO_GL": env.get("MUJOCO_GL", "egl")}


def test_the_wheel_holds_the_assets_and_no_board(installed):
    _, wheel = installed
    names = zipfile.ZipFile(wheel).namelist()
    assert wheel.stat().st_size < 100e6, wheel.stat().st_size
    shipped = (
        "assets/crossformer_cpu/model.safetensors",
        "assets/convbc_widowx/config.json",
        "assets/xarm6/meshes/",
        "envs/widowx/xmls/scene.xml",
        "go1_expert/policy.zip",
    )
    for part in shipped:
        assert any(part in n for n in names), part
    assert not any(n.endswith("board.csv") for n in names)


def test_the_installed_cli_evaluates_a_shipped_checkpoint_from_another_folder(installed, tmp_path):
    venv, _ = installed
    cli = venv / "bin" / "crossformer-bench"
    env = _env()
    code = "import crossformer_bench; print(crossformer_bench.__file__)"
    where = _sh(venv / "bin" / "python", "-c", code, cwd=tmp_path, env=env)
    assert str(venv) in where.stdout and str(ROOT) not in where.stdout
    assert ROW in _sh(cli, "list", cwd=tmp_path, env=env).stdout
    listed = _sh(cli, "checkpoints", cwd=tmp_path, env=env).stdout
    assert "crossformer_cpu" in listed and "No board scores" in listed
    _sh(cli, "evaluate", "--policy", "crossformer", "--checkpoint", "crossformer_cpu",
        "--suite", ROW, "--trials", "2", "--out", "run", cwd=tmp_path, env=env)  # fmt: skip
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["checkpoint"].startswith(str(venv)) and run["image_size"] == 64
    episodes = (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()
    assert len(episodes) == 2 and not any(json.loads(e).get("error") for e in episodes)
    assert "checkpoint `assets/crossformer_cpu`" in (tmp_path / "run" / "results.md").read_text()


def test_the_installed_cli_serves_a_shipped_checkpoint(installed, tmp_path):
    venv, _ = installed
    cli = venv / "bin" / "crossformer-bench"
    env = _env() | {"PYTHONUNBUFFERED": "1"}
    server = subprocess.Popen(
        [str(cli), "serve", "--policy", "crossformer", "--checkpoint", "crossformer_cpu",
         "--port", "0"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        lines = []
        for line in server.stdout:
            lines.append(line)
            found = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
            if found:
                break
        assert found, "".join(lines)
        url = f"ws://127.0.0.1:{found.group(1)}"
        _sh(cli, "evaluate", "--policy", "remote", "--url", url, "--suite", ROW,
            "--trials", "1", "--out", "remote", cwd=tmp_path, env=env)  # fmt: skip
        run = json.loads((tmp_path / "remote" / "run.json").read_text())
        assert run["server_metadata"]["image_size"] == 64
        episodes = (tmp_path / "remote" / "episodes.jsonl").read_text().splitlines()
        assert len(episodes) == 1 and not json.loads(episodes[0]).get("error")
    finally:
        server.terminate()
        server.wait(timeout=30)
