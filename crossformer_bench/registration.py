"""Registers the env table of ``spec.ENVS`` with Gymnasium (once per process)."""

from __future__ import annotations

import gymnasium as gym

from crossformer_bench.spec import ENVS


def register_envs() -> None:
    """Register every env of the spec that has an entry point; idempotent."""
    for spec in ENVS.values():
        if spec.entry_point is None or spec.id in gym.registry:
            continue
        gym.register(
            id=spec.id,
            entry_point=spec.entry_point,
            max_episode_steps=spec.max_episode_steps,
            disable_env_checker=False,
        )
