"""The dataset format: HDF5 shards in a robomimic/LIBERO-like layout, a manifest and statistics.

A dataset is a folder::

    manifest.json            what is in it: shards with their episodes, frames and sha256, the
                             generator's version and arguments, the success rate
    stats.json               per-key statistics of actions and proprio (mean, std, min, max,
                             p01, p99), as the CrossFormer repo normalises per dataset
    shard_00000.hdf5 ...     whole episodes, written to a temp file and renamed into place

and each shard holds::

    data/                    attrs: dataset, format_version
      demo_N/                attrs: env_id, seed, language_instruction, embodiment, head,
                             control_hz, num_samples, success, score
        obs/<key>            (T, ...) per step: images uint8 (T, H, W, 3) gzip-compressed one
                             frame a chunk; proprio float32 (T, D)
        task/<key>           the episode's task images (goal images, keyed like the camera)
        info/<key>           per-step diagnostics (robot pose, TCP position, closest map node)
        actions              (T, A) float32, the action taken after obs[t]
        rewards, dones       (T,) float32 and bool (dones[-1] is True)

``N`` numbers episodes across the whole dataset. ``docs/DATASETS.md`` says how to read it with
h5py alone.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from crossformer_bench.fileio import atomic_write

FORMAT_VERSION = 1
MANIFEST = "manifest.json"
STATS = "stats.json"
IMAGE_COMPRESSION = {"compression": "gzip", "compression_opts": 4}


class DatasetError(ValueError):
    """A dataset file is missing, corrupt, truncated or not in this format; names the file."""


@dataclass
class Episode:
    """One recorded episode, in memory, before it is written to a shard."""

    env_id: str
    seed: int
    attrs: dict[str, Any]
    obs: dict[str, list[np.ndarray]] = field(default_factory=dict)
    task: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, list[np.ndarray]] = field(default_factory=dict)
    actions: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.actions)


def shard_name(index: int) -> str:
    return f"shard_{index:05d}.hdf5"


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _is_image(key: str, value: np.ndarray) -> bool:
    return value.dtype == np.uint8 and value.ndim == 4


def write_shard(path: Path, dataset: str, episodes: list[tuple[int, Episode]]) -> None:
    """Write ``(demo index, episode)`` pairs to ``path`` atomically: a temp file beside it is
    written, flushed to disk and renamed over ``path``, so a killed writer leaves no shard."""
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as f:
        data = f.create_group("data")
        data.attrs["dataset"] = dataset
        data.attrs["format_version"] = FORMAT_VERSION
        for index, ep in episodes:
            g = data.create_group(f"demo_{index}")
            for k, v in ep.attrs.items():
                g.attrs[k] = "" if v is None else v
            g.attrs["num_samples"] = len(ep)
            for group, values in (("obs", ep.obs), ("info", ep.info)):
                sub = g.create_group(group)
                for k, seq in values.items():
                    arr = np.asarray(seq)
                    if _is_image(k, arr):
                        sub.create_dataset(
                            k, data=arr, chunks=(1, *arr.shape[1:]), **IMAGE_COMPRESSION
                        )
                    else:
                        sub.create_dataset(k, data=arr)
            task = g.create_group("task")
            for k, v in ep.task.items():
                task.create_dataset(k, data=v, **(IMAGE_COMPRESSION if v.ndim == 3 else {}))
            g.create_dataset("actions", data=np.asarray(ep.actions, dtype=np.float32))
            g.create_dataset("rewards", data=np.asarray(ep.rewards, dtype=np.float32))
            dones = np.zeros(len(ep), dtype=bool)
            dones[-1] = True
            g.create_dataset("dones", data=dones)
    with tmp.open("rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def open_shard(path: str | Path) -> h5py.File:
    """Open a shard for reading; a missing, truncated or foreign file raises ``DatasetError``."""
    path = Path(path)
    if not path.exists():
        raise DatasetError(f"{path}: shard file not found")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise DatasetError(
            f"{path}: not a readable HDF5 shard (truncated or corrupt?): {e}"
        ) from None
    if "data" not in f or f["data"].attrs.get("format_version") != FORMAT_VERSION:
        f.close()
        raise DatasetError(
            f"{path}: not a crossformer-bench shard (no data group of format {FORMAT_VERSION})"
        )
    return f


def read_manifest(root: str | Path) -> dict[str, Any]:
    """A dataset's manifest; a missing or malformed one raises ``DatasetError``."""
    path = Path(root) / MANIFEST
    if not path.exists():
        raise DatasetError(f"{path}: no manifest: not a dataset folder (or not generated yet)")
    try:
        manifest = json.loads(path.read_text())
        if not isinstance(manifest, dict) or "shards" not in manifest:
            raise ValueError("no 'shards' entry")
    except ValueError as e:
        raise DatasetError(f"{path}: malformed manifest ({e})") from None
    return manifest


