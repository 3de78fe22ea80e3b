"""RLDS export behind the ``rlds`` extra: TFDS builder folders read back with
``tfds.builder_from_directory`` and compared, step by step, with the HDF5 source (exactly: images
are PNG). Skipped where tensorflow-datasets is not installed (it is not in the dev extra)."""

from __future__ import annotations

import importlib.util
import json
import os

import numpy as np
import pytest

from crossformer_bench import spec
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.data.format import (
    Episode,
    compute_stats,
    sha256,
    shard_name,
    write_manifest,
    write_shard,
)
from crossformer_bench.data.lerobot import export_data

HAVE_TFDS = importlib.util.find_spec("tensorflow_datasets") is not None
needs_tfds = pytest.mark.skipif(
    not HAVE_TFDS,
    reason="tensorflow-datasets is not installed: pip install 'crossformer-bench[rlds]'",
)


def _episode(dataset: str, n: int, rng, goal: bool) -> Episode:
    """A hand-built episode with every kind of entry of its embodiment (8 px images)."""
    ds = get_dataset(dataset)
    emb = spec.EMBODIMENTS[ds.embodiment]
    head = spec.HEADS[emb.head]
    ep = Episode(
        env_id=ds.env_ids[0],
        seed=int(rng.integers(1000)),
        attrs={
            "env_id": ds.env_ids[0],
            "seed": int(rng.integers(1000)),
            "language_instruction": "" if emb.head == "nav" else f"task {n}",
            "embodiment": emb.name,
            "success": bool(n % 2),
            "score": 0.1 * n,
            "variant": f"v{n}",
        },
    )
    for cam in emb.cameras:
        ep.obs[cam] = list(rng.integers(0, 256, (n, 8, 8, 3), dtype=np.uint8))
        if cam in spec.STEP_GOALS:
            ep.obs[spec.STEP_GOALS[cam]] = list(rng.integers(0, 256, (n, 8, 8, 3), dtype=np.uint8))
        if goal:
            ep.task[cam] = rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)
    if emb.proprio:
        dim = spec.PROPRIO_DIMS[emb.proprio]
        ep.obs[emb.proprio] = list(rng.normal(size=(n, dim)).astype(np.float32))
    if emb.head == "nav":
        ep.task["map_poses"] = rng.normal(size=(n + 3, 3)).astype(np.float32)
        ep.info["closest_node"] = list(rng.integers(0, 9, n).astype(np.float32))
    ep.info["pose"] = list(rng.normal(size=(n, 3)).astype(np.float32))
    ep.actions = list(rng.normal(size=(n, head.action_dim)).astype(np.float32))
    ep.rewards = list(rng.random(n).astype(np.float32))
    return ep


def _dataset(root, dataset: str, lengths: list[int]):
    """A complete dataset folder of hand-built episodes, two a shard; the second has goals."""
    rng = np.random.default_rng(len(lengths))
    root.mkdir(parents=True)
    eps = [(i, _episode(dataset, n, rng, goal=i == 1)) for i, n in enumerate(lengths)]
    shards = []
    for j in range(0, len(eps), 2):
        path = root / shard_name(j // 2)
        write_shard(path, dataset, eps[j : j + 2])
        frames = sum(len(e) for _, e in eps[j : j + 2])
        shards.append({"file": path.name, "index": j // 2, "episodes": len(eps[j : j + 2]),
                       "frames": frames, "sha256": sha256(path)})  # fmt: skip
    manifest = {"dataset": dataset, "shards": shards, "complete": True, "episodes": len(eps)}
    write_manifest(root, manifest)
    proprio = (get_dataset(dataset).proprio,) if get_dataset(dataset).proprio else ()
    (root / "stats.json").write_text(json.dumps(compute_stats(root, proprio)))
    return eps


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    root = tmp_path_factory.mktemp("src")
    eps = {
        "aloha_sim": _dataset(root / "aloha_sim", "aloha_sim", [5, 7, 4]),
        "locobot_sim": _dataset(root / "locobot_sim", "locobot_sim", [6, 3]),
    }
    return root, eps


def _stack(steps: list[dict]) -> dict:
    """An episode's steps (a dict a step) as a dict of arrays, a step a row."""
    if isinstance(steps[0], dict):
        return {k: _stack([s[k] for s in steps]) for k in steps[0]}
    return np.stack(steps)


@needs_tfds
def test_rlds_export_reads_back_through_builder_from_directory(source, tmp_path):
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
    import tensorflow_datasets as tfds

    root, eps = source
    out = tmp_path / "rlds"
    written = export_data(root, out, "rlds", mixture="crossformer_paper")
    assert sorted(written) == ["aloha_sim", "locobot_sim"]
    assert json.loads((out / "mixture.json").read_text())["format"] == "rlds"
    for name, episodes in eps.items():
        builder = tfds.builder_from_directory(out / name)
        assert builder.info.name == name and str(builder.info.version) == "1.0.0"
        assert builder.info.splits["train"].num_examples == len(episodes)
        read = list(tfds.as_numpy(builder.as_dataset(split="train")))
        assert len(read) == len(episodes)
        for (_, ep), got in zip(episodes, read, strict=True):
            steps = _stack(list(got["steps"]))
            meta = got["episode_metadata"]
            n = len(ep)
            assert np.array_equal(steps["action"], np.asarray(ep.actions))
            assert np.array_equal(steps["reward"], np.asarray(ep.rewards))
            assert steps["is_first"].tolist() == [True] + [False] * (n - 1)
            assert steps["is_last"].tolist() == [False] * (n - 1) + [True]
            assert bool(steps["is_terminal"][-1]) == ep.attrs["success"]
            for key, values in ep.obs.items():
                assert np.array_equal(steps["observation"][key], np.asarray(values)), key
            for key, values in ep.info.items():
                assert np.array_equal(steps["info"][key], np.asarray(values)), key
            text = {t.decode() for t in steps["language_instruction"]}
            assert text == {ep.attrs["language_instruction"]}
            assert meta["env_id"].decode() == ep.attrs["env_id"]
            assert meta["seed"] == ep.attrs["seed"] and meta["score"] == ep.attrs["score"]
            for cam in spec.EMBODIMENTS[get_dataset(name).embodiment].cameras:
                assert bool(meta["has_goal_image"][cam]) == (cam in ep.task)
                if cam in ep.task:
                    assert np.array_equal(meta["goal_images"][cam], ep.task[cam])
            if "map_poses" in ep.task:
                assert np.array_equal(meta["map_poses"], ep.task["map_poses"])


@pytest.mark.skipif(HAVE_TFDS, reason="checks the message where tensorflow-datasets is missing")
def test_rlds_without_the_extra_says_how_to_install_it(source, tmp_path):
    root, _ = source
    with pytest.raises(ImportError, match=r"crossformer-bench\[rlds\]"):
        export_data(root / "aloha_sim", tmp_path / "rlds", "rlds")
    assert not (tmp_path / "rlds").exists()
