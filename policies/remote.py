"""The ``remote`` policy: a policy served over a websocket (``crossformer-bench serve``, or any
server speaking openpi's protocol), evaluated as if it ran here.

Each request carries the observation, the instruction as ``prompt`` (every request, as openpi's
servers read it), the task on an episode's first request and the ``crossformer_bench`` map the
protocol describes (``crossformer_bench/serve.py``). A reply's ``actions`` (``(k, action_dim)``
or one action) run whole before the next request. A dropped connection is reopened (up to
``retries`` times, with the episode's actions so far, so a server's copy of the episode catches
up); a server that does not answer within ``timeout`` seconds, refuses the request or stays
unreachable raises ``PolicyUnavailable``, which the runner records as a failed episode.
"""

from __future__ import annotations

import time
from contextlib import ExitStack
from typing import Any

import gymnasium as gym
import numpy as np
from websockets.exceptions import ConnectionClosed, InvalidURI, WebSocketException
from websockets.sync.client import ClientConnection, connect

from crossformer_bench.policies.base import Policy, PolicyUnavailable
from crossformer_bench.spec import LANGUAGE_INSTRUCTION
from crossformer_bench.wire import CONTROL, MAX_MESSAGE, WireError, packb, unpackb


def _check_url(url: str) -> str:
    if not str(url).startswith(("ws://", "wss://")):
        raise ValueError(f"remote policy url must start with ws:// or wss://, got {url!r}")
    return str(url)


def _read(ws: ClientConnection, url: str, timeout: float) -> Any:
    """The server's next message, decoded; ``PolicyUnavailable`` says why there is none."""
    try:
        message = ws.recv(timeout=timeout)
    except TimeoutError:
        raise PolicyUnavailable(
            f"the policy server at {url} did not answer within {timeout:g} s"
        ) from None
    if isinstance(message, str):
        raise PolicyUnavailable(f"the policy server at {url} refused: {message}")
    try:
        return unpackb(message)
    except WireError as e:
        raise PolicyUnavailable(f"the policy server at {url} sent garbage: {e}") from None


def _open(stack: ExitStack, url: str, timeout: float) -> tuple[ClientConnection, dict]:
    """Connect to ``url`` (the connection held by ``stack``) and read the metadata map a server
    sends first; on any failure ``stack`` is closed and ``PolicyUnavailable`` says why."""
    try:
        ws = stack.enter_context(
            connect(url, open_timeout=timeout, compression=None, max_size=MAX_MESSAGE)
        )
        metadata = _read(ws, url, timeout)
        if not isinstance(metadata, dict):
            raise PolicyUnavailable(f"{url} sent no metadata map on connect")
    except (OSError, TimeoutError, InvalidURI, WebSocketException) as e:
        stack.close()
        raise PolicyUnavailable(
            f"cannot reach the policy server at {url}: {type(e).__name__}: {e}"
        ) from None
    except PolicyUnavailable:
        stack.close()
        raise
    return ws, metadata


class RemotePolicy(Policy):
    """A policy behind ``url`` (``ws://host:port``); see the module docstring."""

    name = "remote"

    def __init__(self, env: gym.Env, url: str, timeout: float = 30.0, retries: int = 3):
        super().__init__(env)
        u = env.unwrapped
        self.url, self.timeout, self.retries = _check_url(url), float(timeout), int(retries)
        self.env_id = u.task_spec.id
        self.image_size = int(u.image_size[0])
        self._dim = int(np.prod(self.action_space.shape))
        self.metadata: dict[str, Any] | None = None
        self._ws: ClientConnection | None = None
        self._stack = ExitStack()
        self._episode: dict[str, Any] = {}
        self._ran: list[np.ndarray] = []
        self._start = False

    # ----- connection ------------------------------------------------------------------------
    def _connect(self) -> ClientConnection:
        ws, self.metadata = _open(self._stack, self.url, self.timeout)
        return ws

    # ----- policy ----------------------------------------------------------------------------
    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self._episode = {"task": task, "seed": 0 if seed is None else int(seed)}
        self._ran = []
        self._start = True

    def _request(self, observation: dict[str, Any], replay: bool) -> dict[str, Any]:
        ctrl: dict[str, Any] = {
            "env_id": self.env_id,
            "seed": self._episode.get("seed", 0),
            "image_size": self.image_size,
            "episode_start": self._start or replay,
        }
        request = {k: np.asarray(v) for k, v in observation.items()}
        task = self._episode.get("task", {})
        if task.get(LANGUAGE_INSTRUCTION):
            request["prompt"] = task[
                LANGUAGE_INSTRUCTION
            ]  # every request, as openpi's servers read it
        if ctrl["episode_start"]:
            request["task"] = task
            if replay and self._ran:
                ctrl["replay"] = np.asarray(self._ran, dtype=np.float32)
        request[CONTROL] = ctrl
        return request

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        for attempt in range(self.retries + 1):
            if self._ws is None:
                self._ws = self._connect()
            try:
                self._ws.send(packb(self._request(observation, replay=attempt > 0)))
                reply = _read(self._ws, self.url, self.timeout)
                break
            except (ConnectionClosed, OSError):
                self._close_ws()
                if attempt == self.retries:
                    raise PolicyUnavailable(
                        f"the connection to the policy server at {self.url} dropped "
                        f"{self.retries + 1} times"
                    ) from None
                time.sleep(min(2.0, 0.25 * 2**attempt))
            except PolicyUnavailable:
                self._close_ws()
                raise
        self._start = False
        actions = reply.get("actions") if isinstance(reply, dict) else None
        if not isinstance(actions, np.ndarray) or actions.size == 0:
            raise PolicyUnavailable(f"the policy server at {self.url} sent no 'actions' array")
        chunk = np.atleast_2d(actions).astype(np.float64)
        if chunk.ndim != 2 or chunk.shape[1] != self._dim:
            raise PolicyUnavailable(
                f"the policy server at {self.url} sent actions of shape {actions.shape}; this env "
                f"takes (k, {self._dim})"
            )
        self._ran.extend(np.clip(chunk, self.action_space.low, self.action_space.high))
        return chunk

    def _close_ws(self) -> None:
        try:
            self._stack.close()
        except Exception:  # the connection is already gone
            pass
        self._ws = None

    def close(self) -> None:
        self._close_ws()


def fetch_metadata(url: str, timeout: float = 10.0) -> dict[str, Any]:
    """Connect to ``url``, read the metadata a server sends on connect, disconnect."""
    with ExitStack() as stack:
        return _open(stack, _check_url(url), timeout)[1]
