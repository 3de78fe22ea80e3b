"""The one policy interface every policy implements, and the executor that runs action chunks.

A policy predicts a chunk of actions ``(horizon, action_dim)`` for its embodiment's head.
``ChunkExecutor`` turns chunks into one action per env step, either receding-horizon (run the
first ``execute`` actions of each chunk, then ask again) or with ACT-style temporal ensembling
(ask every step, average the overlapping predictions for the current step).

A policy object holds one env's state (history, task); ``act_batch`` asks the policies of
several envs at once, in one call of a class's ``Policy.act_batch`` for those that share a
``batch_key`` (a learned policy: one model forward for all of them), so a loop stepping K envs
runs its model at batch K.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Hashable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np


class Policy(ABC):
    """A policy for one env: ``reset(task)`` at the start of an episode, then ``act(obs)``.

    ``task`` is the dict the env returns as ``info["task"]`` at reset (``language_instruction``
    and/or goal images keyed like the observation images). ``act`` returns a float array of shape
    ``(horizon, action_dim)`` with ``horizon >= 1``.
    """

    name: str = "policy"
    # True for a policy that reads the env's simulation state (the scripted experts), not only
    # the observation: a policy server then mirrors the client's episode in an env of its own.
    reads_env_state: bool = False

    def __init__(self, env: gym.Env):
        self.action_space = env.action_space

    @abstractmethod
    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        """Start an episode conditioned on ``task``; ``seed`` makes stochastic policies repeat."""

    @abstractmethod
    def act(self, observation: dict[str, Any]) -> np.ndarray:
        """Return the next action chunk, shape ``(horizon, action_dim)``."""

    def observe(self, observation: dict[str, Any]) -> None:  # noqa: B027 - optional hook
        """Take in the observation of a step that asks no chunk (receding-horizon execution
        runs a queued action): a policy with an observation history keeps it, so its frames
        stay one step apart, as in training. The default ignores it."""

    def batch_key(self) -> Hashable | None:
        """Policies (of one class) with the same key answer together in one ``act_batch`` call,
        e.g. those sharing a model and a head; None, the default, never batches this one."""
        return None

    @classmethod
    def act_batch(
        cls, policies: Sequence[Policy], observations: Sequence[dict[str, Any]]
    ) -> list[np.ndarray]:
        """``policies[i].act(observations[i])`` for every i, as one call: each policy is one
        env's, with its own state. The module's ``act_batch`` calls this with policies of this
        class sharing one ``batch_key``; the default loops over ``act``, and a learned policy
        overrides it to run one forward pass for all of them."""
        return [p.act(o) for p, o in zip(policies, observations, strict=True)]

    def chunk_execution(self) -> dict[str, Any]:
        """``ChunkExecutor`` arguments for this policy's chunks; default: run each chunk whole."""
        return {"mode": "receding", "execute": None}

    def close(self) -> None:  # noqa: B027 - optional hook, most policies hold nothing
        """Release resources (models, renderers); the default holds none."""


class PolicyUnavailable(RuntimeError):
    """The policy cannot answer (a remote server that died, timed out or refused the request):
    the runner records the episode as failed, with this message, and goes on."""


def act_batch(
    policies: Sequence[Policy],
    observations: Sequence[dict[str, Any]],
    errors: type[Exception] | tuple[type[Exception], ...] = (),
) -> list[np.ndarray | Exception]:
    """Each policy's ``act`` on its observation (one env each), the same chunks as calling them
    one at a time: policies of one class sharing a ``batch_key`` answer in one call of their
    class's ``act_batch`` (one model forward for a learned policy), the others one by one.

    An exception of a type in ``errors`` raised for a policy is returned in its place (for every
    policy of its group) instead of raised, so one unreachable remote policy fails one env.
    """
    if len(policies) != len(observations):
        raise ValueError(f"{len(policies)} policies but {len(observations)} observations")
    out: list[Any] = [None] * len(policies)
    groups: dict[tuple[type[Policy], Hashable], list[int]] = {}
    for i, policy in enumerate(policies):
        key = policy.batch_key()
        # A policy that does not batch is a group of its own, answered by its ``act``.
        group = (type(policy), ("alone", i) if key is None else ("key", key))
        groups.setdefault(group, []).append(i)
    for (cls, (kind, _)), index in groups.items():
        try:
            if kind == "alone":
                chunks = [policies[index[0]].act(observations[index[0]])]
            else:
                chunks = cls.act_batch(
                    [policies[i] for i in index], [observations[i] for i in index]
                )
        except errors as e:
            chunks = [e] * len(index)
        for i, chunk in zip(index, chunks, strict=True):
            out[i] = chunk
    return out


