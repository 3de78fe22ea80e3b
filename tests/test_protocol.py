"""Protocols: seeds, trial rules and confidence intervals against known values."""

import pytest
from toy_env import TOY_SPEC

from crossformer_bench.data.generate import SEED_BASE
from crossformer_bench.evaluation.protocol import (
    PROTOCOLS,
    get_protocol,
    t_interval,
    wilson_interval,
)
from crossformer_bench.spec import ENVS, SUBGOAL_FRACTION, SUCCESS


def test_paper_protocol_uses_paper_trials_on_seeds_from_zero():
    paper = PROTOCOLS["paper"]
    for spec in ENVS.values():
        assert list(paper.seeds(spec)) == list(range(spec.paper_trials))
        assert paper.accepts(spec, spec.paper_trials)
        assert not paper.accepts(spec, spec.paper_trials + 1)


def test_extended_protocol_has_75_trials_on_disjoint_seeds_and_10_go1_runs():
    paper, extended = PROTOCOLS["paper"], PROTOCOLS["extended"]
    for spec in ENVS.values():
        seeds = set(extended.seeds(spec))
        want = 75 if spec.max_trials is None else spec.max_trials
        assert len(seeds) == max(want, spec.paper_trials)
        assert not seeds & set(paper.seeds(spec, trials=1000))
        assert extended.accepts(spec, 100) and not extended.accepts(spec, len(seeds) - 1)
    go1 = [s for s in ENVS.values() if s.embodiment == "Go1"]
    assert go1 and all(len(extended.seeds(s)) == 10 for s in go1)
    assert extended.rule(go1[0]) == "at least 10"


def test_dev_protocol_tunes_on_seeds_of_its_own_and_never_reaches_the_board():
    dev = PROTOCOLS["dev"]
    assert not dev.leaderboard and all(PROTOCOLS[p].leaderboard for p in ("paper", "extended"))
    for spec in ENVS.values():
        seeds = set(dev.seeds(spec, trials=1000))
        for other in ("paper", "extended"):
            assert not seeds & set(PROTOCOLS[other].seeds(spec, trials=1000))
        assert max(seeds) < SEED_BASE  # the data generators' seeds start there
    assert len(dev.seeds(ENVS["CrossFormer/ALOHA-Uncap-v0"])) == 24


def test_trials_override_and_bounds():
    assert len(PROTOCOLS["paper"].seeds(TOY_SPEC, trials=7)) == 7
    with pytest.raises(ValueError, match="trials >= 2"):
        PROTOCOLS["extended"].seeds(TOY_SPEC, trials=1)
    with pytest.raises(ValueError, match="valid protocols: paper, extended"):
        get_protocol("long")


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (8, 10, 0.4901625, 0.9433178),  # textbook value (statsmodels proportion_confint, wilson)
        (0, 12, 0.0, 0.2424940),  # closed form z^2 / (n + z^2), z = 1.959964
        (12, 12, 0.7575060, 1.0),
    ],
)
def test_wilson_interval_known_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert lo == pytest.approx(low, abs=1e-6)
    assert hi == pytest.approx(high, abs=1e-6)


def test_t_interval_and_clipping():
    lo, hi = t_interval([0.0, 0.5, 1.0])
    assert (lo, hi) == pytest.approx((0.5 - 1.2420, 0.5 + 1.2420), abs=1e-4)  # t(2)=4.3027
    extended = PROTOCOLS["extended"]
    assert extended.interval(SUBGOAL_FRACTION, [0.0, 0.5, 1.0]) == (0.0, 1.0)
    assert extended.interval(SUCCESS, [1, 0, 1, 1, 1, 1, 1, 1, 0, 1]) == pytest.approx(
        (0.4901625, 0.9433178), abs=1e-6
    )
    assert PROTOCOLS["paper"].interval(SUCCESS, [1, 0]) is None
