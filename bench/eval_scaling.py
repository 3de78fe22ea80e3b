"""Evaluation throughput: episodes/s by backend, worker count and envs per worker, as ratios.

    python bench/eval_scaling.py [--workers 1 2] [--backends process ray]
        [--envs-per-worker 1 4 8] [--trials 8] [--policy scripted]
        [--checkpoint CKPT] [--image-size N] [ENV_ID ...]

Runs the same episodes (fresh output folders, paper seeds 0..trials-1) once per combination of
backend, worker count and envs per worker (K: K envs of a worker stepped in lockstep, one
batched policy call a step) and prints episodes/s, env steps/s and three ratios: against the
first combination, the Ray backend against the process pool at the same workers and K, and K
against K = 1 at the same backend and workers. Worker start-up (spawn, imports, model loading,
starting a local Ray) is included, as it is in a real run. A checkpoint's envs run at its training
image size, as ``evaluate`` runs them.
"""

from __future__ import annotations

import argparse
import itertools
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

from crossformer_bench import spec
from crossformer_bench.evaluation import RunConfig
from crossformer_bench.evaluation.runner import evaluate
from crossformer_bench.policies import resolve_policy


def image_size(policy: str, checkpoint: str | None, asked: int | None) -> int:
    """The checkpoint's training size where it has one, else ``asked`` (default 128)."""
    factory, _ = resolve_policy(policy)
    trained_at = getattr(factory, "checkpoint_image_size", None)
    if checkpoint and trained_at is not None:
        size = trained_at(checkpoint)
        if asked not in (None, size):
            raise SystemExit(f"{checkpoint} was trained at {size} px, not {asked}")
        return size
    return asked or 128


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=spec.registered_env_ids())
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--backends", nargs="+", default=["process"], choices=["process", "ray"])
    parser.add_argument("--envs-per-worker", type=int, nargs="+", default=[1])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--policy", default="scripted")
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--image-size", type=int, default=None)
    args = parser.parse_args()
    specs = [spec.env_spec(i) for i in args.env_ids]
    size = image_size(args.policy, args.checkpoint, args.image_size)
    config = RunConfig(
        args.policy, "paper", trials=args.trials, checkpoint=args.checkpoint, image_size=size
    )
    n = len(specs) * args.trials
    print(
        f"{n} episodes ({len(specs)} envs x {args.trials} seeds), policy {args.policy}"
        f"{f' ({args.checkpoint})' if args.checkpoint else ''}, {size} px, {os.cpu_count()} CPUs"
    )
    rates: dict[tuple[str, int, int], float] = {}
    for backend, w, k in itertools.product(args.backends, args.workers, args.envs_per_worker):
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            records = evaluate(specs, config, out, workers=w, backend=backend, envs_per_worker=k)
            wall = time.perf_counter() - t
        rate = rates[backend, w, k] = n / wall
        first = next(iter(rates.values()))
        steps = sum(r["steps"] for r in records) / wall
        line = (
            f"{backend:7s} workers {w:2d} K {k:2d}: {rate:6.2f} episodes/s, {steps:7.1f} steps/s,"
            f" speed-up {rate / first:4.2f}x"
        )
        if backend == "ray" and ("process", w, k) in rates:
            line += f", ray / process {rate / rates['process', w, k]:4.2f}"
        if k != 1 and (backend, w, 1) in rates:
            line += f", K={k} / K=1 {rate / rates[backend, w, 1]:4.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
