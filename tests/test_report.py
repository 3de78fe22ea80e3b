"""``crossformer-bench report``: averages and the Go1 rule, intervals, the paper's columns, and
refusing runs that do not compare."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from crossformer_bench import __version__, spec
from crossformer_bench.cli import app
from crossformer_bench.evaluation.report import (
    ReportError,
    build_report,
    render_markdown,
    write_csv,
)

SPOON, CARROT = "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/WidowX-CarrotOnPlate-v0"
UNCAP, GO1 = "CrossFormer/ALOHA-Uncap-v0", "CrossFormer/Go1-Walk-v0"
ROBUST = "CrossFormer/Go1-WalkRobust-v0"


def _run(path, episodes, protocol="paper", policy="crossformer", version=__version__):
    """An evaluation folder holding ``episodes``: {env_id: [score, ...]}."""
    path.mkdir(parents=True)
    config = {"policy": policy, "protocol": protocol, "benchmark_version": version}
    (path / "run.json").write_text(json.dumps(config))
    lines = [
        {"env_id": env_id, "seed": i, "score": s, "success": s == 1.0, "steps": 10}
        for env_id, scores in episodes.items()
        for i, s in enumerate(scores)
    ]
    (path / "episodes.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    return path


def test_averages_pool_an_embodiment_and_leave_the_go1_out_of_the_second(tmp_path):
    run = _run(
        tmp_path / "a",
        {SPOON: [1, 0, 0, 0], CARROT: [1, 1, 0, 0, 0, 0, 0, 0], UNCAP: [1, 1], GO1: [0.7, 0.9]},
        protocol="extended",
    )
    (column,) = build_report([("CrossFormer", [run])]).columns
    assert column.rows[SPOON].score == 0.25 and column.rows[SPOON].trials == 4
    lo, hi = column.rows[SPOON].ci
    assert 0.0 < lo < 0.25 < hi < 1.0  # Wilson, not a normal interval
    widowx = column.embodiments["WidowX"]
    assert widowx.score == pytest.approx(3 / 12) and widowx.trials == 12 and widowx.ci
    assert column.average.score == pytest.approx((3 / 12 + 1.0 + 0.8) / 3)
    assert column.average_without.score == pytest.approx((3 / 12 + 1.0) / 2)


def test_rows_beside_the_paper_are_shown_but_not_averaged(tmp_path):
    run = _run(tmp_path / "a", {GO1: [1.0], ROBUST: [0.2], UNCAP: [0.0]})
    report = build_report([("x", [run])])
    (column,) = report.columns
    assert column.rows[ROBUST].score == 0.2
    assert column.average.score == pytest.approx(0.5)
    assert "Go1-WalkRobust-v0" in render_markdown(report)


def test_a_column_gathers_runs_of_distinct_rows_and_the_paper_columns_stand_beside(tmp_path):
    a = _run(tmp_path / "sr-widowx", {SPOON: [1, 1]}, policy="crossformer")
    b = _run(tmp_path / "sr-aloha", {UNCAP: [0, 1]}, policy="act")
    report = build_report([("Single-Robot", [a, b])])
    (column,) = report.columns
    assert set(column.rows) == {SPOON, UNCAP} and column.policies == ("crossformer", "act")
    text = render_markdown(report)
    assert "| Single-Robot | Paper: Single-Robot | Paper: Best Prior | Paper: CrossFormer |" in text
    row = next(line for line in text.splitlines() if "Uncap the pen" in line)
    assert row.endswith("| 0.60 | 0.70 | 0.80 |")  # the paper's ALOHA Uncap row
    with pytest.raises(ReportError, match="both hold episodes of"):
        build_report([("x", [a, _run(tmp_path / "again", {SPOON: [0]})])])


def test_the_paper_averages_come_out_of_the_spec_as_the_paper_prints_them(tmp_path):
    paper = [r for r in spec.paper_env_specs()]
    run = _run(tmp_path / "all", {r.id: [0.0] for r in paper})
    last = render_markdown(build_report([("x", [run])])).split("**Average**")[1].splitlines()[0]
    assert last.split("|")[-4:-1] == [" 0.68 ", " 0.51 ", " 0.73 "]


@pytest.mark.parametrize(
    "second, message",
    [
        ({"protocol": "extended"}, "different protocols or benchmark versions"),
        ({"version": "0.0.1"}, "different protocols or benchmark versions"),
    ],
)
def test_runs_that_do_not_compare_are_refused(tmp_path, second, message):
    a = _run(tmp_path / "a", {SPOON: [1]})
    b = _run(tmp_path / "b", {CARROT: [1]}, **second)
    with pytest.raises(ReportError, match=message):
        build_report([("a", [a]), ("b", [b])])
    with pytest.raises(ReportError, match=message):
        build_report([("ab", [a, b])])


def test_bad_folders_are_named_and_a_cut_short_last_line_is_skipped_not_rewritten(tmp_path):
    with pytest.raises(ReportError, match="not an evaluation run"):
        build_report([("x", [tmp_path])])
    run = _run(tmp_path / "a", {SPOON: [1, 0]})
    log = run / "episodes.jsonl"
    text = log.read_text() + '{"env_id": "CrossFormer/WidowX-Spo'
    log.write_text(text)
    (column,) = build_report([("x", [run])]).columns
    assert column.rows[SPOON].trials == 2 and log.read_text() == text
    log.write_text("not json\n" + text)
    with pytest.raises(ReportError, match="episodes.jsonl:1: corrupt"):
        build_report([("x", [run])])
    (run / "run.json").write_text("[]")
    with pytest.raises(ReportError, match="not a run configuration"):
        build_report([("x", [run])])


def test_cli_writes_the_table_csv_and_both_figures(tmp_path):
    a = _run(tmp_path / "cf", {SPOON: [1, 0], GO1: [0.9]})
    b = _run(tmp_path / "sr", {SPOON: [0, 0]}, policy="mlp")
    out = tmp_path / "report"
    result = CliRunner().invoke(app, ["report", str(a), f"Single-Robot={b}", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "figure4.png",
        "figure5.png",
        "report.csv",
        "report.md",
    ]
    head = (out / "report.md").read_text().splitlines()[4]
    assert head.startswith("| Embodiment | Task | crossformer | Single-Robot |")
    lines = (out / "report.csv").read_text().splitlines()
    assert lines[0].startswith("column,env_id,embodiment,task,score,ci_low,ci_high,trials")
    assert any(x.startswith("crossformer,,,average without Go1 (1 of 12 rows),0.5,") for x in lines)
    bad = CliRunner().invoke(app, ["report", "=x", "--out", str(out)])
    assert bad.exit_code != 0 and "LABEL=RUN" in bad.output


def test_an_average_over_part_of_the_table_says_which_part(tmp_path):
    part = _run(tmp_path / "part", {SPOON: [1], GO1: [1.0]})
    whole = _run(tmp_path / "whole", {r.id: [0.0] for r in spec.paper_env_specs()})
    report = build_report([("part", [part]), ("whole", [whole])])
    n = len(spec.paper_env_specs())
    lines = render_markdown(report).splitlines()
    rows = {line.split("|")[1].strip(): line for line in lines if line.startswith("|")}
    assert f"1.00 (2; 2 of {n} rows) | 0.00 ({n}) |" in rows["**Average**"]
    assert f"1.00 (1; 1 of {n - 1} rows) | 0.00 ({n - 1}) |" in rows["**Average without Go1**"]
    write_csv(report, tmp_path / "r.csv")
    tasks = [line.split(",")[3] for line in (tmp_path / "r.csv").read_text().splitlines()]
    assert f"average ({2} of {n} rows)" in tasks and "average" in tasks


def test_cells_marked_where_paired_tests_tell_columns_apart_and_the_transfer_table(tmp_path):
    cf = _run(tmp_path / "cf", {SPOON: [1] * 20, UNCAP: [1, 0] * 10}, protocol="extended")
    sr = _run(tmp_path / "sr", {SPOON: [0] * 20, UNCAP: [0, 1] * 10}, protocol="extended")
    bp = _run(tmp_path / "bp", {SPOON: [1] * 20}, protocol="extended")
    report = build_report([("CrossFormer", [cf]), ("Single-Robot", [sr]), ("Best Prior", [bp])])
    spoon = report.paired["CrossFormer"].rows[0]
    assert spoon.p_value == pytest.approx(2 * 0.5**20)  # 20 seeds only the CrossFormer solves
    text = render_markdown(report)
    row = next(line for line in text.splitlines() if "Put the spoon" in line)
    assert row.count("(20) ▲") == 2 and "▼" not in row  # CrossFormer and Best Prior over SR
    uncap = next(line for line in text.splitlines() if "Uncap the pen" in line)
    assert "▲" not in uncap and "▼" not in uncap  # 10 discordant each way: cannot tell
    transfer = text.split("## Transfer, paired")[1]
    assert "| CrossFormer - Single-Robot | WidowX | 20 | +1.00 [+1.00, +1.00] |" in transfer
    assert "| CrossFormer - Best Prior | WidowX | 20 | +0.00 [+0.00, +0.00] | 1 |" in transfer


def test_rows_recorded_on_another_version_of_their_env_are_marked_stale(tmp_path):
    from crossformer_bench.evaluation.fingerprint import row_fingerprint

    run = _run(tmp_path / "a", {SPOON: [1, 0], CARROT: [0, 0]})
    config = json.loads((run / "run.json").read_text())
    config["fingerprints"] = {SPOON: row_fingerprint("paper", SPOON, 128), CARROT: "0" * 12}
    (run / "run.json").write_text(json.dumps(config))
    report = build_report([("x", [run])])
    assert report.columns[0].stale == (CARROT,)
    text = render_markdown(report).splitlines()
    spoon = next(line for line in text if "Put the spoon" in line)
    carrot = next(line for line in text if "Put the carrot" in line)
    assert "†" not in spoon and "(2) †" in carrot
    assert any(line.startswith("- †: recorded on another version") for line in text)
