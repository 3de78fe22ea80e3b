"""Named evaluation protocols: how many trials each env gets, on which seeds, with which interval.

``paper`` repeats the paper's detailed results table: each env's ``paper_trials`` on seeds
``0 .. n-1``. ``extended`` runs at least 75 trials a task (SimplerEnv's maintainers advise against
25-trial noise) on a disjoint seed range and reports 95% confidence intervals: Wilson for success
metrics, a Student t-interval (clipped to the metric's range) for fractional metrics. ``dev`` is
for choices made by measurement (how a policy's chunks run, a checkpoint to ship): its own seeds,
so nothing is tuned on the episodes a score is reported on, and never on the leaderboard.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from crossformer_bench.spec import NORMALIZED_REWARD, SUBGOAL_FRACTION, SUCCESS, EnvSpec

# Every protocol owns a block of this many seeds, so two protocols never share an episode.
SEED_BLOCK = 1_000_000

# The values a task's score can take, by metric. A normalized reward can exceed the expert's (> 1)
# or be negative (penalties), so it is only required to be finite.
SCORE_RANGE: dict[str, tuple[float, float]] = {
    SUCCESS: (0.0, 1.0),
    SUBGOAL_FRACTION: (0.0, 1.0),
    NORMALIZED_REWARD: (-math.inf, math.inf),
}


@dataclass(frozen=True)
class Protocol:
    """A named protocol.

    ``exact``: a run must use exactly ``trials(spec)`` trials per env (paper); otherwise at least
    that many (extended). ``confidence`` is the level of the reported intervals, ``None`` for none.
    ``leaderboard``: whether its scores may be submitted (not the tuning protocol's).
    """

    name: str
    description: str
    seed_offset: int
    min_trials: int = 0
    exact: bool = True
    confidence: float | None = None
    leaderboard: bool = True

    def trials(self, spec: EnvSpec) -> int:
        """The protocol's trial count for ``spec``: the paper's, raised to ``min_trials`` (as
        far as the row's ``max_trials`` lets, where it has one)."""
        n = max(spec.paper_trials, self.min_trials)
        if spec.max_trials is not None:
            n = min(n, max(spec.paper_trials, spec.max_trials))
        return n

    def seeds(self, spec: EnvSpec, trials: int | None = None) -> range:
        """The seeds of ``trials`` episodes (default: the protocol's count) on ``spec``."""
        n = self.trials(spec) if trials is None else trials
        if not 1 <= n <= SEED_BLOCK:
            raise ValueError(f"trials must be in [1, {SEED_BLOCK}], got {n}")
        if self.confidence is not None and n < 2:
            raise ValueError(f"protocol {self.name!r} reports intervals and needs trials >= 2")
        return range(self.seed_offset, self.seed_offset + n)

    def accepts(self, spec: EnvSpec, trials: int) -> bool:
        """Whether ``trials`` trials on ``spec`` is a valid run of this protocol."""
        want = self.trials(spec)
        return trials == want if self.exact else trials >= want

    def rule(self, spec: EnvSpec) -> str:
        """The trial rule for ``spec`` in words, for error messages."""
        return f"{'exactly' if self.exact else 'at least'} {self.trials(spec)}"

    def interval(self, metric: str, scores: Sequence[float]) -> tuple[float, float] | None:
        """The confidence interval of the mean of ``scores``, or ``None`` without one."""
        if self.confidence is None:
            return None
        if metric == SUCCESS:
            return wilson_interval(round(sum(scores)), len(scores), self.confidence)
        low, high = t_interval(scores, self.confidence)
        lo, hi = SCORE_RANGE[metric]
        return max(low, lo), min(high, hi)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion: well behaved at 0 and n successes."""
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes}/{n}")
    from scipy import stats  # imported here: scipy.stats costs a second at start-up

    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = successes / n
    denom = 1 + z**2 / n
    center = (p + z**2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    # At 0 or n successes one bound is exactly 0 or 1; computed, it is off by rounding.
    low = 0.0 if successes == 0 else center - half
    high = 1.0 if successes == n else center + half
    return low, high


def t_interval(scores: Sequence[float], confidence: float = 0.95) -> tuple[float, float]:
    """Student t-interval of the mean, for fractional scores (subgoals reached, reward ratios)."""
    n = len(scores)
    if n < 2:
        raise ValueError(f"a t-interval needs at least 2 scores, got {n}")
    mean = math.fsum(scores) / n
    sd = math.sqrt(math.fsum((s - mean) ** 2 for s in scores) / (n - 1))
    from scipy import stats

    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return mean - half, mean + half


PROTOCOLS: dict[str, Protocol] = {
    p.name: p
    for p in (
        Protocol(
            "paper",
            "the paper's trial counts per env on fixed seeds 0..n-1",
            seed_offset=0,
        ),
        Protocol(
            "extended",
            "at least 75 trials per env on a disjoint seed range, with 95% confidence intervals",
            seed_offset=SEED_BLOCK,
            min_trials=75,
            exact=False,
            confidence=0.95,
        ),
        Protocol(
            "dev",
            "tuning seeds for choices made by measurement, disjoint from both; never on the board",
            seed_offset=2 * SEED_BLOCK,
            min_trials=24,
            exact=False,
            confidence=0.95,
            leaderboard=False,
        ),
    )
}


def get_protocol(name: str) -> Protocol:
    """The protocol called ``name``; an unknown name lists the valid ones."""
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise ValueError(
            f"unknown protocol {name!r}; valid protocols: {', '.join(PROTOCOLS)}"
        ) from None
