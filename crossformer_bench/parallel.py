"""Worker processes for evaluation and data generation: spawned, ended with their parent, and
yielding results as they finish."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any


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
    import torch

    torch.set_num_threads(threads)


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
