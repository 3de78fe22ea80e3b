"""Envs survive a fork: vectorised with gymnasium's AsyncVectorEnv (fork) and SB3's SubprocVecEnv
after the parent rendered, one env of each family, each in a fresh interpreter under a timeout
(before the fix the first render in a forked child hung for ever). The default run checks one
family per env base (the tabletop arms, ALOHA, the navigation envs, the Go1); the families that
share a base with one of those run with ``-m slow``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from crossformer_bench.spec import env_families

# One family of each env base in the default run (about 15 s a family in the full suite).
DEFAULT = ("widowx", "aloha", "locobot", "go1")


@pytest.mark.parametrize(
    "env_id",
    [
        pytest.param(ids[0], marks=() if family in DEFAULT else pytest.mark.slow)
        for family, ids in env_families().items()
    ],
)
def test_vector_envs_after_the_parent_rendered(env_id):
    script = Path(__file__).with_name("fork_check.py")
    try:
        done = subprocess.run(
            [sys.executable, str(script), env_id], capture_output=True, text=True, timeout=180
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{env_id}: vectorising after the parent rendered hung (no reply in 180 s)")
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr[-2000:]


def test_the_default_families_are_families():
    assert set(DEFAULT) <= set(env_families())
