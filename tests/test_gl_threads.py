"""An env's GL contexts are freed in the thread that rendered with them, even when the garbage
collector finalises the env in another thread (which, beside the owner's renders, crashed Mesa's
llvmpipe in the default test run)."""

from __future__ import annotations

import gc
import subprocess
import sys
import threading

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from crossformer_bench.envs import base

ENV = "CrossFormer/WidowX-CarrotOnPlate-v0"


@pytest.fixture
def close_threads(monkeypatch):
    """The ids of the threads in which renderers are closed, in order."""
    seen: list[int] = []
    close = mujoco.Renderer.close

    def recording_close(self):
        if getattr(self, "_mjr_context", None) is not None:
            seen.append(threading.get_ident())
        close(self)

    monkeypatch.setattr(mujoco.Renderer, "close", recording_close)
    return seen


def _rendered_env(seed: int = 0):
    env = gym.make(ENV, image_size=16)
    obs, _ = env.reset(seed=seed)
    assert obs["image_primary"].any()
    return env


def _drop_in_another_thread(holder: list) -> int:
    """Drop the last reference to ``holder``'s env inside a new thread; return that thread's id."""
    ident: list[int] = []

    def run():
        ident.append(threading.get_ident())
        holder.clear()
        gc.collect()

    t = threading.Thread(target=run)
    t.start()
    t.join()
    return ident[0]


def test_an_env_dropped_in_another_thread_is_freed_by_the_thread_that_rendered(close_threads):
    main = threading.get_ident()
    holder = [_rendered_env()]
    other = _drop_in_another_thread(holder)
    assert other != main and close_threads == []  # nothing freed in the other thread
    assert base._ORPHANS.get(main), "the renderer should wait for its own thread"
    again = _rendered_env(seed=1)  # the owner's next render frees it first
    assert close_threads == [main] and main not in base._ORPHANS
    again.close()
    assert close_threads == [main, main]


def test_an_env_dropped_in_its_own_thread_is_freed_at_once(close_threads):
    env = _rendered_env()
    del env
    gc.collect()
    assert close_threads == [threading.get_ident()]


def test_close_in_the_owner_thread_frees_the_orphans_too(close_threads):
    holder = [_rendered_env()]
    _drop_in_another_thread(holder)
    keep = gym.make(ENV, image_size=16)
    keep.close()  # never rendered: closing it still frees this thread's orphans
    assert close_threads == [threading.get_ident()]


def test_the_renders_after_an_orphaned_env_are_unchanged():
    first = _rendered_env(seed=3)
    expected, _ = first.reset(seed=4)
    holder = [first]
    _drop_in_another_thread(holder)
    env = _rendered_env(seed=3)
    got, _ = env.reset(seed=4)
    env.close()
    np.testing.assert_array_equal(got["image_primary"], expected["image_primary"])


def test_an_env_left_open_at_exit_is_freed_without_an_error():
    """An env still open when the interpreter exits is finalised after the module's globals are
    cleared: its ``__del__`` must not need them (it printed "Exception ignored ... __del__")."""
    code = f"""
import gymnasium as gym
import crossformer_bench.registration
env = gym.make({ENV!r}, image_size=16)
env.reset(seed=0)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr, done.stderr
