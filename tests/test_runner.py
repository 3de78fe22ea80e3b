"""The runner: episodes, resume from episodes.jsonl, config checks, parallel workers."""

import json

import pytest
from toy_env import TOY_ID, TOY_SPEC

from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.evaluation.runner import (
    CONFIG_FILE,
    EPISODES_FILE,
    EpisodeFailed,
    EpisodeLogError,
    RunConfigMismatch,
)
from crossformer_bench.spec import ENVS


def _lines(out):
    return (out / EPISODES_FILE).read_text().splitlines()


def _seeds(out):
    return [json.loads(line)["seed"] for line in _lines(out)]


def test_episode_records(run_toy, tmp_path):
    assert TOY_ID not in ENVS
    episodes = run_toy()
    assert [e["seed"] for e in episodes] == [0, 1, 2, 3]
    for e in episodes:
        assert e["env_id"] == TOY_ID and e["policy"] == "scripted" and e["protocol"] == "paper"
        assert e["success"] is True and e["score"] == 1.0 and 1 <= e["steps"] <= 20
        assert e["wall_s"] >= 0 and e["diverged"] is None and e["clipped_steps"] == 0
    assert json.loads((tmp_path / "run" / CONFIG_FILE).read_text())["policy"] == "scripted"


def test_random_policy_rarely_succeeds(run_toy):
    episodes = run_toy(policy="random", trials=20)
    assert sum(e["success"] for e in episodes) <= 2
    assert all(e["steps"] == 20 for e in episodes if not e["success"])


def test_resume_skips_finished_episodes(run_toy, tmp_path):
    out = tmp_path / "run"
    first = run_toy(trials=6)
    assert len(_lines(out)) == 6
    assert run_toy(trials=6) == first
    assert len(_lines(out)) == 6

    kept = [line for line in _lines(out) if json.loads(line)["seed"] not in (1, 4)]
    (out / EPISODES_FILE).write_text("\n".join(kept) + "\n")
    again = run_toy(trials=6)
    assert _seeds(out) == [0, 2, 3, 5, 1, 4]
    strip = [{k: v for k, v in e.items() if k != "wall_s"} for e in again]
    assert strip == [{k: v for k, v in e.items() if k != "wall_s"} for e in first]


def test_truncated_last_line_is_dropped_and_rerun(run_toy, tmp_path):
    out = tmp_path / "run"
    run_toy()
    text = (out / EPISODES_FILE).read_text()
    half_of_last = len(_lines(out)[-1]) // 2
    (out / EPISODES_FILE).write_text(text[: len(text) - 1 - half_of_last])
    episodes = run_toy()
    assert [e["seed"] for e in episodes] == [0, 1, 2, 3]
    assert _seeds(out) == [0, 1, 2, 3]
    assert (out / EPISODES_FILE).read_text().endswith("\n")


def test_corrupt_middle_line_is_an_error(run_toy, tmp_path):
    out = tmp_path / "run"
    run_toy()
    lines = _lines(out)
    lines[1] = lines[1][:10]
    (out / EPISODES_FILE).write_text("\n".join(lines) + "\n")
    with pytest.raises(EpisodeLogError, match=f"{EPISODES_FILE}:2: corrupt"):
        run_toy()


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"policy": "random"}, "policy"),
        ({"trials": 3}, "trials"),
        ({"checkpoint": "/tmp/other.pt"}, "checkpoint"),
    ],
)
def test_config_mismatch_is_an_error(run_toy, tmp_path, change, field):
    run_toy()
    cfg = {"policy": "scripted", "protocol": "paper", "image_size": 8} | change
    with pytest.raises(RunConfigMismatch, match=f"{field}: .* there, .* now"):
        evaluate([TOY_SPEC], RunConfig(**cfg), tmp_path / "run")
    assert len(_lines(tmp_path / "run")) == 4


def test_episodes_without_config_are_refused(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / EPISODES_FILE).write_text("")
    with pytest.raises(RunConfigMismatch, match="without run.json"):
        evaluate([TOY_SPEC], RunConfig("scripted", "paper", image_size=8), out)


def test_two_workers_give_the_same_episodes_as_one(run_toy, tmp_path):
    def key(episodes):
        return sorted(
            json.dumps({k: v for k, v in e.items() if k != "wall_s"}, sort_keys=True)
            for e in episodes
        )

    serial = run_toy(policy="random", trials=8, out=tmp_path / "serial")
    parallel = run_toy(policy="random", trials=8, workers=2, out=tmp_path / "parallel")
    assert [e["seed"] for e in parallel] == list(range(8))
    assert key(serial) == key(parallel)
    assert len(_lines(tmp_path / "parallel")) == 8


def test_a_failing_episode_names_env_and_seed(tmp_path):
    cfg = RunConfig("scripted", "paper", checkpoint="/no/such.ckpt", image_size=8)
    with pytest.raises(EpisodeFailed, match=f"{TOY_ID} seed 0: TypeError"):
        evaluate([TOY_SPEC], cfg, tmp_path / "run")
