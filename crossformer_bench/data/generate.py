"""Generators: record a dataset from its envs' experts, in worker processes or Ray tasks, shard by
shard.

The plan is fixed by the arguments alone, never by the number of workers (``episode_plan``):
episode ``i`` of a dataset is recorded on env ``env_ids[i % n]``, in the variant its plan names
(the env's discrete choices, ``variants()``: a location, an object set, a side, cycled in a seeded
order so that every variant of an env gets the same number of episodes, give or take one), from
seeds ``SEED_BASE + i * MAX_ATTEMPTS + a``, ``a = 0, 1, ...`` until the expert (with noise)
succeeds (or once, with ``keep_failures``). A retry changes the seed, never the variant, so which
seeds succeed cannot skew the coverage. Episodes ``[j * K, (j + 1) * K)`` make shard ``j``. Shards
are written atomically and listed in the manifest as they finish, so a killed run leaves whole
shards only, and rerunning the same command skips them and writes the rest. Seeds start far from
the evaluation protocols' seed ranges, and navigation is recorded on the envs' procedural training
layouts, never on the locations the evaluation scores. On the Ray backend a shard is written on
the worker's own disk and sent back whole: the driver checks its sha256 and writes it, so the
folder is the same, byte for byte, as the process backend's.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zlib
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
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
from crossformer_bench.envs.nav.layouts import EVALUATION_LOCATIONS
from crossformer_bench.fileio import atomic_write, config_diff
from crossformer_bench.parallel import check_backend, run_jobs
from crossformer_bench.policies import ChunkExecutor
from crossformer_bench.policies.scripted import ScriptedPolicy
from crossformer_bench.spec import EMBODIMENTS, LANGUAGE_INSTRUCTION

SEED_BASE = 10_000_000
MAX_ATTEMPTS = 50
SHARD_EPISODES = 10
# The episode plan's version, part of every manifest's arguments: a folder generated under an
# older plan (2: variants planned, navigation on training layouts) is refused, never resumed.
PLAN_VERSION = 2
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
    # Where navigation is recorded: "training" (the procedural layouts). "evaluation" records the
    # very maps the evaluation scores, a leak kept only to measure what memorising them is worth
    # (bench/nav_memorisation.py); such a manifest says so.
    nav_layouts: str = "training"
    plan_version: int = PLAN_VERSION


def env_kwargs(env_id: str, dataset: DatasetSpec, config: GenerateConfig) -> dict[str, Any]:
    """The arguments the generator makes ``env_id`` with (beside the image size)."""
    kwargs = {"max_episode_steps": dataset.max_steps} if dataset.max_steps else {}
    kwargs |= GENERATOR_ENV_KWARGS.get(env_id, {})
    if dataset.head == "nav":
        kwargs["layouts"] = config.nav_layouts
    return kwargs


def evaluation_locations() -> set[str]:
    """The names of every navigation env's own locations (the ones evaluation visits); no
    dataset records them."""
    return {loc.name for loc in EVALUATION_LOCATIONS}


def episode_plan(
    dataset: DatasetSpec, episodes: Sequence[int], variants: Mapping[str, Sequence[str]]
) -> list[tuple[int, str, str | None]]:
    """``(i, env id, variant)`` of each episode ``i``: the env cycles, and the ``j``-th episode of
    an env takes its variant ``order[j % m]`` of a permutation seeded by dataset and env, so every
    variant is recorded within one episode of the others (None where the env has none)."""
    n = len(dataset.env_ids)
    orders = {}
    for env_id in dataset.env_ids:
        names = list(variants.get(env_id, ()))
        rng = np.random.default_rng(zlib.crc32(f"{dataset.name}/{env_id}".encode()))
        orders[env_id] = [names[k] for k in rng.permutation(len(names))]
    out = []
    for i in episodes:
        env_id = dataset.env_ids[i % n]
        order = orders[env_id]
        out.append((i, env_id, order[(i // n) % len(order)] if order else None))
    return out


def record_episode(
    env: gym.Env, executor: ChunkExecutor, seed: int, variant: str | None = None
) -> Episode:
    """Run one episode of ``executor`` on ``env`` from ``seed`` (in ``variant``, if given) and
    record every step."""
    obs, info = env.reset(seed=seed, options={"variant": variant} if variant else None)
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
            "variant": info.get("variant", ""),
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


def _env(env_id: str, dataset: DatasetSpec, config: GenerateConfig):
    key = (env_id, config.image_size, config.noise, config.nav_layouts)
    if key not in _ENVS:
        kwargs = env_kwargs(env_id, dataset, config)
        env = gym.make(env_id, image_size=config.image_size, **kwargs)
        _ENVS[key] = (env, ChunkExecutor(ScriptedPolicy(env, noise=config.noise)))
    return _ENVS[key]


def generate_shard(job: ShardJob) -> dict[str, Any]:
    """Record shard ``job.index`` and write it; returns its manifest entry."""
    import crossformer_bench  # noqa: F401 - registers the envs in a spawned worker

    cfg = job.config
    ds = get_dataset(cfg.dataset)
    first = job.index * cfg.shard_episodes
    last = min(cfg.episodes, first + cfg.shard_episodes)
    episodes, attempts, seeds = [], 0, []
    variants = {e: _env(e, ds, cfg)[0].unwrapped.variants() for e in ds.env_ids}
    counts: Counter = Counter()
    for i, env_id, variant in episode_plan(ds, range(first, last), variants):
        env, executor = _env(env_id, ds, cfg)
        for a in range(1 if cfg.keep_failures else MAX_ATTEMPTS):
            seed = SEED_BASE + i * MAX_ATTEMPTS + a
            ep = record_episode(env, executor, seed, variant)
            attempts += 1
            if cfg.keep_failures or ep.attrs["success"]:
                ep.attrs.update(dataset=ds.name, paper_dataset=ds.paper_dataset, noise=cfg.noise)
                episodes.append((i, ep))
                seeds.append(seed)
                counts[(env_id, ep.attrs["variant"])] += 1
                break
        else:
            raise RuntimeError(
                f"{env_id}: the expert failed {MAX_ATTEMPTS} seeds in a row for episode {i} "
                f"(variant {variant!r}, noise {cfg.noise}); lower --noise"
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
        "variants": _nested(counts),
        "sha256": sha256(path),
    }


def shard_bytes(job: ShardJob) -> tuple[dict[str, Any], bytes]:
    """Record shard ``job.index`` into a temp folder of this machine (a Ray worker may not see the
    driver's disk); its manifest entry and the file's bytes, for the driver to write."""
    with tempfile.TemporaryDirectory(prefix="crossformer-shard-") as tmp:
        entry = generate_shard(replace(job, out=tmp))
        return entry, (Path(tmp) / entry["file"]).read_bytes()


def receive_shard(out: Path, entry: dict[str, Any], data: bytes) -> dict[str, Any]:
    """Write a shard sent back by ``shard_bytes`` to ``out`` once its bytes match the sha256 its
    entry names (else ``DatasetError``, and nothing is written); returns the entry.

    Written as ``write_shard`` writes (a temp file beside it, fsynced, renamed), so a killed run
    leaves no partial shard and the file gets the same permissions as the process backend's.
    """
    got = hashlib.sha256(data).hexdigest()
    if got != entry["sha256"]:
        raise DatasetError(
            f"{entry['file']}: the shard received has sha256 {got}, its worker recorded "
            f"{entry['sha256']}; nothing written, rerun to generate it again"
        )
    path = out / entry["file"]
    tmp = path.with_name(path.name + ".tmp")
    try:
        with tmp.open("wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return entry


def _nested(counts: Mapping[tuple[str, str], int]) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {}
    for (env_id, variant), n in sorted(counts.items()):
        out.setdefault(env_id, {})[variant] = n
    return out


def _new_manifest(ds: DatasetSpec, config: GenerateConfig) -> dict[str, Any]:
    return {
        "dataset": ds.name,
        "embodiment": ds.embodiment,
        "head": ds.head,
        "control_hz": ds.control_hz,
        "paper_dataset": ds.paper_dataset,
        "env_ids": list(ds.env_ids),
        "env_kwargs": {i: kw for i in ds.env_ids if (kw := env_kwargs(i, ds, config))},
        "records_evaluation_locations": ds.head == "nav" and config.nav_layouts == "evaluation",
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
    *,
    backend: str = "process",
    address: str | None = None,
) -> dict[str, Any]:
    """Generate (or finish) ``config.dataset`` in ``out``; returns the final manifest.

    ``progress(done_episodes, total_episodes)`` is called before the first new shard and after
    each one. Statistics are computed once every shard is written. ``backend`` runs the workers
    (``parallel.BACKENDS``: ``process``, or ``ray`` on the Ray at ``address``); it is not among
    the arguments the manifest stores, so a folder started on one backend resumes on another.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    check_backend(backend)
    if config.episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {config.episodes}")
    if config.noise < 0:
        raise ValueError(f"noise must be >= 0, got {config.noise}")
    if config.nav_layouts not in ("training", "evaluation"):
        raise ValueError(
            f"nav_layouts must be 'training' or 'evaluation', got {config.nav_layouts!r}"
        )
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
    for entry in _run(jobs, workers, out, backend, address):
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
    counts: Counter = Counter()
    for s in shards:
        for env_id, per in s.get("variants", {}).items():
            counts.update({(env_id, v): n for v, n in per.items()})
    manifest["variants"] = _nested(counts)
    manifest["success_rate"] = manifest["episodes"] / attempts if attempts else None


def _run(
    jobs: list[ShardJob],
    workers: int,
    out: Path,
    backend: str = "process",
    address: str | None = None,
):
    """Yield the new shards' manifest entries as they finish, each shard in ``out`` by then: in
    this process for one process worker, from a pool (which writes to ``out`` itself), or from Ray
    tasks (whose shards the driver writes)."""
    if not jobs:
        return
    if backend == "ray":
        for entry, data in run_jobs(shard_bytes, jobs, workers, backend, address):
            yield receive_shard(out, entry, data)
        return
    if workers == 1:
        for job in jobs:
            yield generate_shard(job)
        return
    yield from run_jobs(generate_shard, jobs, workers, backend, address)
