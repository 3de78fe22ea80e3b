"""LeRobot dataset v3: export the project's HDF5 datasets to it, and read such a dataset back.

Researchers train with LeRobot (ACT, diffusion policy, ...); its dataset v3 is the most used open
format for robot learning data. ``export_lerobot`` writes one sim dataset in that layout, as
LeRobot's own code (lerobot 0.4: ``datasets/utils.py``, ``lerobot_dataset.py``,
``video_utils.py``, ``compute_stats.py``) writes and reads it::

    meta/info.json                             codebase_version "v3.0", robot_type (the
                                               embodiment), fps, features (dtype, shape, names),
                                               splits, the path templates, the file-size limits
    meta/stats.json                            per feature: min, max, mean, std, count, q01..q99
    meta/tasks.parquet                         the instructions (the index) and their task_index
    meta/episodes/chunk-000/file-000.parquet   an episode a row: length, tasks, where its frames
                                               and video lie, its statistics, its HDF5 attributes
    data/chunk-000/file-000.parquet            a frame a row (files roll over at 100 MB)
    videos/<key>/chunk-000/file-000.mp4        a camera's frames, many episodes a file (200 MB)

How the HDF5 layout maps (``docs/FORMATS.md`` has the table): ``obs/<camera>`` becomes the video
(or, with ``images="parquet"``, PNG-in-Parquet image) feature ``observation.images.<camera>``;
the embodiment's proprio ``observation.state``; ``actions`` ``action``; ``rewards`` and ``dones``
``next.reward`` and ``next.done``; ``info/<key>`` ``info.<key>``; the episode's goal images
``task/<key>`` the per-frame image feature ``task.images.<key>``; the language instruction the
episode's task; the rest of an episode (its attributes, a navigation map's node poses) columns
``attrs/<name>`` and ``task/<key>`` of the episodes metadata. ``export_data`` exports a dataset
folder or a whole mixture folder (one LeRobot dataset per dataset, ``mixture.json`` beside them
recording the mixture's weights).

``lerobot_roots`` goes the other way: a LeRobot v3 dataset of an embodiment the spec knows (its
``robot_type``; its features mapped by name) is converted once into the HDF5 layout, in a cache
folder named by the dataset's fingerprint (``cache_dir``), so ``train --data`` and
``TrainingWindows`` read it as any generated dataset. The writers need the ``lerobot`` extra
(pyarrow, PyAV, Hugging Face ``datasets``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from crossformer_bench import __version__, spec
from crossformer_bench.data.datasets import DATASETS, IMAGE_SIZE, dataset_name, get_dataset
from crossformer_bench.data.format import (
    FORMAT_VERSION,
    MANIFEST,
    STATS,
    DatasetError,
    Episode,
    compute_stats,
    open_shard,
    read_complete,
    read_manifest,
    sha256,
    shard_name,
    write_manifest,
    write_shard,
)
from crossformer_bench.fileio import atomic_write

# LeRobot's v3 constants (lerobot/datasets/utils.py and lerobot_dataset.py).
CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
EPISODES_DIR = "meta/episodes"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = EPISODES_DIR + "/" + CHUNK_FILE + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
CHUNKS_SIZE = 1000  # files per chunk folder
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
DEFAULT_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")
# LeRobot's default encoding (video_utils.encode_video_frames): AV1 through SVT-AV1, yuv420p, a
# keyframe every 2 frames (fast random access), crf 30, preset 12. libx264 (H.264) plays
# everywhere.
CODECS = ("libsvtav1", "libx264")
IMAGE_MODES = ("video", "parquet")
FORMATS = ("lerobot", "rlds")
MIXTURE_FILE = "mixture.json"
# The block of info.json that says what made the export (LeRobot ignores keys it does not know).
BLOCK = "crossformer_bench"
EXPORT_VERSION = 1
# Bump when the conversion to HDF5 changes: cached conversions of another version are redone.
IMPORT_VERSION = 1
IMPORT_SHARD_EPISODES = 10  # episodes per shard, as ``generate`` writes them by default
INSTALL_HINT = "pip install 'crossformer-bench[lerobot]' (pyarrow, av, datasets)"

ACTION_NAMES = {name: list(h.action_names) for name, h in spec.HEADS.items()}


class LeRobotError(DatasetError):
    """A LeRobot dataset is missing, corrupt, of another version or of no known embodiment."""


def _require(*modules: str) -> None:
    """Import the extra's modules up front, so a missing one says how to install it."""
    import importlib

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise ImportError(f"the LeRobot format needs {name} ({e}): {INSTALL_HINT}") from None


@dataclass(frozen=True)
class ExportConfig:
    """How ``export_lerobot`` writes: images as video (``codec``, ``crf``, a keyframe every
    ``gop`` frames, ``encoder_threads`` or the codec's default) or as PNG in the Parquet files,
    and LeRobot's file limits."""

    images: str = "video"
    codec: str = "libsvtav1"
    crf: int = 30
    gop: int = 2
    encoder_threads: int | None = None
    chunks_size: int = CHUNKS_SIZE
    data_files_size_in_mb: float = DATA_FILES_SIZE_IN_MB
    video_files_size_in_mb: float = VIDEO_FILES_SIZE_IN_MB

    def __post_init__(self):
        if self.images not in IMAGE_MODES:
            raise ValueError(f"images must be one of {IMAGE_MODES}, got {self.images!r}")
        if self.codec not in CODECS:
            raise ValueError(f"unknown codec {self.codec!r}; valid: {', '.join(CODECS)}")
        if not 0 <= self.crf <= 63 or self.gop < 1 or self.chunks_size < 1:
            raise ValueError("crf must be in 0..63, gop and chunks_size >= 1")
        if self.encoder_threads is not None and self.encoder_threads < 1:
            raise ValueError(f"encoder_threads must be >= 1, got {self.encoder_threads}")


# -- reading the HDF5 source ----------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """An HDF5 attribute as a plain Python value (numpy scalars and bytes unwrapped)."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _demo_number(name: str) -> int:
    return int(name.removeprefix("demo_")) if name.removeprefix("demo_").isdigit() else 1 << 62


def _source_episodes(root: Path, manifest: dict) -> Iterator[Episode]:
    """Every episode of an HDF5 dataset, shard by shard, ``demo_N`` in the order of ``N``."""
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for demo in sorted(f["data"], key=_demo_number):
                g = f["data"][demo]
                yield Episode(
                    env_id=str(_plain(g.attrs.get("env_id", ""))),
                    seed=int(_plain(g.attrs.get("seed", -1))),
                    attrs={k: _plain(v) for k, v in g.attrs.items()},
                    obs={k: g["obs"][k][()] for k in g.get("obs", {})},
                    task={k: g["task"][k][()] for k in g.get("task", {})},
                    info={k: g["info"][k][()] for k in g.get("info", {})},
                    actions=g["actions"][()],
                    rewards=g["rewards"][()] if "rewards" in g else np.zeros(len(g["actions"])),
                )


