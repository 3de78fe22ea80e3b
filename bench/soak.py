"""Soak: thousands of reset/step cycles and make/close cycles per env family, with memory.

    python bench/soak.py [--cycles 1000] [--steps 5] [--makes 50] [--size 64] [ENV_ID ...]

For one env of each family (default) it warms up (the first reset builds renderers and, for
navigation, the topological map), then runs ``cycles`` episodes of ``reset`` plus ``steps``
steps at the middle of the action space, then ``makes`` rounds of ``gym.make``, ``reset`` and
``close``, and prints the resident memory (RSS) after the warm-up, after the cycles and after the
make/close rounds. Growth beyond a few MB over thousands of cycles is a leak (renderers, MjData,
recordings left behind).
"""

from __future__ import annotations

import argparse
import gc
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

import gymnasium as gym
import psutil

import crossformer_bench  # noqa: F401 - registers the envs
from crossformer_bench import spec


def rss_mb() -> float:
    gc.collect()
    return psutil.Process().memory_info().rss / 2**20


def soak(env_id: str, cycles: int, steps: int, makes: int, size: int) -> dict[str, float]:
    def episode(env, seed):
        env.reset(seed=seed)
        space = env.action_space
        mid = ((space.low + space.high) / 2).astype(space.dtype)
        for _ in range(steps):
            env.step(mid)

    start = time.perf_counter()
    env = gym.make(env_id, image_size=size)
    for seed in range(3):
        episode(env, seed)
    warm = rss_mb()
    half = {}
    for seed in range(cycles):
        if seed == cycles // 2:
            half["cycles"] = rss_mb()
        episode(env, seed)
    cycled = rss_mb()
    env.close()
    for seed in range(makes):
        if seed == makes // 2:
            half["makes"] = rss_mb()
        other = gym.make(env_id, image_size=size)
        other.reset(seed=seed)
        other.close()
    made = rss_mb()
    return {
        "warm": warm,
        "cycled": cycled,
        "made": made,
        "cycle_growth": cycled - half.get("cycles", warm),
        "make_growth": made - half.get("makes", cycled),
        "s": time.perf_counter() - start,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "env_ids", nargs="*", default=[ids[0] for ids in spec.env_families().values()]
    )
    parser.add_argument("--cycles", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--makes", type=int, default=50)
    parser.add_argument("--size", type=int, default=64)
    args = parser.parse_args()
    print(
        f"{args.cycles} reset+{args.steps}-step cycles, then {args.makes} make/reset/close "
        f"rounds, {args.size} px; RSS in MB"
    )
    print(
        f"{'env':38s} {'warm':>7s} {'cycled':>7s} {'made':>7s}"
        f" {'2nd-half growth: cycles':>24s} {'makes':>6s} {'seconds':>8s}"
    )
    for env_id in args.env_ids:
        r = soak(env_id, args.cycles, args.steps, args.makes, args.size)
        print(
            f"{env_id.removeprefix('CrossFormer/'):38s} {r['warm']:7.1f} {r['cycled']:7.1f}"
            f" {r['made']:7.1f} {r['cycle_growth']:+24.1f} {r['make_growth']:+6.1f} {r['s']:8.1f}"
        )


if __name__ == "__main__":
    main()