class ChunkExecutor:
    """Serves one action per step from a policy's chunks.

    ``mode="receding"`` executes the first ``execute`` actions of each chunk (all of it when
    ``execute`` is None). ``mode="ensemble"`` queries the policy every step and averages every
    still-valid prediction for the current step with weights ``exp(-k * i)``, ``i = 0`` for the
    oldest prediction, as ACT does. Actions outside the action space are clipped to its bounds
    here, explicitly, and counted in ``clipped`` so a report can say how often a policy asked for
    more than the robot can do.

    Called with an observation it queries the policy when it needs to and returns the action.
    A loop over several envs asks each executor ``needs_query()``, computes the chunks of those
    that do in one ``act_batch`` call, ``push``es them, then takes every ``next_action()``.
    """

    def __init__(
        self,
        policy: Policy,
        mode: str = "receding",
        execute: int | None = None,
        ensemble_k: float = 0.01,
    ):
        if mode not in ("receding", "ensemble"):
            raise ValueError(f"mode must be 'receding' or 'ensemble', got {mode!r}")
        if execute is not None and execute < 1:
            raise ValueError(f"execute must be >= 1 or None, got {execute}")
        self.policy = policy
        self.mode = mode
        self.execute = execute
        self.ensemble_k = ensemble_k
        space = policy.action_space
        self._low = np.asarray(space.low, dtype=np.float64)
        self._high = np.asarray(space.high, dtype=np.float64)
        self._dim = int(np.prod(space.shape))
        self.reset_queue()

    def reset_queue(self) -> None:
        self._queue: deque[np.ndarray] = deque()
        self._history: list[tuple[int, np.ndarray]] = []
        self._t = 0
        self._pushed = False
        self.clipped = 0

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self.reset_queue()
        self.policy.reset(task, seed=seed)

    def needs_query(self) -> bool:
        """Whether this step's action needs a new chunk from the policy (``push`` it before
        ``next_action``): receding when the queue is empty, ensemble every step."""
        return self.mode == "ensemble" or not self._queue

    def _checked(self, chunk: np.ndarray) -> np.ndarray:
        chunk = np.asarray(chunk, dtype=np.float64)
        if chunk.ndim != 2 or chunk.shape[0] < 1 or chunk.shape[1] != self._dim:
            raise ValueError(
                f"policy {self.policy.name!r} returned an action chunk of shape {chunk.shape}; "
                f"expected (horizon >= 1, {self._dim})"
            )
        return chunk

    def push(self, chunk: np.ndarray, seconds: float | None = None) -> None:
        """Take in the policy's chunk for this step's observation: from ``policy.act`` here, or
        computed outside (a batched call for several envs' executors). ``seconds``, how long
        the call took, matters only to an executor that models latency."""
        chunk = self._checked(chunk)
        if self.mode == "receding":
            n = len(chunk) if self.execute is None else min(self.execute, len(chunk))
            self._queue.extend(chunk[:n])
        else:
            self._history.append((self._t, chunk))
        self._pushed = True

    def next_action(self) -> np.ndarray:
        """This step's action from the chunks pushed so far, clipped; moves on one step."""
        if self.needs_query() and not self._pushed:
            raise RuntimeError("the executor needs a chunk this step: push one first")
        self._pushed = False
        if self.mode == "receding":
            action = self._queue.popleft()
        else:
            self._history = [(s, c) for s, c in self._history if self._t - s < len(c)]
            action = self._ensembled()
        self._t += 1
        return self._emit(action)

    def _ensembled(self) -> np.ndarray:
        """The weighted mean of every prediction in ``_history`` for step ``_t`` (valid ones)."""
        preds = np.asarray([c[self._t - s] for s, c in self._history])
        weights = np.exp(-self.ensemble_k * np.arange(len(preds)))
        return weights @ preds / weights.sum()

    def _emit(self, action: np.ndarray) -> np.ndarray:
        """``action`` clipped to the action space (counted in ``clipped``), in its dtype."""
        clipped = np.clip(action, self._low, self._high)
        if not np.array_equal(clipped, action):
            self.clipped += 1
        return self._typed(clipped)

    def _typed(self, action: np.ndarray) -> np.ndarray:
        space = self.policy.action_space
        return action.astype(space.dtype).reshape(space.shape)

    def held(self) -> tuple[np.ndarray, int] | None:
        """The action that keeps running for the first substeps of this step, and how many,
        where a chunk arrived mid-step (``LatencyExecutor``); None here."""
        return None

    def __call__(self, observation: dict[str, Any]) -> np.ndarray:
        """This step's action, asking the policy for a chunk when one is needed (else showing it
        the observation: ``Policy.observe``)."""
        if self.needs_query():
            self.push(self.policy.act(observation))
        else:
            self.policy.observe(observation)
        return self.next_action()

    def next_actions(self, observation: dict[str, Any]) -> np.ndarray:
        """Every action to run before the policy is queried again, shape ``(k, action_dim)``:
        the executed part of a new chunk (receding) or this step's action (ensemble). A policy
        server returns these, so its client runs them whole (and the policy sees only the
        observations it is queried with)."""
        actions = [self(observation)]
        while self.mode == "receding" and self._queue:
            actions.append(self.next_action())
        return np.stack(actions)
