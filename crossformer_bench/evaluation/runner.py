"""Runs evaluation episodes, serially, in worker processes or on Ray, and resumes from
``episodes.jsonl``.

An output folder holds one run: ``run.json`` (policy, protocol, trials, checkpoint, image size,
benchmark version) and ``episodes.jsonl`` (one finished episode a line, appended and flushed as
episodes finish). A rerun with the same folder skips the (env_id, seed) pairs already recorded, and
refuses to mix in episodes of a different configuration.
"""

from __future__ import annotations

import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from itertools import groupby
from pathlib import Path
from typing import Any

import gymnasium as gym
from filelock import FileLock, Timeout

from crossformer_bench import __version__
from crossformer_bench.evaluation.machine import record_machine
from crossformer_bench.evaluation.protocol import Protocol, get_protocol
from crossformer_bench.fileio import atomic_write, config_diff
from crossformer_bench.parallel import check_backend, run_jobs
from crossformer_bench.policies import ChunkExecutor, PolicyUnavailable, make_policy
from crossformer_bench.policies.base import act_batch
from crossformer_bench.policies.config_checks import parse_execution
from crossformer_bench.policies.latency import MEASURED, LatencyExecutor
from crossformer_bench.spec import EMBODIMENTS, EnvSpec

EPISODES_FILE = "episodes.jsonl"
CONFIG_FILE = "run.json"
LOCK_FILE = ".lock"
HOLDER_FILE = ".lock.holder"

# A worker's envs, each with the executor of the policy built for it, by (env id, slot): slot i
# is the i-th env of a group of episodes run side by side (``envs_per_worker``).
Cache = dict[tuple[str, int], tuple[gym.Env, ChunkExecutor]]


class RunConfigMismatch(ValueError):
    """The output folder holds episodes of a different run configuration."""


class EpisodeLogError(ValueError):
    """``episodes.jsonl`` is corrupt somewhere other than a truncated last line."""


class RunLocked(RuntimeError):
    """Another evaluation is writing to the same output folder; names its holder."""


class EpisodeFailed(RuntimeError):
    """An episode raised; the message names the env and the seed."""


@dataclass(frozen=True)
class RunConfig:
    """What must be equal for two runs' episodes to be pooled in one output folder."""

    policy: str
    protocol: str
    trials: int | None = None
    checkpoint: str | None = None
    image_size: int = 128
    benchmark_version: str = __version__
    url: str | None = None  # the server of a remote policy
    # How the chunks run where not as the policy says (``parse_execution``'s canonical text,
    # e.g. "nav=2"): part of the run, so episodes of two execution modes never pool.
    execution: str | None = None
    # Where a navigation env's localizer comes from: None, the ground truth (the default), or
    # "policy", the policy's own (``policy.localizer()``, e.g. the ViNT-like distance head).
    localizer: str | None = None
    # Inference latency in the loop (``policies.latency``): milliseconds as text ("50"), or
    # "measured" (each forward pass's own time); None: the world waits for the policy.
    latency: str | None = None


@dataclass(frozen=True)
class Job:
    """One episode to run; carries the env's spec so a worker can register a test-only env."""

    spec: EnvSpec
    seed: int
    config: RunConfig
    record: str | None = None  # folder for a rerun recording of the episode, if asked


def plan(
    specs: Sequence[EnvSpec], protocol: Protocol, trials: int | None = None
) -> list[tuple[EnvSpec, int]]:
    """Every (spec, seed) pair of the run, in spec order then seed order."""
    return [(s, seed) for s in specs for seed in protocol.seeds(s, trials)]


def check_config(out_dir: Path, config: RunConfig) -> None:
    """Write ``run.json``, or check that the one already there matches ``config``."""
    path = out_dir / CONFIG_FILE
    wanted = asdict(config)
    if not path.exists():
        if (out_dir / EPISODES_FILE).exists():
            raise RunConfigMismatch(
                f"{out_dir / EPISODES_FILE} exists without {CONFIG_FILE}: cannot tell which run "
                "wrote it; use another --out or delete the folder"
            )
        atomic_write(path, json.dumps(wanted, indent=2) + "\n")
        return
    found = json.loads(path.read_text())
    diff = config_diff(found, wanted)
    if diff:
        raise RunConfigMismatch(
            f"{path} was written by a different run ({'; '.join(diff)}); episodes of different "
            "runs are never mixed: use another --out or delete the folder"
        )


