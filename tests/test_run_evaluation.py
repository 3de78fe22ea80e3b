"""``run_evaluation`` from Python: the CLI's evaluate without the CLI, returning what it wrote."""

import pytest
from toy_env import TOY_ID, TOY_SPEC

from crossformer_bench import leaderboard
from crossformer_bench.evaluation import EvaluationError, pipeline, run_evaluation
from crossformer_bench.spec import ENVS


@pytest.fixture
def toy_envs(monkeypatch):
    monkeypatch.setattr(pipeline, "ENVS", {**ENVS, TOY_ID: TOY_SPEC})


def test_run_evaluation_writes_the_outputs_and_returns_them(toy_envs, tmp_path):
    notes = []
    out = tmp_path / "run"
    result = run_evaluation(
        "scripted", TOY_ID, out=out, image_size=8, notify=lambda h, d: notes.append(h + d)
    )
    assert result.out == out and result.submission == out / "submission.csv"
    assert [(r.spec.id, r.trials, r.score) for r in result.results] == [(TOY_ID, 4, 1.0)]
    assert len(result.episodes) == 4 and result.missing == [] and notes == []
    assert (out / "results.md").read_text() == result.table and (out / "results.png").exists()
    rows = leaderboard.validate(result.submission, pipeline.ENVS)
    assert {r["submission"] for r in rows} == {"run"}


def test_run_evaluation_notes_a_tuning_protocol_and_writes_no_submission(toy_envs, tmp_path):
    notes = []
    result = run_evaluation(
        "scripted",
        [TOY_ID],
        protocol="dev",
        out=tmp_path / "dev",
        image_size=8,
        notify=lambda h, d: notes.append(h + d),
    )
    assert result.submission is None and not (tmp_path / "dev" / "submission.csv").exists()
    assert notes == ["submission.csv not written: 'dev' is a tuning protocol, never on the board"]


@pytest.mark.parametrize(
    ("kwargs", "option", "words"),
    [
        ({"protocol": "long"}, "--protocol", "unknown protocol 'long'"),
        ({"suite": "CrossFormer/Nope-v0"}, "--suite", "unknown env id"),
        ({"localizer": "gps"}, "--localizer", "unknown localizer"),
        ({"checkpoint": "x"}, "--checkpoint", "takes no checkpoint"),
    ],
)
def test_run_evaluation_refuses_bad_arguments_before_running(kwargs, option, words, tmp_path):
    with pytest.raises(EvaluationError, match=words) as refused:
        run_evaluation("random", **{"out": tmp_path / "o", **kwargs})
    assert refused.value.option == option and not (tmp_path / "o").exists()
