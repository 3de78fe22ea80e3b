"""Digests of whole rollouts, to show that a speed change left every episode as it was.

    python bench/rollout_digests.py --out before.json [ENV_ID ...]    # on the old tree
    python bench/rollout_digests.py --compare before.json [ENV_ID ...]  # on the new one

For each env: the reference expert on seeds 0 and 1, the expert with action noise 0.2 on seed 2
(the data generators' kind of episode) and seeded uniform-random actions on seed 3 (a learned
policy's kind: arbitrary rotations and gripper commands), each to its end or ``--max-steps``. A
digest hashes every action, every observation array (pixels included), reward, termination flag,
numeric ``info`` entry and the final ``qpos``/``qvel``, so any changed bit of any step shows.
``--compare`` prints the cases that differ and exits 1 if any does.

``bench/results/rollout_digests.json`` holds this tree's digests from a Zen 5 EPYC (numpy on
OpenBLAS's Haswell kernels, as the package pins them): ``--compare`` it on another CPU to see
whether that CPU's rollouts are the same (docs/REPRODUCIBILITY.md).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

# First: it registers the envs and pins numpy's BLAS kernels before numpy loads (kernels.py), so
# that digests from two CPUs compare.
import crossformer_bench  # noqa: F401

# isort: split
import gymnasium as gym
import numpy as np
from tqdm import tqdm

from crossformer_bench import spec
from crossformer_bench.policies.scripted import ScriptedPolicy

CASES = (("expert", 0, 0.0), ("expert", 1, 0.0), ("noisy", 2, 0.2), ("random", 3, None))


def _feed(h, value) -> None:
    if isinstance(value, dict):
        for k in sorted(value):
            h.update(str(k).encode())
            _feed(h, value[k])
    elif isinstance(value, list | tuple):
        for v in value:
            _feed(h, v)
    elif isinstance(value, str):
        h.update(value.encode())
    elif isinstance(value, np.ndarray | np.generic | bool | int | float):
        h.update(np.ascontiguousarray(value).tobytes())


def rollout_digest(env_id: str, seed: int, noise: float | None, max_steps: int, size: int):
    """(digest, steps, success) of one episode; ``noise`` None runs seeded random actions."""
    env = gym.make(env_id, image_size=size)
    try:
        obs, info = env.reset(seed=seed)
        policy = None if noise is None else ScriptedPolicy(env, noise=noise)
        if policy is not None:
            policy.reset(info["task"], seed=seed)
        rng = np.random.default_rng(seed)
        space = env.action_space
        h = hashlib.sha256()
        _feed(h, obs)
        steps, success = 0, False
        while steps < max_steps:
            if policy is None:
                action = rng.uniform(space.low, space.high).astype(space.dtype)
            else:
                action = policy.act(obs)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            steps += 1
            success = success or bool(info.get("is_success", False))
            _feed(h, np.asarray(action))
            _feed(h, obs)
            _feed(h, {k: v for k, v in info.items() if k != "task"})
            _feed(h, np.array([reward, terminated, truncated], dtype=np.float64))
            if terminated or truncated:
                break
        data = env.unwrapped.data
        _feed(h, data.qpos)
        _feed(h, data.qvel)
        return h.hexdigest(), steps, success
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=spec.registered_env_ids())
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", type=Path, help="write the digests to this JSON file")
    what.add_argument("--compare", type=Path, help="compare with digests written earlier")
    parser.add_argument("--max-steps", type=int, default=400)
    parser.add_argument("--size", type=int, default=64, help="camera image size (px)")
    args = parser.parse_args()

    digests = {}
    jobs = [(e, c) for e in args.env_ids for c in CASES]
    for env_id, (kind, seed, noise) in tqdm(jobs, desc="rollouts"):
        d, steps, success = rollout_digest(env_id, seed, noise, args.max_steps, args.size)
        digests[f"{env_id} {kind} seed {seed}"] = {"digest": d, "steps": steps, "success": success}

    if args.out:
        args.out.write_text(json.dumps(digests, indent=1) + "\n")
        print(f"{len(digests)} rollouts -> {args.out}")
        return
    before = json.loads(args.compare.read_text())
    changed = [k for k, v in digests.items() if before.get(k) != v]
    missing = [k for k in digests if k not in before]
    for k in changed:
        print(f"differs: {k}: {before.get(k)} -> {digests[k]}")
    print(
        f"{len(digests) - len(changed)} of {len(digests)} rollouts identical"
        + (f" ({len(missing)} not in {args.compare})" if missing else "")
    )
    sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
