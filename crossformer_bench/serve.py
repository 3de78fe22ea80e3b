"""``crossformer-bench serve``: any policy of the registry behind a websocket, in openpi's protocol.

On connect the server sends its metadata (``PolicyServer.metadata``). Each request is one
observation map (the env's observation keys, as numpy arrays) with a ``crossformer_bench`` map:
``env_id``, ``seed`` and ``image_size`` of the client's env and ``episode_start`` on an episode's
first request (then also ``task``, the reset's ``info["task"]``, and, after a reconnect, ``replay``:
the actions the episode has run so far). Each reply is ``{"actions": (k, action_dim) float32}``:
every action to run before the next request (the served policy's own chunk execution: a receding
chunk's executed part, one ensembled action), so the client runs them whole.

Each connection has its own session: an env of the client's id and image size (built once per
env id) for the policy's spaces, reset with the client's seed at each episode start. A policy that
reads simulation state (``Policy.reads_env_state``: the scripted experts) gets that env stepped
with the actions it returned, so its copy follows the client's episode exactly (the envs are
deterministic). A request the server cannot use (not msgpack, an unknown env, an observation of
the wrong shape) gets the reason as a text frame and the connection closes; the server keeps
serving. It binds to 127.0.0.1 unless told otherwise.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.server import Server, ServerConnection, serve

from crossformer_bench import __version__
from crossformer_bench.spec import ENVS
from crossformer_bench.wire import CONTROL, MAX_MESSAGE, WireError, packb, unpackb

log = logging.getLogger(__name__)

PROTOCOL_VERSION = 1
MIN_IMAGE, MAX_IMAGE = 8, 1024  # the image sizes a client may ask the server's env to render


class BadRequest(ValueError):
    """A request the session cannot serve; the message says why."""


class Session:
    """One connection's policies and envs, by env id, and its current episode."""

    def __init__(self, policy: str, kwargs: dict[str, Any], image_size: int | None = None):
        self.policy_name = policy
        self.kwargs = kwargs
        self.image_size = image_size
        self.slots: dict[tuple[str, int], tuple[gym.Env, Any]] = {}
        self.current: tuple[gym.Env, Any] | None = None
        self.done = False

    def _slot(self, env_id: str, image_size: int):
        from crossformer_bench.policies import make_policy
        from crossformer_bench.policies.base import ChunkExecutor

        key = (env_id, image_size)
        if key not in self.slots:
            if env_id not in ENVS or not ENVS[env_id].registered:
                raise BadRequest(f"unknown env id {env_id!r}")
            env = gym.make(env_id, image_size=image_size)
            policy = make_policy(self.policy_name, env, **self.kwargs)
            self.slots[key] = (env, ChunkExecutor(policy, **policy.chunk_execution()))
        return self.slots[key]

    def _start(self, ctrl: dict[str, Any], request: dict[str, Any]) -> None:
        try:
            env_id, seed = str(ctrl["env_id"]), int(ctrl["seed"])
            image_size = int(ctrl.get("image_size", 128))
        except (KeyError, TypeError, ValueError) as e:
            raise BadRequest(f"episode_start needs env_id, seed and image_size ({e})") from None
        if not MIN_IMAGE <= image_size <= MAX_IMAGE:
            raise BadRequest(f"image_size must be in [{MIN_IMAGE}, {MAX_IMAGE}], got {image_size}")
        if self.image_size is not None and image_size != self.image_size:
            raise BadRequest(
                f"this policy was trained at {self.image_size} px; the client's env renders "
                f"{image_size} px (evaluate with --image-size {self.image_size})"
            )
        env, executor = self.current = self._slot(env_id, image_size)
        obs, info = env.reset(seed=seed)
        task = request.get("task") or info["task"]
        executor.reset(task, seed=seed)
        self.done = False
        # After a reconnect: run the episode so far again, policy included, so both the env and
        # the policy's own state (history, queued actions, a script's phase) catch up.
        for action in np.asarray(ctrl.get("replay", np.zeros((0, 0))), dtype=np.float64):
            executor(obs)
            a = action.astype(env.action_space.dtype).reshape(env.action_space.shape)
            obs, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                raise BadRequest("replay: the episode ended before its actions did")

    def _follow(self, action: np.ndarray) -> None:
        """Step this session's env with an action the client ran (policies that read state)."""
        env, executor = self.current
        if executor.policy.reads_env_state and not self.done:
            a = np.asarray(action, dtype=env.action_space.dtype).reshape(env.action_space.shape)
            _, _, terminated, truncated, _ = env.step(a)
            self.done = terminated or truncated

    def handle(self, request: Any) -> dict[str, Any]:
        if not isinstance(request, dict) or not isinstance(request.get(CONTROL), dict):
            raise BadRequest(
                f"a request is an observation map with a {CONTROL!r} map (env_id, seed, "
                "image_size, episode_start): see crossformer_bench/serve.py"
            )
        ctrl = request[CONTROL]
        if ctrl.get("episode_start"):
            self._start(ctrl, request)
        if self.current is None:
            raise BadRequest("the first request of a connection must have episode_start")
        env, executor = self.current
        obs = {}
        for key, space in env.observation_space.spaces.items():
            value = request.get(key)
            if not isinstance(value, np.ndarray) or value.shape != space.shape:
                got = value.shape if isinstance(value, np.ndarray) else type(value).__name__
                raise BadRequest(f"observation {key!r}: expected an array {space.shape}, got {got}")
            obs[key] = value.astype(space.dtype, copy=False)
        actions = executor.next_actions(obs).astype(np.float32)
        return {"actions": actions}

    def after_reply(self, reply: dict[str, Any]) -> None:
        for action in reply["actions"]:
            self._follow(action)

    def close(self) -> None:
        for env, executor in self.slots.values():
            executor.policy.close()
            env.close()


