"""Latency in the loop: the world keeps moving while the policy computes.

The paper's robots ran their policies in real time; a simulation that pauses the world for every
forward pass scores a slow policy as well as a fast one. ``LatencyExecutor`` runs a policy's
chunks as a robot would with an inference latency of ``L`` control steps (``latency_ms / dt`` at
the row's control rate, or the forward pass's measured time):

- a query made on step ``t``'s observation answers at ``t + L``; until then the actions already
  queued run (the rest of the previous chunk), and where none is left the robot idles: ``idle
  (last)``, the env's ``idle_action`` (the last command for joint targets and velocities, no
  motion for delta commands);
- the answer's first ``floor(L)`` actions were meant for steps that have passed and are dropped
  (real-time chunking: the chunk's action ``i`` is for step ``t + i``); where ``L`` ends inside a
  control step, the previous action runs for that share of the step's physics substeps and the
  new one for the rest (``held()``, which the env applies: ``envs.base`` ``hold_action``);
- receding: the next query starts while ``floor(L)`` queued actions are left, so its answer lands
  as the queue runs out; ensemble: a query starts as soon as the previous one has answered, and
  each step averages the predictions that have arrived;
- one query is in flight at a time, and the first of an episode is free (the robot starts when
  its first command arrives), so ``L = 0`` runs exactly as ``ChunkExecutor``.

With a fixed ``latency_ms`` everything is deterministic; ``measured`` uses the wall time of each
forward pass (``push(chunk, seconds)``) and so depends on the machine, which the run records.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np

from crossformer_bench.policies.base import ChunkExecutor, Policy

MEASURED = "measured"


class LatencyExecutor(ChunkExecutor):
    """A ``ChunkExecutor`` with ``latency_ms`` (or ``MEASURED``) of inference latency at a
    control period of ``dt`` seconds split into ``substeps`` physics substeps."""

    def __init__(
        self,
        policy: Policy,
        latency_ms: float | str,
        dt: float,
        substeps: int = 1,
        mode: str = "receding",
        execute: int | None = None,
        ensemble_k: float = 0.01,
        idle: Callable[[np.ndarray], np.ndarray] | None = None,
    ):
        if latency_ms != MEASURED and not (
            isinstance(latency_ms, int | float) and math.isfinite(latency_ms) and latency_ms >= 0
        ):
            raise ValueError(
                f"latency_ms must be a number >= 0 or {MEASURED!r}, got {latency_ms!r}"
            )
        if dt <= 0 or substeps < 1:
            raise ValueError(f"dt must be > 0 and substeps >= 1, got {dt}, {substeps}")
        self.latency_ms, self.dt, self.substeps = latency_ms, dt, substeps
        self.idle = idle or (lambda last: last)
        super().__init__(policy, mode, execute, ensemble_k)

    def reset_queue(self) -> None:
        super().reset_queue()
        self._pending: tuple[int, int, np.ndarray, int] | None = None
        self._last: np.ndarray | None = None
        self._hold: tuple[np.ndarray, int] | None = None
        self._estimate = 0.0 if self.latency_ms == MEASURED else self.latency_ms / 1000 / self.dt
        self.latencies_ms: list[float] = []

    def _steps(self, seconds: float | None) -> float:
        if self.latency_ms != MEASURED:
            return self.latency_ms / 1000 / self.dt
        if seconds is None:
            raise ValueError("a measured latency needs push(chunk, seconds)")
        self._estimate = seconds / self.dt
        return self._estimate

    def needs_query(self) -> bool:
        self._due()
        if self._pending is not None:
            return False
        if self.mode == "ensemble":
            return True
        lead = math.floor(self._estimate) if self._last is not None else 0
        return len(self._queue) <= lead

    def push(self, chunk: np.ndarray, seconds: float | None = None) -> None:
        chunk = self._checked(chunk)
        self._due()
        if self._pending is not None:
            raise RuntimeError("a query is still in flight: one at a time (see needs_query)")
        steps = self._steps(seconds)
        if self._last is None:
            steps = 0.0  # the first command of an episode: the world waits for it
        self.latencies_ms.append(steps * self.dt * 1000)
        whole = math.floor(steps)
        part = round((steps - whole) * self.substeps)
        if part == self.substeps:
            whole, part = whole + 1, 0
        self._pending = (self._t + whole, part, chunk, self._t)
        self._pushed = True

    def _due(self) -> None:
        """Take in an answer due at the very start of this step (no substep share of the old
        action left), so the step's query and action see it."""
        if self._pending is not None and self._pending[0] == self._t and self._pending[1] == 0:
            self._arrive()

    def _arrive(self) -> int:
        """Take in the answer due this step, if any; the substeps the old action still runs."""
        if self._pending is None or self._pending[0] != self._t:
            return 0
        _, part, chunk, asked = self._pending
        self._pending = None
        if self.mode == "receding":
            start = min(self._t - asked, len(chunk) - 1)
            stop = max(len(chunk) if self.execute is None else self.execute, start + 1)
            self._queue = deque(chunk[start:stop])
        else:
            self._history.append((asked, chunk))
        return part

    def _planned(self) -> np.ndarray | None:
        """This step's action from what has arrived, without taking it; None where nothing has."""
        if self.mode == "receding":
            return self._queue[0] if self._queue else None
        self._history = [(s, c) for s, c in self._history if self._t - s < len(c)]
        return self._ensembled() if self._history else None

    def next_action(self) -> np.ndarray:
        if self.needs_query() and not self._pushed:
            raise RuntimeError("the executor needs a chunk this step: push one first")
        self._pushed = False
        before = self._planned()
        old = before if before is not None or self._last is None else self.idle(self._last)
        part = self._arrive()
        action = self._planned()
        if action is None:
            action = old
        elif self.mode == "receding":
            self._queue.popleft()
        if part and old is not None:
            self._hold = (self._typed(np.clip(old, self._low, self._high)), part)
        else:
            self._hold = None
        self._last = action
        self._t += 1
        return self._emit(action)

    def held(self) -> tuple[np.ndarray, int] | None:
        return self._hold
