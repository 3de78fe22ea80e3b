"""Every policy behind one interface (``Policy``), and the registries the CLI reads.

``POLICIES`` builds any policy for an env; ``LEARNED`` names the policies the shared trainer
(``crossformer-bench train``) can train, with their configs and model classes.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from crossformer_bench.policies.base import ChunkExecutor, Policy, PolicyUnavailable

_PKG = "crossformer_bench.policies"


def _import_path(path: str) -> Any:
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


class _Lazy(Mapping):
    """A name -> object mapping whose objects import on first use, so that a process that runs
    only the scripted or random policies (an evaluation worker, the CLI) never imports torch."""

    def __init__(self, build: Callable[[str], Any], names: Sequence[str]):
        self._build, self._names, self._done = build, tuple(names), {}

    def __getitem__(self, name: str) -> Any:
        if name not in self._names:
            raise KeyError(name)
        if name not in self._done:
            self._done[name] = self._build(name)
        return self._done[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


# The one registration point of each built-in policy: its factory's ``module:Class`` (what
# ``evaluate`` and ``serve`` build) and, for a trainable one, its model class in ``modeling.py``
# beside its ``configuration.py`` (what ``train`` builds; ``CONFIGS`` and ``get_config`` there).
_BUILT_IN: dict[str, tuple[str, str | None]] = {
    "scripted": ("scripted:ScriptedPolicy", None),
    # Each env's reference expert (scripted, or the RL expert for Go1): the same policy.
    "expert": ("scripted:ScriptedPolicy", None),
    "random": ("random_policy:RandomPolicy", None),
    # Blind floors: open-loop replay of an expert demo, and the expert's mean action.
    "replay": ("blind:ReplayPolicy", None),
    "mean-action": ("blind:MeanActionPolicy", None),
    "crossformer": ("crossformer.policy:CrossFormerPolicy", "CrossFormerModel"),
    # A proprio-only MLP: the small BC reference of the Go1 rows, a no-vision floor on ALOHA.
    "mlp": ("mlp.policy:MLPPolicy", "MLPModel"),
    # Conv behaviour cloning (FiLM conv encoder per view, action chunks): the fast small policy.
    "convbc": ("convbc.policy:ConvBCPolicy", "ConvBCModel"),
    # ACT (action chunking with transformers): the best prior method on ALOHA.
    "act": ("act.policy:ACTPolicy", "ACTModel"),
    # A ViNT-like navigation policy: the best prior method on LoCoBot and the Tello.
    "vint": ("vint.policy:ViNTPolicy", "ViNTModel"),
    # After Yang et al. 2024: navigation and manipulation in one aligned action space.
    "aligned": ("aligned.policy:AlignedPolicy", "AlignedModel"),
    # A policy served over a websocket (`crossformer-bench serve`, or an openpi-style server).
    "remote": ("remote:RemotePolicy", None),
}
POLICIES: Mapping[str, Callable[..., Policy]] = _Lazy(
    lambda name: _import_path(f"{_PKG}.{_BUILT_IN[name][0]}"), list(_BUILT_IN)
)


@dataclass(frozen=True)
class LearnedPolicy:
    """A trainable policy: its named configs and how to build its model from one."""

    name: str
    configs: tuple[str, ...]
    get_config: Callable[..., Any]
    build_model: Callable[[Any], Any]

    def parameter_count(self, config: Any) -> int:
        """The model's parameters at ``config``, built on torch's meta device (no memory)."""
        import torch

        with torch.device("meta"):
            return sum(p.numel() for p in self.build_model(config).parameters())


# The trainable policies' model classes, from their ``_BUILT_IN`` entries.
_TRAINABLE = {name: model for name, (_, model) in _BUILT_IN.items() if model is not None}


def _learned(name: str) -> LearnedPolicy:
    configuration = importlib.import_module(f"{_PKG}.{name}.configuration")
    model = _import_path(f"{_PKG}.{name}.modeling:{_TRAINABLE[name]}")
    return LearnedPolicy(name, tuple(configuration.CONFIGS), configuration.get_config, model)


LEARNED: Mapping[str, LearnedPolicy] = _Lazy(_learned, list(_TRAINABLE))


# Installed packages register policies under this entry-point group (``name = "pkg.mod:Factory"``).
ENTRY_POINT_GROUP = "crossformer_bench.policies"


class PolicyLoadError(ValueError):
    """A policy name that names nothing, a factory that does not import, or one that builds
    something other than a ``Policy``; the message names it."""


def _entry_points() -> dict[str, Any]:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _import_factory(path: str) -> Callable[..., Policy]:
    module_name, _, attr = path.partition(":")
    if not module_name or not attr:
        raise PolicyLoadError(f"policy {path!r}: a plugin is 'package.module:Factory'")
    if os.getcwd() not in sys.path:  # a module beside the user, as `python -m` would find it
        sys.path.insert(0, os.getcwd())
    try:
        obj = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except Exception as e:
        raise PolicyLoadError(f"policy {path!r} did not import: {type(e).__name__}: {e}") from e
    if not callable(obj):
        raise PolicyLoadError(f"policy {path!r} is a {type(obj).__name__}, not a factory")
    return obj


def _load_entry_point(ep: Any) -> tuple[Callable[..., Policy], str]:
    dist = ep.dist.name if ep.dist else "?"
    try:
        factory = ep.load()
    except Exception as e:
        raise PolicyLoadError(
            f"policy {ep.name!r} (entry point {ep.value} of {dist}) did not import: "
            f"{type(e).__name__}: {e}"
        ) from e
    return factory, f"entry point of {dist}"


def resolve_policy(name: str) -> tuple[Callable[..., Policy], str]:
    """The factory behind ``name`` and where it comes from: a built-in name, an installed
    package's entry point (group ``crossformer_bench.policies``), or ``package.module:Factory``."""
    if name in POLICIES:
        return POLICIES[name], "built in"
    if ":" in name:
        return _import_factory(name), "module path"
    eps = _entry_points()
    if name in eps:
        return _load_entry_point(eps[name])
    valid = [*POLICIES, *eps]
    raise PolicyLoadError(
        f"unknown policy {name!r}; valid policies: {', '.join(valid)}, or a plugin "
        "'package.module:Factory'"
    )


