"""Submission CSVs: what evaluate writes validates; malformed files are refused, by line."""

import re
from pathlib import Path

import pytest

from crossformer_bench.evaluation import RunConfig, summarize
from crossformer_bench.leaderboard import COLUMNS, SubmissionError, validate, write_submission
from crossformer_bench.spec import ENVS

SPOON, GO1 = "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/Go1-Walk-v0"
HEADER = ",".join(c for c in COLUMNS if c != "cpu")  # an optional column left out
GOOD = f"sub,scripted,,{SPOON},paper,success,12,0.75,,,128,0.1.0,2025-01-31,"
# Same submission, another env, but a different image size: not one run.
OTHER_RUN = GOOD.replace(SPOON, "CrossFormer/WidowX-CarrotOnPlate-v0").replace(",128,", ",64,")
SCHEMA = Path(__file__).parents[1] / "leaderboard" / "SCHEMA.md"


def _write(tmp_path, *rows, header=HEADER):
    path = tmp_path / "sub.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def _episodes(env_id, scores):
    return [{"env_id": env_id, "seed": i, "score": s, "steps": 1} for i, s in enumerate(scores)]


@pytest.mark.parametrize("protocol", ["paper", "extended"])
def test_written_submission_validates(tmp_path, protocol):
    n = 12 if protocol == "paper" else 80
    episodes = _episodes(SPOON, [1.0] * (n - 3) + [0.0] * 3) + _episodes(GO1, [0.9, 1.1] * (n // 2))
    if protocol == "paper":
        episodes = episodes[: n + 1]
    results = summarize(episodes, [ENVS[SPOON], ENVS[GO1]], protocol)
    config = RunConfig("scripted", protocol)
    path = write_submission(tmp_path / "submission.csv", results, config, "scripted-run")
    rows = validate(path)
    assert [(r["env_id"], r["trials"]) for r in rows] == [(SPOON, n), (GO1, n if n > 12 else 1)]
    assert rows[0]["score"] == pytest.approx((n - 3) / n, abs=1e-6)
    assert (rows[0]["ci_low"] is None) == (protocol == "paper")


def test_schema_example_validates(tmp_path):
    example = re.search(r"```csv\n(.*?)```", SCHEMA.read_text(), re.S).group(1)
    path = tmp_path / "example.csv"
    path.write_text(example)
    assert len(validate(path)) == 2


@pytest.mark.parametrize(
    ("rows", "header", "problem"),
    [
        ([GOOD], HEADER.replace(",trials", ""), r"sub.csv:1: missing column\(s\): trials"),
        ([GOOD.replace(",0.75,", ",1.25,")], HEADER, r":2: score must be in \[0.0, 1.0\]"),
        ([GOOD.replace(SPOON, "CrossFormer/WidowX-Nope-v0")], HEADER, r":2: unknown env_id"),
        ([GOOD.replace(",12,", ",10,")], HEADER, r":2: trials must be exactly 12 .* got 10"),
        ([GOOD, GOOD], HEADER, r":3: duplicate row .* \(first on line 2\)"),
        (
            [GOOD.replace(",12,", ",twelve,")],
            HEADER,
            r":2: trials must be an integer, got 'twelve'",
        ),
        ([GOOD.replace(",0.75,", ",high,")], HEADER, r":2: score must be a number, got 'high'"),
        ([GOOD.replace(",0.75,", ",nan,")], HEADER, r":2: score must be finite"),
        ([GOOD.replace(",0.75,", ",0.7,")], HEADER, r":2: score 0.7 is not a whole number"),
        ([GOOD.replace(",success,", ",subgoal_fraction,")], HEADER, r":2: metric of .* 'success'"),
        (
            [GOOD.replace(",paper,", ",long,")],
            HEADER,
            r":2: unknown protocol 'long'; valid: paper, extended$",
        ),
        (
            [GOOD.replace(",paper,", ",dev,")],
            HEADER,
            r":2: protocol 'dev' is for tuning and never on the board",
        ),
        ([GOOD.replace(",,,128", ",0.5,0.9,128")], HEADER, r":2: ci_low and ci_high must be empty"),
        ([GOOD.replace(",128,", ",4,")], HEADER, r":2: image_size must be >= 8"),
        ([GOOD.replace("2025-01-31", "31/01/2025")], HEADER, r":2: date must be YYYY-MM-DD"),
        ([GOOD + ",extra"], HEADER, r":2: row has a different number of fields"),
        ([GOOD, OTHER_RUN], HEADER, r":3: image_size differ from line 2 of the same submission"),
        ([], HEADER, r"sub.csv: no rows"),
        ([GOOD + "policy"], HEADER, r":2: localizer is for navigation envs only"),
        ([GOOD + "vint"], HEADER, r":2: localizer must be empty \(ground truth\) .* got 'vint'"),
    ],
)
def test_malformed_submissions_are_refused(tmp_path, rows, header, problem):
    path = _write(tmp_path, *rows, header=header)
    with pytest.raises(SubmissionError, match=problem):
        validate(path)


def test_a_file_without_the_optional_localizer_column_reads_as_ground_truth(tmp_path):
    header = ",".join(c for c in COLUMNS if c not in ("localizer", "cpu"))
    rows = validate(_write(tmp_path, GOOD.removesuffix(","), header=header))
    assert rows[0]["localizer"] == ""
    nav = GOOD.replace(SPOON, "CrossFormer/LoCoBot-Cornering-v0").replace(",12,", ",2,")
    nav = nav.replace(",success,", ",subgoal_fraction,")
    assert validate(_write(tmp_path, nav + "policy"))[0]["localizer"] == "policy"


def test_extended_rows_need_a_consistent_interval(tmp_path):
    row = f"sub,p,,{SPOON},extended,success,80,0.75,{{}},{{}},128,0.1.0,2025-01-31,"
    with pytest.raises(SubmissionError, match="ci_low and ci_high are required"):
        validate(_write(tmp_path, row.format("", "")))
    with pytest.raises(SubmissionError, match="ci_low <= score <= ci_high"):
        validate(_write(tmp_path, row.format("0.8", "0.9")))
    assert validate(_write(tmp_path, row.format("0.64", "0.83")))[0]["ci_high"] == 0.83


def test_every_problem_is_reported(tmp_path):
    bad = [GOOD.replace(",12,", ",8,"), GOOD.replace(SPOON, "X/Y-v0")]
    with pytest.raises(SubmissionError) as err:
        validate(_write(tmp_path, *bad))
    assert str(err.value).count("sub.csv:") == 2


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "submission.csv"
    path.write_text("old\n")
    results = summarize(_episodes(SPOON, [1.0] * 5), [ENVS[SPOON]], "paper")
    with pytest.raises(SubmissionError, match="trials must be exactly 12"):
        write_submission(path, results, RunConfig("scripted", "paper"), "s")
    assert path.read_text() == "old\n"
    assert list(tmp_path.iterdir()) == [path]
