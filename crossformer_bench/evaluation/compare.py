"""Paired comparison of evaluation runs on the seeds they share.

Every policy is scored on the same seeds of a protocol, so two runs' episodes pair up by
``(env_id, seed)``. Per row ``compare_runs`` takes the seeds both runs ran and tests whether
their scores differ: McNemar's exact test (a two-sided binomial test on the discordant pairs)
for success rows, Wilcoxon's signed-rank test for subgoal fraction and normalised reward; the
mean difference comes with a 95% percentile bootstrap interval over the paired seeds. Holm's
step-down correction runs over the rows of one comparison. Per embodiment (trials pooled, as the
results tables pool them) and overall (the mean of the embodiments) the difference and its
interval come from a paired bootstrap that resamples seeds within each row.

Runs are refused when their episodes are not the same episodes: another protocol, image size or
benchmark version, or another fingerprint (``evaluation.fingerprint``) of a row both recorded.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crossformer_bench import spec
from crossformer_bench.evaluation.runner import (
    CONFIG_FILE,
    EPISODES_FILE,
    EpisodeLogError,
    read_episodes,
)

BOARD_RUNS = Path("leaderboard") / "runs"
# What must be equal for two runs' seeds to be the same episodes (``run.json`` keys).
SAME_EPISODES = ("protocol", "image_size", "benchmark_version")
BOOTSTRAP_RESAMPLES = 10_000


class CompareError(ValueError):
    """Runs that cannot be compared, or a run folder that cannot be read."""


@dataclass(frozen=True)
class Run:
    """A run's configuration and its per-seed scores, keyed ``(env_id, seed)``."""

    name: str
    path: Path
    config: dict[str, Any]
    scores: dict[tuple[str, int], float]


def verdict(p: float, diff: float, alpha: float, a: str, b: str) -> str:
    """Which of ``a`` and ``b`` is better at level ``alpha``, or that the data cannot tell."""
    if p >= alpha:
        return "cannot tell"
    return f"{a} better" if diff > 0 else f"{b} better"


@dataclass(frozen=True)
class RowComparison:
    """One row: ``a`` minus ``b`` over the seeds both ran."""

    env_id: str
    metric: str
    pairs: int
    a: float
    b: float
    diff: float
    ci: tuple[float, float]
    p_value: float
    p_holm: float
    test: str

    def verdict(self, alpha: float, a: str, b: str) -> str:
        return verdict(self.p_holm, self.diff, alpha, a, b)


@dataclass(frozen=True)
class GroupComparison:
    """An embodiment (or ``overall``): the paired bootstrap difference of ``a`` minus ``b``."""

    label: str
    pairs: int
    diff: float
    ci: tuple[float, float]
    p_value: float

    def verdict(self, alpha: float, a: str, b: str) -> str:
        return verdict(self.p_value, self.diff, alpha, a, b)


@dataclass(frozen=True)
class Comparison:
    """``a`` against ``b``: every shared row, each embodiment, overall."""

    a: str
    b: str
    protocol: str
    alpha: float
    rows: tuple[RowComparison, ...]
    groups: tuple[GroupComparison, ...]


def resolve_run(ref: str | Path, board_runs: Path = BOARD_RUNS) -> Path:
    """A run folder: ``ref`` itself, or the board entry of that name under ``board_runs``."""
    path = Path(ref)
    if (path / CONFIG_FILE).exists():
        return path
    entry = board_runs / str(ref)
    if (entry / CONFIG_FILE).exists():
        return entry
    raise CompareError(
        f"{ref}: neither a run folder (with {CONFIG_FILE}) nor a board entry under {board_runs}"
    )