def _is_image(value: np.ndarray, per_step: bool = True) -> bool:
    return value.dtype == np.uint8 and value.ndim == (4 if per_step else 3) and value.shape[-1] == 3


def _state_names(key: str) -> list[str] | None:
    """The entries of a proprio vector, by name, where the spec's env says them."""
    if key == spec.PROPRIO_BIMANUAL:
        return list(ACTION_NAMES["bimanual"])
    if key == spec.PROPRIO_QUADRUPED:
        try:
            from crossformer_bench.envs.go1.walk import PROPRIO_LAYOUT
        except ImportError:
            return None
        names = []
        for name, sl in PROPRIO_LAYOUT.items():
            n = sl.stop - sl.start
            names += [name] if n == 1 else [f"{name}_{i}" for i in range(n)]
        return names
    return None


def _entries(demo, emb: spec.EmbodimentSpec) -> dict[str, tuple[tuple[str, str], tuple, Any]]:
    """An HDF5 episode's LeRobot features: name -> ((group, key), per-frame shape, dtype)."""
    out = {}
    for k, d in demo.get("obs", {}).items():
        if d.dtype == np.uint8 and d.ndim == 4 and d.shape[-1] == 3:
            name = f"observation.images.{k}"
        else:
            name = "observation.state" if k == emb.proprio else f"observation.{k}"
        out[name] = (("obs", k), d.shape[1:], d.dtype)
    for k, d in demo.get("task", {}).items():
        if d.dtype == np.uint8 and d.ndim == 3 and d.shape[-1] == 3:
            out[f"task.images.{k}"] = (("task", k), d.shape, d.dtype)
    out["action"] = (("", "actions"), demo["actions"].shape[1:], np.dtype(np.float32))
    out["next.reward"] = (("", "rewards"), (), np.dtype(np.float32))
    out["next.done"] = (("", "dones"), (), np.dtype(bool))
    for k, d in demo.get("info", {}).items():
        out[f"info.{k}"] = (("info", k), d.shape[1:], d.dtype)
    return out


def _scan(root: Path, manifest: dict, emb: spec.EmbodimentSpec) -> dict[str, tuple]:
    """The features of every episode (read from the shards' structure, not their data): a goal
    image some episodes lack is kept (zeros there, ``task_images`` names who has it); any other
    feature must be in every episode, with one per-frame shape."""
    found: dict[str, tuple] = {}
    counts: dict[str, int] = {}
    n = 0
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for demo in f["data"].values():
                n += 1
                for name, entry in _entries(demo, emb).items():
                    if name in found and tuple(found[name][1]) != tuple(entry[1]):
                        raise DatasetError(
                            f"{root / shard['file']}: {'/'.join(filter(None, entry[0]))} is "
                            f"{entry[1]} a frame there, {found[name][1]} in an earlier episode"
                        )
                    found.setdefault(name, entry)
                    counts[name] = counts.get(name, 0) + 1
    if not n:
        raise DatasetError(f"{root}: the dataset has no episodes")
    for name, count in counts.items():
        if count != n and not name.startswith("task.images."):
            raise DatasetError(
                f"{root}: {'/'.join(filter(None, found[name][0]))} is in {count} of {n} "
                "episodes; a LeRobot feature needs it in every one"
            )
    return found


def _features(found: dict[str, tuple], emb: spec.EmbodimentSpec, images: str) -> dict:
    """info.json's features: dtype, shape, names (LeRobot's, the index features last)."""
    features: dict[str, dict] = {}
    for name, ((_, key), shape, dtype) in found.items():
        if name.startswith(("observation.images.", "task.images.")):
            features[name] = {
                "dtype": images if images == "video" else "image",
                "shape": list(shape),
                "names": ["height", "width", "channels"],
            }
            continue
        dim = int(np.prod(shape)) if shape else 1
        names = None
        if name == "action":
            names = ACTION_NAMES.get(emb.head)
        elif name == "observation.state":
            names = _state_names(key)
        features[name] = {
            "dtype": "bool" if dtype == np.bool_ else str(dtype),
            "shape": [dim],
            "names": names if names is not None and len(names) == dim else None,
        }
    features["timestamp"] = {"dtype": "float32", "shape": [1], "names": None}
    for key in DEFAULT_FEATURES[1:]:
        features[key] = {"dtype": "int64", "shape": [1], "names": None}
    return features


def _column(ep: Episode, entry: tuple) -> np.ndarray:
    """An episode's values of a feature, a frame a row."""
    (group, key), shape, dtype = entry
    n = len(ep)
    if group == "":
        if key == "dones":
            dones = np.zeros(n, dtype=bool)
            dones[-1] = True
            return dones
        return np.asarray(getattr(ep, key), dtype=dtype)
    if group == "task":  # an episode's goal image, the same at every frame (zeros if it has none)
        value = ep.task.get(key)
        value = np.zeros(shape, dtype=dtype) if value is None else np.asarray(value)
        return np.broadcast_to(value, (n, *value.shape))
    return np.asarray(getattr(ep, group)[key])


# -- statistics (LeRobot's layout: images per channel in [0, 1], shaped (3, 1, 1)) ----------------


def feature_stats(values: np.ndarray, image: bool) -> dict[str, np.ndarray]:
    """min, max, mean, std, q01..q99 and count of a feature's values (N, ...); an image's per
    channel, in [0, 1] (``image_stats``)."""
    if image:
        return image_stats(values)
    v = np.asarray(values).reshape(len(values), -1).astype(np.float64)
    out = {"min": v.min(0), "max": v.max(0), "mean": v.mean(0), "std": v.std(0)}
    for name, row in zip(QUANTILES, np.quantile(v, list(QUANTILES.values()), axis=0), strict=True):
        out[name] = row
    out["count"] = np.array([len(values)])
    return out


