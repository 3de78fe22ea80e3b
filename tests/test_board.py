"""The leaderboard: add refuses hostile or malformed files by line and never leaves the board
changed; show ranks submissions by overall average with the paper's per-embodiment averages."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from crossformer_bench import leaderboard
from crossformer_bench.evaluation.fingerprint import row_fingerprint
from crossformer_bench.evaluation.protocol import PROTOCOLS
from crossformer_bench.leaderboard import COLUMNS, SubmissionError, add, read_board, render_board
from crossformer_bench.spec import ENVS

SPOON = "CrossFormer/WidowX-SpoonOnCloth-v0"
CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
UNCAP = "CrossFormer/ALOHA-Uncap-v0"
HEADER = ",".join(COLUMNS)


def _row(sub="a", policy="scripted", env=SPOON, score="0.75", trials="12", **kw):
    """A submission row; its fingerprint today's for its protocol, env and image size."""
    cells = dict(
        submission=sub, policy=policy, checkpoint="", env_id=env, protocol="paper",
        metric="success", trials=trials, score=score, ci_low="", ci_high="", image_size="128",
        benchmark_version="0.1.0", date="2026-12-16", localizer="", cpu="", latency="",
    ) | kw  # fmt: skip
    if "fingerprint" not in cells and env in ENVS and cells["protocol"] in PROTOCOLS:
        cells["fingerprint"] = row_fingerprint(
            cells["protocol"], env, int(cells["image_size"]), cells["benchmark_version"]
        )
    return ",".join(cells.get(c, "") for c in COLUMNS)


def _file(tmp_path, *rows, name="sub.csv", raw: bytes | None = None) -> Path:
    path = tmp_path / name
    path.write_bytes(raw if raw is not None else ("\n".join([HEADER, *rows]) + "\n").encode())
    return path


@pytest.fixture
def board(tmp_path):
    root = tmp_path / "board"
    add(_file(tmp_path, _row("a"), _row("a", env=CARROT, score="0.5"), name="first.csv"), root)
    return root


def _snapshot(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir())}


def test_add_appends_and_show_ranks_by_overall_average(tmp_path, board):
    add(_file(tmp_path, _row("b", "random", score="0"), _row("b", "random", env=UNCAP,
        score="0.1", trials="10")), board)  # fmt: skip
    rows = read_board(board)
    assert [r["submission"] for r in rows] == ["a", "a", "b", "b"]
    md = render_board(rows)
    lines = md.splitlines()
    assert lines[0].startswith("| rank | submission | policy | protocol | tasks | average |")
    assert "WidowX" in lines[0] and "ALOHA" in lines[0]
    assert lines[2].startswith("| 1 | a | scripted | paper | 2 | 0.625 (2 of 13 paper rows) |")
    # b: WidowX 0 and ALOHA 0.1, the mean of the embodiment scores
    assert lines[3].startswith("| 2 | b | random | paper | 2 | 0.050 (2 of 13 paper rows) | 0.000")
    csv_text = render_board(rows, "csv")
    assert csv_text.splitlines()[1].startswith("1,a,scripted,paper,2,0.625 (2 of 13 paper rows)")


def test_a_policy_localised_run_is_its_own_entry(tmp_path, board):
    """ViNT with ground truth and with its own localizer: two entries, each refused twice."""
    nav = dict(policy="vint", checkpoint="assets/vint_cpu", env="CrossFormer/LoCoBot-Cornering-v0",
               trials="2", score="0.5", metric="subgoal_fraction")  # fmt: skip
    add(_file(tmp_path, _row("truth", **nav), name="t.csv"), board)
    add(_file(tmp_path, _row("own", localizer="policy", **nav), name="o.csv"), board)
    assert [r["localizer"] for r in read_board(board)][-2:] == ["", "policy"]
    with pytest.raises(SubmissionError, match="with localizer 'policy'"):
        add(_file(tmp_path, _row("again", localizer="policy", **nav), name="a.csv"), board)
    assert "vint (own localizer)" in render_board(read_board(board))


def test_show_ranks_a_full_submission_above_a_partial_one_with_a_higher_mean():
    from crossformer_bench.spec import paper_env_specs

    def row(sub, env, score):
        return dict(submission=sub, policy="p", protocol="paper", env_id=env, trials=10,
                    score=score, image_size=128, benchmark_version="0.1.0",
                    fingerprint=row_fingerprint("paper", env, 128))  # fmt: skip

    rows = [row("full", s.id, 0.1) for s in paper_env_specs()]
    rows += [row("part", SPOON, 1.0), row("two", UNCAP, 1.0), row("two", CARROT, 0.5)]
    lines = render_board(rows).splitlines()[2:]
    assert [line.split(" | ")[1] for line in lines] == ["full", "two", "part"]
    assert lines[0].split(" | ")[5] == "0.100"
    assert lines[2].split(" | ")[5] == "1.000 (1 of 13 paper rows)"


