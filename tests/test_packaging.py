"""A built wheel holds every scene XML, mesh, licence and shipped checkpoint the tree has, under
the import names the code looks them up by (``crossformer_bench.envs``, ``.policies`` and
``.assets``), every policy package among them."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

from helpers import load_script

ROOT = Path(__file__).parents[1]
MAPPED = {
    "envs": "crossformer_bench/envs",
    "policies": "crossformer_bench/policies",
    "assets": "crossformer_bench/assets",
}


def test_wheel_ships_every_data_file(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
         "-w", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert "BuildBackendWarning" not in done.stderr, done.stderr[-3000:]
    (wheel,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        f"{prefix}/{path.relative_to(ROOT / folder).as_posix()}"
        for folder, prefix in MAPPED.items()
        for path in (ROOT / folder).rglob("*")
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc"
    }
    missing = sorted(expected - names)
    assert not missing, f"the wheel lacks {len(missing)} files, e.g. {missing[:5]}"
    assert any(n.endswith("go1_expert/policy.zip") for n in names)
    _the_docs_wheel_table_is_current(wheel)


def _the_docs_wheel_table_is_current(wheel: Path) -> None:
    """docs/PACKAGING.md's wheel table (``bench/results/wheel_contents.json``) counts the shipped
    checkpoints this wheel holds: shipping or dropping one without rerunning the bench fails."""
    now = load_script("bench/wheel_contents.py").contents(wheel)
    recorded = json.loads((ROOT / "bench/results/wheel_contents.json").read_text())
    keep = ("files", "unpacked")
    assert (recorded["checkpoints"], {k: recorded["parts"]["checkpoints"][k] for k in keep}) == (
        now["checkpoints"],
        {k: now["parts"]["checkpoints"][k] for k in keep},
    ), "the shipped checkpoints changed: run `.venv/bin/python bench/wheel_contents.py`"
