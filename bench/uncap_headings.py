"""Where ALOHA-Uncap is lost: success by the pen's starting heading, beside the demos' headings.

Usage: ``python bench/uncap_headings.py [--data data/aloha_sim] [--max-episodes N] RUN ...``.
Each RUN is an evaluation folder (its ``episodes.jsonl``); every Uncap episode's seed is reset
again to read the pen's heading (the env draws it uniform in [-0.7, 0.7] rad, 0 pointing the cap
at the right arm), and one line a run prints successes / episodes per heading bin. The last line
counts the training demos of ``--data`` in the same bins.

Why: the reference learner's Uncap failures all had headings above +0.35 rad, and the project's
conv BC and ACT lose the same bin (docs/LEARNERS.md); a bin the demos barely cover is a data
problem that no model change fixes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import crossformer_bench.envs  # noqa: F401  (registers the envs)
from crossformer_bench.data.format import open_shard, read_manifest
from crossformer_bench.evaluation.runner import read_episodes

UNCAP = "CrossFormer/ALOHA-Uncap-v0"
BINS = np.array([-0.7, -0.35, 0.0, 0.35, 0.7])


def heading(env, seed: int) -> float:
    """The pen's yaw (rad) after ``reset(seed)``."""
    env.reset(seed=seed)
    return env.unwrapped.body_yaw("pen")


def by_bin(headings, scores) -> list[tuple[float, int]]:
    """(successes, episodes) per heading bin of ``BINS``."""
    idx = np.clip(np.digitize(headings, BINS) - 1, 0, len(BINS) - 2)
    scores = np.asarray(scores, dtype=float)
    return [(scores[idx == b].sum(), int((idx == b).sum())) for b in range(len(BINS) - 1)]


def demo_seeds(root: Path) -> list[int]:
    seeds = []
    for shard in read_manifest(root)["shards"]:
        with open_shard(root / shard["file"]) as f:
            groups = f["data"].values()
            seeds += [int(g.attrs["seed"]) for g in groups if g.attrs["env_id"] == UNCAP]
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="evaluation folders")
    parser.add_argument("--data", type=Path, default=Path("data/aloha_sim"))
    parser.add_argument("--max-episodes", type=int, default=None)
    args = parser.parse_args()
    env = gym.make(UNCAP, image_size=16)
    labels = " | ".join(f"[{lo:+.2f}, {hi:+.2f})" for lo, hi in zip(BINS, BINS[1:], strict=False))
    print(f"pen heading (rad): {labels}")
    for run in args.runs:
        episodes, _ = read_episodes(run / "episodes.jsonl")
        episodes = [e for e in episodes if e["env_id"] == UNCAP][: args.max_episodes]
        h = [heading(env, int(e["seed"])) for e in episodes]
        cells = " | ".join(f"{s:.0f}/{n}" for s, n in by_bin(h, [e["score"] for e in episodes]))
        print(f"{run}: {cells}")
    seeds = demo_seeds(args.data)[: args.max_episodes]
    counts = by_bin([heading(env, s) for s in seeds], np.zeros(len(seeds)))
    print(f"demos in {args.data}: " + " | ".join(str(n) for _, n in counts))
    env.close()


if __name__ == "__main__":
    main()
