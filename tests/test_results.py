"""The results table and plot on hand-made episodes: scores, trial counts, averages."""

import pytest

from crossformer_bench.evaluation import RunConfig, render_markdown, summarize
from crossformer_bench.evaluation.results import (
    embodiment_averages,
    overall_average,
    plot_results,
)
from crossformer_bench.spec import ENVS, SUCCESS, paper_env_specs


def _episodes(env_id, scores):
    return [
        {"env_id": env_id, "seed": i, "score": s, "success": s == 1.0, "steps": 10}
        for i, s in enumerate(scores)
    ]


SPOON, CARROT = "CrossFormer/WidowX-SpoonOnCloth-v0", "CrossFormer/WidowX-CarrotOnPlate-v0"
FLIP, GO1 = "CrossFormer/Franka-FlipPot-v0", "CrossFormer/Go1-Walk-v0"
LOCO = "CrossFormer/LoCoBot-Cornering-v0"


@pytest.fixture
def hand_made():
    """WidowX 3/4 and 1/2, Franka 1/4, LoCoBot 0.5 and 1.0, Go1 0.8."""
    return (
        _episodes(SPOON, [1, 1, 1, 0])
        + _episodes(CARROT, [1, 0])
        + _episodes(FLIP, [0, 0, 1, 0])
        + _episodes(LOCO, [0.5, 1.0])
        + _episodes(GO1, [0.8])
    )


def test_summary_and_averages(hand_made):
    results = summarize(hand_made, paper_env_specs(), "paper")
    assert [(r.spec.id, r.trials, r.score) for r in results] == [
        (SPOON, 4, 0.75),
        (CARROT, 2, 0.5),
        (FLIP, 4, 0.25),
        (LOCO, 2, 0.75),
        (GO1, 1, 0.8),
    ]
    widowx = embodiment_averages(results)["WidowX"]
    assert (widowx.score, widowx.trials) == (pytest.approx(4 / 6), 6)  # pooled over trials
    overall = overall_average(results)
    assert overall.score == pytest.approx((4 / 6 + 0.25 + 0.75 + 0.8) / 4)
    assert overall.trials == 13
    without = overall_average(results, exclude=("Go1",))
    assert without.score == pytest.approx((4 / 6 + 0.25 + 0.75) / 3)
    assert without.trials == 12


def test_markdown_table(hand_made):
    results = summarize(hand_made, paper_env_specs(), "paper")
    config = RunConfig("scripted", "paper", image_size=64)
    text = render_markdown(results, config, missing=["CrossFormer/Tello-Cornering-v0"])
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert rows[0] == "| Embodiment | Task | scripted |"
    assert rows[2:] == [
        "| WidowX | Put the spoon on the cloth | 0.75 (4) |",
        "|  | Put the carrot on the plate | 0.50 (2) |",
        "|  | *WidowX average* | 0.67 (6) |",
        "| Franka | Flip the pot upright | 0.25 (4) |",
        "| LoCoBot | Cornering | 0.75 (2) |",
        "| Go1 | Walk forward | 0.80 (1) |",
        "| **Average** |  | 0.62 (13) |",
        "| **Average without Go1** |  | 0.56 (12) |",
    ]
    assert "Not evaluated (env not built yet): CrossFormer/Tello-Cornering-v0" in text


def test_extended_table_has_confidence_intervals():
    results = summarize(_episodes(SPOON, [1] * 8 + [0] * 2), [ENVS[SPOON]], "extended")
    text = render_markdown(results, RunConfig("scripted", "extended"))
    assert "| Embodiment | Task | scripted | 95% CI |" in text
    assert "| WidowX | Put the spoon on the cloth | 0.80 (10) | [0.49, 0.94] |" in text


def test_paper_scores_reproduce_the_papers_average():
    """Episodes with the paper's CrossFormer scores give the paper's average, 0.73 (116)."""
    episodes = []
    for spec in paper_env_specs():
        n = spec.paper_trials
        if spec.metric == SUCCESS:
            k = round(spec.paper_score * n)
            episodes += _episodes(spec.id, [1.0] * k + [0.0] * (n - k))
        else:
            episodes += _episodes(spec.id, [spec.paper_score] * n)
    results = summarize(episodes, paper_env_specs(), "paper")
    assert f"{overall_average(results).score:.2f}" == "0.73"
    assert overall_average(results, exclude=("Go1",)).trials == 116


def test_unknown_env_in_episodes_is_an_error():
    with pytest.raises(ValueError, match="not among the specs"):
        summarize(_episodes("Other/Env-v0", [1]), paper_env_specs(), "paper")


