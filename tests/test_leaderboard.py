"""Submission CSVs: what evaluate writes validates; malformed files are refused, by line."""

import re
from pathlib import Path

import pytest

from crossformer_bench.evaluation import RunConfig, summarize
from crossformer_bench.evaluation.fingerprint import row_fingerprint
from crossformer_bench.leaderboard import COLUMNS, SubmissionError, validate, write_submission
from crossformer_bench.spec import ENVS

SPOON, GO1 = "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/Go1-Walk-v0"
HEADER = ",".join(
    c for c in COLUMNS if c not in ("cpu", "latency", "fingerprint")
)  # optional, left out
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
    header = ",".join(c for c in COLUMNS if c not in ("localizer", "cpu", "latency", "fingerprint"))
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


# ----- one screen for every way a file comes in: validate, add and show ---------------------
ROW = dict(
    submission="sub", policy="scripted", checkpoint="", env_id=SPOON, protocol="paper",
    metric="success", trials="12", score="0.75", ci_low="", ci_high="", image_size="128",
    benchmark_version="0.1.0", date="2025-01-31", localizer="", cpu="", latency="",
    fingerprint=row_fingerprint("paper", SPOON, 128),
)  # fmt: skip
FORMULAS = ('=HYPERLINK("http://evil.example/","x")', "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)")


def _csv(*rows: dict, header=COLUMNS) -> bytes:
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerows([header, *([r.get(c, "") for c in header] for r in rows)])
    return buf.getvalue().encode()


def _hostile() -> dict[str, tuple[bytes | int, str]]:
    """Each hostile file (its bytes, or the size of an over-size one) and the problem named."""
    cases: dict[str, tuple[bytes | int, str]] = {}
    for i, col in enumerate(COLUMNS):
        formula = FORMULAS[i % len(FORMULAS)]
        cases[f"formula in {col}"] = (
            _csv(ROW | {col: formula}),
            f":2: cell {formula!r} starts with {formula[0]!r}",
        )
    cases |= {
        "control character": (_csv(ROW | {"policy": "ev\x1bil"}), ":2: control character(s)"),
        "line break in a cell": (_csv(ROW | {"policy": "two\nlines"}), "a cell holds a line break"),
        "not UTF-8": (_csv(ROW).replace(b"scripted", b"caf\xe9"), ":2: not UTF-8"),
        "over-size": (-1, "bytes, more than the"),
        "missing column": (_csv(ROW, header=COLUMNS[:-5]), ":1: missing column(s): date"),
        "unknown column": (_csv(ROW, header=(*COLUMNS, "notes")), ":1: unknown column(s): notes"),
        "NaN score": (_csv(ROW | {"score": "NaN"}), ":2: score must be finite, got 'NaN'"),
        "infinite score": (_csv(ROW | {"score": "inf"}), ":2: score must be finite"),
    }
    return cases


HOSTILE = _hostile()


def _put(path: Path, content: bytes | int, limit: int) -> Path:
    """Write a hostile file; an over-size one is sparse, one byte past ``limit``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, int):
        with path.open("wb") as f:
            f.truncate(limit + 1)
    else:
        path.write_bytes(content)
    return path


@pytest.fixture
def board(tmp_path):
    from crossformer_bench.leaderboard import add

    root = tmp_path / "board"
    good = tmp_path / "good.csv"
    good.write_bytes(_csv(ROW | {"submission": "kept", "policy": "kept-policy"}))
    add(good, root)
    return root


def _cli(*args) -> tuple[int, str]:
    from typer.testing import CliRunner

    from crossformer_bench import cli

    result = CliRunner().invoke(cli.app, [str(a) for a in args])
    return result.exit_code, " ".join(result.output.split())


@pytest.mark.parametrize("case", list(HOSTILE))
def test_validate_add_and_show_refuse_every_hostile_file_alike(tmp_path, board, case):
    from crossformer_bench import leaderboard
    from crossformer_bench.leaderboard import add, read_board

    content, problem = HOSTILE[case]
    sub = _put(tmp_path / "sub.csv", content, leaderboard.MAX_BYTES)
    before = (board / leaderboard.BOARD_FILE).read_bytes()
    for refuse in (lambda: validate(sub), lambda: add(sub, board)):
        with pytest.raises(SubmissionError, match=re.escape(problem)):
            refuse()
    assert (board / leaderboard.BOARD_FILE).read_bytes() == before
    shown = tmp_path / "hostile-board"
    _put(shown / leaderboard.BOARD_FILE, content, leaderboard.BOARD_MAX_BYTES)
    with pytest.raises(SubmissionError, match=re.escape(problem)):
        read_board(shown)

    for args, said in (
        (("leaderboard", "validate", sub), "invalid:"),
        (("leaderboard", "add", sub, "--board", board), "refused:"),
        (("leaderboard", "show", "--board", shown), "the board is broken:"),
    ):
        code, output = _cli(*args)
        assert code == 1 and said in output and problem in output, (args, output)
        assert "Traceback" not in output
    assert (board / leaderboard.BOARD_FILE).read_bytes() == before


def test_a_formula_name_is_refused_before_it_is_written(tmp_path):
    path = tmp_path / "submission.csv"
    results = summarize(_episodes(SPOON, [1.0] * 12), [ENVS[SPOON]], "paper")
    with pytest.raises(SubmissionError, match="cell '=HYPERLINK"):
        write_submission(path, results, RunConfig("scripted", "paper"), '=HYPERLINK("x")')
    assert not path.exists()


def test_an_empty_board_reads_empty_and_add_never_writes_one_show_refuses(
    tmp_path, board, monkeypatch
):
    from crossformer_bench import leaderboard
    from crossformer_bench.leaderboard import add, read_board

    empty = tmp_path / "empty"
    for text in (b"", b"\n", _csv()):
        _put(empty / leaderboard.BOARD_FILE, text, 0)
        assert read_board(empty) == []
    monkeypatch.setattr(leaderboard, "BOARD_MAX_ROWS", 1)
    before = (board / leaderboard.BOARD_FILE).read_bytes()
    sub = _put(tmp_path / "sub.csv", _csv(ROW), leaderboard.MAX_BYTES)
    with pytest.raises(SubmissionError, match="the board would not read back: .* more than 1 rows"):
        add(sub, board)
    assert (board / leaderboard.BOARD_FILE).read_bytes() == before
