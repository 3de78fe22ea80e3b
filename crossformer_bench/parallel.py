"""Workers for evaluation and data generation, yielding results as they finish: spawned
processes on this machine (``process``, ended with their parent), or Ray tasks on a local Ray or
a cluster (``ray``; ray is an optional extra, imported only here)."""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import socket
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from itertools import islice
from typing import Any

BACKENDS = ("process", "ray")
# Ray reruns a task whose worker process died (killed, out of memory, a lost node) this often;
# a task that raises is never rerun: its error is the run's.
RAY_MAX_RETRIES = 3
RAY_OBJECT_STORE_BYTES = 256 * 1024**2
# A local Ray runs its task workers at this niceness, not Ray's default 15: they are the run's
# work, and at 15 they yield the cores to everything else on the machine (Ray's own processes
# among them), which the process pool's workers, at 0, do not (docs/RAY.md, measured).
RAY_LOCAL_WORKER_NICENESS = 0


class RayUnavailable(RuntimeError):
    """The ray backend cannot run: ray is not installed, or no cluster answers at the address."""


def exit_with_parent() -> None:
    """Worker initializer: end the worker when the parent process dies (a killed run); pool
    workers would otherwise wait for work forever."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=lambda: (parent.join(), os._exit(1)), daemon=True).start()


def _init_worker(threads: int) -> None:
    """Worker initializer: end with the parent; leave Ctrl-C to the parent (which stops the
    workers itself, so they print no tracebacks); share the cores among the workers' torch
    thread pools (each would otherwise take every core, and ``workers`` of them oversubscribe)."""
    exit_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    share_threads(threads)


def share_threads(threads: int) -> None:
    """Give this process's torch ``threads`` intra-op threads, without importing torch: torch
    reads ``OMP_NUM_THREADS`` when it is imported, so a worker that never needs it (a scripted
    policy's) starts without its second of imports."""
    os.environ["OMP_NUM_THREADS"] = str(threads)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def run_in_processes(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> Iterator[Any]:
    """Yield ``fn(job)`` for every job, in the order they finish, from up to ``workers`` spawned
    processes (spawn: MuJoCo's GL contexts do not survive a fork).

    When the caller stops early, a job raises or the user presses Ctrl-C, the workers are
    terminated at once rather than left to finish their running jobs: what was yielded before
    is all there is, and no worker process outlives the call.
    """
    if not jobs:
        return
    ctx = multiprocessing.get_context("spawn")
    n = min(workers, len(jobs))
    pool = ctx.Pool(n, initializer=_init_worker, initargs=(max(1, (os.cpu_count() or 1) // n),))
    finished = False
    try:
        yield from pool.imap_unordered(fn, jobs)
        finished = True
    finally:
        if finished:
            pool.close()
        else:
            pool.terminate()
        pool.join()


def check_backend(backend: str) -> str:
    """``backend`` if it names one of ``BACKENDS``; else a ValueError listing them."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    return backend


def run_jobs(
    fn: Callable[[Any], Any],
    jobs: Sequence[Any],
    workers: int,
    backend: str = "process",
    address: str | None = None,
) -> Iterator[Any]:
    """Yield ``fn(job)`` for every job in finish order, on ``backend`` (checked now, before any
    job runs): ``run_in_processes`` or ``run_in_ray`` (``address`` is Ray's)."""
    if check_backend(backend) == "ray":
        return run_in_ray(fn, jobs, workers, address)
    return run_in_processes(fn, jobs, workers)


def run_in_ray(
    fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int, address: str | None = None
) -> Iterator[Any]:
    """Yield ``fn(job)`` for every job, in the order they finish, from up to ``workers`` Ray tasks
    in flight: ``run_in_processes``' contract on Ray.

    Ray is the one already initialised in this process if any (left as it is), else the cluster
    at ``address`` (default the ``RAY_ADDRESS`` environment variable; disconnected from after the
    call, never stopped), else a local one started for the call (``workers`` CPUs, a small object
    store, no dashboard, workers at ``RAY_LOCAL_WORKER_NICENESS``) and shut down after it.
    ``fn`` and the jobs must be importable where the tasks run. A task whose worker dies is rerun
    by Ray (``RAY_MAX_RETRIES``); one that raises re-raises its own exception here. When the
    caller stops early, a job raises or the user presses Ctrl-C, the tasks still running are
    cancelled (their workers killed); each finished job is yielded once.
    """
    if not jobs:
        return
    ray = import_ray()
    owned = _connect(ray, workers, address)
    try:
        options: dict[str, Any] = {"max_retries": RAY_MAX_RETRIES, "retry_exceptions": False}
        if os.environ.get("MUJOCO_GL"):  # a cluster's workers do not have the driver's env
            options["runtime_env"] = {"env_vars": {"MUJOCO_GL": os.environ["MUJOCO_GL"]}}
        task = ray.remote(_ray_task).options(**options)
        todo = iter(jobs)
        pending = [task.remote(fn, job) for job in islice(todo, workers)]
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                try:
                    result = ray.get(ready[0])
                except ray.exceptions.RayTaskError as e:
                    if isinstance(e.cause, Exception):  # the job's own error, as the pool gives
                        raise e.cause from e
                    raise
                pending.extend(task.remote(fn, job) for job in islice(todo, 1))
                yield result
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    finally:
        if owned:
            ray.shutdown()


def import_ray():
    try:
        import ray
    except ImportError:
        raise RayUnavailable(
            '--backend ray needs ray: pip install -e ".[ray]" (or pip install "ray>=2.9")'
        ) from None
    return ray


def _connect(ray, workers: int, address: str | None) -> bool:
    """Initialise Ray for ``run_in_ray``; True when this call did (so it shuts down after: the
    local Ray it started stops, a cluster it connected to only loses this driver)."""
    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS") or None
    quiet = {"logging_level": logging.WARNING}
    if address is None:
        ray.init(
            address="local",
            num_cpus=workers,
            object_store_memory=RAY_OBJECT_STORE_BYTES,
            include_dashboard=False,
            _system_config={"worker_niceness": RAY_LOCAL_WORKER_NICENESS},
            **quiet,
        )
        return True
    _check_reachable(address)
    try:
        ray.init(address=address, **quiet)
    except ConnectionError as e:
        raise RayUnavailable(f"no Ray cluster at {address}: {e}") from None
    return True


def _check_reachable(address: str) -> None:
    """Fail at once when nothing listens at a ``HOST:PORT`` address (``ray.init`` would wait for
    it for minutes); ``auto`` and ``ray://`` addresses are left to Ray."""
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return
    try:
        socket.create_connection((host or "127.0.0.1", int(port)), timeout=5).close()
    except OSError as e:
        raise RayUnavailable(
            f"no Ray cluster at {address} ({e.strerror or e}); start one with `ray start --head` "
            "there, or give another --ray-address / RAY_ADDRESS"
        ) from None


_RAY_WORKER_READY = False


def _ray_task(fn: Callable[[Any], Any], job: Any) -> Any:
    """A Ray task: set this worker up once (as ``_init_worker`` does a pool's), then ``fn(job)``."""
    global _RAY_WORKER_READY
    if not _RAY_WORKER_READY:
        _init_ray_worker()
        _RAY_WORKER_READY = True
    return fn(job)


def _init_ray_worker() -> None:
    """Share this node's cores among the Ray tasks it can run at once (one a Ray CPU), as the
    pool shares them among its workers."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    slots = next((n["Resources"].get("CPU", 1) for n in ray.nodes() if n["NodeID"] == node), 1)
    share_threads(max(1, (os.cpu_count() or 1) // max(1, int(slots))))
