"""Parallel evaluation scaling: episodes/s with N worker processes over episodes/s with one.

    python bench/eval_scaling.py [--workers 1 2] [--trials 8] [--policy scripted] [ENV_ID ...]

Runs the same episodes (fresh output folders, paper seeds 0..trials-1) once per worker count and
prints the rate and the speed-up against the first count. Worker start-up (spawn, imports, model
compilation) is included, as it is in a real run.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

from crossformer_bench import spec
from crossformer_bench.evaluation import RunConfig
from crossformer_bench.evaluation.runner import evaluate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=spec.registered_env_ids())
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--policy", default="scripted")
    parser.add_argument("--image-size", type=int, default=128)
    args = parser.parse_args()
    specs = [spec.env_spec(i) for i in args.env_ids]
    config = RunConfig(args.policy, "paper", trials=args.trials, image_size=args.image_size)
    n = len(specs) * args.trials
    print(
        f"{n} episodes ({len(specs)} envs x {args.trials} seeds), policy {args.policy}, "
        f"{os.cpu_count()} CPUs"
    )
    base = None
    for w in args.workers:
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            evaluate(specs, config, out, workers=w)
            rate = n / (time.perf_counter() - t)
        base = base or rate
        print(f"workers {w:2d}: {rate:6.2f} episodes/s, speed-up {rate / base:4.2f}x")


if __name__ == "__main__":
    main()