def image_stats(frames: np.ndarray) -> dict[str, np.ndarray]:
    """``feature_stats`` of uint8 frames (N, H, W, 3) from each channel's 256-bin histogram:
    the same numbers as over the pixels (quantiles linearly interpolated, as ``np.quantile``),
    at a fraction of the time. A broadcast view of one frame (a goal image) is counted once."""
    frames = np.asarray(frames)
    repeat = len(frames)
    if frames.strides[0] == 0:
        frames = frames[:1]
    values = np.arange(256, dtype=np.float64)
    stats: dict[str, list[float]] = {k: [] for k in ("min", "max", "mean", "std", *QUANTILES)}
    for c in range(3):
        hist = np.bincount(frames[..., c].ravel(), minlength=256).astype(np.float64)
        total = hist.sum()
        mean = (hist * values).sum() / total
        cum = np.cumsum(hist)
        stats["min"].append(float(np.flatnonzero(hist)[0]))
        stats["max"].append(float(np.flatnonzero(hist)[-1]))
        stats["mean"].append(mean)
        stats["std"].append(np.sqrt((hist * (values - mean) ** 2).sum() / total))
        for name, q in QUANTILES.items():
            pos = q * (total - 1)
            lo, hi = np.searchsorted(cum, [np.floor(pos), np.ceil(pos)], side="right")
            stats[name].append(lo + (hi - lo) * (pos - np.floor(pos)))
    out = {k: np.asarray(v, dtype=np.float64).reshape(3, 1, 1) / 255.0 for k, v in stats.items()}
    out["count"] = np.array([repeat])
    return out


def aggregate_stats(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Statistics of the union of parts, as LeRobot aggregates episodes: exact min, max, mean
    and std (the parallel variance), quantiles as the count-weighted mean of the parts'."""
    counts = np.array([p["count"][0] for p in parts], dtype=np.float64)
    total = counts.sum()
    shape = (-1,) + (1,) * (np.asarray(parts[0]["mean"]).ndim)
    w = counts.reshape(shape)
    means = np.stack([p["mean"] for p in parts])
    mean = (means * w).sum(0) / total
    var = ((np.stack([p["std"] for p in parts]) ** 2 + (means - mean) ** 2) * w).sum(0) / total
    out = {
        "min": np.min(np.stack([p["min"] for p in parts]), 0),
        "max": np.max(np.stack([p["max"] for p in parts]), 0),
        "mean": mean,
        "std": np.sqrt(var),
    }
    for name in QUANTILES:
        out[name] = (np.stack([p[name] for p in parts]) * w).sum(0) / total
    out["count"] = np.array([int(total)])
    return out


def _json_stats(stats: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, Any]]:
    return {k: {s: np.asarray(v).tolist() for s, v in st.items()} for k, st in stats.items()}


# -- writers --------------------------------------------------------------------------------------


def _next_file(chunk: int, file: int, chunks_size: int) -> tuple[int, int]:
    return (chunk + 1, 0) if file + 1 >= chunks_size else (chunk, file + 1)


class _ParquetFiles:
    """Appends tables to ``data/chunk-*/file-*.parquet``, starting a new file (never in the
    middle of an episode) once a file would pass its size limit."""

    def __init__(self, root: Path, schema, limit_mb: float, chunks_size: int):
        self.root, self.schema = root, schema
        self.limit = limit_mb * 1024 * 1024
        self.chunks_size = chunks_size
        self.chunk = self.file = 0
        self.bytes = 0
        self.writer = None

    def write(self, table) -> tuple[int, int]:
        import pyarrow.parquet as pq

        if self.writer is not None and self.bytes + table.nbytes > self.limit:
            self.close()
            self.chunk, self.file = _next_file(self.chunk, self.file, self.chunks_size)
        if self.writer is None:
            path = self.root / DATA_PATH.format(chunk_index=self.chunk, file_index=self.file)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.writer = pq.ParquetWriter(path, self.schema, compression="snappy")
            self.bytes = 0
        self.writer.write_table(table)
        self.bytes += table.nbytes
        return self.chunk, self.file

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None


class _VideoFiles:
    """Encodes one camera's frames, episode after episode, into ``videos/<key>/chunk-*/file-*.mp4``
    (frame ``k`` of a file at ``k / fps`` s), starting a new file after an episode once the file
    passes its size limit."""

    def __init__(self, root: Path, key: str, fps: int, config: ExportConfig):
        self.root, self.key, self.fps, self.config = root, key, fps, config
        self.limit = config.video_files_size_in_mb * 1024 * 1024
        self.chunk = self.file = 0
        self.container = self.stream = None
        self.frames = 0
        self.bytes = 0

    def path(self, chunk: int, file: int) -> Path:
        return self.root / VIDEO_PATH.format(video_key=self.key, chunk_index=chunk, file_index=file)

    def _open(self, height: int, width: int) -> None:
        import av

        if height % 2 or width % 2:
            raise ValueError(
                f"{self.key}: yuv420p video needs even image sides, got {height}x{width}"
            )
        os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 prints its configuration otherwise
        c = self.config
        options = {"g": str(c.gop), "crf": str(c.crf)}
        if c.codec == "libsvtav1":
            options["preset"] = "12"
            if c.encoder_threads:
                options["svtav1-params"] = f"lp={c.encoder_threads}"
        elif c.encoder_threads:
            options["threads"] = str(c.encoder_threads)
        path = self.path(self.chunk, self.file)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.container = av.open(str(path), "w")
        self.stream = self.container.add_stream(c.codec, rate=self.fps, options=options)
        self.stream.width, self.stream.height = width, height
        self.stream.pix_fmt = "yuv420p"
        self.stream.time_base = Fraction(1, self.fps)
        self.frames = self.bytes = 0

    def _mux(self, packets) -> None:
        for packet in packets:
            self.bytes += packet.size
            self.container.mux(packet)

    def add(self, frames: np.ndarray) -> dict[str, Any]:
        """Encode an episode's frames (T, H, W, 3); its entries of the episodes metadata."""
        import av

        if self.container is None:
            self._open(*frames.shape[1:3])
        start = self.frames
        for frame in frames:
            vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
            vf.pts = self.frames
            self._mux(self.stream.encode(vf))
            self.frames += 1
        meta = {
            f"videos/{self.key}/chunk_index": self.chunk,
            f"videos/{self.key}/file_index": self.file,
            f"videos/{self.key}/from_timestamp": start / self.fps,
            f"videos/{self.key}/to_timestamp": self.frames / self.fps,
        }
        if self.bytes >= self.limit:
            self.close()
            self.chunk, self.file = _next_file(self.chunk, self.file, self.config.chunks_size)
        return meta

    def close(self) -> None:
        if self.container is not None:
            self._mux(self.stream.encode())
            self.container.close()
            self.container = self.stream = None


def video_info(path: Path) -> dict[str, Any]:
    """A video feature's ``info`` entry of info.json, read from its first file (as LeRobot's
    ``get_video_info``)."""
    import av

    with av.open(str(path)) as f:
        s = f.streams.video[0]
        return {
            "video.height": s.height,
            "video.width": s.width,
            "video.codec": s.codec.canonical_name,
            "video.pix_fmt": s.pix_fmt,
            "video.is_depth_map": False,
            "video.fps": int(s.base_rate),
            "video.channels": 3,
            "has_audio": len(f.streams.audio) > 0,
        }


