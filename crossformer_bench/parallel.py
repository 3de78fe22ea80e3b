"""Worker processes for evaluation and data generation: spawned, ended with their parent, and
yielding results as they finish."""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any


def exit_with_parent() -> None:
    """Worker initializer: end the worker when the parent process dies (a killed run); pool
    workers would otherwise wait for work forever."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=lambda: (parent.join(), os._exit(1)), daemon=True).start()


def _init_worker(threads: int) -> None:
    """Worker initializer: end with the parent, and share the cores among the workers' torch
    thread pools (each would otherwise take every core, and ``workers`` of them oversubscribe)."""
    exit_with_parent()
    import torch

    torch.set_num_threads(threads)


def run_in_processes(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> Iterator[Any]:
    """Yield ``fn(job)`` for every job, in the order they finish, from up to ``workers`` spawned
    processes (spawn: MuJoCo's GL contexts do not survive a fork). Pending jobs are cancelled
    when the caller stops early or a job raises."""
    if not jobs:
        return
    ctx = multiprocessing.get_context("spawn")
    n = min(workers, len(jobs))
    pool = ProcessPoolExecutor(
        max_workers=n,
        mp_context=ctx,
        initializer=_init_worker,
        initargs=(max(1, (os.cpu_count() or 1) // n),),
    )
    try:
        pending = {pool.submit(fn, job) for job in jobs}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
