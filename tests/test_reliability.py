"""Runs as people really run them: one run a folder at a time, Ctrl-C with workers, early stops."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from toy_env import SLOW_RESET_S, TOY_SPEC

from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.evaluation.runner import EPISODES_FILE, RunLocked
from crossformer_bench.parallel import run_in_processes


def napping(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def torch_threads(import_torch: bool) -> tuple[bool, int | None]:
    """Test job: whether torch was imported before the job asked for it, and its threads."""
    loaded = "torch" in sys.modules
    if not import_torch:
        return loaded, None
    import torch

    return loaded, torch.get_num_threads()


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().split()[2] != "Z"


def test_stopping_early_ends_the_workers_at_once():
    start = time.perf_counter()
    results = run_in_processes(napping, [0.1, 30.0, 30.0], workers=3)
    assert next(results) == 0.1
    results.close()
    assert time.perf_counter() - start < 15


def test_workers_share_the_cores_and_import_torch_only_when_a_job_does():
    assert list(run_in_processes(torch_threads, [False, False], workers=2)) == [(False, None)] * 2
    threads = {n for _, n in run_in_processes(torch_threads, [True, True], workers=2)}
    assert threads == {max(1, (os.cpu_count() or 1) // 2)}


def test_a_second_run_on_the_same_folder_is_refused_and_a_killed_holder_frees_it(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path\n"
            "from crossformer_bench.evaluation.runner import run_lock\n"
            "lock = run_lock(Path(sys.argv[1])); lock.__enter__()\n"
            "print('held', flush=True); time.sleep(120)",
            str(out),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        cfg = RunConfig(policy="scripted", protocol="paper", image_size=8)
        with pytest.raises(RunLocked, match=f"in use by another evaluation.*{holder.pid}"):
            evaluate([TOY_SPEC], cfg, out)
        assert not (out / EPISODES_FILE).exists()
    finally:
        holder.kill()
        holder.wait()
    episodes = evaluate([TOY_SPEC], cfg, out)
    assert len(episodes) == 4


def test_ctrl_c_stops_within_seconds_keeps_finished_episodes_and_resumes(tmp_path):
    """Two workers, seed 0 at once and the others 6 s or more: Ctrl-C right after the first
    finishes ends the run at once (not when the running episodes end), keeps what finished, and
    the rerun (its resets made quick) fills in the rest."""
    out = tmp_path / "slow"
    script = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "from toy_env import SLOW_SPEC\n"
        "from crossformer_bench.evaluation import RunConfig, evaluate\n"
        "cfg = RunConfig(policy='scripted', protocol='paper', image_size=8)\n"
        "evaluate([SLOW_SPEC], cfg, sys.argv[2], workers=2)\n"
    )
    cmd = [sys.executable, "-c", script, str(Path(__file__).parent), str(out)]
    # Ctrl-C as a terminal delivers it: a suite started in the background (``cmd &``, nohup)
    # ignores SIGINT, and a child that inherits the ignore never sees it.
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    log = out / EPISODES_FILE
    deadline = time.time() + 120
    while time.time() < deadline and not (log.exists() and log.read_text().count("\n") >= 1):
        time.sleep(0.05)
    assert log.exists(), "no episode finished"
    workers = _children(proc.pid)
    assert workers, "the run has no worker processes"
    proc.send_signal(signal.SIGINT)
    start = time.time()
    proc.wait(timeout=60)
    assert time.time() - start < SLOW_RESET_S / 2, "the run waited for its running episodes"
    time.sleep(0.5)
    assert not [p for p in workers if _alive(p)], "a worker outlived the run"
    kept = [json.loads(line) for line in log.read_text().splitlines()]
    assert 1 <= len(kept) < 4 and len({r["seed"] for r in kept}) == len(kept)
    quick = {**os.environ, "TOY_SLOW_RESET_S": "0"}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=quick)
    assert done.returncode == 0, done.stderr[-2000:]
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert sorted(r["seed"] for r in records) == [0, 1, 2, 3]
    assert records[: len(kept)] == kept