def check_fingerprints(out_dir: Path, config: RunConfig, specs: dict[str, EnvSpec]) -> None:
    """Record each row's protocol fingerprint in ``run.json`` (``fingerprints``), or refuse to
    add episodes to a row whose recorded fingerprint is not today's (its env changed)."""
    from crossformer_bench.evaluation.fingerprint import row_fingerprint

    path = out_dir / CONFIG_FILE
    stored = json.loads(path.read_text())
    prints = dict(stored.get("fingerprints") or {})
    changed = []
    for env_id in specs:
        now = row_fingerprint(
            config.protocol, env_id, config.image_size, config.benchmark_version, specs
        )
        if prints.setdefault(env_id, now) != now:
            changed.append(f"{env_id}: {prints[env_id]} there, {now} now")
    if changed:
        raise RunConfigMismatch(
            f"{path}: the episodes of {', '.join(changed)} are not today's (an env or the "
            "protocol changed since they were recorded): use another --out"
        )
    if prints != stored.get("fingerprints"):
        atomic_write(path, json.dumps({**stored, "fingerprints": prints}, indent=2) + "\n")


@contextmanager
def run_lock(out_dir: Path) -> Iterator[None]:
    """Hold the output folder for one run at a time.

    An OS file lock (released by the kernel when its process ends, so a killed run never blocks
    the next one) and, beside it, who holds it (pid, host, start time, command) for the message
    a second run gets.
    """
    lock = FileLock(str(out_dir / LOCK_FILE))
    holder = out_dir / HOLDER_FILE
    try:
        lock.acquire(timeout=0)
    except Timeout:
        try:
            who = holder.read_text(encoding="utf-8").strip()
        except OSError:
            who = "unknown holder"
        raise RunLocked(
            f"{out_dir} is in use by another evaluation ({who}); wait for it to finish, or use "
            "another --out"
        ) from None
    try:
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": time.strftime("%Y-%m-%d %H:%M:%S"),
            "command": " ".join(sys.argv),
        }
        atomic_write(holder, json.dumps(info))
        yield
    finally:
        holder.unlink(missing_ok=True)
        lock.release()


