"""Generators: record a dataset from its envs' experts, in worker processes, shard by shard.

The plan is fixed by the arguments alone, never by the number of workers: episode ``i`` of a
dataset is recorded on env ``env_ids[i % n]`` from seeds ``SEED_BASE + i * MAX_ATTEMPTS + a``,
``a = 0, 1, ...`` until the expert (with noise) succeeds (or once, with ``keep_failures``), and
episodes ``[j * K, (j + 1) * K)`` make shard ``j``. Shards are written atomically and listed in the
manifest as they finish, so a killed run leaves whole shards only, and rerunning the same command
skips them and writes the rest. Seeds start far from the evaluation protocols' seed ranges.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from crossformer_bench import __version__
from crossformer_bench.data.datasets import (
    DEFAULT_NOISE,
    GENERATOR_ENV_KWARGS,
    IMAGE_SIZE,
    DatasetSpec,
    get_dataset,
)
from crossformer_bench.data.format import (
    FORMAT_VERSION,
    MANIFEST,
    STATS,
    DatasetError,
    Episode,
    compute_stats,
    read_manifest,
    sha256,
    shard_name,
    verify_shards,
    write_manifest,
    write_shard,
)
from crossformer_bench.fileio import atomic_write, config_diff
from crossformer_bench.parallel import run_in_processes
from crossformer_bench.policies import ChunkExecutor
from crossformer_bench.policies.scripted import ScriptedPolicy
from crossformer_bench.spec import EMBODIMENTS, LANGUAGE_INSTRUCTION

SEED_BASE = 10_000_000
MAX_ATTEMPTS = 50
SHARD_EPISODES = 10
INFO_SUFFIXES = ("tcp_pos", "pose", "closest_node", "subgoal_node")


class GeneratorConfigMismatch(DatasetError):
    """The output folder holds a dataset generated with other arguments."""


@dataclass(frozen=True)
class GenerateConfig:
    """Everything that fixes a dataset's content; stored in the manifest and checked on resume."""

    dataset: str
    episodes: int
    noise: float = DEFAULT_NOISE
    image_size: int = IMAGE_SIZE
    keep_failures: bool = False
    shard_episodes: int = SHARD_EPISODES
    format_version: int = FORMAT_VERSION


