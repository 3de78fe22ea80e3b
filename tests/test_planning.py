"""Trial planning: the textbook formulas, simulations that agree with them, and the inverse."""

import math
import re

import numpy as np
import pytest
from scipy import stats
from typer.testing import CliRunner

from crossformer_bench import cli
from crossformer_bench.evaluation import planning
from crossformer_bench.evaluation.planning import detectable_delta, trials_needed


def test_the_unpaired_formula_is_the_textbook_pooled_one():
    """p0 0.3 against 0.5, alpha 0.05, power 0.8: 93 a group (Fleiss, no continuity correction)."""
    za, zb = stats.norm.ppf(0.975), stats.norm.ppf(0.8)
    p0, p1 = 0.3, 0.5
    bar = (p0 + p1) / 2
    by_hand = za * math.sqrt(2 * bar * (1 - bar)) + zb * math.sqrt(p0 * (1 - p0) + p1 * (1 - p1))
    by_hand = by_hand**2 / (p1 - p0) ** 2
    plan = trials_needed(0.3, 0.2)
    assert plan.trials == math.ceil(by_hand) == 93
    assert plan.method == "normal" and "pooled" in plan.test


def test_the_unpaired_formula_is_near_statsmodels_arcsine_one():
    power_mod = pytest.importorskip(
        "statsmodels.stats.power", reason="statsmodels is not installed (not a dependency)"
    )
    from statsmodels.stats.proportion import proportion_effectsize

    h = proportion_effectsize(0.5, 0.3)
    theirs = power_mod.NormalIndPower().solve_power(h, alpha=0.05, power=0.8, ratio=1)
    assert trials_needed(0.3, 0.2).trials == pytest.approx(theirs, rel=0.05)


def test_the_paired_formula_is_connors_mcnemar_one():
    za, zb = stats.norm.ppf(0.975), stats.norm.ppf(0.8)
    delta, psi = 0.1, 0.25
    by_hand = (za * math.sqrt(psi) + zb * math.sqrt(psi - delta**2)) ** 2 / delta**2
    assert trials_needed(0.3, delta, paired=True, discordant=psi).trials == math.ceil(by_hand)
    least = (za * math.sqrt(delta) + zb * math.sqrt(delta - delta**2)) ** 2 / delta**2
    assert trials_needed(0.3, delta, paired=True).trials == math.ceil(least) == 77


@pytest.mark.parametrize("kw", [{}, {"paired": True}, {"paired": True, "discordant": 0.3}], ids=str)
def test_simulation_agrees_with_the_normal_approximation(kw):
    normal = trials_needed(0.3, 0.2, **kw).trials
    simulated = trials_needed(0.3, 0.2, method="simulation", simulations=1000, **kw)
    # The exact tests are a little conservative: a few more trials, never fewer by much.
    assert 0.9 * normal <= simulated.trials <= 1.2 * normal
    assert simulated.achieved_power >= 0.8 and "simulations" in simulated.test
    again = trials_needed(0.3, 0.2, method="simulation", simulations=1000, **kw)
    assert again == simulated  # a fixed seed: the same plan every run


def test_pairing_needs_fewer_trials_when_the_policies_rarely_disagree():
    unpaired = trials_needed(0.3, 0.1).trials
    assert trials_needed(0.3, 0.1, paired=True, discordant=0.15).trials < unpaired / 2
    for method in planning.METHODS:
        low = trials_needed(0.3, 0.1, paired=True, method=method, simulations=400).trials
        assert low < trials_needed(0.3, 0.1, method=method, simulations=400).trials


@pytest.mark.parametrize("kw", [{}, {"paired": True}, {"paired": True, "discordant": 0.3}], ids=str)
def test_the_detectable_delta_inverts_the_trial_count(kw):
    delta = detectable_delta(0.3, 75, **kw)
    assert trials_needed(0.3, delta, **kw).trials <= 75
    assert trials_needed(0.3, delta - 0.002, **kw).trials > 75
    assert detectable_delta(0.3, 75, method="simulation", simulations=400, **kw) >= delta - 0.01


def test_a_rise_too_large_for_the_trials_is_none():
    assert detectable_delta(0.95, 5) is None


def test_the_vectorised_exact_tests_match_scipys():
    rng = np.random.default_rng(3)
    for n in (1, 4, 25, 150):
        x0, x1 = rng.integers(0, n + 1, 60), rng.integers(0, n + 1, 60)
        ours = planning.fisher_p(x0, x1, n)
        scipys = [
            stats.fisher_exact([[a, n - a], [b, n - b]]).pvalue for a, b in zip(x0, x1, strict=True)
        ]
        np.testing.assert_allclose(ours, scipys, rtol=1e-9, atol=1e-12)
    pairs = rng.integers(1, 60, 80)
    wins = rng.integers(0, pairs + 1)
    scipys = [stats.binomtest(int(k), int(d), 0.5).pvalue for k, d in zip(wins, pairs, strict=True)]
    np.testing.assert_allclose(planning.mcnemar_p(wins, pairs), scipys, rtol=1e-9, atol=1e-12)
    assert planning.mcnemar_p([0], [0])[0] == 1.0


@pytest.mark.parametrize(
    ("kw", "problem"),
    [
        ({"p0": 0.0}, "p0 must be in (0, 1)"),
        ({"p0": 1.0}, "p0 must be in (0, 1)"),
        ({"p0": float("nan")}, "p0 must be in (0, 1)"),
        ({"delta": 0.0}, "delta must not be 0"),
        ({"delta": 0.8}, "p0 + delta must be in (0, 1]"),
        ({"delta": -0.3}, "p0 + delta must be in (0, 1]"),
        ({"alpha": 0.0}, "alpha must be in (0, 1)"),
        ({"alpha": 1.5}, "alpha must be in (0, 1)"),
        ({"power": 1.0}, "power must be in (0, 1)"),
        ({"method": "exact"}, "method must be one of normal, simulation"),
        ({"discordant": 0.2}, "give --paired with it"),
        ({"paired": True, "discordant": 0.05}, "discordant must be in [|delta|"),
        ({"paired": True, "discordant": 0.9}, "discordant must be in [|delta|"),
        ({"method": "simulation", "simulations": 0}, "simulations must be at least 1"),
    ],
)
def test_bad_inputs_are_refused_by_name(kw, problem):
    args = {"p0": 0.3, "delta": 0.1} | kw
    with pytest.raises(ValueError, match=re.escape(problem)):
        trials_needed(**args)


def test_a_drop_is_planned_like_a_rise():
    assert trials_needed(0.5, -0.2).trials == trials_needed(0.3, 0.2).trials


def test_cli_plan_prints_the_count_the_method_and_the_extended_protocols_reach():
    runner = CliRunner()
    result = runner.invoke(cli.app, ["plan", "--p0", "0.3", "--delta", "0.2"])
    out = " ".join(result.output.split())
    assert result.exit_code == 0, out
    assert "needed: 93 trials a row, for each policy" in out
    assert "method: normal: two-proportion z-test" in out
    assert "extended protocol (75 trials a row)" in out and "+0.223" in out
    paired = runner.invoke(cli.app, ["plan", "--p0", "0.3", "--delta", "0.1", "--paired"])
    assert "needed: 77 trials a row, both policies on the same seeds" in paired.output
    bad = runner.invoke(cli.app, ["plan", "--p0", "1.3", "--delta", "0.1"])
    assert bad.exit_code == 1 and "error: p0 must be in (0, 1), got 1.3" in bad.output
    assert "Traceback" not in bad.output
