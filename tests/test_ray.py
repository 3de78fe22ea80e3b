"""The Ray backend: the same episodes and shards as the process pool, retries of dead workers,
errors, and resuming a run across backends. Each Ray run starts (and stops) its own local Ray."""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from crossformer_bench import cli
from crossformer_bench.data.format import MANIFEST, read_manifest, verify_shards
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.evaluation.runner import EPISODES_FILE, EpisodeFailed
from crossformer_bench.parallel import RayUnavailable, import_ray, run_in_ray, run_jobs
from crossformer_bench.spec import ENVS

ray = pytest.importorskip("ray")

WIDOWX = ["CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/WidowX-CarrotOnPlate-v0"]
CONFIG = RunConfig("scripted", "paper", trials=2, image_size=16)
KEYS = ("env_id", "seed", "success", "score", "steps")


def _records(episodes):
    return sorted(tuple(e[k] for k in KEYS) for e in episodes)


def _log(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / EPISODES_FILE).read_text().splitlines()]


def _timed(label, fn, *args, **kwargs):
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    print(f"\n{label}: {time.perf_counter() - start:.1f} s")
    return result


@pytest.fixture(scope="module")
def process_run(tmp_path_factory):
    """The reference: the WidowX run on the process pool (2 workers)."""
    out = tmp_path_factory.mktemp("process")
    specs = [ENVS[i] for i in WIDOWX]
    return _timed("evaluate, process backend", evaluate, specs, CONFIG, out, workers=2)


def test_ray_evaluation_gives_the_pool_records(process_run, tmp_path):
    out = tmp_path / "ray"
    args = ["evaluate", "--policy", "scripted", "--trials", "2", "--image-size", "16"]
    args += ["--workers", "2", "--backend", "ray", "--out", str(out), *WIDOWX]
    result = _timed("evaluate, ray backend (CLI)", CliRunner().invoke, cli.app, args)
    assert result.exit_code == 0, result.output
    assert _records(_log(out)) == _records(process_run)
    assert len(process_run) == 4
    assert not ray.is_initialized()  # the local Ray of the run is shut down


def test_ray_generation_writes_the_pool_shards_byte_for_byte(tmp_path):
    cfg = GenerateConfig("widowx_sim", 4, image_size=16, shard_episodes=2)
    pool = _timed("generate, process backend", generate, cfg, tmp_path / "pool", workers=2)
    on_ray = _timed(
        "generate, ray backend", generate, cfg, tmp_path / "ray", workers=2, backend="ray"
    )
    assert [s["sha256"] for s in on_ray["shards"]] == [s["sha256"] for s in pool["shards"]]
    assert len(on_ray["shards"]) == 2 and on_ray["complete"]
    assert on_ray == read_manifest(tmp_path / "ray")
    for shard in pool["shards"]:
        a, b = (tmp_path / d / shard["file"] for d in ("pool", "ray"))
        assert a.read_bytes() == b.read_bytes()
        assert a.stat().st_mode == b.stat().st_mode
    verify_shards(tmp_path / "ray")
    assert sorted(p.name for p in (tmp_path / "ray").iterdir()) == sorted(
        p.name for p in (tmp_path / "pool").iterdir()
    )
    assert (tmp_path / "ray" / MANIFEST).exists() and not ray.is_initialized()


def _dies_once(job: tuple[int, str]) -> tuple[int, int, int]:
    """Test job: job 1's first attempt kills its worker process, as a crash or an OOM kill would;
    the others return their index, their torch threads and their niceness."""
    index, folder = job
    marker = Path(folder) / f"attempt_{index}"
    if index == 1 and not marker.exists():
        marker.touch()
        os._exit(1)
    import torch

    return index, torch.get_num_threads(), os.nice(0)