def read_episodes(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """The episode records in ``path``, read only, and whether its last line is whole.

    A last line cut short by a killed run is dropped (the bool is then False); blank lines are
    skipped; a corrupt line elsewhere, or a record without ``env_id`` and ``seed``, raises
    ``EpisodeLogError`` naming the line. The one reader of the log: evaluation resumes from
    it, ``report``, ``compare`` and ``audit`` score it.
    """
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    complete = lines[-1] == ""  # ends in a newline, or is empty
    if complete:
        lines.pop()
    episodes = []
    for i, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            if not isinstance(record, dict) or "env_id" not in record or "seed" not in record:
                raise ValueError("not an episode record")
        except ValueError as e:
            if i == len(lines):
                complete = False
                break
            raise EpisodeLogError(f"{path}:{i}: corrupt episode record ({e})") from None
        episodes.append(record)
    return episodes, complete


def load_episodes(path: Path) -> list[dict[str, Any]]:
    """The episodes recorded in ``path`` (none if missing), for appending to: a last line cut
    short by a killed run is dropped and the file rewritten without it (``read_episodes``)."""
    if not path.exists():
        return []
    episodes, complete = read_episodes(path)
    if not complete:
        atomic_write(path, "".join(json.dumps(r) + "\n" for r in episodes))
    return episodes


def evaluate(
    specs: Sequence[EnvSpec],
    config: RunConfig,
    out_dir: str | Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    record: str | Path | None = None,
    backend: str = "process",
    address: str | None = None,
    envs_per_worker: int = 1,
) -> list[dict[str, Any]]:
    """Run every episode of ``plan(specs, protocol, config.trials)`` not yet in ``out_dir``.

    ``specs`` are spec rows (the CLI passes rows of ``spec.ENVS``; tests pass rows of a test-only
    env, whose ``entry_point`` the workers register). ``progress(done, total)`` is called once
    before the first new episode and after each one. The policy gets ``checkpoint=`` when the
    config names one. ``record`` names a folder for a rerun recording (``.rrd``) of each new
    episode. ``backend`` runs the workers (``parallel.BACKENDS``: ``process``, or ``ray`` on the Ray
    at ``address``, see ``parallel.run_in_ray``); it is not part of the run's configuration, so a
    run started on one backend resumes on another. Returns the planned episodes (old and new) in
    plan order.

    ``envs_per_worker`` K > 1 runs up to K episodes of one env side by side in a worker (K env
    instances stepped in lockstep), with one batched policy call a step for the envs that need
    a chunk (``policies.base.act_batch``: one model forward for a learned policy). The records
    are those of K = 1 (all but ``wall_s``), so it is not part of the run's configuration; for a
    learned policy that holds with one torch thread a worker, which ``evaluate`` gives when the
    workers fill the cores (``policies.batch_invariance``). On a CUDA device, one worker holding
    the model and batching all its envs is the point: run ``--workers 1 --envs-per-worker K``.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if envs_per_worker < 1:
        raise ValueError(f"envs_per_worker must be >= 1, got {envs_per_worker}")
    check_backend(backend)
    protocol = get_protocol(config.protocol)
    unbuilt = [s.id for s in specs if s.entry_point is None]
    if unbuilt:
        raise ValueError(f"envs not built yet (no entry point): {', '.join(unbuilt)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pairs = plan(specs, protocol, config.trials)
    with run_lock(out_dir):
        return _run_plan(
            out_dir,
            pairs,
            config,
            workers,
            progress,
            record,
            backend=backend,
            address=address,
            envs_per_worker=envs_per_worker,
        )


def _run_plan(
    out_dir,
    pairs,
    config,
    workers,
    progress,
    record,
    *,
    backend="process",
    address=None,
    envs_per_worker=1,
) -> list[dict[str, Any]]:
    """``evaluate`` once the folder is held: check run.json, skip recorded episodes, run others."""
    check_config(out_dir, config)
    check_fingerprints(out_dir, config, {spec.id: spec for spec, _ in pairs})
    log = out_dir / EPISODES_FILE
    done = {(e["env_id"], e["seed"]): e for e in load_episodes(log)}
    rec = None if record is None else str(record)
    jobs = [Job(spec, seed, config, rec) for spec, seed in pairs if (spec.id, seed) not in done]
    total, count = len(pairs), len(pairs) - len(jobs)
    if jobs:
        record_machine(out_dir)
    if progress:
        progress(count, total)
    with log.open("a", encoding="utf-8") as f:
        for record in _run_jobs(jobs, workers, backend, address, envs_per_worker):
            f.write(json.dumps(record) + "\n")
            f.flush()
            done[(record["env_id"], record["seed"])] = record
            count += 1
            if progress:
                progress(count, total)
    return [done[(spec.id, seed)] for spec, seed in pairs]


def _run_jobs(
    jobs: list[Job],
    workers: int,
    backend: str = "process",
    address: str | None = None,
    envs_per_worker: int = 1,
):
    """Yield episode records as they finish: in this process for one process worker, else from
    ``backend``'s workers (a pool, or Ray tasks). With ``envs_per_worker`` K > 1 a worker's unit
    of work is a group of up to K episodes of one env (``group_jobs``), its records yielded
    together."""
    if not jobs:
        return
    groups = group_jobs(jobs, envs_per_worker)
    if workers == 1 and backend == "process":
        cache: Cache = {}
        try:
            for group in groups:
                yield from run_episodes(group, cache)
        finally:
            _close(cache)
        return
    for records in run_jobs(_worker_episodes, groups, workers, backend, address):
        yield from records


def group_jobs(jobs: Sequence[Job], k: int) -> list[list[Job]]:
    """The jobs, in order, cut into groups of up to ``k`` consecutive jobs of the same env, an
    env's groups as even as can be (10 jobs at ``k`` 8 are 5 + 5, not 8 + 2, so one long row does
    not wait on a single worker)."""
    groups = []
    for _, same in groupby(jobs, key=lambda job: job.spec):
        same = list(same)
        n = -(-len(same) // k)
        size, extra = divmod(len(same), n)
        start = 0
        for i in range(n):
            end = start + size + (i < extra)
            groups.append(same[start:end])
            start = end
    return groups


# Each worker process keeps its envs (and the policy built for each) across episodes.
_WORKER_CACHE: Cache = {}


def _worker_episodes(jobs: list[Job]) -> list[dict[str, Any]]:
    return run_episodes(jobs, _WORKER_CACHE)


def run_episode(job: Job, cache: Cache) -> dict[str, Any]:
    """Run one episode: reset env and policy with the episode seed, step until it ends.

    The record keeps the final step's ``info["episode_metrics"]`` under ``metrics`` (e.g. the
    Go1 run's absolute reward and speed, a navigation episode's subgoals reached).

    A failure is re-raised as ``EpisodeFailed`` naming the env and seed, so a crash in a worker
    process says which episode to rerun.
    """
    return run_episodes([job], cache)[0]


def _slot(job: Job, slot: int, cache: Cache) -> tuple[gym.Env, ChunkExecutor]:
    """The env ``slot`` of ``job``'s env id in this worker, and its policy's executor, built on
    first use."""
    spec, cfg = job.spec, job.config
    if (spec.id, slot) not in cache:
        if spec.id not in gym.registry:
            gym.register(
                spec.id, entry_point=spec.entry_point, max_episode_steps=spec.max_episode_steps
            )
        env = gym.make(spec.id, image_size=cfg.image_size)
        kwargs = {"checkpoint": cfg.checkpoint} if cfg.checkpoint else {}
        if cfg.url:
            kwargs["url"] = cfg.url
        policy = make_policy(cfg.policy, env, **kwargs)
        if cfg.localizer == "policy":
            _use_policy_localizer(env, policy, spec.id)
        execution = policy.chunk_execution()
        head = EMBODIMENTS[spec.embodiment].head
        execution.update(parse_execution(cfg.execution or "").get(head, {}))
        cache[(spec.id, slot)] = (env, _executor(policy, env, cfg, execution))
    return cache[(spec.id, slot)]


def parse_latency(text: str | float | None) -> str | None:
    """``--latency-ms``'s value as ``RunConfig.latency`` holds it: milliseconds (``"50"``,
    ``"12.5"``), ``"measured"``, or None for none (0 too: the world waits for the policy)."""
    if text is None:
        return None
    if str(text).strip() == MEASURED:
        return MEASURED
    try:
        ms = float(text)
    except ValueError:
        raise ValueError(
            f"latency must be milliseconds >= 0 or {MEASURED!r}, got {text!r}"
        ) from None
    if not math.isfinite(ms) or ms < 0:
        raise ValueError(f"latency must be milliseconds >= 0 or {MEASURED!r}, got {text!r}")
    return None if ms == 0 else f"{ms:g}"


def _executor(policy, env: gym.Env, cfg: RunConfig, execution: dict[str, Any]) -> ChunkExecutor:
    if cfg.latency is None:
        return ChunkExecutor(policy, **execution)
    u = env.unwrapped
    if not hasattr(u, "hold_action"):
        raise ValueError(f"{cfg.latency} ms latency needs an env with substeps; {u} has none")
    ms = MEASURED if cfg.latency == MEASURED else float(cfg.latency)
    idle = getattr(u, "idle_action", None)
    return LatencyExecutor(policy, ms, dt=u.dt, substeps=u.n_substeps, idle=idle, **execution)


def _use_policy_localizer(env: gym.Env, policy, env_id: str) -> None:
    """Give a navigation env the policy's localizer in place of the ground truth."""
    make = getattr(policy, "localizer", None)
    if make is None:
        raise ValueError(f"policy {policy.name!r} has no localizer (the vint policy has one)")
    if not hasattr(env.unwrapped, "localizer"):
        raise ValueError(f"{env_id} is not a navigation env: it has no localizer to replace")
    env.unwrapped.localizer = make()


