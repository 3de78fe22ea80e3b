"""Protocol fingerprints: a short hash over what defines a row's episodes.

A board row is comparable with another only if both scored the same episodes. What makes an
episode is the protocol (its name and seed block), the image size, the benchmark version and the
env: its spec row (id with version, task, modality, metric, time limit, entry point) and its
configuration, which the envs keep as data: the upper-case constants of the modules of its
folder and of its base classes' folders (initial-state ranges, thresholds, control rates; the
experts' and trainers' modules and the other rows' env modules excluded: they do not make its
episodes), the public plain class
attributes along its MRO, and the bytes of the scene files in those folders' ``xmls/``.

``row_fingerprint`` hashes that for one row; a changed initial-state range, a new XML or a new
version gives another fingerprint, and ``leaderboard add`` refuses a row whose fingerprint is not
the current one for its protocol. Code changes that keep every constant and scene (a refactor)
keep the fingerprint; what the hash covers is exactly what this docstring lists.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import pkgutil
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from types import MappingProxyType, ModuleType
from typing import Any

import numpy as np

from crossformer_bench import __version__, spec
from crossformer_bench.evaluation.protocol import get_protocol

ENVS_PACKAGE = "crossformer_bench.envs"
# Modules of an env folder that do not make episodes: the scripted experts and the RL trainers.
NOT_EPISODE_MODULES = ("expert", "train")
SPEC_FIELDS = ("id", "task", "modality", "metric", "max_episode_steps", "entry_point")
LENGTH = 12


def _plain(value: Any) -> Any:
    """``value`` as JSON data if it is plain configuration (numbers, text, their containers,
    numeric arrays), else ``None`` (``_SKIP``)."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return value.tolist()
    if isinstance(value, np.generic) and value.dtype.kind in "biuf":
        return value.item()
    if isinstance(value, tuple | list):
        items = [_plain(v) for v in value]
        return _SKIP if any(i is _SKIP for i in items) else items
    if isinstance(value, dict | MappingProxyType):
        if not all(isinstance(k, str) for k in value):
            return _SKIP
        items = {k: _plain(v) for k, v in value.items()}
        return _SKIP if any(i is _SKIP for i in items.values()) else items
    return _SKIP


_SKIP = object()


def _constants(module: ModuleType) -> dict[str, Any]:
    out = {}
    for name, value in vars(module).items():
        if name.isupper() and not name.startswith("_"):
            plain = _plain(value)
            if plain is not _SKIP:
                out[name] = plain
    return out


def _folder_modules(package: str, skip: set[str]) -> list[ModuleType]:
    """The modules of one env folder (not its subfolders), experts, trainers and ``skip``
    aside."""
    pkg = importlib.import_module(package)
    names = [
        f"{package}.{m.name}"
        for m in pkgutil.iter_modules(pkg.__path__)
        if not m.ispkg and m.name not in NOT_EPISODE_MODULES
    ]
    return [pkg] + [importlib.import_module(n) for n in sorted(names) if n not in skip]


def _scene_files(folder: Path) -> dict[str, str]:
    xmls = folder / "xmls"
    if not xmls.is_dir():
        return {}
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(xmls.rglob("*"))
        if p.is_file()
    }


def _class_attributes(cls: type) -> dict[str, Any]:
    out = {}
    for name, value in vars(cls).items():
        if not name.startswith("_"):
            plain = _plain(value)
            if plain is not _SKIP:
                out[name] = plain
    return out


def env_description(
    env_spec: spec.EnvSpec, specs: Mapping[str, spec.EnvSpec] = spec.ENVS
) -> dict[str, Any]:
    """What defines ``env_spec``'s episodes, as JSON data (see the module docstring); the
    entry-point modules of ``specs``' other rows are not part of it."""
    row = {f: getattr(env_spec, f) for f in SPEC_FIELDS}
    if env_spec.entry_point is None:
        return {"spec": row}
    module_name, _, cls_name = env_spec.entry_point.partition(":")
    cls = getattr(importlib.import_module(module_name), cls_name)
    classes = [c for c in cls.__mro__ if c.__module__.startswith(ENVS_PACKAGE)]
    packages = sorted({c.__module__.rpartition(".")[0] for c in classes})
    others = {s.entry_point.partition(":")[0] for s in specs.values() if s.entry_point}
    others.discard(module_name)
    constants, scenes = {}, {}
    for package in packages:
        for module in _folder_modules(package, others):
            consts = _constants(module)
            if consts:
                constants[module.__name__] = consts
        scenes[package] = _scene_files(Path(importlib.import_module(package).__file__).parent)
    attributes = {f"{c.__module__}.{c.__qualname__}": _class_attributes(c) for c in classes}
    return {"spec": row, "constants": constants, "attributes": attributes, "scenes": scenes}


def _digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:LENGTH]


@cache
def _env_digest(env_spec: spec.EnvSpec) -> str:
    return _digest(env_description(env_spec))


def row_fingerprint(
    protocol: str,
    env_id: str,
    image_size: int,
    benchmark_version: str = __version__,
    specs: Mapping[str, spec.EnvSpec] = spec.ENVS,
) -> str:
    """The fingerprint of ``env_id``'s episodes on ``protocol`` at ``image_size`` px."""
    if env_id not in specs:
        raise ValueError(f"unknown env id {env_id!r}")
    proto = get_protocol(protocol)
    return _digest(
        {
            "protocol": proto.name,
            "seed_offset": proto.seed_offset,
            "image_size": int(image_size),
            "benchmark_version": benchmark_version,
            "env": _env_digest(specs[env_id]),
        }
    )


def clear_cache() -> None:
    """Forget the env descriptions computed so far (after a test changes an env's constants)."""
    _env_digest.cache_clear()