def load_run(ref: str | Path, board_runs: Path = BOARD_RUNS) -> Run:
    """Read a run folder's ``run.json`` and ``episodes.jsonl`` (never writing to either; a
    cut-short last line, a killed run's, is skipped)."""
    path = resolve_run(ref, board_runs)
    try:
        config = json.loads((path / CONFIG_FILE).read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CompareError(f"{path / CONFIG_FILE}: not JSON ({e})") from None
    if not isinstance(config, dict) or "protocol" not in config:
        raise CompareError(f"{path / CONFIG_FILE}: not an evaluation run's configuration")
    episodes = path / EPISODES_FILE
    if not episodes.exists():
        raise CompareError(f"{path}: no {EPISODES_FILE}; nothing to compare")
    try:
        records, _ = read_episodes(episodes)
    except EpisodeLogError as e:
        raise CompareError(str(e)) from None
    scores: dict[tuple[str, int], float] = {}
    for i, e in enumerate(records, start=1):
        try:
            env_id, seed = e["env_id"], int(e["seed"])
            metric = spec.ENVS[env_id].metric
            score = float(e["score"])
            value = float(e["success"]) if metric == spec.SUCCESS else score
        except (ValueError, KeyError, TypeError) as err:
            raise CompareError(f"{episodes}: episode record {i}: not scorable ({err!r})") from None
        if not math.isfinite(score):
            raise CompareError(f"{episodes}: episode record {i}: score {score} is not finite")
        scores[(env_id, seed)] = value
    return Run(str(ref), path, config, scores)


def merge_runs(name: str, refs: Sequence[str | Path], board_runs: Path = BOARD_RUNS) -> Run:
    """One run of several folders that hold different rows (a report column), their episodes
    and fingerprints pooled; the folders must agree on ``SAME_EPISODES``."""
    runs = [load_run(r, board_runs) for r in refs]
    check_comparable(runs)
    scores: dict[tuple[str, int], float] = {}
    prints: dict[str, str] = {}
    for r in runs:
        scores.update(r.scores)
        prints.update(r.config.get("fingerprints") or {})
    config = {**runs[0].config, "fingerprints": prints}
    return Run(name, runs[0].path, config, scores)


def check_comparable(runs: Sequence[Run]) -> None:
    """Refuse runs whose shared seeds are not the same episodes: another ``SAME_EPISODES`` entry,
    or another fingerprint (``run.json``'s ``fingerprints``) of a row both runs recorded."""
    first = runs[0]
    for other in runs[1:]:
        for key in SAME_EPISODES:
            x, y = first.config.get(key), other.config.get(key)
            if x != y:
                raise CompareError(
                    f"{first.name} and {other.name} differ in {key} ({x!r} vs {y!r}): "
                    "their seeds are not the same episodes"
                )
        ours = first.config.get("fingerprints") or {}
        theirs = other.config.get("fingerprints") or {}
        for env_id in sorted(set(ours) & set(theirs)):
            if ours[env_id] != theirs[env_id]:
                raise CompareError(
                    f"{first.name} and {other.name} differ in the fingerprint of {env_id} "
                    f"({ours[env_id]} vs {theirs[env_id]}): its env or protocol changed"
                )


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (monotone, capped at 1), in the input's order."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    adjusted = [1.0] * len(p_values)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p_values) - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def paired_test(metric: str, a: Sequence[float], b: Sequence[float]) -> tuple[float, str]:
    """The two-sided p-value that paired scores differ and the test's name: exact McNemar for
    success, Wilcoxon signed-rank otherwise; 1.0 when no pair differs."""
    from scipy import stats

    if metric == spec.SUCCESS:
        a_only = sum(1 for x, y in zip(a, b, strict=True) if x > y)
        b_only = sum(1 for x, y in zip(a, b, strict=True) if y > x)
        if a_only + b_only == 0:
            return 1.0, "McNemar exact"
        return float(stats.binomtest(a_only, a_only + b_only, 0.5).pvalue), "McNemar exact"
    diffs = [x - y for x, y in zip(a, b, strict=True) if not math.isclose(x, y)]
    if not diffs:
        return 1.0, "Wilcoxon"
    return float(stats.wilcoxon(diffs).pvalue), "Wilcoxon"


def _stratified_means(
    diffs: Sequence[np.ndarray], rng: np.random.Generator, resamples: int
) -> np.ndarray:
    """``resamples`` x rows: each row's mean difference over its seeds drawn with replacement."""
    out = np.empty((resamples, len(diffs)))
    for j, d in enumerate(diffs):
        idx = rng.integers(0, len(d), size=(resamples, len(d)))
        out[:, j] = d[idx].mean(axis=1)
    return out


def _interval(
    samples: np.ndarray, observed: float, pairs: int
) -> tuple[tuple[float, float], float]:
    """A percentile 95% interval and the two-sided bootstrap p-value of a zero difference over
    ``pairs`` paired seeds. The p is at least one over the resamples (no smaller p can be told
    from them) and at least what an exact sign test of ``pairs`` pairs can reach, 2^(1 - pairs):
    a bootstrap of one pair (the paper protocol's single Go1 run) never varies, which is no
    evidence of a difference."""
    lo, hi = np.quantile(samples, [0.025, 0.975])
    floor = max(1 / len(samples), 2.0 ** (1 - pairs))
    if np.ptp(samples) == 0:
        return (float(lo), float(hi)), 1.0 if observed == 0 else min(1.0, floor)
    tail = min(np.mean(samples <= 0), np.mean(samples >= 0))
    return (float(lo), float(hi)), float(np.clip(2 * tail, floor, 1.0))


def compare_runs(
    a: Run,
    b: Run,
    alpha: float = 0.05,
    seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
    specs: Mapping[str, spec.EnvSpec] = spec.ENVS,
) -> Comparison:
    """``a`` against ``b`` on the seeds both ran (see the module docstring)."""
    check_comparable([a, b])
    shared = sorted(set(a.scores) & set(b.scores))
    if not shared:
        raise CompareError(f"{a.name} and {b.name} share no (env, seed) episode")
    rng = np.random.default_rng(seed)
    by_row: dict[str, list[tuple[float, float]]] = {}
    for key in shared:
        by_row.setdefault(key[0], []).append((a.scores[key], b.scores[key]))
    env_ids = [e for e in specs if e in by_row] + sorted(e for e in by_row if e not in specs)
    raw, diffs = [], []
    for env_id in env_ids:
        pairs = np.array(by_row[env_id])
        metric = specs[env_id].metric
        p, test = paired_test(metric, pairs[:, 0].tolist(), pairs[:, 1].tolist())
        d = pairs[:, 0] - pairs[:, 1]
        ci, _ = _interval(_stratified_means([d], rng, resamples)[:, 0], float(d.mean()), len(d))
        raw.append((env_id, metric, pairs, p, test, ci))
        diffs.append(d)
    adjusted = holm([r[3] for r in raw])
    rows = tuple(
        RowComparison(
            env_id,
            metric,
            len(pairs),
            float(pairs[:, 0].mean()),
            float(pairs[:, 1].mean()),
            float((pairs[:, 0] - pairs[:, 1]).mean()),
            ci,
            p,
            p_adj,
            test,
        )
        for (env_id, metric, pairs, p, test, ci), p_adj in zip(raw, adjusted, strict=True)
    )
    return Comparison(
        a.name,
        b.name,
        str(a.config["protocol"]),
        alpha,
        rows,
        _groups(env_ids, diffs, rng, resamples, specs),
    )


def _groups(
    env_ids: list[str],
    diffs: list[np.ndarray],
    rng: np.random.Generator,
    resamples: int,
    specs: Mapping[str, spec.EnvSpec],
) -> tuple[GroupComparison, ...]:
    """Per embodiment (trial-weighted over its rows) and overall (the embodiments' mean)."""
    samples = _stratified_means(diffs, rng, resamples)
    observed = np.array([d.mean() for d in diffs])
    sizes = np.array([len(d) for d in diffs], dtype=float)
    embodiments: dict[str, list[int]] = {}
    for j, env_id in enumerate(env_ids):
        label = specs[env_id].embodiment if env_id in specs else env_id
        embodiments.setdefault(label, []).append(j)
    groups, emb_samples, emb_observed = [], [], []
    for label, cols in embodiments.items():
        w = sizes[cols] / sizes[cols].sum()
        s, o = samples[:, cols] @ w, float(observed[cols] @ w)
        ci, p = _interval(s, o, int(sizes[cols].sum()))
        groups.append(GroupComparison(label, int(sizes[cols].sum()), o, ci, p))
        emb_samples.append(s)
        emb_observed.append(o)
    overall = np.mean(emb_samples, axis=0)
    ci, p = _interval(overall, float(np.mean(emb_observed)), int(sizes.sum()))
    groups.append(GroupComparison("overall", int(sizes.sum()), float(np.mean(emb_observed)), ci, p))
    return tuple(groups)


def _short(env_id: str) -> str:
    return env_id.removeprefix("CrossFormer/")


def comparison_rows(c: Comparison) -> list[list[str]]:
    """The comparison as table cells: row or group, pairs, a, b, difference [95%], p, verdict."""
    cells = []
    for r in c.rows:
        cells.append(
            [
                _short(r.env_id),
                str(r.pairs),
                f"{r.a:.2f}",
                f"{r.b:.2f}",
                f"{r.diff:+.2f} [{r.ci[0]:+.2f}, {r.ci[1]:+.2f}]",
                f"{r.p_value:.3g} ({r.test})",
                f"{r.p_holm:.3g}",
                r.verdict(c.alpha, c.a, c.b),
            ]
        )
    for g in c.groups:
        cells.append(
            [
                g.label,
                str(g.pairs),
                "",
                "",
                f"{g.diff:+.2f} [{g.ci[0]:+.2f}, {g.ci[1]:+.2f}]",
                f"{g.p_value:.3g} (bootstrap)",
                "",
                g.verdict(c.alpha, c.a, c.b),
            ]
        )
    return cells


HEADER = ("row", "pairs", "A", "B", "A - B [95%]", "p", "p (Holm)", "verdict")


def render_markdown(c: Comparison) -> str:
    """A Markdown table of ``comparison_rows`` under a line naming A, B and the protocol."""
    lines = [
        f"A = `{c.a}`, B = `{c.b}`, protocol `{c.protocol}`, paired on shared seeds, "
        f"alpha {c.alpha} (rows Holm-corrected)",
        "",
        "| " + " | ".join(HEADER) + " |",
        "| " + " | ".join("---" for _ in HEADER) + " |",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in comparison_rows(c)]
    return "\n".join(lines) + "\n"
