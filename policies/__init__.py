"""Every policy behind one interface (``Policy``), and the registries the CLI reads.

``POLICIES`` builds any policy for an env; ``LEARNED`` names the policies the shared trainer
(``crossformer-bench train``) can train, with their configs and model classes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from crossformer_bench.policies.base import ChunkExecutor, Policy
from crossformer_bench.policies.blind import MeanActionPolicy, ReplayPolicy
from crossformer_bench.policies.crossformer.configuration import CONFIGS as CROSSFORMER_CONFIGS
from crossformer_bench.policies.crossformer.configuration import get_config as crossformer_config
from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
from crossformer_bench.policies.crossformer.policy import CrossFormerPolicy
from crossformer_bench.policies.random_policy import RandomPolicy
from crossformer_bench.policies.scripted import ScriptedPolicy

POLICIES: dict[str, Callable[..., Policy]] = {
    "scripted": ScriptedPolicy,
    # Each env's reference expert (scripted, or the RL expert for Go1): the same policy.
    "expert": ScriptedPolicy,
    "random": RandomPolicy,
    # Blind floors: open-loop replay of an expert demo, and the expert's mean action.
    "replay": ReplayPolicy,
    "mean-action": MeanActionPolicy,
    "crossformer": CrossFormerPolicy,
}


@dataclass(frozen=True)
class LearnedPolicy:
    """A trainable policy: its named configs and how to build its model from one."""

    name: str
    configs: tuple[str, ...]
    get_config: Callable[..., Any]
    build_model: Callable[[Any], Any]


LEARNED: dict[str, LearnedPolicy] = {
    "crossformer": LearnedPolicy(
        "crossformer", tuple(CROSSFORMER_CONFIGS), crossformer_config, CrossFormerModel
    ),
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


def get_learned(name: str) -> LearnedPolicy:
    """The trainable policy ``name``; an unknown name lists the valid ones."""
    try:
        return LEARNED[name]
    except KeyError:
        raise ValueError(
            f"unknown trainable policy {name!r}; valid: {', '.join(LEARNED)}"
        ) from None


__all__ = [
    "LEARNED",
    "POLICIES",
    "ChunkExecutor",
    "LearnedPolicy",
    "Policy",
    "get_learned",
    "make_policy",
]