def _png(frame: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(frame).save(buf, format="PNG")
    return buf.getvalue()


def _hf_features(features: dict[str, dict]):
    """The ``datasets.Features`` of the frames' Parquet files (LeRobot's
    ``get_hf_features_from_features``): their schema carries it, so ``datasets`` decodes images."""
    import datasets

    seq = getattr(datasets, "List", None) or datasets.Sequence
    out = {}
    for key, ft in features.items():
        if ft["dtype"] == "video":
            continue
        if ft["dtype"] == "image":
            out[key] = datasets.Image()
        elif ft["shape"] == [1]:
            out[key] = datasets.Value(ft["dtype"])
        else:
            out[key] = seq(datasets.Value(ft["dtype"]), length=ft["shape"][0])
    return datasets.Features(out)


def _arrow(values: np.ndarray, ft: dict, type_):
    import pyarrow as pa

    if ft["dtype"] == "image":
        return pa.array([{"bytes": _png(f), "path": None} for f in values], type=type_)
    if ft["shape"] == [1]:
        return pa.array(np.asarray(values).reshape(-1), type=type_)
    flat = pa.array(np.ascontiguousarray(values).reshape(-1), type=type_.value_type)
    return pa.FixedSizeListArray.from_arrays(flat, type=type_)


# -- export ---------------------------------------------------------------------------------------


def _fresh_out(out: Path) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise FileExistsError(
            f"{out} exists and is not empty: export-data writes a new folder (give another --out "
            "or remove it)"
        )


def _staged(out: Path, write: Callable[[Path], Any]) -> Any:
    """Run ``write(tmp)`` on a temp folder beside ``out``, then rename it to ``out`` (which must
    be missing or empty): an export that fails leaves nothing behind, and touches nothing."""
    _fresh_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        result = write(tmp)
        _fresh_out(out)
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return result


def _write_lerobot(
    root: Path,
    dest: Path,
    config: ExportConfig,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Write the HDF5 dataset at ``root`` as a LeRobot v3 dataset into the empty ``dest``."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    manifest = read_complete(root)
    ds = get_dataset(manifest["dataset"])
    emb = spec.EMBODIMENTS[ds.embodiment]
    if emb.control_hz != int(emb.control_hz):
        raise ValueError(
            f"{emb.name}: LeRobot's fps is an integer, the control rate is {emb.control_hz}"
        )
    fps = int(emb.control_hz)
    total = int(manifest.get("episodes") or sum(s["episodes"] for s in manifest["shards"]))
    found = _scan(root, manifest, emb)
    features = _features(found, emb, config.images)
    schema = _hf_features(features).arrow_schema
    data = _ParquetFiles(dest, schema, config.data_files_size_in_mb, config.chunks_size)
    visual = [k for k, ft in features.items() if ft["dtype"] in ("video", "image")]
    videos = {k: _VideoFiles(dest, k, fps, config) for k in visual if config.images == "video"}
    goals = [k for k in found if k.startswith("task.images.")]
    tasks: dict[str, int] = {}
    rows: list[dict[str, Any]] = []
    numeric: dict[str, list[np.ndarray]] = {k: [] for k in features if k not in visual}
    image_parts: dict[str, list[dict]] = {k: [] for k in visual}
    frames = 0
    try:
        for e, ep in enumerate(_source_episodes(root, manifest)):
            n = len(ep)
            cols = {name: _column(ep, entry) for name, entry in found.items()}
            instruction = str(ep.attrs.get(spec.LANGUAGE_INSTRUCTION, ""))
            task_index = tasks.setdefault(instruction, len(tasks))
            cols["timestamp"] = (np.arange(n) / fps).astype(np.float32)
            cols["frame_index"] = np.arange(n, dtype=np.int64)
            cols["episode_index"] = np.full(n, e, dtype=np.int64)
            cols["index"] = np.arange(frames, frames + n, dtype=np.int64)
            cols["task_index"] = np.full(n, task_index, dtype=np.int64)
            table = pa.Table.from_arrays(
                [_arrow(cols[f.name], features[f.name], f.type) for f in schema], schema=schema
            )
            chunk, file = data.write(table)
            row: dict[str, Any] = {
                "episode_index": e,
                "tasks": [instruction],
                "length": n,
                "data/chunk_index": chunk,
                "data/file_index": file,
                "dataset_from_index": frames,
                "dataset_to_index": frames + n,
            }
            for k, writer in videos.items():
                row.update(writer.add(cols[k]))
            if goals:
                row["task_images"] = [k for k in goals if k.removeprefix("task.images.") in ep.task]
            row["meta/episodes/chunk_index"] = 0
            row["meta/episodes/file_index"] = 0
            for k in features:
                st = feature_stats(cols[k], k in visual)
                row.update({f"stats/{k}/{s}": np.asarray(v).tolist() for s, v in st.items()})
                if k in visual:
                    image_parts[k].append(st)
                else:
                    numeric[k].append(np.asarray(cols[k]))
            row.update({f"attrs/{k}": v for k, v in ep.attrs.items()})
            for k, v in ep.task.items():
                if not _is_image(np.asarray(v), per_step=False):
                    row[f"task/{k}"] = np.asarray(v).tolist()
            rows.append(row)
            frames += n
            if progress:
                progress(e + 1, total)
    finally:
        data.close()
        for writer in videos.values():
            writer.close()
    (dest / TASKS_PATH).parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame({"task_index": list(tasks.values())}, index=list(tasks)).to_parquet(
        dest / TASKS_PATH
    )
    episodes_path = dest / EPISODES_PATH.format(chunk_index=0, file_index=0)
    episodes_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(rows), episodes_path)
    stats = {k: feature_stats(np.concatenate(v), False) for k, v in numeric.items()}
    stats |= {k: aggregate_stats(parts) for k, parts in image_parts.items()}
    atomic_write(dest / STATS_PATH, json.dumps(_json_stats(stats), indent=4) + "\n")
    for k, writer in videos.items():
        features[k]["info"] = video_info(writer.path(0, 0))
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": emb.name,
        "total_episodes": len(rows),
        "total_frames": frames,
        "total_tasks": len(tasks),
        "chunks_size": config.chunks_size,
        "data_files_size_in_mb": config.data_files_size_in_mb,
        "video_files_size_in_mb": config.video_files_size_in_mb,
        "fps": fps,
        "splits": {"train": f"0:{len(rows)}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH if videos else None,
        "features": features,
        BLOCK: {
            "export_version": EXPORT_VERSION,
            "package_version": __version__,
            "dataset": ds.name,
            "embodiment": emb.name,
            "head": emb.head,
            "paper_dataset": ds.paper_dataset,
            "control_hz": emb.control_hz,
            "env_ids": manifest.get("env_ids", []),
            "env_kwargs": manifest.get("env_kwargs", {}),
            "records_evaluation_locations": manifest.get("records_evaluation_locations", False),
            "generator": manifest.get("generator"),
            "images": config.images,
            "video": {
                "codec": config.codec,
                "crf": config.crf,
                "g": config.gop,
                "pix_fmt": "yuv420p",
            }
            if videos
            else None,
        },
    }
    atomic_write(dest / INFO_PATH, json.dumps(info, indent=4) + "\n")
    return {"dataset": ds.name, "episodes": len(rows), "frames": frames, "info": info}


def export_lerobot(
    root: str | Path,
    out: str | Path,
    config: ExportConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Export the HDF5 dataset at ``root`` to a new LeRobot v3 dataset ``out`` (missing or
    empty); returns its summary (dataset, episodes, frames, info). ``progress(done, total)``
    is called after each episode."""
    _require("pyarrow", "av", "datasets", "pandas")
    config = config or ExportConfig()
    return _staged(Path(out), lambda tmp: _write_lerobot(Path(root), tmp, config, progress))


def _hdf5_roots(path: Path) -> dict[str, Path]:
    """The HDF5 datasets at ``path``: itself, or its subfolders (a mixture's folder)."""
    folders = (
        [path]
        if (path / MANIFEST).exists()
        else sorted(p.parent for p in path.glob(f"*/{MANIFEST}"))
    )
    return {read_manifest(f)["dataset"]: f for f in folders}


def export_data(
    data: str | Path,
    out: str | Path,
    fmt: str = "lerobot",
    mixture: str = "crossformer_paper",
    config: ExportConfig | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, dict[str, Any]]:
    """Export a dataset folder, or the datasets of ``mixture`` in a mixture folder, to ``out``
    in ``fmt`` (``FORMATS``): a dataset folder becomes ``out`` itself, a mixture one dataset per
    subfolder of ``out`` and ``mixture.json`` (the weights, renormalised over the datasets
    present). Returns each dataset's summary, with its folder. ``progress(dataset, done,
    total)`` is called after each episode."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; valid: {', '.join(FORMATS)}")
    data, out = Path(data), Path(out)
    if not data.is_dir():
        raise FileNotFoundError(f"{data}: no such dataset folder")
    if fmt == "lerobot":
        _require("pyarrow", "av", "datasets", "pandas")
        config = config or ExportConfig()

        def write_one(root: Path, dest: Path, name: str) -> dict[str, Any]:
            report = (lambda d, t: progress(name, d, t)) if progress else None
            return _write_lerobot(root, dest, config, report)
    else:
        from crossformer_bench.data.rlds import write_rlds

        def write_one(root: Path, dest: Path, name: str) -> dict[str, Any]:
            report = (lambda d, t: progress(name, d, t)) if progress else None
            return write_rlds(root, dest, report)

    roots = _hdf5_roots(data)
    if not roots:
        raise DatasetError(
            f"{data}: no dataset (no {MANIFEST} here or one level down); export-data reads the "
            "folders `generate` writes"
        )
    if (data / MANIFEST).exists():
        name, root = next(iter(roots.items()))
        summary = _staged(out, lambda tmp: write_one(root, tmp, name))
        return {name: summary | {"folder": out}}
    from crossformer_bench.data.mixture import get_mixture

    mix = get_mixture(mixture)
    if mix.env_ids:
        raise DatasetError(
            f"mixture {mixture!r} keeps some envs' episodes only; export-data writes whole "
            "datasets: name them with single:<dataset> or head:<head>"
        )
    present = [n for n in mix.weights if n in roots]
    if not present:
        raise DatasetError(
            f"{data}: holds none of mixture {mixture!r}'s datasets ({sorted(roots)})"
        )
    weights = mix.restricted(present).weights

    def write_all(tmp: Path) -> dict[str, dict[str, Any]]:
        done = {}
        for name in present:
            (tmp / name).mkdir()
            done[name] = write_one(roots[name], tmp / name, name) | {"folder": out / name}
        record = {
            "mixture": mixture,
            "format": fmt,
            "weights": dict(weights),
            "datasets": {n: n for n in present},
            "missing": [n for n in mix.weights if n not in roots],
            "left_out": sorted(set(roots) - set(present)),
            "package_version": __version__,
        }
        atomic_write(tmp / MIXTURE_FILE, json.dumps(record, indent=2) + "\n")
        return done

    return _staged(out, write_all)


# -- import ---------------------------------------------------------------------------------------


def cache_dir() -> Path:
    """Where imported datasets are cached: ``$CROSSFORMER_BENCH_CACHE``, else
    ``$XDG_CACHE_HOME/crossformer-bench`` (``~/.cache/crossformer-bench``)."""
    if os.environ.get("CROSSFORMER_BENCH_CACHE"):
        return Path(os.environ["CROSSFORMER_BENCH_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "crossformer-bench"


def is_lerobot(path: str | Path) -> bool:
    return (Path(path) / INFO_PATH).is_file()


def read_info(folder: str | Path) -> dict[str, Any]:
    """A LeRobot dataset's meta/info.json, checked to be v3 with the entries the import reads."""
    path = Path(folder) / INFO_PATH
    try:
        info = json.loads(path.read_text())
    except FileNotFoundError:
        raise LeRobotError(f"{path}: not found: not a LeRobot dataset folder") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise LeRobotError(f"{path}: not readable JSON (truncated or corrupt?): {e}") from None
    if not isinstance(info, dict):
        raise LeRobotError(f"{path}: not a JSON object")
    version = str(info.get("codebase_version", ""))
    if not version.startswith("v3."):
        raise LeRobotError(
            f"{path}: codebase_version {version or None!r}: only LeRobot dataset v3 is read "
            "(convert an older one with LeRobot's convert_dataset_v21_to_v30 first)"
        )
    for key in ("fps", "features", "data_path"):
        if key not in info:
            raise LeRobotError(f"{path}: no {key!r} entry")
    if not isinstance(info["features"], dict) or "action" not in info["features"]:
        raise LeRobotError(f"{path}: no 'action' feature: nothing to train a policy on")
    return info


def _norm(text: Any) -> str:
    return re.sub(r"[^a-z0-9]", "", str(text).lower())


def lerobot_dataset(folder: str | Path, info: dict[str, Any]) -> str:
    """The sim dataset a LeRobot dataset joins: the one its export names, else its
    ``robot_type``'s embodiment's (matched ignoring case and punctuation)."""
    named = (info.get(BLOCK) or {}).get("dataset")
    if named in DATASETS:
        return named
    robot = info.get("robot_type")
    for emb in spec.EMBODIMENTS.values():
        if robot is not None and _norm(emb.name) == _norm(robot):
            try:
                return get_dataset(dataset_name(emb.name)).name
            except ValueError as e:
                raise LeRobotError(f"{folder}: robot_type {robot!r}: {e}") from None
    if robot in DATASETS:
        return robot
    known = ", ".join(e.name for e in spec.EMBODIMENTS.values() if not e.zero_shot)
    raise LeRobotError(
        f"{Path(folder) / INFO_PATH}: robot_type {robot!r} is no embodiment of the spec (known: "
        f"{known}): a LeRobot dataset joins the mixture as its embodiment's dataset"
    )


def fingerprint(folder: str | Path) -> tuple[str, str]:
    """(cache key, content hash) of a LeRobot dataset: the content hash covers its metadata
    files (info, tasks, episodes with their statistics), the cache key that and the name and
    size of every data and video file, and the import's version."""
    folder = Path(folder)
    meta = hashlib.sha256()
    files = [folder / INFO_PATH, folder / TASKS_PATH, *sorted((folder / EPISODES_DIR).rglob("*"))]
    for f in files:
        if f.is_file():
            meta.update(f.relative_to(folder).as_posix().encode() + b"\0" + f.read_bytes())
    key = hashlib.sha256(f"{IMPORT_VERSION}\0{meta.hexdigest()}".encode())
    for sub in ("data", "videos"):
        for f in sorted((folder / sub).rglob("*")):
            if f.is_file():
                key.update(f"{f.relative_to(folder).as_posix()}\0{f.stat().st_size}\0".encode())
    return key.hexdigest(), meta.hexdigest()


def _read_parquet(path: Path, columns: list[str] | None = None):
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not path.is_file():
        raise LeRobotError(f"{path}: not found (the dataset's metadata names it)")
    try:
        return pq.read_table(path, columns=columns)
    except (OSError, ValueError, pa.ArrowException) as e:
        raise LeRobotError(
            f"{path}: not a readable Parquet file (truncated or corrupt?): {e}"
        ) from None


def _read_episodes(folder: Path, info: dict) -> list[dict[str, Any]]:
    import pyarrow as pa

    paths = sorted((folder / EPISODES_DIR).glob("*/*.parquet"))
    if not paths:
        raise LeRobotError(
            f"{folder / EPISODES_DIR}: no episodes metadata (chunk-*/file-*.parquet)"
        )
    tables = [_read_parquet(p) for p in paths]
    try:
        table = pa.concat_tables(tables, promote_options="permissive")
    except pa.ArrowException as e:
        raise LeRobotError(f"{folder / EPISODES_DIR}: the files' columns disagree ({e})") from None
    keep = [c for c in table.column_names if not c.startswith("stats/")]
    rows = sorted(table.select(keep).to_pylist(), key=lambda r: r.get("episode_index", -1))
    need = ["episode_index", "length", "data/chunk_index", "data/file_index"]
    for key in [k for k, ft in info["features"].items() if ft.get("dtype") == "video"]:
        need += [f"videos/{key}/chunk_index", f"videos/{key}/file_index"]
        need += [f"videos/{key}/from_timestamp"]
    missing = [c for c in need if c not in keep]
    if missing:
        raise LeRobotError(f"{paths[0]}: the episodes metadata lacks {missing}")
    if not rows:
        raise LeRobotError(f"{folder}: the dataset has no episodes")
    return rows


def _read_tasks(folder: Path) -> dict[int, str]:
    table = _read_parquet(folder / TASKS_PATH)
    if "task_index" not in table.column_names:
        raise LeRobotError(f"{folder / TASKS_PATH}: no task_index column")
    text = [c for c in table.column_names if c != "task_index"]
    if not text:
        raise LeRobotError(f"{folder / TASKS_PATH}: no task text column")
    names = "task" if "task" in text else text[0]
    return dict(zip(table["task_index"].to_pylist(), table[names].to_pylist(), strict=True))


def _hw(ft: dict) -> tuple[int, int]:
    shape, names = list(ft.get("shape", [])), ft.get("names") or []
    if len(shape) != 3:
        raise LeRobotError(f"an image feature of shape {shape}: want (height, width, channels)")
    if names and names[0] in ("channels", "channel", "c"):
        return int(shape[1]), int(shape[2])
    return int(shape[0]), int(shape[1])


def _camera_key(camera: str, visual: list[str]) -> str | None:
    """The image feature that is ``camera``: ``observation.images.<camera>``, else one whose
    name matches without its ``image_``/``cam_``/``camera_`` prefix (``cam_high`` is
    ``image_high``)."""
    full = f"observation.images.{camera}"
    if full in visual:
        return full

    def bare(name: str) -> str:
        return re.sub(r"^(image|images|cam|camera|rgb)_", "", name.lower())

    want = bare(camera)
    hits = [k for k in visual if bare(k.removeprefix("observation.images.")) == want]
    return hits[0] if len(hits) == 1 else None


def _mapping(folder: Path, info: dict, emb: spec.EmbodimentSpec) -> dict[str, tuple[str, str]]:
    """Each LeRobot feature the import reads -> (HDF5 group, key), by name; a feature the
    embodiment needs and the dataset lacks (or of another size) is an error naming both."""
    features = info["features"]
    where = folder / INFO_PATH
    head = spec.HEADS[emb.head]

    def dim(key: str) -> int:
        return int(np.prod(features[key].get("shape") or [1]))

    if dim("action") != head.action_dim:
        raise LeRobotError(
            f"{where}: 'action' has {dim('action')} entries; {emb.name}'s {emb.head} head takes "
            f"{head.action_dim}"
        )
    out = {"action": ("", "actions")}
    if emb.proprio:
        names = ("observation.state", f"observation.{emb.proprio}")
        key = next((k for k in names if k in features), None)
        want = spec.PROPRIO_DIMS[emb.proprio]
        if key is None or dim(key) != want:
            found = f"{key} has {dim(key)}" if key else "there is no observation.state"
            raise LeRobotError(
                f"{where}: {emb.name} needs its {emb.proprio} ({want} entries) as "
                f"observation.state; {found}"
            )
        out[key] = ("obs", emb.proprio)
    visual = [
        k
        for k, ft in features.items()
        if ft.get("dtype") in ("video", "image") and k.startswith("observation.images.")
    ]
    goals = {f"observation.images.{g}" for g in spec.STEP_GOALS.values()}
    cameras = [k for k in visual if k not in goals]
    for camera in emb.cameras:
        key = _camera_key(camera, cameras)
        if key is None and len(emb.cameras) == 1 and len(cameras) == 1:
            key = cameras[0]
        if key is None:
            raise LeRobotError(
                f"{where}: {emb.name} needs the camera {camera} (observation.images.{camera}); "
                f"the dataset's image features are {cameras or 'none'}"
            )
        out[key] = ("obs", camera)
        goal = spec.STEP_GOALS.get(camera)
        if goal and f"observation.images.{goal}" in visual:
            out[f"observation.images.{goal}"] = ("obs", goal)
    for key, ft in features.items():
        if key.startswith("task.images.") and ft.get("dtype") in ("video", "image"):
            out[key] = ("task", key.removeprefix("task.images."))
        elif key.startswith("info."):
            out[key] = ("info", key.removeprefix("info."))
        elif key == "next.reward":
            out[key] = ("", "rewards")
    return out


class _FrameFiles:
    """The frames' Parquet files, one held at a time; an episode's rows by its metadata."""

    def __init__(self, folder: Path, template: str, columns: list[str]):
        self.folder, self.template, self.columns = folder, template, columns
        self.key = None

    def _load(self, chunk: int, file: int) -> None:
        path = self.folder / self.template.format(chunk_index=chunk, file_index=file)
        table = _read_parquet(path)
        missing = [c for c in [*self.columns, "episode_index"] if c not in table.column_names]
        if missing:
            raise LeRobotError(f"{path}: no column {missing} (info.json lists the features)")
        self.path, self.table = path, table
        episode = table["episode_index"].to_numpy()
        self.order = np.argsort(episode, kind="stable")
        self.sorted = episode[self.order]
        self.key = (chunk, file)

    def episode(self, row: dict) -> Any:
        key = (int(row["data/chunk_index"]), int(row["data/file_index"]))
        if key != self.key:
            self._load(*key)
        e, n = int(row["episode_index"]), int(row["length"])
        lo, hi = np.searchsorted(self.sorted, [e, e + 1])
        if hi - lo != n:
            raise LeRobotError(
                f"{self.path}: episode {e} has {hi - lo} frames there, its metadata says {n}"
            )
        sub = self.table.take(self.order[lo:hi])
        if "frame_index" in sub.column_names:
            sub = sub.take(np.argsort(sub["frame_index"].to_numpy(), kind="stable"))
        return sub


def _numpy(column, n: int) -> np.ndarray:
    import pyarrow as pa

    column = column.combine_chunks() if hasattr(column, "combine_chunks") else column
    if pa.types.is_fixed_size_list(column.type):
        return column.flatten().to_numpy(zero_copy_only=False).reshape(n, -1)
    if pa.types.is_list(column.type) or pa.types.is_large_list(column.type):
        return np.asarray(column.to_pylist())
    return column.to_numpy(zero_copy_only=False)


def _decode_png(cell: dict | None, folder: Path) -> np.ndarray:
    from PIL import Image

    if cell and cell.get("bytes"):
        source = io.BytesIO(cell["bytes"])
    elif cell and cell.get("path"):
        source = folder / cell["path"]
    else:
        raise LeRobotError(f"{folder}: an image cell has neither bytes nor a path")
    with Image.open(source) as im:
        return np.asarray(im.convert("RGB"))


class _VideoReader:
    """A camera's frames, file after file, decoded in order (an episode's frames are those from
    its ``from_timestamp`` on; a file is reopened only for an episode earlier in it)."""

    def __init__(self, folder: Path, template: str, key: str, fps: float):
        self.folder, self.template, self.key, self.fps = folder, template, key, fps
        self.file = None
        self.container = None

    def _open(self, file: tuple[int, int]) -> None:
        import av

        self.close()
        path = self.folder / self.template.format(
            video_key=self.key, chunk_index=file[0], file_index=file[1]
        )
        if not path.is_file():
            raise LeRobotError(f"{path}: not found (the episodes metadata names it)")
        try:
            self.container = av.open(str(path))
            self.frames = self.container.decode(self.container.streams.video[0])
        except (av.error.FFmpegError, IndexError) as e:
            raise LeRobotError(f"{path}: not a readable video ({e})") from None
        self.path, self.file, self.pos, self.count = path, file, 0, 0

    def read(self, row: dict, n: int) -> np.ndarray:
        import av

        k = self.key
        file = (int(row[f"videos/{k}/chunk_index"]), int(row[f"videos/{k}/file_index"]))
        start = round(float(row[f"videos/{k}/from_timestamp"]) * self.fps)
        if file != self.file or start < self.pos:
            self._open(file)
        out = []
        try:
            while len(out) < n:
                frame = next(self.frames, None)
                if frame is None:
                    break
                index = round(frame.time * self.fps) if frame.time is not None else self.count
                self.count += 1
                if index >= start:
                    out.append(frame.to_ndarray(format="rgb24"))
        except av.error.FFmpegError as e:
            raise LeRobotError(f"{self.path}: cannot decode ({e})") from None
        self.pos = start + len(out)
        if len(out) < n:
            raise LeRobotError(
                f"{self.path}: the video ends {len(out)} frames into episode "
                f"{row['episode_index']}, which has {n} (from {start / self.fps:.3f} s)"
            )
        return np.stack(out)

    def close(self) -> None:
        if self.container is not None:
            self.container.close()
            self.container = None


def _resize(frames: np.ndarray, size: int) -> np.ndarray:
    if frames.shape[1:3] == (size, size):
        return frames
    from PIL import Image

    return np.stack(
        [np.asarray(Image.fromarray(f).resize((size, size), Image.BILINEAR)) for f in frames]
    )


def _convert(folder: Path, info: dict, name: str, content: str, dest: Path) -> dict[str, Any]:
    """Write the LeRobot dataset at ``folder`` into ``dest`` in the HDF5 layout."""
    from tqdm import tqdm

    ds = get_dataset(name)
    emb = spec.EMBODIMENTS[ds.embodiment]
    block = info.get(BLOCK) or {}
    features = info["features"]
    fps = float(info["fps"])
    if fps != emb.control_hz:
        print(
            f"note: {folder} is at {fps:g} fps, {emb.name} is controlled at {emb.control_hz:g} Hz; "
            "its frames are taken as control steps",
            file=sys.stderr,
        )
    mapping = _mapping(folder, info, emb)
    episodes = _read_episodes(folder, info)
    tasks = _read_tasks(folder)
    visual = [k for k in mapping if features[k].get("dtype") in ("video", "image")]
    videos = [k for k in visual if features[k]["dtype"] == "video"]
    if videos and not info.get("video_path"):
        raise LeRobotError(f"{folder / INFO_PATH}: video features but no video_path")
    sides = {_hw(features[k]) for k in visual}
    size = next(iter(sides))[0] if len(sides) == 1 and len(set(next(iter(sides)))) == 1 else None
    size = size or IMAGE_SIZE
    columns = [k for k in mapping if k not in videos]
    frames_files = _FrameFiles(folder, info["data_path"], columns)
    readers = {k: _VideoReader(folder, info["video_path"], k, fps) for k in videos}
    shard_episodes = int((block.get("generator") or {}).get("args", {}).get("shard_episodes", 0))
    shard_episodes = shard_episodes or IMPORT_SHARD_EPISODES
    shards, batch, total = [], [], 0

    def flush() -> None:
        index = len(shards)
        path = dest / shard_name(index)
        write_shard(path, name, batch)
        shards.append(
            {
                "file": path.name,
                "index": index,
                "episodes": len(batch),
                "frames": int(sum(len(ep) for _, ep in batch)),
                "env_ids": sorted({ep.env_id for _, ep in batch}),
                "sha256": sha256(path),
            }
        )
        batch.clear()

    try:
        for e, row in enumerate(tqdm(episodes, desc=f"importing {folder.name}", unit="episode")):
            n = int(row["length"])
            table = frames_files.episode(row)
            attrs = {
                k.removeprefix("attrs/"): v
                for k, v in row.items()
                if k.startswith("attrs/") and v is not None
            }
            if spec.LANGUAGE_INSTRUCTION not in attrs:
                if "task_index" in table.column_names and len(table):
                    text = tasks.get(int(table["task_index"][0].as_py()))
                else:
                    text = (row.get("tasks") or [""])[0]
                attrs[spec.LANGUAGE_INSTRUCTION] = text or ""
            attrs.update(dataset=name, embodiment=emb.name, head=emb.head)
            attrs.setdefault("control_hz", emb.control_hz)
            attrs.setdefault("env_id", "")
            attrs.setdefault("seed", e)
            ep = Episode(env_id=str(attrs["env_id"]), seed=int(attrs["seed"]), attrs=attrs)
            for feature, (group, key) in mapping.items():
                if feature in videos:
                    value = _resize(readers[feature].read(row, n), size)
                elif feature in visual:
                    cells = table[feature].to_pylist()
                    value = _resize(np.stack([_decode_png(c, folder) for c in cells]), size)
                else:
                    value = _numpy(table[feature], n)
                if group == "":
                    value = np.asarray(value, dtype=np.float32).reshape(n, -1)
                    setattr(ep, key, value if key == "actions" else value.reshape(n))
                elif group == "task":
                    if row.get("task_images") is None or feature in row["task_images"]:
                        ep.task[key] = value[0]
                elif feature in visual:
                    ep.obs[key] = value
                elif group == "obs":
                    ep.obs[key] = np.asarray(value, dtype=np.float32).reshape(n, -1)
                else:
                    value = np.asarray(value).reshape(n, -1)
                    ep.info[key] = value.reshape(n) if value.shape[1] == 1 else value
            if "next.reward" not in mapping:
                ep.rewards = np.zeros(n, dtype=np.float32)
            for k, v in row.items():
                if k.startswith("task/") and v is not None:
                    ep.task[k.removeprefix("task/")] = np.asarray(v, dtype=np.float32)
            batch.append((e, ep))
            total += n
            if len(batch) == shard_episodes:
                flush()
        if batch:
            flush()
    finally:
        for r in readers.values():
            r.close()
    manifest = {
        "dataset": name,
        "embodiment": emb.name,
        "head": emb.head,
        "control_hz": emb.control_hz,
        "paper_dataset": ds.paper_dataset,
        "env_ids": sorted({e for s in shards for e in s["env_ids"] if e}),
        "env_kwargs": block.get("env_kwargs", {}),
        "records_evaluation_locations": bool(block.get("records_evaluation_locations", False)),
        "generator": {
            "version": __version__,
            "args": {
                "dataset": name,
                "episodes": len(episodes),
                "image_size": size,
                "shard_episodes": shard_episodes,
                "format_version": FORMAT_VERSION,
            },
            "imported_from": {
                "format": "lerobot",
                "codebase_version": info["codebase_version"],
                "metadata_sha256": content,
                "import_version": IMPORT_VERSION,
                "exported_generator": block.get("generator"),
            },
        },
        "source": {"path": str(folder.resolve()), "fps": fps, "image_sides": sorted(sides)},
        "shards": shards,
        "complete": False,
        "episodes": len(episodes),
        "frames": total,
    }
    write_manifest(dest, manifest)
    proprio = (ds.proprio,) if ds.proprio else ()
    atomic_write(dest / STATS, json.dumps(compute_stats(dest, proprio), indent=2) + "\n")
    manifest["complete"] = True
    write_manifest(dest, manifest)
    return manifest


def import_lerobot(folder: str | Path, cache: str | Path | None = None) -> Path:
    """The HDF5 copy of the LeRobot v3 dataset at ``folder``, converted into ``cache``
    (``cache_dir()``) on first use and reused while the dataset's fingerprint holds."""
    _require("pyarrow", "av")
    folder = Path(folder)
    info = read_info(folder)
    name = lerobot_dataset(folder, info)
    key, content = fingerprint(folder)
    dest = Path(cache or cache_dir()) / "lerobot" / f"{name}-{key[:16]}"
    if (dest / MANIFEST).exists() and read_manifest(dest).get("complete"):
        return dest
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp"))
    try:
        _convert(folder, info, name, content, tmp)
        shutil.rmtree(dest, ignore_errors=True)
        try:
            os.replace(tmp, dest)
        except OSError:
            if not (dest / MANIFEST).exists():  # not another process that converted it first
                raise
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return dest


def lerobot_roots(path: str | Path, roots: dict[str, Path] | None = None) -> dict[str, Path]:
    """``roots`` (HDF5 dataset folders by name) joined by the LeRobot v3 datasets at ``path``
    (itself, or its subfolders), each as its cached HDF5 copy (``import_lerobot``); two datasets
    of one name are an error naming both."""
    path = Path(path)
    roots = dict(roots or {})
    if is_lerobot(path):
        folders = [path]
    else:
        folders = sorted(p.parent.parent for p in path.glob(f"*/{INFO_PATH}"))
    sources = {n: r for n, r in roots.items()}
    for folder in folders:
        name = lerobot_dataset(folder, read_info(folder))
        if name in roots:
            raise LeRobotError(
                f"{path}: two datasets of {name}: {sources[name]} and the LeRobot dataset {folder}"
            )
        roots[name] = import_lerobot(folder)
        sources[name] = folder
    return roots
