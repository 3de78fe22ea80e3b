"""Every ``bench/`` script runs to the end on a tiny setting, so none of them rots."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.training.trainer import single_dataset_run, train

BENCH = Path(__file__).parents[1] / "bench"
CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
ACT_RUN = BENCH.parent / "leaderboard" / "runs" / "act-cpu-extended"
# Each script's tiny arguments ("{data}" is a tiny mixture folder) and a line its output has.
TINY = {
    "action_errors.py": (
        ["--data", "{data}", "--windows", "8", "--by-row", "crossformer={data}/ckpt/best"],
        "chunk steps",
    ),
    "env_speed.py": (["--steps", "2", "--size", "16", CARROT, "CrossFormer/Go1-Walk-v0"], "Go1"),
    "eval_scaling.py": (
        ["--workers", "1", "--trials", "1", "--image-size", "16", CARROT],
        "speed-up",
    ),
    "execution_modes.py": (
        ["--checkpoint", "{data}/ckpt/best", "--head", "single_arm", "--modes", "1,all"]
        + ["--trials", "2", "--workers", "1", "--root", "{data}/modes", CARROT],
        "single_arm=all",
    ),
    "latency_sweep.py": (
        ["--latencies", "0,300", "--trials", "2", "--image-size", "16", "--root", "{data}/lat"]
        + ["--out", "{data}/latdocs", f"crossformer:{{data}}/ckpt/best:{CARROT}"],
        "latency.md",
    ),
    "loader_speed.py": (["{data}", "--batch", "2", "--batches", "2"], "samples/s"),
    "train_speed.py": (
        ["{data}", "--config", "tiny", "--steps", "1", "--batch", "2", "--workers", "0", "1"]
        + ["--against", "convbc:tiny", "--profile"],
        "convbc:tiny / crossformer:tiny",
    ),
    "policy_latency.py": (["--config", "tiny", "--repeats", "1"], "bimanual"),
    "nav_memorisation.py": (
        ["--root", "{data}/nav", "--steps", "1", "--episodes", "3", "--trials", "2"]
        + ["--workers", "1", "--envs-per-worker", "4", "--config", "tiny", "--image-size", "16"]
        + ["--skills", "cornering"],
        "memorising the test maps is worth",
    ),
    "reference_bc.py": (
        ["--data", "{data}", "--root", "{data}/bc", "--families", "widowx_sim", "--steps", "1"]
        + ["--trials", "2", "--workers", "1", "--config", "tiny", "--image-size", "16"],
        "reference BC",
    ),
    "proprio_tokens.py": (
        ["--data", "{data}", "--root", "{data}/tok", "--dataset", "aloha_sim", "--steps", "2"]
        + ["--config", "tiny", "--hidden", "4"],
        "per-scalar MLP (4)",
    ),
    "image_tokens.py": (
        ["--data", "{data}", "--episodes", "2", "--steps", "2", "--config", "tiny"],
        "mean R^2 of the TCP motion",
    ),
    "expert_seeds.py": (
        ["--seeds", "2", "--workers", "1", "--image-size", "16", "--out", "{data}/experts.json"]
        + [CARROT],
        "CarrotOnPlate-v0: 2/2",
    ),
    "gpu_recipe.py": (
        ["--out", "{data}/gpu", "--mixture", "single:widowx_sim", "--policy", "convbc"]
        + ["--config", "tiny", "--episodes-scale", "0.005", "--image-size", "16", "--steps", "4"]
        + ["--minutes", "1", "--batch-size", "4", "--workers", "1", "--loader-workers", "0"]
        + ["--device", "cpu", "--val-every", "2"],
        '"largest_file_mib"',
    ),
    "remote_latency.py": (["--calls", "3", "--image-size", "16"], "remote / in process"),
    "rollout_digests.py": (
        ["--out", "{data}/digests.json", "--max-steps", "2", "--size", "16", CARROT],
        "4 rollouts",
    ),
    "row_floors.py": (["--out", "{data}/floors.json", "convbc_widowx"], "layer shapes; floors"),
    "wheel_contents.py": (["--out", "{data}/wheel.json"], "checkpoints; wrote"),
    "uncap_headings.py": (
        ["--data", "{data}/aloha_sim", "--max-episodes", "2", str(ACT_RUN)],
        "demos in",
    ),
    "soak.py": (
        ["--cycles", "2", "--steps", "1", "--makes", "2", "--size", "16", CARROT],
        "Carrot",
    ),
}


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench_data")
    generate(GenerateConfig("widowx_sim", 3, image_size=16), root / "widowx_sim")
    generate(GenerateConfig("aloha_sim", 3, image_size=16), root / "aloha_sim")
    cfg = single_dataset_run(root / "ckpt", root, "widowx_sim", "tiny", 2)
    train(replace(cfg, val_every=2, workers=0))
    return root


def test_every_bench_script_is_covered():
    assert {p.name for p in BENCH.glob("*.py")} == set(TINY)


# Scripts whose tiny setting is still long: the nav memorisation study's untrained policies
# drive two LoCoBot episodes an arm to the 400-step limit (over a minute on 2 cores); the wheel
# study builds the whole wheel (about 50 s: compressing the shipped weights).
SLOW = {"nav_memorisation.py", "wheel_contents.py"}


@pytest.mark.parametrize(
    "script", [pytest.param(s, marks=[pytest.mark.slow] * (s in SLOW)) for s in sorted(TINY)]
)
def test_bench_script_runs(script, data):
    args, expected = TINY[script]
    args = [a.format(data=data) for a in args]
    done = subprocess.run(
        [sys.executable, str(BENCH / script), *args], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert expected in done.stdout, done.stdout


def test_rollout_digests_compare_names_a_changed_rollout(tmp_path):
    """``--compare`` passes on the digests of the same code and names the case that differs."""
    import json

    out = tmp_path / "digests.json"
    cmd = [sys.executable, str(BENCH / "rollout_digests.py"), "--max-steps", "2", "--size", "16"]
    subprocess.run([*cmd, "--out", str(out), CARROT], check=True, capture_output=True)
    digests = json.loads(out.read_text())
    case = f"{CARROT} noisy seed 2"
    digests[case]["digest"] = "0" * 64
    out.write_text(json.dumps(digests))
    done = subprocess.run([*cmd, "--compare", str(out), CARROT], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr[-2000:]
    assert f"differs: {case}" in done.stdout and "3 of 4 rollouts identical" in done.stdout