def test_plot_writes_a_png(hand_made, tmp_path):
    results = summarize(hand_made, paper_env_specs(), "paper")
    path = plot_results(results, tmp_path / "results.png", "scripted: paper protocol")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_diverged_and_clipped_episodes_are_reported():
    episodes = _episodes(SPOON, [1.0, 0.0, 0.0])
    episodes[1]["diverged"] = "non-finite qpos"
    episodes[2]["clipped_steps"] = 4
    results = summarize(episodes, [ENVS[SPOON]], "paper")
    assert (results[0].diverged, results[0].clipped_steps, results[0].steps) == (1, 4, 30)
    text = render_markdown(results, RunConfig("random", "paper"))
    assert f"{SPOON}: 1 of 3 episodes diverged" in text
    assert f"{SPOON}: actions clipped to the action space on 4 of 30 steps" in text


def test_partial_success_is_counted_where_the_env_reports_it():
    episodes = _episodes(SPOON, [1.0, 0.0, 0.0]) + _episodes(LOCO, [0.5])
    for e, partial in zip(episodes, (True, True, False, True), strict=True):
        e["partial_success"] = partial
    results = summarize(episodes + _episodes(CARROT, [0.0]), paper_env_specs(), "paper")
    assert [r.partial for r in results] == [2, None, 1]  # no stage reported: None
    text = render_markdown(results, RunConfig("random", "paper"))
    assert "Partial success" in text and "spoon on the cloth 2/3" in text
    assert "carrot" not in text.split("Partial success")[1].split("\n")[0]  # no stage: no entry


def _board_row(policy, env_id, score, trials, protocol="paper", checkpoint="", version="0.1.0"):
    return {
        "policy": policy,
        "checkpoint": checkpoint,
        "env_id": env_id,
        "protocol": protocol,
        "score": score,
        "trials": trials,
        "benchmark_version": version,
    }


def test_reference_columns_come_from_the_boards_rows_on_the_same_protocol(hand_made):
    from crossformer_bench.evaluation import REFERENCE_POLICIES, reference_scores

    board = [
        _board_row("replay", SPOON, 0.25, 12),
        _board_row("random", SPOON, 0.0, 12),
        _board_row("random", CARROT, 0.0, 12),
        _board_row("random", FLIP, 0.5, 75, protocol="extended"),  # another protocol
        _board_row("expert", FLIP, 1.0, 12, checkpoint="ckpt"),  # a checkpoint: not a reference
        _board_row("my-policy", FLIP, 1.0, 12),  # not a reference policy
    ]
    refs = reference_scores(board, "paper")
    assert list(refs) == ["random", "replay"]  # REFERENCE_POLICIES order, present ones only
    assert set(refs) <= set(REFERENCE_POLICIES)
    assert set(refs["random"]) == {SPOON, CARROT}
    results = summarize(hand_made, paper_env_specs(), "paper")
    text = render_markdown(results, RunConfig("scripted", "paper", image_size=64), (), refs)
    header = next(line for line in text.splitlines() if line.startswith("| Embodiment"))
    assert header == "| Embodiment | Task | scripted | random | replay |"
    spoon = next(line for line in text.splitlines() if "Put the spoon on the cloth" in line)
    assert spoon.endswith("| 0.00 (12) | 0.25 (12) |")
    flip = next(line for line in text.splitlines() if "Flip the pot upright" in line)
    assert flip.endswith("| 0.25 (4) | | |")  # no reference rows for FlipPot: blank cells
    assert "Reference columns (random, replay)" in text
    # The evaluated policy never gets a second column of its own.
    text = render_markdown(results, RunConfig("random", "paper", image_size=64), (), refs)
    assert "| Embodiment | Task | random | replay |" in text


def test_no_reference_rows_says_so(hand_made):
    results = summarize(hand_made, paper_env_specs(), "paper")
    note = "No reference columns: the board has none."
    text = render_markdown(results, RunConfig("scripted", "paper", image_size=64), (), {}, note)
    assert "| Embodiment | Task | scripted |\n" in text and note in text


def test_a_row_beside_the_papers_names_itself():
    robust = ENVS["CrossFormer/Go1-WalkRobust-v0"]
    eps = _episodes(GO1, [0.8]) + _episodes(robust.id, [0.5])
    results = summarize(eps, [ENVS[GO1], robust], "paper")
    text = render_markdown(results, RunConfig("scripted", "paper", image_size=64))
    assert "| Walk forward (Go1-WalkRobust-v0) | 0.50 (1) |" in text
    assert "| Go1 | Walk forward | 0.80 (1) |" in text
