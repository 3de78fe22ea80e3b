"""Plumbing shared by every MuJoCo env: seeding, headless rendering, action checks, divergence.

Subclasses fill small hooks (``_reset_scene``, ``_apply_action``, ``_observe``, ``_evaluate``)
and never touch ``reset``/``step`` themselves, so every env checks actions, reports failures and
renders the same way.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import weakref
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from crossformer_bench.spec import ENVS, EnvSpec

# Envs holding renderers, so a fork can release every GL context first (see _release_gl).
_RENDERING: weakref.WeakSet = weakref.WeakSet()

# Renderers of envs that were garbage-collected in a thread other than the one that rendered
# with them, by that thread's id: each waits there for its own thread to free it (see __del__).
_ORPHANS: dict[int, list[mujoco.Renderer]] = {}
_ORPHANS_LOCK = threading.Lock()


def _free_orphans(every_thread: bool = False) -> None:
    """Free the orphaned renderers that belong to the calling thread (or, before a fork, when
    no other thread renders on, every thread's)."""
    if not _ORPHANS:
        return
    with _ORPHANS_LOCK:
        if every_thread:
            orphans = [r for rs in _ORPHANS.values() for r in rs]
            _ORPHANS.clear()
        else:
            orphans = _ORPHANS.pop(threading.get_ident(), [])
    for renderer in orphans:
        renderer.close()


def _release_gl() -> None:
    """Before a fork: close every env's renderers and terminate MuJoCo's EGL display.

    A GL context (and Mesa's render threads behind it) does not survive a fork: a child that
    reuses the inherited EGL display hangs in its first render, which is what a user gets from
    ``AsyncVectorEnv`` (fork on Linux) after looking at one env. With nothing open at the fork,
    the child initialises its own display, and the parent reopens its renderers on the next
    render (same pixels: rendering is stateless).
    """
    for env in list(_RENDERING):
        env.close_renderers()
    _free_orphans(every_thread=True)
    egl = sys.modules.get("mujoco.egl")
    if egl is not None and getattr(egl, "EGL_DISPLAY", None) is not None:
        egl._terminate_display()


os.register_at_fork(before=_release_gl)

# MuJoCo warnings that mean the simulation state can no longer be trusted.
_DIVERGENCE_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (MuJoCo reset the state)",
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad qpos",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad qvel",
}


@dataclass
class Evaluation:
    """What a task's ``_evaluate`` reports after each control step.

    ``score`` is the task metric of the spec (1/0 for success tasks, a fraction for navigation).
    ``reward_terms`` are added up into the step reward and reported as ``info["reward_<term>"]``.
    """

    success: bool
    score: float
    reward_terms: dict[str, float] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)


def fast_render_quality(model: mujoco.MjModel, width: int, height: int) -> None:
    """No shadows and no multisampling (15-25x faster on a software renderer), and an offscreen
    buffer large enough for the requested images."""
    model.vis.quality.shadowsize = 0
    model.vis.quality.offsamples = 0
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)


