"""How many trials a row it takes to tell two success rates apart, and the inverse.

Unpaired: two policies on independent episodes, the two-proportion z-test with the pooled
variance under H0 (the normal approximation), or a simulation of Fisher's exact test. Paired:
both policies on the same seeds, McNemar's test (Connor 1987's normal approximation, or a
simulation of the exact test: a binomial test on the discordant pairs, as ``compare`` runs it).
Simulations use a fixed seed, so a plan is the same on every run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

METHODS = ("normal", "simulation")
SIMULATIONS = 2000
SEED = 0
MAX_TRIALS = 1_000_000


@dataclass(frozen=True)
class Plan:
    """Trials a row (``paired``: seeds both policies run; else each policy's own trials)."""

    trials: int
    p0: float
    delta: float
    paired: bool
    discordant: float | None
    alpha: float
    power: float
    method: str
    test: str
    achieved_power: float | None = None  # the simulated power at ``trials`` (simulation only)


def check(
    p0: float,
    delta: float,
    alpha: float = 0.05,
    power: float = 0.8,
    paired: bool = False,
    discordant: float | None = None,
    method: str = "normal",
    simulations: int = SIMULATIONS,
) -> None:
    """``ValueError`` naming the first input that makes no plan."""
    if not 0 < p0 < 1:
        raise ValueError(f"p0 must be in (0, 1), got {p0}")
    if delta == 0:
        raise ValueError("delta must not be 0: no trial count detects no difference")
    if not 0 < p0 + delta <= 1:
        raise ValueError(f"p0 + delta must be in (0, 1], got {p0} + {delta} = {p0 + delta:g}")
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    if not 0 < power < 1:
        raise ValueError(f"power must be in (0, 1), got {power}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if simulations < 1:
        raise ValueError(f"simulations must be at least 1, got {simulations}")
    if discordant is None:
        return
    if not paired:
        raise ValueError("discordant is the paired design's; give --paired with it")
    p1 = p0 + delta
    most = min(p0 + p1, 2 - p0 - p1)
    if not abs(delta) <= discordant <= most:
        raise ValueError(
            f"discordant must be in [|delta|, min(p0 + p1, 2 - p0 - p1)] = [{abs(delta):g}, "
            f"{most:g}] for p0 {p0} and p0 + delta {p1:g}, got {discordant}"
        )


def _z(alpha: float, power: float) -> tuple[float, float]:
    from scipy import stats

    return float(stats.norm.ppf(1 - alpha / 2)), float(stats.norm.ppf(power))


def normal_trials(
    p0: float, delta: float, alpha: float, power: float, paired: bool, discordant: float | None
) -> float:
    """The normal approximation's trial count, unrounded (``discordant`` None: ``|delta|``)."""
    za, zb = _z(alpha, power)
    if paired:
        psi = abs(delta) if discordant is None else discordant
        return (za * math.sqrt(psi) + zb * math.sqrt(max(psi - delta**2, 0.0))) ** 2 / delta**2
    p1 = p0 + delta
    pooled = (p0 + p1) / 2
    spread = za * math.sqrt(2 * pooled * (1 - pooled)) + zb * math.sqrt(
        p0 * (1 - p0) + p1 * (1 - p1)
    )
    return spread**2 / delta**2


def fisher_p(x0: np.ndarray, x1: np.ndarray, n: int) -> np.ndarray:
    """Two-sided Fisher exact p-values of ``x0`` and ``x1`` successes out of ``n`` each, as
    ``scipy.stats.fisher_exact`` computes them, for many tables at once. Given the total the
    count ``x0`` is hypergeometric; its pmf is summed within 40 standard deviations of the mean
    (what lies outside weighs under 1e-20), and a table outside has p 0."""
    from scipy.special import gammaln

    def log_choose(a, b):
        return gammaln(a + 1) - gammaln(b + 1) - gammaln(a - b + 1)

    x0, x1 = np.asarray(x0), np.asarray(x1)
    out = np.zeros(x0.shape)
    totals = x0 + x1
    for s in np.unique(totals).tolist():
        half = 40 * math.sqrt(s * (2 * n - s) / (4 * (2 * n - 1))) + 2 if n > 1 else 2
        first = max(0, s - n, math.floor(s / 2 - half))
        support = np.arange(first, min(s, n, math.ceil(s / 2 + half)) + 1)
        pmf = np.exp(
            log_choose(s, support) + log_choose(2 * n - s, n - support) - log_choose(2 * n, n)
        )
        order = np.sort(pmf)
        tail = np.cumsum(order)
        at = np.flatnonzero(totals == s)
        inside = at[(x0[at] >= first) & (x0[at] <= support[-1])]
        limit = pmf[x0[inside] - first] * (1 + 1e-7)
        out[inside] = np.minimum(tail[np.searchsorted(order, limit, side="right") - 1], 1.0)
    return out


def simulated_power(
    p0: float,
    delta: float,
    trials: int,
    alpha: float = 0.05,
    paired: bool = False,
    discordant: float | None = None,
    simulations: int = SIMULATIONS,
    seed: int = SEED,
) -> float:
    """The share of ``simulations`` experiments of ``trials`` a row that the exact test
    (Fisher's, or McNemar's when ``paired``) rejects at two-sided ``alpha``."""
    rng = np.random.default_rng(seed)
    if not paired:
        x0 = rng.binomial(trials, p0, simulations)
        x1 = rng.binomial(trials, p0 + delta, simulations)
        return float(np.mean(fisher_p(x0, x1, trials) <= alpha))
    psi = abs(delta) if discordant is None else discordant
    pairs = rng.binomial(trials, psi, simulations)
    wins = rng.binomial(pairs, (psi + delta) / (2 * psi))
    return float(np.mean(mcnemar_p(wins, pairs) <= alpha))


def mcnemar_p(wins: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Exact McNemar p-values, ``wins`` of ``pairs`` discordant pairs going one policy's way:
    ``scipy.stats.binomtest(wins, pairs, 0.5).pvalue`` (two-sided; at p 0.5 twice the smaller
    tail), for many at once; 1 without a discordant pair."""
    from scipy import stats

    wins, pairs = np.asarray(wins), np.asarray(pairs)
    return np.minimum(2 * stats.binom.cdf(np.minimum(wins, pairs - wins), pairs, 0.5), 1.0)


def trials_needed(
    p0: float,
    delta: float,
    alpha: float = 0.05,
    power: float = 0.8,
    paired: bool = False,
    discordant: float | None = None,
    method: str = "normal",
    simulations: int = SIMULATIONS,
    seed: int = SEED,
) -> Plan:
    """The fewest trials a row that detect a change ``delta`` from success rate ``p0`` with
    ``power`` at two-sided ``alpha``. ``simulation`` bisects on the simulated power, starting
    from the normal approximation (the exact tests' power is close to monotone in trials)."""
    check(p0, delta, alpha, power, paired, discordant, method, simulations)
    plan = dict(
        p0=p0, delta=delta, paired=paired, discordant=discordant, alpha=alpha, power=power,
        method=method,
    )  # fmt: skip
    approx = max(1, math.ceil(normal_trials(p0, delta, alpha, power, paired, discordant)))
    if method == "normal":
        test = "McNemar's test" if paired else "two-proportion z-test, pooled variance under H0"
        return Plan(approx, test=f"{test}, normal approximation", **plan)

    def power_at(n: int) -> float:
        return simulated_power(p0, delta, n, alpha, paired, discordant, simulations, seed)

    low, high = 0, approx
    while power_at(high) < power:
        low, high = high, 2 * high
        if high > MAX_TRIALS:
            raise ValueError(f"more than {MAX_TRIALS} trials a row would be needed")
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if power_at(mid) >= power else (mid, high)
    test = "exact McNemar (binomial test on discordant pairs)" if paired else "Fisher's exact test"
    return Plan(
        high, test=f"{test}, {simulations} simulations, seed {seed}",
        achieved_power=power_at(high), **plan,
    )  # fmt: skip


def detectable_delta(
    p0: float,
    trials: int,
    alpha: float = 0.05,
    power: float = 0.8,
    paired: bool = False,
    discordant: float | None = None,
    method: str = "normal",
    simulations: int = SIMULATIONS,
    seed: int = SEED,
) -> float | None:
    """The smallest rise over ``p0`` that ``trials`` trials a row detect with ``power`` (the
    inverse of ``trials_needed``), or None when no rise up to a success rate of 1 is. Paired
    with ``discordant`` None, the discordance is the rise itself, its least possible value."""
    check(p0, 1 - p0, alpha, power, paired, None, method, simulations)
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    low, high = 1e-9, 1 - p0
    if discordant is not None:
        if not 0 < discordant <= 1:
            raise ValueError(f"discordant must be in (0, 1], got {discordant}")
        low, high = max(low, discordant - 2 * p0), min(high, discordant, 2 - 2 * p0 - discordant)
        if low > high:
            raise ValueError(f"no rise over p0 {p0} has discordance {discordant}")

    def enough(delta: float) -> bool:
        if method == "normal":
            return normal_trials(p0, delta, alpha, power, paired, discordant) <= trials
        got = simulated_power(p0, delta, trials, alpha, paired, discordant, simulations, seed)
        return got >= power

    if not enough(high):
        return None
    if enough(low):
        return low
    while high - low > 1e-4:
        mid = (low + high) / 2
        low, high = (low, mid) if enough(mid) else (mid, high)
    return high