@pytest.fixture
def importable_here():
    """Ship this module's job functions to the Ray workers by value (they do not import tests/)."""
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield
    ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_a_killed_ray_worker_is_retried_and_each_result_recorded_once(importable_here, tmp_path):
    jobs = [(i, str(tmp_path)) for i in range(5)]
    results = _timed("run_in_ray, one worker killed", list, run_in_ray(_dies_once, jobs, 2))
    assert (tmp_path / "attempt_1").exists()  # the first attempt did die
    assert sorted(i for i, _, _ in results) == [0, 1, 2, 3, 4]
    # each worker's torch threads: this machine's cores shared by its 2 Ray CPUs, as the pool does
    assert {threads for _, threads, _ in results} == {max(1, (os.cpu_count() or 1) // 2)}
    # and its priority: the pool's (Ray would nice its task workers to 15)
    assert {nice for _, _, nice in results} == {os.nice(0)}
    assert not ray.is_initialized()


def _naps(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


@pytest.mark.slow  # about 7-11 s; the default run stays under 10 minutes
def test_stopping_early_cancels_the_running_tasks_and_leaves_a_callers_ray(importable_here):
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level="WARNING")
    try:
        results = run_in_ray(_naps, [0.1, 60.0, 60.0], workers=2)
        assert next(results) == 0.1
        start = time.perf_counter()
        results.close()
        while ray.available_resources().get("CPU") != 2 and time.perf_counter() - start < 15:
            time.sleep(0.1)
        assert ray.available_resources().get("CPU") == 2  # both 60 s tasks are gone
        assert ray.is_initialized()  # the caller's Ray is left running
    finally:
        ray.shutdown()


@pytest.mark.slow  # about 7-11 s; the default run stays under 10 minutes
def test_a_raising_job_is_its_own_error_not_retried(tmp_path):
    cfg = RunConfig("scripted", "paper", trials=1, checkpoint="/no/such.ckpt", image_size=16)
    with pytest.raises(EpisodeFailed, match=f"{WIDOWX[0]} seed 0: TypeError"):
        evaluate([ENVS[WIDOWX[0]]], cfg, tmp_path / "run", workers=1, backend="ray")
    assert not (tmp_path / "run" / EPISODES_FILE).read_text()
    assert not ray.is_initialized()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unknown_backend_and_missing_ray_or_cluster_are_clear_errors(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="unknown backend 'dask'; valid backends: process, ray"):
        evaluate([ENVS[WIDOWX[0]]], CONFIG, tmp_path / "e", backend="dask")
    with pytest.raises(ValueError, match="valid backends: process, ray"):
        generate(GenerateConfig("widowx_sim", 2), tmp_path / "g", backend="dask")
    with pytest.raises(ValueError, match="valid backends"):
        run_jobs(_naps, [0.0], 1, backend="dask")
    result = CliRunner().invoke(cli.app, ["generate", "widowx_sim", "--backend", "dask"])
    assert result.exit_code == 2 and "valid backends" in result.output
    result = CliRunner().invoke(cli.app, ["generate", "widowx_sim", "--ray-address", "h:1"])
    assert result.exit_code == 2 and "--ray-address is for --backend ray" in result.output

    address = f"127.0.0.1:{_free_port()}"  # nothing listens there
    start = time.perf_counter()
    with pytest.raises(RayUnavailable, match=f"no Ray cluster at {address}"):
        list(run_in_ray(_naps, [0.0], 1, address=address))
    monkeypatch.setenv("RAY_ADDRESS", address)
    with pytest.raises(RayUnavailable, match=f"no Ray cluster at {address}"):
        list(run_in_ray(_naps, [0.0], 1))
    out = tmp_path / "cli"
    args = ["generate", "widowx_sim", "--episodes", "2", "--out", str(out), "--backend", "ray"]
    result = CliRunner().invoke(cli.app, args)
    assert result.exit_code == 1 and "no Ray cluster at" in result.output
    assert time.perf_counter() - start < 30 and not ray.is_initialized()

    monkeypatch.setitem(sys.modules, "ray", None)  # as if ray were not installed
    with pytest.raises(RayUnavailable, match=r'pip install -e "\.\[ray\]"'):
        import_ray()
    result = CliRunner().invoke(cli.app, ["generate", "widowx_sim", "--backend", "ray"])
    assert result.exit_code == 2 and "pip install" in result.output


@pytest.mark.slow  # about 7-11 s; the default run stays under 10 minutes
def test_an_interrupted_pool_run_finishes_on_ray_with_each_episode_once(process_run, tmp_path):
    out, specs = tmp_path / "run", [ENVS[i] for i in WIDOWX]

    def stop_after_two(done, total):
        if done >= 2:
            raise KeyboardInterrupt  # Ctrl-C once two episodes are recorded

    with pytest.raises(KeyboardInterrupt):
        evaluate(specs, CONFIG, out, workers=2, progress=stop_after_two)
    assert len(_log(out)) == 2
    episodes = _timed(
        "evaluate, ray backend, resumed", evaluate, specs, CONFIG, out, workers=2, backend="ray"
    )
    logged = _log(out)
    assert len(logged) == 4
    assert len({(e["env_id"], e["seed"]) for e in logged}) == 4
    assert _records(logged) == _records(episodes) == _records(process_run)
