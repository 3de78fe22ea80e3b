"""RLDS export: a sim dataset as a TFDS builder folder, the format the original CrossFormer and
Octo code (and Open X-Embodiment) read.

``write_rlds`` (``crossformer-bench export-data --format rlds``, the ``rlds`` extra:
tensorflow-datasets and tensorflow) writes one dataset as a TFDS builder directory
(``dataset_info.json``, ``features.json``, TFRecord shards of the ``train`` split, episodes in
order), readable with ``tfds.builder_from_directory(folder)``. An episode is RLDS's::

    steps/                  a Dataset, a step a row
      observation/<key>     the HDF5 obs keys (images PNG-encoded, lossless; proprio float32)
      action                float32 (A,)
      reward, discount      float32 (discount 1)
      is_first, is_last     bool; is_terminal True at the last step of a successful episode
      language_instruction  text
      info/<key>            the per-step diagnostics (float32)
    episode_metadata/       the HDF5 attributes (env_id, seed, variant, success, ...),
                            file_path (shard/demo), goal_images/<key> and has_goal_image/<key>,
                            and a navigation map's node poses (map_poses, (M, 3))
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from crossformer_bench import __version__, spec
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.data.format import (
    DatasetError,
    open_shard,
    read_complete,
)
from crossformer_bench.data.lerobot import _demo_number, _plain

RLDS_VERSION = "1.0.0"
INSTALL_HINT = "pip install 'crossformer-bench[rlds]' (tensorflow-datasets, tensorflow)"


def _tfds():
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
    try:
        import tensorflow_datasets as tfds
    except ImportError as e:
        raise ImportError(
            f"the RLDS format needs tensorflow-datasets ({e}): {INSTALL_HINT}"
        ) from None
    return tfds


def _is_image(d) -> bool:
    return d.dtype == np.uint8 and d.shape[-1] == 3 and d.ndim in (3, 4)


def _scan(root: Path, manifest: dict) -> dict[str, Any]:
    """What the episodes hold (from the shards' structure): per-step obs and info keys with
    their shapes and dtypes (in every episode), goal images and other task arrays (in some),
    and the attributes with their Python types."""
    obs, info, goals, arrays, attrs = {}, {}, {}, {}, {}
    n = 0
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for g in f["data"].values():
                n += 1
                for group, out in (("obs", obs), ("info", info)):
                    for k, d in g.get(group, {}).items():
                        out.setdefault(k, (d.shape[1:], d.dtype, []))[2].append(1)
                for k, d in g.get("task", {}).items():
                    if _is_image(d):
                        goals.setdefault(k, d.shape)
                    else:
                        arrays.setdefault(k, (d.shape[1:], d.dtype))
                for k, v in g.attrs.items():
                    attrs.setdefault(k, type(_plain(v)))
                action_dim = g["actions"].shape[1]
    if not n:
        raise DatasetError(f"{root}: the dataset has no episodes")
    for group, found in (("obs", obs), ("info", info)):
        for k, (_, _, seen) in found.items():
            if len(seen) != n:
                raise DatasetError(f"{root}: {group}/{k} is in {len(seen)} of {n} episodes")
    return {"obs": obs, "info": info, "goals": goals, "arrays": arrays, "attrs": attrs,
            "action_dim": action_dim, "episodes": n}  # fmt: skip


def _features(tfds, found: dict, emb: spec.EmbodimentSpec):
    f = tfds.features
    observation = {}
    for k, (shape, dtype, _) in found["obs"].items():
        if dtype == np.uint8 and len(shape) == 3:
            observation[k] = f.Image(shape=shape, dtype=np.uint8, encoding_format="png")
        else:
            observation[k] = f.Tensor(shape=shape, dtype=np.float32)
    steps = {
        "observation": f.FeaturesDict(observation),
        "action": f.Tensor(shape=(found["action_dim"],), dtype=np.float32),
        "reward": f.Scalar(dtype=np.float32),
        "discount": f.Scalar(dtype=np.float32),
        "is_first": f.Scalar(dtype=np.bool_),
        "is_last": f.Scalar(dtype=np.bool_),
        "is_terminal": f.Scalar(dtype=np.bool_),
        "language_instruction": f.Text(),
    }
    if found["info"]:
        steps["info"] = f.FeaturesDict(
            {
                k: f.Tensor(shape=shape, dtype=np.float32)
                for k, (shape, _, _) in found["info"].items()
            }
        )
    kinds = {str: f.Text(), bool: f.Scalar(dtype=np.bool_), int: f.Scalar(dtype=np.int64)}
    exact = f.Tensor(shape=(), dtype=np.float64, encoding="bytes")  # a float_list is float32
    meta = {k: kinds.get(t, exact) for k, t in found["attrs"].items()}
    meta["file_path"] = f.Text()
    meta["episode_index"] = f.Scalar(dtype=np.int64)
    if found["goals"]:
        meta["goal_images"] = f.FeaturesDict(
            {
                k: f.Image(shape=s, dtype=np.uint8, encoding_format="png")
                for k, s in found["goals"].items()
            }
        )
        meta["has_goal_image"] = f.FeaturesDict(
            {k: f.Scalar(dtype=np.bool_) for k in found["goals"]}
        )
    for k, (shape, _) in found["arrays"].items():
        meta[k] = f.Tensor(shape=(None, *shape), dtype=np.float32)
    return f.FeaturesDict({"steps": f.Dataset(steps), "episode_metadata": f.FeaturesDict(meta)})


def _examples(root: Path, manifest: dict, found: dict, progress) -> Iterator[tuple[int, dict]]:
    e = 0
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for demo in sorted(f["data"], key=_demo_number):
                g = f["data"][demo]
                attrs = {k: _plain(v) for k, v in g.attrs.items()}
                actions = g["actions"][()].astype(np.float32)
                n = len(actions)
                instruction = str(attrs.get(spec.LANGUAGE_INSTRUCTION, ""))
                last = np.arange(n) == n - 1
                steps = {
                    "observation": {k: g["obs"][k][()] for k in found["obs"]},
                    "action": actions,
                    "reward": g["rewards"][()].astype(np.float32),
                    "discount": np.ones(n, dtype=np.float32),
                    "is_first": np.arange(n) == 0,
                    "is_last": last,
                    "is_terminal": last & bool(attrs.get("success", False)),
                    "language_instruction": [instruction] * n,
                }
                for k in found["obs"]:
                    if steps["observation"][k].dtype != np.uint8:
                        steps["observation"][k] = steps["observation"][k].astype(np.float32)
                if found["info"]:
                    steps["info"] = {k: g["info"][k][()].astype(np.float32) for k in found["info"]}
                meta = {k: attrs.get(k, t()) for k, t in found["attrs"].items()}
                meta |= {"file_path": f"{shard['file']}/{demo}", "episode_index": e}
                task = g.get("task", {})
                if found["goals"]:
                    meta["goal_images"] = {
                        k: task[k][()] if k in task else np.zeros(s, dtype=np.uint8)
                        for k, s in found["goals"].items()
                    }
                    meta["has_goal_image"] = {k: k in task for k in found["goals"]}
                for k, (shape, _) in found["arrays"].items():
                    value = task[k][()] if k in task else np.zeros((0, *shape))
                    meta[k] = value.astype(np.float32)
                yield e, {"steps": steps, "episode_metadata": meta}
                e += 1
                if progress:
                    progress(e, found["episodes"])


def write_rlds(
    root: Path, dest: Path, progress: Callable[[int, int], None] | None = None
) -> dict[str, Any]:
    """Write the HDF5 dataset at ``root`` as a TFDS builder folder into the empty ``dest``
    (``tfds.builder_from_directory(dest)`` reads it); returns its summary."""
    tfds = _tfds()
    root, dest = Path(root), Path(dest)
    manifest = read_complete(root)
    ds = get_dataset(manifest["dataset"])
    emb = spec.EMBODIMENTS[ds.embodiment]
    found = _scan(root, manifest)
    staging = dest / ".tfds"
    tfds.dataset_builders.store_as_tfds_dataset(
        name=ds.name,
        version=RLDS_VERSION,
        features=_features(tfds, found, emb),
        split_datasets={"train": _examples(root, manifest, found, progress)},
        data_dir=str(staging),
        description=(
            f"{ds.name}: {emb.name} ({emb.head} head, {emb.control_hz:g} Hz), standing in for "
            f"{ds.paper_dataset}; exported by crossformer-bench {__version__} from {root.name}."
        ),
        disable_shuffling=True,
    )
    for path in (staging / ds.name / RLDS_VERSION).iterdir():
        shutil.move(str(path), dest / path.name)
    shutil.rmtree(staging)
    frames = int(sum(s["frames"] for s in manifest["shards"]))
    return {"dataset": ds.name, "episodes": found["episodes"], "frames": frames}