def record_episode(env: gym.Env, executor: ChunkExecutor, seed: int) -> Episode:
    """Run one episode of ``executor`` on ``env`` from ``seed`` and record every step."""
    obs, info = env.reset(seed=seed)
    executor.reset(info["task"], seed=seed)
    u = env.unwrapped
    emb = EMBODIMENTS[u.task_spec.embodiment]
    task = info["task"]
    ep = Episode(
        env_id=u.task_spec.id,
        seed=seed,
        attrs={
            "env_id": u.task_spec.id,
            "seed": seed,
            "language_instruction": task.get(LANGUAGE_INSTRUCTION, ""),
            "embodiment": emb.name,
            "head": emb.head,
            "control_hz": emb.control_hz,
        },
    )
    ep.task = {k: np.asarray(v) for k, v in task.items() if isinstance(v, np.ndarray)}
    if hasattr(u, "topomap"):
        ep.task["map_poses"] = np.asarray(u.topomap().poses, dtype=np.float32)
    done = False
    while not done:
        for k, v in obs.items():
            ep.obs.setdefault(k, []).append(np.asarray(v))
        action = executor(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        ep.actions.append(np.asarray(action, dtype=np.float32))
        ep.rewards.append(float(reward))
        for k, v in info.items():
            if k.endswith(INFO_SUFFIXES):
                ep.info.setdefault(k, []).append(np.asarray(v, dtype=np.float32))
        done = terminated or truncated
    ep.attrs["success"] = bool(info.get("is_success", False))
    ep.attrs["score"] = float(info.get("score", 0.0))
    return ep


@dataclass(frozen=True)
class ShardJob:
    config: GenerateConfig
    index: int
    out: str


_ENVS: dict[str, tuple[gym.Env, ChunkExecutor]] = {}


def _env(env_id: str, config: GenerateConfig, max_steps: int | None):
    if env_id not in _ENVS:
        kwargs = {"max_episode_steps": max_steps} if max_steps else {}
        kwargs |= GENERATOR_ENV_KWARGS.get(env_id, {})
        env = gym.make(env_id, image_size=config.image_size, **kwargs)
        _ENVS[env_id] = (env, ChunkExecutor(ScriptedPolicy(env, noise=config.noise)))
    return _ENVS[env_id]


def generate_shard(job: ShardJob) -> dict[str, Any]:
    """Record shard ``job.index`` and write it; returns its manifest entry."""
    import crossformer_bench  # noqa: F401 - registers the envs in a spawned worker

    cfg = job.config
    ds = get_dataset(cfg.dataset)
    first = job.index * cfg.shard_episodes
    last = min(cfg.episodes, first + cfg.shard_episodes)
    episodes, attempts, seeds = [], 0, []
    for i in range(first, last):
        env_id = ds.env_ids[i % len(ds.env_ids)]
        env, executor = _env(env_id, cfg, ds.max_steps)
        for a in range(1 if cfg.keep_failures else MAX_ATTEMPTS):
            seed = SEED_BASE + i * MAX_ATTEMPTS + a
            ep = record_episode(env, executor, seed)
            attempts += 1
            if cfg.keep_failures or ep.attrs["success"]:
                ep.attrs.update(dataset=ds.name, paper_dataset=ds.paper_dataset, noise=cfg.noise)
                episodes.append((i, ep))
                seeds.append(seed)
                break
        else:
            raise RuntimeError(
                f"{env_id}: the expert failed {MAX_ATTEMPTS} seeds in a row for episode {i} "
                f"(noise {cfg.noise}); lower --noise"
            )
    path = Path(job.out) / shard_name(job.index)
    write_shard(path, ds.name, episodes)
    return {
        "file": path.name,
        "index": job.index,
        "episodes": len(episodes),
        "frames": int(sum(len(ep) for _, ep in episodes)),
        "attempts": attempts,
        "seeds": seeds,
        "env_ids": sorted({ep.env_id for _, ep in episodes}),
        "sha256": sha256(path),
    }


def _new_manifest(ds: DatasetSpec, config: GenerateConfig) -> dict[str, Any]:
    return {
        "dataset": ds.name,
        "embodiment": ds.embodiment,
        "head": ds.head,
        "control_hz": ds.control_hz,
        "paper_dataset": ds.paper_dataset,
        "env_ids": list(ds.env_ids),
        "env_kwargs": {i: GENERATOR_ENV_KWARGS[i] for i in ds.env_ids if i in GENERATOR_ENV_KWARGS},
        "generator": {"version": __version__, "args": asdict(config)},
        "shards": [],
        "complete": False,
    }


def _check_resume(out: Path, config: GenerateConfig) -> dict[str, Any] | None:
    if not (out / MANIFEST).exists():
        if any(out.glob("shard_*.hdf5")):
            raise GeneratorConfigMismatch(
                f"{out} holds shards but no {MANIFEST}: cannot tell how they were generated; use "
                "another --out or delete the folder"
            )
        return None
    manifest = read_manifest(out)
    found = manifest.get("generator", {}).get("args", {})
    wanted = asdict(config)
    diff = config_diff(found, wanted)
    if diff:
        raise GeneratorConfigMismatch(
            f"{out / MANIFEST} was generated with other arguments ({'; '.join(diff)}); use another "
            "--out or delete the folder"
        )
    verify_shards(out, manifest)
    return manifest


def generate(
    config: GenerateConfig,
    out: str | Path,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Generate (or finish) ``config.dataset`` in ``out``; returns the final manifest.

    ``progress(done_episodes, total_episodes)`` is called before the first new shard and after
    each one. Statistics are computed once every shard is written.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if config.episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {config.episodes}")
    if config.noise < 0:
        raise ValueError(f"noise must be >= 0, got {config.noise}")
    ds = get_dataset(config.dataset)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob("*.tmp"):
        stale.unlink()
    manifest = _check_resume(out, config) or _new_manifest(ds, config)
    n_shards = -(-config.episodes // config.shard_episodes)
    done = {s["index"] for s in manifest["shards"]}
    jobs = [ShardJob(config, j, str(out)) for j in range(n_shards) if j not in done]
    count = sum(s["episodes"] for s in manifest["shards"])
    if progress:
        progress(count, config.episodes)
    for entry in _run(jobs, workers):
        manifest["shards"] = sorted([*manifest["shards"], entry], key=lambda s: s["index"])
        _totals(manifest)
        write_manifest(out, manifest)
        count += entry["episodes"]
        if progress:
            progress(count, config.episodes)
    _totals(manifest)
    if not manifest["complete"] or not (out / STATS).exists():
        proprio = (ds.proprio,) if ds.proprio else ()
        atomic_write(out / STATS, json.dumps(compute_stats(out, proprio), indent=2) + "\n")
        manifest["complete"] = True
        write_manifest(out, manifest)
    return manifest


def _totals(manifest: dict[str, Any]) -> None:
    shards = manifest["shards"]
    manifest["episodes"] = sum(s["episodes"] for s in shards)
    manifest["frames"] = sum(s["frames"] for s in shards)
    attempts = sum(s["attempts"] for s in shards)
    manifest["attempts"] = attempts
    manifest["success_rate"] = manifest["episodes"] / attempts if attempts else None


def _run(jobs: list[ShardJob], workers: int):
    if not jobs:
        return
    if workers == 1:
        for job in jobs:
            yield generate_shard(job)
        return
    yield from run_in_processes(generate_shard, jobs, workers)
