"""The one policy interface every policy implements, and the executor that runs action chunks.

A policy predicts a chunk of actions ``(horizon, action_dim)`` for its embodiment's head.
``ChunkExecutor`` turns chunks into one action per env step, either receding-horizon (run the
first ``execute`` actions of each chunk, then ask again) or with ACT-style temporal ensembling
(ask every step, average the overlapping predictions for the current step).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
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

    def chunk_execution(self) -> dict[str, Any]:
        """``ChunkExecutor`` arguments for this policy's chunks; default: run each chunk whole."""
        return {"mode": "receding", "execute": None}

    def close(self) -> None:  # noqa: B027 - optional hook, most policies hold nothing
        """Release resources (models, renderers); the default holds none."""


class PolicyUnavailable(RuntimeError):
    """The policy cannot answer (a remote server that died, timed out or refused the request):
    the runner records the episode as failed, with this message, and goes on."""


class ChunkExecutor:
    """Serves one action per step from a policy's chunks.

    ``mode="receding"`` executes the first ``execute`` actions of each chunk (all of it when
    ``execute`` is None). ``mode="ensemble"`` queries the policy every step and averages every
    still-valid prediction for the current step with weights ``exp(-k * i)``, ``i = 0`` for the
    oldest prediction, as ACT does. Actions outside the action space are clipped to its bounds
    here, explicitly, and counted in ``clipped`` so a report can say how often a policy asked for
    more than the robot can do.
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
        self.clipped = 0

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self.reset_queue()
        self.policy.reset(task, seed=seed)

    def _chunk(self, observation: dict[str, Any]) -> np.ndarray:
        chunk = np.asarray(self.policy.act(observation), dtype=np.float64)
        if chunk.ndim != 2 or chunk.shape[0] < 1 or chunk.shape[1] != self._dim:
            raise ValueError(
                f"policy {self.policy.name!r} returned an action chunk of shape {chunk.shape}; "
                f"expected (horizon >= 1, {self._dim})"
            )
        return chunk

    def __call__(self, observation: dict[str, Any]) -> np.ndarray:
        if self.mode == "receding":
            if not self._queue:
                chunk = self._chunk(observation)
                n = len(chunk) if self.execute is None else min(self.execute, len(chunk))
                self._queue.extend(chunk[:n])
            action = self._queue.popleft()
        else:
            self._history.append((self._t, self._chunk(observation)))
            self._history = [(s, c) for s, c in self._history if self._t - s < len(c)]
            preds = np.asarray([c[self._t - s] for s, c in self._history])
            weights = np.exp(-self.ensemble_k * np.arange(len(preds)))
            action = weights @ preds / weights.sum()
        self._t += 1
        clipped = np.clip(action, self._low, self._high)
        if not np.array_equal(clipped, action):
            self.clipped += 1
        return clipped.astype(self.policy.action_space.dtype).reshape(
            self.policy.action_space.shape
        )

    def next_actions(self, observation: dict[str, Any]) -> np.ndarray:
        """Every action to run before the policy is queried again, shape ``(k, action_dim)``:
        the executed part of a new chunk (receding) or this step's action (ensemble). A policy
        server returns these, so its client runs them whole."""
        actions = [self(observation)]
        while self.mode == "receding" and self._queue:
            actions.append(self(observation))
        return np.stack(actions)