def test_show_never_prints_a_negative_zero():
    from crossformer_bench.leaderboard import _score_cell

    assert _score_cell(-1e-7) == "0.000"
    assert _score_cell(-0.0004) == "0.000"
    assert _score_cell(-0.002) == "-0.002"


HOSTILE = {
    "unknown env id": ([_row("x", env="CrossFormer/Nope-v0")], ":2: unknown env_id"),
    "score of 1.5": ([_row("x", score="1.5")], ":2: score must be in [0.0, 1.0]"),
    "duplicate of the board": ([_row("x")], ":2: the board already has policy 'scripted'"),
    "submission name taken": ([_row("a", policy="other")], ":2: submission name 'a' is taken"),
    "formula cell": ([_row("x", policy="=HYPERLINK(1)")], ":2: cell '=HYPERLINK(1)' starts with"),
    "plus formula": ([_row("x", checkpoint="+cmd")], ":2: cell '+cmd' starts with '+'"),
    "minus formula": ([_row("x", checkpoint="-2+3")], ":2: cell '-2+3' starts with '-'"),
    "at formula": ([_row("x", policy="@SUM(A1)")], ":2: cell '@SUM(A1)' starts with '@'"),
    "control character": ([_row("x", policy="ev\x07il")], ":2: control character(s) U+0007"),
    "wrong columns": (["a,b,c"], ":2: row has a different number of fields"),
    "repeat within the file": ([_row("x", policy="p"), _row("y", policy="p")], ":3: repeats"),
}


@pytest.mark.parametrize("case", list(HOSTILE))
def test_hostile_or_bad_files_are_refused_by_line_and_the_board_is_untouched(tmp_path, board, case):
    rows, problem = HOSTILE[case]
    before = _snapshot(board)
    with pytest.raises(SubmissionError, match=re.escape(problem)):
        add(_file(tmp_path, *rows), board)
    assert _snapshot(board) == before


def test_wrong_encoding_huge_files_and_bad_headers_are_refused(tmp_path, board):
    before = _snapshot(board)
    latin = (HEADER + "\n" + _row("x", policy="caf\xe9") + "\n").encode("latin-1")
    with pytest.raises(SubmissionError, match=":2: not UTF-8"):
        add(_file(tmp_path, raw=latin), board)
    with pytest.raises(SubmissionError, match="byte-order mark"):
        add(_file(tmp_path, raw=b"\xef\xbb\xbf" + (HEADER + "\n" + _row("x")).encode()), board)
    huge = _file(tmp_path, raw=b"x" * (leaderboard.MAX_BYTES + 1))
    with pytest.raises(SubmissionError, match="more than the 1000000 allowed"):
        add(huge, board)
    with pytest.raises(SubmissionError, match=":1: missing column"):
        add(_file(tmp_path, raw=b"submission,policy\nx,y\n"), board)
    assert _snapshot(board) == before


def test_negative_numbers_are_numbers_not_formulas(tmp_path, board):
    go1 = "CrossFormer/Go1-Walk-v0"
    row = _row("g", env=go1, metric="normalized_reward", score="-0.25", trials="3")
    from crossformer_bench import spec

    row = row.replace(",3,", f",{spec.ENVS[go1].paper_trials},")
    assert add(_file(tmp_path, row), board) == 1