# The final info of an episode whose policy stopped answering.
_UNAVAILABLE = {"is_success": False, "score": 0.0}


class _Episode:
    """One env's episode in a group run side by side (``run_episodes``)."""

    def __init__(self, job: Job, env: gym.Env, executor: ChunkExecutor):
        self.job, self.env, self.executor = job, env, executor
        self.start = time.perf_counter()
        self.obs, self.info = env.reset(seed=job.seed)
        executor.reset(self.info["task"], seed=job.seed)
        self.recorder = _recorder(job, self.info) if job.record else None
        self.steps, self.done, self.error, self.wall_s = 0, False, None, 0.0

    def step(self) -> None:
        action = self.executor.next_action()
        held = self.executor.held()
        if held is not None:
            self.env.unwrapped.hold_action(*held)
        if self.recorder:
            self.recorder.step(self.steps, self.obs, action, self.info)
        self.obs, _, terminated, truncated, self.info = self.env.step(action)
        self.steps += 1
        if terminated or truncated:
            self.finish()

    def fail(self, error: PolicyUnavailable) -> None:
        self.error, self.info = str(error), dict(_UNAVAILABLE)
        self.finish()

    def finish(self) -> None:
        self.done, self.wall_s = True, time.perf_counter() - self.start
        if self.recorder:
            self.recorder.step(self.steps, self.obs, None, self.info)
            self.recorder.close()

    def record(self) -> dict[str, Any]:
        out = _record(
            self.job, self.info, self.steps, self.wall_s, self.executor.clipped, self.error
        )
        latencies = getattr(self.executor, "latencies_ms", None)
        if latencies is not None:  # the mean over its queries but the first, which is free
            delayed = latencies[1:]
            out["latency_ms"] = round(sum(delayed) / len(delayed), 3) if delayed else None
        return out