class MujocoTaskEnv(gym.Env):
    """Base of every env of the benchmark.

    Subclasses set ``env_id`` (a key of ``spec.ENVS``) and implement the hooks. The base:

    - builds the image observation spaces from the embodiment's cameras at ``image_size``;
    - seeds ``self.np_random`` in ``reset`` and hands it to ``_reset_scene``, so ``reset(seed=s)``
      gives the same episode, pixels included, in this process or another;
    - checks every action: wrong shape, non-float dtype, NaN/inf or values outside the declared
      bounds raise ``ValueError`` naming the problem;
    - steps physics ``n_substeps`` times a control step (the spec's control rate) and ends the
      episode as truncated, with ``info["diverged"]`` saying why, when the state turns
      non-finite or MuJoCo warns;
    - reports ``info["is_success"]``, ``info["score"]`` (the task metric) and the reward terms.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}
    env_id: str = ""

    def __init__(
        self,
        model: mujoco.MjModel,
        image_size: tuple[int, int] | int = 128,
        render_mode: str | None = None,
        render_size: tuple[int, int] | int | None = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.task_spec: EnvSpec = ENVS[self.env_id]
        self.image_size = _hw(image_size, "image_size")
        self.render_size = _hw(render_size or image_size, "render_size")
        self.render_mode = render_mode
        self.model = model
        self.data = mujoco.MjData(model)
        # One control step at the spec's rate: the timestep must divide it.
        self.n_substeps = round(1.0 / (self.task_spec.control_hz * model.opt.timestep))
        self.dt = self.model.opt.timestep * self.n_substeps
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        h, w = self.image_size
        rh, rw = self.render_size
        fast_render_quality(model, max(w, rw), max(h, rh))
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._gl_thread: int | None = None  # the thread whose GL calls the renderers are
        self.cameras: dict[str, str] = dict(self.camera_names())
        self.observation_space = spaces.Dict(
            {key: spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8) for key in self.cameras}
            | self._extra_observation_spaces()
        )
        self.action_space = self._make_action_space()
        self._action_bounds: tuple[spaces.Box, np.ndarray, np.ndarray] | None = None
        self._task: dict[str, Any] = {}
        self._steps = 0
        self._success_ever = False
        self._held: tuple[np.ndarray, int] | None = None
        self.requested_variant: str | None = None
        self.variant: str | None = None

    # ----- hooks -----------------------------------------------------------------------------
    def camera_names(self) -> dict[str, str]:
        """Map observation key -> MJCF camera name."""
        raise NotImplementedError

    def _extra_observation_spaces(self) -> dict[str, spaces.Space]:
        """Non-image observation entries (proprio); none by default."""
        return {}

    def _make_action_space(self) -> spaces.Box:
        raise NotImplementedError

    def _reset_scene(self, rng: np.random.Generator) -> dict[str, Any]:
        """Lay out a new episode from ``rng`` on a freshly reset ``self.data``; return the task
        dict (``language_instruction`` and/or goal images)."""
        raise NotImplementedError

    def _apply_action(self, action: np.ndarray) -> None:
        """Turn a checked action into actuator controls for the coming control step."""
        raise NotImplementedError

    def _after_substep(self) -> None:
        """Called after every physics substep (e.g. to track contacts); nothing by default."""

    def _observe_extra(self) -> dict[str, Any]:
        return {}

    def _evaluate(self) -> Evaluation:
        raise NotImplementedError

    def _step_info(self) -> dict[str, Any]:
        """Per-step diagnostics added to ``info``; none by default."""
        return {}

    def variants(self) -> tuple[str, ...]:
        """The discrete choices a seed makes in this env (a location, an object set, a side), by
        name; none by default. ``reset(options={"variant": name})`` forces one: the data
        generators cover every variant evenly that way, whatever the seeds that succeed. Without
        the option the seed draws it, as in evaluation. ``_reset_scene`` reads
        ``requested_variant`` and sets ``variant`` to the one it used."""
        return ()

    def _check_variant(self, name: Any) -> str | None:
        if name is None:
            return None
        valid = self.variants()
        if name not in valid:
            shown = ", ".join(map(repr, valid[:12])) + (", ..." if len(valid) > 12 else "")
            raise ValueError(
                f"{self.env_id}: unknown variant {name!r}; "
                + (f"valid: {shown}" if valid else "this env has no variants")
            )
        return str(name)

    def success_evaluation(self, success: bool, **metrics: Any) -> Evaluation:
        """The evaluation of a ``success``-metric task: a sparse ``reward_success`` on the
        solving step and a score of 1.0 once the episode has been solved."""
        return Evaluation(
            success=bool(success),
            score=float(success or self._success_ever),
            reward_terms={"success": float(success)},
            metrics=metrics,
        )

    # ----- plumbing --------------------------------------------------------------------------
    def render_camera(self, camera: str, size: tuple[int, int] | None = None) -> np.ndarray:
        """Render MJCF camera ``camera`` at ``size`` (h, w) as a uint8 HxWx3 array."""
        h, w = size or self.image_size
        renderer = self._renderers.get((h, w))
        if renderer is None:
            _free_orphans()
            if self._gl_thread is None:
                self._gl_thread = threading.get_ident()
            try:
                renderer = mujoco.Renderer(self.model, height=h, width=w)
            except mujoco.FatalError as e:
                raise RuntimeError(
                    f"MuJoCo could not create an offscreen OpenGL context ({e}). MuJoCo picks its "
                    "backend when it is first imported: set MUJOCO_GL=egl (or osmesa) in the "
                    "environment, or import crossformer_bench before mujoco."
                ) from e
            self._renderers[(h, w)] = renderer
            _RENDERING.add(self)
        renderer.update_scene(self.data, camera=camera)
        return renderer.render().copy()

    def _get_obs(self) -> dict[str, Any]:
        obs = {key: self.render_camera(cam) for key, cam in self.cameras.items()}
        obs.update(self._observe_extra())
        return obs

    @property
    def task(self) -> dict[str, Any]:
        """The current episode's task (as returned in the reset ``info["task"]``)."""
        return self._task

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.requested_variant = self._check_variant((options or {}).get("variant"))
        self.variant = None
        mujoco.mj_resetData(self.model, self.data)
        self._task = self._reset_scene(self.np_random)
        mujoco.mj_forward(self.model, self.data)
        self._steps = 0
        self._success_ever = False
        self._held = None
        self._warnings = self._warning_counts()
        info = {"task": self._task, **self._step_info()}
        if self.variant is not None:
            info["variant"] = self.variant
        return self._get_obs(), info

    def check_action(self, action: Any) -> np.ndarray:
        """Validate ``action`` against the action space; raise ``ValueError`` naming the problem."""
        space = self.action_space
        arr = np.asarray(action)
        if arr.dtype.kind != "f":
            raise ValueError(
                f"action dtype must be floating point, got {arr.dtype} (action space {space})"
            )
        if arr.shape != space.shape:
            raise ValueError(f"action shape must be {space.shape}, got {arr.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            raise ValueError(
                f"action has non-finite values at indices {np.flatnonzero(bad).tolist()}"
            )
        if self._action_bounds is None or self._action_bounds[0] is not space:
            tol = 1e-6  # the bounds with their tolerance, made once per action space
            self._action_bounds = (space, space.low - tol, space.high + tol)
        _, low, high = self._action_bounds
        out = (arr < low) | (arr > high)
        if out.any():
            idx = np.flatnonzero(out).tolist()
            raise ValueError(
                f"action out of bounds at indices {idx}: values {arr[out].tolist()}, "
                f"bounds low={space.low[out].tolist()} high={space.high[out].tolist()}"
            )
        return np.clip(arr.astype(np.float64), space.low, space.high)

    def _warning_counts(self) -> dict[int, int]:
        counts = self.data.warning.number.tolist()  # one array, not a struct per warning
        return {int(w): counts[int(w)] for w in _DIVERGENCE_WARNINGS}

    def _divergence(self) -> str | None:
        d = self.data
        for name in ("qpos", "qvel", "qacc"):
            if not np.isfinite(getattr(d, name)).all():
                return f"non-finite {name}"
        counts = self._warning_counts()
        for w, reason in _DIVERGENCE_WARNINGS.items():
            if counts[int(w)] > self._warnings[int(w)]:
                return f"MuJoCo warning: {reason} at t={d.time:.3f}s"
        return None

    def idle_action(self, last: np.ndarray) -> np.ndarray:
        """What the robot runs on a step no new command reaches (a latency run,
        ``policies.latency``): the last command, as joint targets and velocity commands keep;
        an env of delta commands returns its no-motion command instead."""
        return last

    def hold_action(self, action: Any, substeps: int) -> None:
        """Keep ``action`` running for the first ``substeps`` physics substeps of the next step,
        which then switches to its own action: a command that lands mid-step (latency below a
        control period, ``policies.latency``)."""
        if not 0 < substeps < self.n_substeps:
            raise ValueError(f"substeps must be in 1..{self.n_substeps - 1}, got {substeps}")
        self._held = (self.check_action(action), int(substeps))

    def step(self, action: Any):
        act = self.check_action(action)
        held, self._held = self._held, None
        self._apply_action(act if held is None else held[0])
        for i in range(self.n_substeps):
            if held is not None and i == held[1]:
                self._apply_action(act)
            mujoco.mj_step(self.model, self.data)
            self._after_substep()
        # Checked once a control step: MuJoCo counts its warnings (and resets a state whose qacc
        # blew up), so a divergence mid-step is still seen here.
        diverged = self._divergence()
        self._steps += 1
        if diverged:
            info = {"diverged": diverged, "is_success": False, "score": 0.0, "task": self._task}
            return self._safe_obs(), 0.0, False, True, info
        ev = self._evaluate()
        self._success_ever |= ev.success
        reward = float(sum(ev.reward_terms.values()))
        info = {
            "is_success": bool(ev.success),
            "score": float(ev.score),
            **{f"reward_{k}": float(v) for k, v in ev.reward_terms.items()},
            **ev.metrics,
            **self._step_info(),
        }
        return self._get_obs(), reward, bool(ev.success), False, info

    def _safe_obs(self) -> dict[str, Any]:
        """Observation after divergence: zeros, since rendering a broken state is meaningless."""
        return {
            k: np.zeros(s.shape, dtype=s.dtype) for k, s in self.observation_space.spaces.items()
        }

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        first = next(iter(self.cameras.values()))
        return self.render_camera(first, self.render_size)

    def close_renderers(self) -> None:
        """Free the GL contexts; the next render opens new ones."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._gl_thread = None
        _free_orphans()

    def close(self) -> None:
        self.close_renderers()

    def __del__(
        self, _get_ident=threading.get_ident, _lock=_ORPHANS_LOCK, _orphans=_ORPHANS
    ) -> None:
        """Free the renderers in the thread that rendered with them.

        The garbage collector finalises an unreachable env in whichever thread happens to
        allocate at that moment (a progress bar's, a pool's result handler). A renderer freed
        there makes GL calls beside the owner thread's renders into the same Mesa screen, which
        has crashed llvmpipe (a read of freed memory in its scene's resource list), and a context
        still current in the owner thread cannot be made current there at all. So in another
        thread the renderers wait in ``_ORPHANS`` until their own thread renders or closes.
        (The module's names are bound as defaults: at interpreter exit they may be gone.)"""
        renderers = list(getattr(self, "_renderers", {}).values())
        if not renderers:
            return
        self._renderers.clear()
        owner = self._gl_thread
        if owner is None or owner == _get_ident():
            for renderer in renderers:
                renderer.close()
        else:
            with _lock:
                _orphans.setdefault(owner, []).extend(renderers)


def _hw(size: tuple[int, int] | int, name: str) -> tuple[int, int]:
    """Normalise an image size argument to (height, width) and validate it."""
    if isinstance(size, int | np.integer):
        size = (int(size), int(size))
    if len(size) != 2 or any(not isinstance(v, int | np.integer) or v < 8 for v in size):
        raise ValueError(f"{name} must be an int or (height, width) of ints >= 8, got {size!r}")
    return int(size[0]), int(size[1])


def angle_wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def quat_yaw(quat) -> float:
    """Yaw (rad) of a MuJoCo (w, x, y, z) quaternion."""
    w, x, y, z = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
