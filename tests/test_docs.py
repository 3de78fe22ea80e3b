"""The README and the docs site: generated tables current, links alive, the site builds strictly.

The tables between ``<!-- NAME:start -->`` / ``<!-- NAME:end -->`` markers are written by
``docs/scripts/readme_tables.py`` from the spec, the shipped checkpoints and the board; a change
to any of them without rerunning the script fails here, so no table drifts from its data.
``mkdocs build --strict`` fails on a broken link, a missing anchor or image, a page outside the
nav, or an env docstring mkdocstrings cannot find.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import load_script

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_README_LINES = 250


def test_generated_regions_are_current():
    tables = load_script("docs/scripts/readme_tables.py")
    stale = [
        str(path.relative_to(ROOT))
        for path, text in tables.expected().items()
        if path.read_text(encoding="utf-8") != text
    ]
    assert not stale, (
        f"generated tables out of date in {', '.join(stale)}: "
        "run `.venv/bin/python docs/scripts/readme_tables.py`"
    )


def test_fill_replaces_only_the_region():
    tables = load_script("docs/scripts/readme_tables.py")
    text = "a\n<!-- t:start -->\nold\n<!-- t:end -->\nb\n"
    assert tables.fill(text, "t", "new") == "a\n<!-- t:start -->\n\nnew\n\n<!-- t:end -->\nb\n"
    with pytest.raises(ValueError, match="needs one"):
        tables.fill("no markers", "t", "new")


def test_readme_is_short_and_undated():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_README_LINES
    months = "January|February|March|April|May|June|July|August|September|October|November|December"
    dated = re.findall(rf"\b\d{{4}}-\d{{2}}-\d{{2}}\b|\b(?:{months}) \d{{1,2}}\b", text)
    assert not dated, f"README.md holds dates {dated}: histories go to CHANGELOG.md"


def test_readme_links_exist():
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    relative = [t.split("#", 1)[0] for t in targets if "://" not in t and not t.startswith("#")]
    assert relative, "README.md links into the docs"
    missing = [t for t in relative if not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"


def test_docs_build_strict(tmp_path):
    tools = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers")
    missing = [m for m in tools if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (the dev extra: pip install -e '.[dev]')")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", "mkdocs.yml",
         "--site-dir", str(tmp_path / "site")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "site" / "index.html").exists()
    for page in ("environments/widowx", "results", "leaderboard", "DESIGN"):
        assert (tmp_path / "site" / page / "index.html").exists(), page