def available_policies() -> dict[str, tuple[Callable[..., Policy] | None, str]]:
    """Every named policy, built in and registered by installed packages, with its origin (an
    entry point that fails to import is listed with the error)."""
    out: dict[str, tuple[Callable[..., Policy] | None, str]] = {
        n: (f, "built in") for n, f in POLICIES.items()
    }
    for name, ep in _entry_points().items():
        if name in out:
            continue
        try:
            out[name] = _load_entry_point(ep)
        except PolicyLoadError as e:
            out[name] = (None, str(e))
    return out


def make_policy(name: str, env: gym.Env, **kwargs) -> Policy:
    """Build the policy ``name`` (see ``resolve_policy``) for ``env``; anything that is not a
    ``Policy`` is refused, naming the factory."""
    factory, _ = resolve_policy(name)
    policy = factory(env, **kwargs)
    if not isinstance(policy, Policy):
        raise PolicyLoadError(
            f"policy {name!r} built a {type(policy).__name__}, not a crossformer_bench Policy "
            "(subclass crossformer_bench.policies.Policy: reset(task, seed), act(obs))"
        )
    return policy


def get_learned(name: str) -> LearnedPolicy:
    """The trainable policy ``name``; an unknown name lists the valid ones."""
    try:
        return LEARNED[name]
    except KeyError:
        raise ValueError(
            f"unknown trainable policy {name!r}; valid: {', '.join(LEARNED)}"
        ) from None


__all__ = [
    "ENTRY_POINT_GROUP",
    "LEARNED",
    "POLICIES",
    "PolicyLoadError",
    "ChunkExecutor",
    "LearnedPolicy",
    "Policy",
    "PolicyUnavailable",
    "available_policies",
    "get_learned",
    "make_policy",
    "resolve_policy",
]
