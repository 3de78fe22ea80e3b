"""Policies from outside the package: by module path and by an installed package's entry point."""

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from crossformer_bench.policies import PolicyLoadError, make_policy, resolve_policy

EXAMPLES = Path(__file__).parents[1] / "docs" / "examples"
CLI = str(Path(sys.executable).with_name("crossformer-bench"))
CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"


def _cli(*args, cwd, env=None, timeout=300):
    return subprocess.run(
        [CLI, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def test_the_documented_example_is_scored_by_module_path(tmp_path):
    done = _cli(
        "evaluate", "--policy", "hold_still:make", "--suite", CARROT, "--trials", "2",
        "--image-size", "16", "--out", str(tmp_path / "run"), cwd=EXAMPLES,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    episodes = [json.loads(line) for line in (tmp_path / "run/episodes.jsonl").open()]
    assert [e["seed"] for e in episodes] == [0, 1]
    assert all(e["policy"] == "hold_still:make" and not e["success"] for e in episodes)


def test_bad_plugins_are_refused_naming_them(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plug.py").write_text(
        "import numpy as np\nNOT_CALLABLE = 3\n"
        "def not_a_policy(env):\n    return object()\n"
        "raise_on = None\n"
    )
    (tmp_path / "broken.py").write_text("import not_a_module_anywhere\n")
    env = gym.make(CARROT, image_size=8)
    with pytest.raises(PolicyLoadError, match="'broken:make' did not import: ModuleNotFound"):
        make_policy("broken:make", env)
    with pytest.raises(PolicyLoadError, match="'plug:missing' did not import: AttributeError"):
        make_policy("plug:missing", env)
    with pytest.raises(PolicyLoadError, match="is a int, not a factory"):
        make_policy("plug:NOT_CALLABLE", env)
    with pytest.raises(PolicyLoadError, match="built a object, not a crossformer_bench Policy"):
        make_policy("plug:not_a_policy", env)
    with pytest.raises(PolicyLoadError, match="unknown policy 'nope'"):
        resolve_policy("nope")
    done = _cli("evaluate", "--policy", "broken:make", "--suite", CARROT, cwd=tmp_path)
    assert done.returncode == 2 and "did not import" in done.stderr
    env.close()


def _installed_plugin(root: Path, target: str) -> dict:
    """A package 'mylab' installed under ``root`` (as pip would lay it out) registering 'lab'."""
    (root / "mylab.py").write_text((EXAMPLES / "hold_still.py").read_text())
    info = root / "mylab-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mylab\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[crossformer_bench.policies]\nlab = {target}\n")
    import os

    return {**os.environ, "PYTHONPATH": str(root)}


def test_an_installed_package_registers_a_policy_by_entry_point(tmp_path):
    env = _installed_plugin(tmp_path, "mylab:make")
    listed = _cli("list", cwd=tmp_path, env=env)
    assert listed.returncode == 0
    line = next(x for x in listed.stdout.splitlines() if " lab " in x)
    assert "mylab" in line
    done = _cli(
        "evaluate", "--policy", "lab", "--suite", CARROT, "--trials", "1", "--image-size", "16",
        "--out", str(tmp_path / "run"), cwd=tmp_path, env=env,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]


def test_a_broken_entry_point_is_listed_as_broken_and_refused(tmp_path):
    env = _installed_plugin(tmp_path, "mylab:does_not_exist")
    listed = _cli("list", cwd=tmp_path, env=env)
    assert listed.returncode == 0 and "broken" in listed.stdout
    done = _cli("evaluate", "--policy", "lab", "--suite", CARROT, cwd=tmp_path, env=env)
    assert done.returncode == 2 and "did not import" in done.stderr


def test_a_plugin_policy_acts_like_a_built_in_one():
    sys.path.insert(0, str(EXAMPLES))
    try:
        env = gym.make(CARROT, image_size=8)
        policy = make_policy("hold_still:make", env)
        obs, info = env.reset(seed=0)
        policy.reset(info["task"], seed=0)
        assert np.array_equal(policy.act(obs), np.zeros((1, 7), np.float32))
        env.close()
    finally:
        sys.path.remove(str(EXAMPLES))
