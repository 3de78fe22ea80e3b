"""File helpers: atomic writes (a reader or a killed writer never sees a half-written file) and
the check that a rerun uses the configuration stored in its folder."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` through a temp file beside it and ``os.replace``.

    The old content stays intact until the new one is complete on disk.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temp folder beside ``path`` to fill; once the block ends, its files are fsynced and
    it replaces ``path`` (an existing folder stays whole until then). On an error it is removed
    and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        yield tmp
        for f in tmp.iterdir():
            with f.open("rb") as fh:
                os.fsync(fh.fileno())
        old = path.with_name(f".{path.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        if path.exists():
            os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def config_diff(found: dict, wanted: dict) -> list[str]:
    """The entries of ``wanted`` that a stored configuration ``found`` disagrees with, each as
    ``"key: <stored> there, <wanted> now"`` (a rerun that would mix two configurations)."""
    return [
        f"{k}: {found.get(k)!r} there, {v!r} now" for k, v in wanted.items() if found.get(k) != v
    ]


def portable_path(path: str | os.PathLike) -> str:
    """A shipped asset as ``assets/NAME`` wherever the package is installed, else ``path``
    relative to the working directory when it lies inside it, else as given: what a board row or
    report names, the same on every clone and install of the project."""
    from crossformer_bench.assets import ASSETS_DIR

    p = Path(path).resolve()
    try:
        return "assets/" + p.relative_to(ASSETS_DIR.resolve()).as_posix()
    except ValueError:
        pass
    try:
        return p.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)
