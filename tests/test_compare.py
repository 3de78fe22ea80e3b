"""``compare``: paired tests of two runs on their shared seeds, checked against hand computations;
refusals of runs whose seeds are not the same episodes."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from crossformer_bench.cli import app
from crossformer_bench.evaluation.compare import (
    CompareError,
    compare_runs,
    holm,
    load_run,
    paired_test,
)
from crossformer_bench.spec import SUBGOAL_FRACTION, SUCCESS

UNCAP = "CrossFormer/ALOHA-Uncap-v0"
SUSHI = "CrossFormer/ALOHA-CutSushi-v0"
NAV = "CrossFormer/LoCoBot-Cornering-v0"


def _run(root, name, episodes, **config):
    """A run folder with ``episodes`` as (env_id, seed, value) and ``config`` over a default."""
    path = root / name
    path.mkdir()
    cfg = {"policy": name, "protocol": "extended", "image_size": 64, "benchmark_version": "0.1.0"}
    (path / "run.json").write_text(json.dumps({**cfg, **config}))
    lines = []
    for env_id, seed, v in episodes:
        success = bool(v) if env_id != NAV else None
        lines.append(json.dumps({"env_id": env_id, "seed": seed, "success": success, "score": v}))
    (path / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    return path


def _success(env_id, outcomes):
    return [(env_id, 1_000_000 + i, float(o)) for i, o in enumerate(outcomes)]


def test_mcnemar_and_wilcoxon_match_hand_computations():
    # 1 seed only A solves, 9 only B: two-sided binomial, 2 * (C(10,0) + C(10,1)) / 2^10.
    a = [1] + [0] * 9 + [1] * 5 + [0] * 5
    b = [0] + [1] * 9 + [1] * 5 + [0] * 5
    p, test = paired_test(SUCCESS, a, b)
    assert test == "McNemar exact" and p == pytest.approx(2 * 11 / 1024)
    assert paired_test(SUCCESS, [1, 0], [1, 0])[0] == 1.0
    # Six differences of distinct sizes, all positive: exact signed-rank p = 2 / 2^6.
    p, test = paired_test(SUBGOAL_FRACTION, [0.9, 0.8, 0.7, 0.6, 0.5, 0.4], [0.0] * 6)
    assert test == "Wilcoxon" and p == pytest.approx(2 / 64)


def test_holm_steps_down_and_stays_monotone():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])
    assert holm([]) == []


def test_rows_embodiments_and_overall_on_shared_seeds(tmp_path):
    a_uncap = [1] * 30 + [0] * 10
    b_uncap = [0] * 28 + [1] * 2 + [0] * 10  # A solves 28 seeds B fails, B 0 that A fails
    a = _run(tmp_path, "a", _success(UNCAP, a_uncap) + _success(SUSHI, [1, 0] * 10))
    b = _run(
        tmp_path,
        "b",
        _success(UNCAP, b_uncap + [1] * 5)  # 5 more seeds than A ran: not compared
        + _success(SUSHI, [0, 1] * 10)
        + [(NAV, 1_000_000, 0.5)],
    )
    c = compare_runs(load_run(a), load_run(b))
    uncap, sushi = c.rows
    assert (uncap.env_id, uncap.pairs, uncap.a, uncap.b) == (UNCAP, 40, 0.75, 0.05)
    assert uncap.p_value == pytest.approx(2 * 0.5**28)
    assert uncap.p_holm == pytest.approx(2 * uncap.p_value)  # the smaller of two p-values
    assert uncap.ci[0] > 0 and uncap.verdict(0.05, "a", "b") == "a better"
    # Sushi: 10 discordant each way, no difference.
    assert sushi.diff == 0 and sushi.p_value == 1.0 and sushi.p_holm == 1.0
    assert sushi.verdict(0.05, "a", "b") == "cannot tell"
    aloha, overall = c.groups
    assert aloha.label == "ALOHA" and aloha.pairs == 60
    assert aloha.diff == pytest.approx((0.7 * 40 + 0 * 20) / 60)
    assert aloha.ci[0] < aloha.diff < aloha.ci[1] and aloha.p_value < 0.05
    assert overall.diff == pytest.approx(aloha.diff)
    again = compare_runs(load_run(a), load_run(b))
    assert again == c  # the bootstrap is seeded


def test_a_single_pair_is_no_evidence_however_it_differs(tmp_path):
    """A bootstrap over one seed never varies; the paper protocol's Go1 row is one run."""
    a = compare_runs(
        load_run(_run(tmp_path, "a", [(NAV, 0, 0.998)])),
        load_run(_run(tmp_path, "b", [(NAV, 0, 0.997)])),
    )
    (row,), (group, overall) = a.rows, a.groups
    assert row.p_value == 1.0 and group.p_value == 1.0 and overall.p_value == 1.0
    assert group.verdict(0.05, "a", "b") == "cannot tell"
    many = [(NAV, i, 1.0) for i in range(12)]
    fewer = [(NAV, i, 0.0) for i in range(12)]
    c = compare_runs(load_run(_run(tmp_path, "c", many)), load_run(_run(tmp_path, "d", fewer)))
    assert c.groups[0].p_value == pytest.approx(2.0**-11)  # a sign test's floor at 12 pairs


