"""Every policy behind one interface (``Policy``), and the registry the CLI reads."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from crossformer_bench.policies.base import ChunkExecutor, Policy
from crossformer_bench.policies.random_policy import RandomPolicy
from crossformer_bench.policies.scripted import ScriptedPolicy

POLICIES: dict[str, Callable[..., Policy]] = {
    "scripted": ScriptedPolicy,
    # Each env's reference expert (scripted, or the RL expert for Go1): the same policy.
    "expert": ScriptedPolicy,
    "random": RandomPolicy,
}


def make_policy(name: str, env: gym.Env, **kwargs) -> Policy:
    """Build the policy ``name`` for ``env``; an unknown name lists the valid ones."""
    try:
        factory = POLICIES[name]
    except KeyError:
        raise ValueError(
            f"unknown policy {name!r}; valid policies: {', '.join(POLICIES)}"
        ) from None
    return factory(env, **kwargs)


__all__ = ["POLICIES", "ChunkExecutor", "Policy", "make_policy"]