class PolicyServer:
    """Serves ``policy`` (a registry name, with ``kwargs`` such as ``checkpoint``)."""

    def __init__(
        self,
        policy: str,
        kwargs: dict[str, Any] | None = None,
        host: str = "127.0.0.1",
        port: int = 8000,
        image_size: int | None = None,
    ):
        self.policy = policy
        self.image_size = image_size  # a checkpoint's training size: the only one served
        self.kwargs = {k: str(v) if isinstance(v, Path) else v for k, v in (kwargs or {}).items()}
        self.host, self.port = host, port
        self.server: Server | None = None

    @property
    def metadata(self) -> dict[str, Any]:
        return {
            "server": "crossformer-bench",
            "protocol_version": PROTOCOL_VERSION,
            "benchmark_version": __version__,
            "policy": self.policy,
            **{k: v for k, v in self.kwargs.items() if isinstance(v, str | int | float)},
            **({"image_size": self.image_size} if self.image_size else {}),
        }

    def _handler(self, ws: ServerConnection) -> None:
        session = Session(self.policy, self.kwargs, self.image_size)
        try:
            ws.send(packb(self.metadata))
            while True:
                message = ws.recv()
                t0 = time.perf_counter()
                try:
                    reply = session.handle(unpackb(message))
                except (WireError, BadRequest) as e:
                    log.warning("refused a request from %s: %s", ws.remote_address, e)
                    ws.send(f"crossformer-bench server: bad request: {e}")
                    ws.close(1008, "bad request; the reason is in the previous frame")
                    return
                reply["server_timing"] = {"infer_ms": 1000 * (time.perf_counter() - t0)}
                ws.send(packb(reply))
                session.after_reply(reply)
        except ConnectionClosed:
            pass
        except Exception as e:  # a policy that raised: say why, keep serving other clients
            log.exception("policy error")
            try:
                ws.send(f"crossformer-bench server: policy error: {type(e).__name__}: {e}")
                ws.close(1011, "policy error; the reason is in the previous frame")
            except ConnectionClosed:
                pass
        finally:
            session.close()

    def start(self) -> PolicyServer:
        """Bind (port 0 picks a free port, then in ``self.port``); ``serve_forever`` serves."""
        self.server = serve(
            self._handler, self.host, self.port, compression=None, max_size=MAX_MESSAGE
        )
        self.port = self.server.socket.getsockname()[1]
        return self

    def serve_forever(self) -> None:
        if self.server is None:
            self.start()
        self.server.serve_forever()

    def shutdown(self) -> None:
        if self.server is not None:
            self.server.shutdown()