def dataset_roots(path: str | Path) -> dict[str, Path]:
    """Dataset folders at ``path`` by dataset name: ``path`` itself if it holds a manifest, else
    its subfolders that do (a mixture's folder). A LeRobot v3 dataset there (``meta/info.json``)
    joins them as its HDF5 copy, converted once into a cache (``data.lerobot.lerobot_roots``)."""
    from crossformer_bench.data.lerobot import lerobot_roots

    path = Path(path)
    if (path / MANIFEST).exists():
        folders = [path]
    else:
        folders = sorted(p.parent for p in path.glob(f"*/{MANIFEST}"))
    return lerobot_roots(path, {read_manifest(f)["dataset"]: f for f in folders})


def write_manifest(root: Path, manifest: dict[str, Any]) -> None:
    atomic_write(root / MANIFEST, json.dumps(manifest, indent=2) + "\n")


def verify_shards(root: str | Path, manifest: dict[str, Any] | None = None) -> None:
    """Check every shard of the manifest exists and matches its checksum (``DatasetError``)."""
    root = Path(root)
    manifest = manifest or read_manifest(root)
    for shard in manifest["shards"]:
        path = root / shard["file"]
        if not path.exists():
            raise DatasetError(f"{path}: shard listed in the manifest is missing")
        if sha256(path) != shard["sha256"]:
            raise DatasetError(f"{path}: checksum mismatch (the shard was changed or truncated)")


def read_complete(root: str | Path, verify: bool = True) -> dict[str, Any]:
    """The manifest of the complete dataset at ``root``, its shards checked (``verify``);
    ``DatasetError`` for one still being generated or damaged."""
    manifest = read_manifest(root)
    if not manifest.get("complete"):
        raise DatasetError(f"{root}: the dataset is not complete (rerun its generate command)")
    if verify:
        verify_shards(root, manifest)
    return manifest


def summarize(values: np.ndarray) -> dict[str, list[float]]:
    """mean, std, min, max, p01 and p99 of ``values`` (N, D) along N."""
    v = np.asarray(values, dtype=np.float64)
    return {
        "mean": v.mean(0).tolist(),
        "std": v.std(0).tolist(),
        "min": v.min(0).tolist(),
        "max": v.max(0).tolist(),
        "p01": np.percentile(v, 1, axis=0).tolist(),
        "p99": np.percentile(v, 99, axis=0).tolist(),
        "count": int(len(v)),
    }


def compute_stats(root: str | Path, proprio_keys: tuple[str, ...]) -> dict[str, Any]:
    """Statistics of ``actions`` and of each proprio key over every episode of the dataset."""
    root = Path(root)
    manifest = read_manifest(root)
    actions, proprio = [], {k: [] for k in proprio_keys}
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for demo in f["data"].values():
                actions.append(demo["actions"][()])
                for k in proprio_keys:
                    if k in demo["obs"]:
                        proprio[k].append(demo["obs"][k][()])
    if not actions:
        raise DatasetError(f"{root}: the dataset has no episodes")
    stats = {"actions": summarize(np.concatenate(actions))}
    stats.update({k: summarize(np.concatenate(v)) for k, v in proprio.items() if v})
    return stats


def read_stats(root: str | Path) -> dict[str, Any]:
    path = Path(root) / STATS
    if not path.exists():
        raise DatasetError(f"{path}: no statistics: the dataset is not complete (rerun generate)")
    try:
        return json.loads(path.read_text())
    except ValueError as e:
        raise DatasetError(f"{path}: malformed statistics ({e})") from None