def test_runs_of_other_episodes_are_refused(tmp_path):
    eps = _success(UNCAP, [1, 0, 1])
    a = load_run(_run(tmp_path, "a", eps, fingerprints={UNCAP: "abc", SUSHI: "x"}))
    for name, change, says in [
        ("p", {"protocol": "paper"}, "differ in protocol"),
        ("i", {"image_size": 128}, "differ in image_size"),
        ("v", {"benchmark_version": "0.2.0"}, "differ in benchmark_version"),
        ("f", {"fingerprints": {UNCAP: "abd"}}, f"fingerprint of {UNCAP}"),
    ]:
        other = load_run(_run(tmp_path, name, eps, **change))
        with pytest.raises(CompareError, match=says):
            compare_runs(a, other)
    same = load_run(_run(tmp_path, "s", eps, fingerprints={UNCAP: "abc"}))
    assert compare_runs(a, same).rows[0].pairs == 3
    unprinted = load_run(_run(tmp_path, "old", eps))  # no fingerprint: protocol decides
    assert compare_runs(a, unprinted).rows[0].pairs == 3
    elsewhere = load_run(_run(tmp_path, "e", _success(SUSHI, [1])))
    with pytest.raises(CompareError, match="share no"):
        compare_runs(a, elsewhere)


def test_unreadable_runs_name_the_problem_and_are_not_rewritten(tmp_path):
    path = _run(tmp_path, "a", _success(UNCAP, [1, 0]))
    text = (path / "episodes.jsonl").read_text() + '{"env_id": "CrossFormer/ALOHA-Unc'
    (path / "episodes.jsonl").write_text(text)
    assert len(load_run(path).scores) == 2  # a killed run's last line: skipped, not rewritten
    assert (path / "episodes.jsonl").read_text() == text
    (path / "episodes.jsonl").write_text('{"env_id": 1}\n' + text)
    with pytest.raises(CompareError, match="episodes.jsonl:1"):
        load_run(path)
    with pytest.raises(CompareError, match="neither a run folder"):
        load_run(tmp_path / "missing")
    bad = _run(tmp_path, "nan", [(UNCAP, 1, float("nan"))])
    with pytest.raises(CompareError, match="not finite"):
        load_run(bad)


def test_cli_prints_each_comparison_and_writes_markdown(tmp_path):
    a = _run(tmp_path, "a", _success(UNCAP, [1] * 12))
    b = _run(tmp_path, "b", _success(UNCAP, [0] * 12))
    c = _run(tmp_path, "c", _success(UNCAP, [1] * 11 + [0]))
    md = tmp_path / "cmp.md"
    r = CliRunner().invoke(app, ["compare", str(a), str(b), str(c), "--markdown", str(md)])
    assert r.exit_code == 0, r.output
    text = md.read_text()
    assert text.count("| ALOHA-Uncap-v0 | 12 |") == 2
    assert f"`{a}` better" not in text and f"{a} better" in text  # A beats B at p = 2^-11
    assert "cannot tell" in text  # A against C: one discordant seed
    assert "| 0.000488 (McNemar exact) |" in text  # 2 * 0.5^12
    r = CliRunner().invoke(app, ["compare", str(a)])
    assert r.exit_code == 1 and "at least two runs" in r.output