def run_episodes(jobs: Sequence[Job], cache: Cache) -> list[dict[str, Any]]:
    """Run the episodes of ``jobs`` (one env id) side by side, one env instance each (slots
    0..K-1 of ``cache``), and return their records in job order, as ``run_episode`` would.

    Every env is reset with its own seed, then all unfinished ones step in lockstep: the
    executors that need a chunk this step get it from one ``act_batch`` call; an env that ends
    waits for the others. A failure is re-raised as ``EpisodeFailed`` naming the env and the
    seeds of the episodes it hit.
    """
    current = list(jobs)
    try:
        episodes = []
        for slot, job in enumerate(jobs):
            current = [job]
            episodes.append(_Episode(job, *_slot(job, slot, cache)))
        live = [e for e in episodes if not e.done]
        while live:
            ask = [e for e in live if e.executor.needs_query()]
            current = [e.job for e in ask]
            start = time.perf_counter()
            chunks = act_batch(
                [e.executor.policy for e in ask], [e.obs for e in ask], errors=PolicyUnavailable
            )
            seconds = time.perf_counter() - start
            for e, chunk in zip(ask, chunks, strict=True):
                current = [e.job]
                if isinstance(chunk, PolicyUnavailable):
                    e.fail(chunk)  # a remote policy gone: this episode fails, the others go on
                else:
                    e.executor.push(chunk, seconds)
            asked = {id(e) for e in ask}
            for e in live:
                if id(e) not in asked:
                    current = [e.job]
                    e.executor.policy.observe(e.obs)  # a queued action runs: history goes on
            for e in live:
                if not e.done:
                    current = [e.job]
                    e.step()
            live = [e for e in live if not e.done]
    except Exception as e:
        seeds = ", ".join(str(job.seed) for job in current)
        which = "seed" if len(current) == 1 else "seeds"
        raise EpisodeFailed(f"{jobs[0].spec.id} {which} {seeds}: {type(e).__name__}: {e}") from e
    return [e.record() for e in episodes]


def _record(
    job: Job,
    info: dict[str, Any],
    steps: int,
    wall_s: float,
    clipped: int,
    error: str | None,
) -> dict[str, Any]:
    """The ``episodes.jsonl`` line of a finished episode from its final ``info``."""
    cfg = job.config
    partial = info.get("partial_success")
    extra = {} if error is None else {"error": error}
    return {
        "env_id": job.spec.id,
        "seed": job.seed,
        "success": bool(info.get("is_success", False)),
        "score": float(info["score"]),
        "steps": steps,
        "wall_s": round(wall_s, 4),
        "policy": cfg.policy,
        "protocol": cfg.protocol,
        "partial_success": None if partial is None else bool(partial),
        "diverged": info.get("diverged"),
        "clipped_steps": clipped,
        "metrics": _jsonable(info.get("episode_metrics", {})),
        **extra,
    }


def _recorder(job: Job, info: dict[str, Any]):
    """A rerun recorder for the episode: ``<record>/<env>_seed<seed>.rrd``."""
    from crossformer_bench.data.viewer import Recorder

    task = info["task"]
    name = f"{job.spec.id.split('/')[-1]}_seed{job.seed}"
    rec = Recorder(
        Path(job.record) / f"{name}.rrd",
        name,
        str(task.get("language_instruction", "")),
        {"env_id": job.spec.id, "seed": job.seed, "policy": job.config.policy},
    )
    rec.task_images({k: v for k, v in task.items() if hasattr(v, "ndim")})
    return rec


def _jsonable(metrics: dict[str, Any]) -> dict[str, Any]:
    """An env's ``episode_metrics`` as plain JSON values (numpy scalars and arrays converted)."""
    out = {}
    for k, v in metrics.items():
        if hasattr(v, "tolist"):
            v = v.tolist()
        out[str(k)] = v
    return out


def _close(cache: Cache) -> None:
    for env, executor in cache.values():
        executor.policy.close()
        env.close()
    cache.clear()
