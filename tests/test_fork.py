"""Envs survive a fork: vectorised with gymnasium's AsyncVectorEnv (fork) and SB3's SubprocVecEnv
after the parent rendered, one env of each family, each in a fresh interpreter under a timeout
(before the fix the first render in a forked child hung for ever)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from crossformer_bench.spec import env_families


@pytest.mark.parametrize("env_id", [ids[0] for ids in env_families().values()])
def test_vector_envs_after_the_parent_rendered(env_id):
    script = Path(__file__).with_name("fork_check.py")
    try:
        done = subprocess.run(
            [sys.executable, str(script), env_id], capture_output=True, text=True, timeout=180
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{env_id}: vectorising after the parent rendered hung (no reply in 180 s)")
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr[-2000:]