def test_cli_add_and_show(tmp_path, board):
    cli = str(Path(sys.executable).with_name("crossformer-bench"))
    bad = _file(tmp_path, _row("x", score="1.5"))
    before = _snapshot(board)
    done = subprocess.run(
        [cli, "leaderboard", "add", str(bad), "--board", str(board)], capture_output=True,
        text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 1 and "sub.csv:2: score must be" in done.stderr
    assert _snapshot(board) == before
    shown = subprocess.run(
        [cli, "leaderboard", "show", "--board", str(board), "--format", "csv"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert shown.returncode == 0 and shown.stdout.startswith("rank,submission,policy")


def test_the_shipped_board_reads():
    assert read_board() == [] or all(r["env_id"] for r in read_board())


def test_replace_swaps_the_rows_of_a_rerun_and_nothing_else(tmp_path, board):
    add(_file(tmp_path, _row("r", "random", score="0.25"), name="r1.csv"), board)
    rerun = _file(tmp_path, _row("r", "random", score="0"), name="r2.csv")
    before = _snapshot(board)
    with pytest.raises(SubmissionError, match="already has policy 'random'"):
        add(rerun, board)
    assert _snapshot(board) == before
    assert add(rerun, board, replace=True) == 1
    rows = read_board(board)
    assert [(r["submission"], r["policy"], r["score"]) for r in rows] == [
        ("a", "scripted", 0.75),
        ("a", "scripted", 0.5),
        ("r", "random", 0.0),
    ]


def test_a_rerun_of_some_rows_keeps_its_submission_name_and_no_one_else_can_take_it(
    tmp_path, board
):
    add(_file(tmp_path, _row("r", "random"), _row("r", "random", env=CARROT), name="r1.csv"), board)
    one = _file(tmp_path, _row("r", "random", env=CARROT, score="0"), name="r2.csv")
    with pytest.raises(SubmissionError, match="submission name 'r' is taken"):
        add(one, board)
    assert add(one, board, replace=True) == 1
    rows = [(r["submission"], r["env_id"], r["score"]) for r in read_board(board)]
    assert rows[2:] == [("r", SPOON, 0.75), ("r", CARROT, 0.0)]
    before = _snapshot(board)
    other = _row("r", "mean-action", env=UNCAP, score="0.1", trials="10")
    other = _file(tmp_path, other, name="r3.csv")
    with pytest.raises(SubmissionError, match="submission name 'r' is taken"):
        add(other, board, replace=True)
    assert _snapshot(board) == before


def test_two_checkpoints_of_one_policy_are_two_entries_and_one_checkpoint_is_one(tmp_path, board):
    cf = _row("cf", "crossformer", checkpoint="assets/crossformer_cpu")
    add(_file(tmp_path, cf, name="cf.csv"), board)
    sr = _row("sr", "crossformer", checkpoint="assets/single_robot_nav")
    assert add(_file(tmp_path, sr, name="sr.csv"), board) == 1
    again = _row("again", "crossformer", checkpoint="assets/single_robot_nav")
    with pytest.raises(SubmissionError, match="of checkpoint 'assets/single_robot_nav'"):
        add(_file(tmp_path, again, name="again.csv"), board)


def test_a_submission_names_a_checkpoint_inside_the_project_by_its_relative_path(
    tmp_path, monkeypatch
):
    from crossformer_bench.evaluation.results import TaskResult
    from crossformer_bench.evaluation.runner import RunConfig
    from crossformer_bench.leaderboard import submission_rows
    from crossformer_bench.spec import ENVS

    monkeypatch.chdir(tmp_path)
    result = TaskResult(ENVS[UNCAP], 2, 0.5, None, 0, 0, 0)
    inside = RunConfig("act", "paper", checkpoint=str(tmp_path / "assets" / "act_cpu"))
    outside = RunConfig("act", "paper", checkpoint="/elsewhere/act_cpu")
    assert submission_rows([result], inside, "s")[0]["checkpoint"] == "assets/act_cpu"
    assert submission_rows([result], outside, "s")[0]["checkpoint"] == "/elsewhere/act_cpu"


def test_the_cpu_column_names_a_cpu_kind_or_is_empty(tmp_path):
    """The kind of CPU that recorded a row (vendor and instruction set) rides along to the board;
    anything else in the column is refused by line."""
    root = tmp_path / "board"
    add(_file(tmp_path, _row("a", cpu="amd-avx2+intel-avx512")), root)
    assert [r["cpu"] for r in read_board(root)] == ["amd-avx2+intel-avx512"]
    with pytest.raises(SubmissionError, match=r"sub.csv:2: .*cpu must be empty or like"):
        add(_file(tmp_path, _row("b", cpu="pentium")), root)


def test_a_row_of_another_fingerprint_is_refused_unless_kept_stale(tmp_path, board, monkeypatch):
    from crossformer_bench.envs.aloha import uncap
    from crossformer_bench.evaluation import fingerprint

    recorded = _row("u", env=UNCAP, score="0.1", trials="10")  # today's fingerprint
    monkeypatch.setattr(uncap, "PEN_HIGH", uncap.PEN_HIGH + 0.01)  # the pen's range widens
    fingerprint.clear_cache()
    try:
        before = _snapshot(board)
        with pytest.raises(SubmissionError, match=f"fingerprint .* of {UNCAP} is not today's"):
            add(_file(tmp_path, recorded), board)
        assert _snapshot(board) == before
        assert add(_file(tmp_path, recorded), board, stale=True) == 1
        shown = render_board(read_board(board))
        assert "| scripted (stale: 1 of 1 rows) |" in shown
        unprinted = _row("v", policy="other", fingerprint="")
        with pytest.raises(SubmissionError, match=r"fingerprint \(none\)"):
            add(_file(tmp_path, unprinted), board)
        bad = _row("w", policy="other", fingerprint="xyz")
        with pytest.raises(SubmissionError, match="fingerprint must be empty or 12 hex"):
            add(_file(tmp_path, bad), board)
    finally:
        monkeypatch.undo()
        fingerprint.clear_cache()


def test_latency_runs_are_their_own_entries_and_say_so(tmp_path, board):
    add(_file(tmp_path, _row("slow", latency="100")), board)  # same policy, env: 100 ms
    shown = render_board(read_board(board))
    assert "| scripted (100 ms latency) |" in shown
    with pytest.raises(SubmissionError, match="latency must be empty, milliseconds"):
        add(_file(tmp_path, _row("bad", latency="fast")), board)
