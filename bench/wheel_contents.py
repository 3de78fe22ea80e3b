"""What the wheel holds, by part: build it from a clean copy of the sources and count its files,
their unpacked bytes and their compressed bytes in the archive.

    .venv/bin/python bench/wheel_contents.py    # writes bench/results/wheel_contents.json

``docs/scripts/readme_tables.py`` turns the JSON into the table of docs/PACKAGING.md. Run it
again after shipping or dropping a checkpoint.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from crossformer_bench.checkpoints import shipped_checkpoints

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "crossformer_bench", "envs", "policies", "assets")
PARTS = ("modules", "scenes", "robots", "go1_experts", "checkpoints", "other")


def _part(name: str, checkpoints: set[str]) -> str:
    """The part of the package a wheel member belongs to."""
    if name.endswith(".py"):
        return "modules"
    parts = name.split("/")
    if parts[:2] == ["crossformer_bench", "envs"] and name.endswith(".xml"):
        return "scenes"
    if parts[:2] == ["crossformer_bench", "assets"] and len(parts) > 3:
        folder = parts[2]
        if folder in checkpoints:
            return "checkpoints"
        return "go1_experts" if folder.startswith("go1") else "robots"
    return "other"


def contents(wheel: Path) -> dict:
    """Files, unpacked and compressed bytes of ``wheel`` per part; the checkpoints part is the
    tree's shipped checkpoints (``checkpoints.shipped_checkpoints``)."""
    checkpoints = set(shipped_checkpoints(ROOT / "assets"))
    parts = {p: {"files": 0, "unpacked": 0, "compressed": 0} for p in PARTS}
    with zipfile.ZipFile(wheel) as z:
        for info in z.infolist():
            if info.is_dir():
                continue
            part = parts[_part(info.filename, checkpoints)]
            part["files"] += 1
            part["unpacked"] += info.file_size
            part["compressed"] += info.compress_size
    return {
        "wheel": wheel.name,
        "wheel_bytes": wheel.stat().st_size,
        "checkpoints": sorted(checkpoints),
        "parts": parts,
    }


def build(tmp: Path) -> Path:
    """The wheel built from a copy of the sources (no stale build/ of the working tree)."""
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(path, src / name)
    dist = tmp / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation",
         "--quiet", "-w", str(dist)],
        check=True,
    )  # fmt: skip
    (wheel,) = dist.glob("*.whl")
    return wheel


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "bench/results/wheel_contents.json")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = contents(build(Path(tmp)))
    args.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    mb, n = result["wheel_bytes"] / 1e6, len(result["checkpoints"])
    print(f"{result['wheel']}: {mb:.1f} MB, {n} checkpoints; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
