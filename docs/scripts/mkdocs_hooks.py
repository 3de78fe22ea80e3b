"""MkDocs hooks (``mkdocs.yml``): pictures that live beside their data join the site.

The report's figures (``leaderboard/report/``, written by ``crossformer-bench report``) and each
shipped checkpoint's learning curve (``assets/<name>/learning_curve.png``, written by the trainer)
are served as ``results/<figure>.png`` and ``training/curves/<name>.png``, so the pages show them
without a copy in ``docs/`` that could fall behind.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]


def extra_files() -> dict[str, Path]:
    """Site path -> file of the repository."""
    out = {f"results/{p.name}": p for p in sorted((ROOT / "leaderboard/report").glob("*.png"))}
    for curve in sorted((ROOT / "assets").glob("*/learning_curve.png")):
        out[f"training/curves/{curve.parent.name}.png"] = curve
    return out


def on_files(files, config):
    for uri, path in extra_files().items():
        files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files
