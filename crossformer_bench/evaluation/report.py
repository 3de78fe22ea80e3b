"""``crossformer-bench report``: the paper's comparison from our own evaluation runs.

A report has columns: each one the episodes of one or more ``evaluate`` output folders (a
column such as Single-Robot gathers one run per setting, each on its own rows), named by its
label. It writes the paper's detailed results table (rows = tasks, a score with its interval and
trial count per column, embodiment and overall averages as in ``results``, the overall average
once more without the Go1 as the paper's best-prior average leaves it out), the paper's three
columns beside ours, a CSV of the same numbers, and two bar plots after the paper's figures: 4
(each embodiment's average per column) and 5 (WidowX and LoCoBot, where the paper compares with
the aligned-action policy of Yang et al. 2024).

Each cell is marked where it differs from the Single-Robot column's on the seeds both ran
(``compare``: McNemar or Wilcoxon per row, Holm over the rows of a column; the embodiment
averages by a paired bootstrap), and a transfer table gives the CrossFormer minus the
Single-Robot and minus the Best Prior per embodiment, the paper's question asked paired.

Runs of different protocols or benchmark versions never share a report: their numbers do not
compare. Reading a run never changes it (a cut-short last episode line is skipped, not
rewritten).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crossformer_bench import spec
from crossformer_bench.evaluation.compare import (
    CompareError,
    Comparison,
    Run,
    compare_runs,
    merge_runs,
)
from crossformer_bench.evaluation.protocol import get_protocol
from crossformer_bench.evaluation.results import (
    TaskResult,
    embodiment_averages,
    overall_average,
    summarize,
    task_text,
)
from crossformer_bench.evaluation.runner import (
    CONFIG_FILE,
    EPISODES_FILE,
    EpisodeLogError,
    read_episodes,
)
from crossformer_bench.fileio import atomic_write

# The paper's columns (its detailed results table), as the spec holds them per row.
PAPER_COLUMNS = (
    ("Single-Robot", "paper_single_robot"),
    ("Best Prior", "paper_best_prior"),
    ("CrossFormer", "paper_score"),
)
FIG5_EMBODIMENTS = ("WidowX", "LoCoBot")
# The column every other is tested against, and the transfer table's (column, against) pairs.
REFERENCE_COLUMN = "Single-Robot"
TRANSFER = (("CrossFormer", "Single-Robot"), ("CrossFormer", "Best Prior"))
ALPHA = 0.05
HIGHER, LOWER = "▲", "▼"
STALE = "†"


class ReportError(ValueError):
    """Runs that cannot be reported together, or a folder that is not an evaluation run; the
    message names the folder."""


class ColumnError(ValueError):
    """A ``report`` column argument that is neither RUN nor LABEL=RUN[,RUN...]."""


def parse_columns(args: Sequence[str]) -> list[tuple[str, list[str]]]:
    """The ``report`` command's column arguments, RUN or LABEL=RUN[,RUN...], as (label, runs):
    a bare folder is labelled by its run's policy, with the folder's name beside a repeat."""
    parsed = []
    for arg in args:
        label, sep, runs = arg.partition("=")
        if not sep:
            label, runs = "", arg
        paths = [r for r in runs.split(",") if r]
        if sep and (not label or not paths):
            raise ColumnError(f"{arg!r}: a column is RUN or LABEL=RUN[,RUN...]")
        parsed.append([label, paths])
    for column in parsed:  # a bare folder: its policy's name, the folder's beside a repeat
        if not column[0]:
            cfg = Path(column[1][0]) / CONFIG_FILE
            try:
                column[0] = str(json.loads(cfg.read_text())["policy"])
            except (OSError, ValueError, KeyError, TypeError):
                column[0] = Path(column[1][0]).name
    labels = [c[0] for c in parsed]
    for column in parsed:
        if labels.count(column[0]) > 1 and "=" not in column[0]:
            column[0] = f"{column[0]} ({Path(column[1][0]).name})"
    return [(label, runs) for label, runs in parsed]


@dataclass(frozen=True)
class Score:
    """One cell: a score, its interval (``None`` where the protocol gives none) and trials."""

    score: float
    ci: tuple[float, float] | None
    trials: int


@dataclass(frozen=True)
class Column:
    """One column of the report: its label, runs, and each row's and average's score."""

    label: str
    runs: tuple[str, ...]
    policies: tuple[str, ...]
    rows: dict[str, Score]  # by env id
    embodiments: dict[str, Score]
    average: Score | None
    average_without: Score | None  # without spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE
    # Rows whose run recorded another fingerprint than today's (or none): not today's episodes.
    stale: tuple[str, ...] = ()


def _read_run(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A run folder's ``run.json`` and its complete episode records, read only."""
    cfg_path, ep_path = path / CONFIG_FILE, path / EPISODES_FILE
    if not cfg_path.is_file() or not ep_path.is_file():
        raise ReportError(
            f"{path}: not an evaluation run (no {CONFIG_FILE} and {EPISODES_FILE}; "
            "`crossformer-bench evaluate --out` writes them)"
        )
    try:
        config = json.loads(cfg_path.read_text(encoding="utf-8"))
        protocol, version = config["protocol"], config["benchmark_version"]
        policy = config["policy"]
    except (ValueError, KeyError, TypeError) as e:
        raise ReportError(f"{cfg_path}: not a run configuration ({e})") from None
    if not all(isinstance(v, str) for v in (protocol, version, policy)):
        raise ReportError(f"{cfg_path}: protocol, benchmark_version and policy must be text")
    try:
        episodes, _ = read_episodes(ep_path)
    except EpisodeLogError as e:
        raise ReportError(str(e)) from None
    for i, record in enumerate(episodes, start=1):
        if "score" not in record:
            raise ReportError(f"{ep_path}: episode record {i} has no score")
        if record["env_id"] not in spec.ENVS:
            raise ReportError(f"{ep_path}: episode record {i}: unknown env {record['env_id']!r}")
    return config, episodes


def _pooled_score(protocol: str, metric: str, scores: Sequence[float]) -> Score:
    return Score(
        math.fsum(scores) / len(scores),
        get_protocol(protocol).interval(metric, scores),
        len(scores),
    )


def load_column(label: str, runs: Sequence[str | Path]) -> tuple[Column, str, str]:
    """The column ``label`` from the run folders ``runs``, with their protocol and benchmark
    version. Two runs of one column may not both hold a row."""
    if not runs:
        raise ReportError(f"column {label!r}: no run folder")
    episodes: list[dict[str, Any]] = []
    owner: dict[str, Path] = {}
    seen: dict[tuple[str, str], list[Path]] = {}
    policies = []
    stale = []
    for run in map(Path, runs):
        config, eps = _read_run(run)
        stale += _stale_rows(config, {e["env_id"] for e in eps})
        seen.setdefault((config["protocol"], config["benchmark_version"]), []).append(run)
        policies.append(config["policy"])
        for env_id in dict.fromkeys(e["env_id"] for e in eps):
            if env_id in owner:
                raise ReportError(
                    f"column {label!r}: {owner[env_id]} and {run} both hold episodes of "
                    f"{env_id}; a column takes one run a row"
                )
            owner[env_id] = run
        episodes += eps
    if len(seen) > 1:
        raise _mixed(seen)
    ((protocol, version),) = seen
    specs = [s for s in spec.ENVS.values() if s.id in owner]
    try:
        every = summarize(episodes, specs, protocol)
    except ValueError as e:  # e.g. one Go1 run where the protocol's t-interval needs two
        raise ReportError(f"column {label!r}: {e}") from None
    rows = {r.spec.id: Score(r.score, r.ci, r.trials) for r in every}
    # The averages are over the paper's rows, as the paper's are: a row beside them (a harder
    # version of one) is shown, not averaged.
    results = [r for r in every if not r.spec.headroom]
    by_embodiment: dict[str, list[dict[str, Any]]] = {}
    for e in episodes:
        if not spec.ENVS[e["env_id"]].headroom:
            by_embodiment.setdefault(spec.ENVS[e["env_id"]].embodiment, []).append(e)
    embodiments = {}
    for embodiment, average in embodiment_averages(results).items():
        metric = next(r.spec.metric for r in results if r.spec.embodiment == embodiment)
        pooled = _pooled_score(
            protocol, metric, [float(e["score"]) for e in by_embodiment[embodiment]]
        )
        embodiments[embodiment] = Score(average.score, pooled.ci, average.trials)
    column = Column(
        label,
        tuple(str(r) for r in runs),
        tuple(dict.fromkeys(policies)),
        rows,
        embodiments,
        _average(overall_average(results)),
        _average(overall_average(results, spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE)),
        tuple(e for e in spec.ENVS if e in stale),
    )
    return column, protocol, version


def _stale_rows(config: dict[str, Any], env_ids: set[str]) -> list[str]:
    """The rows of a run whose recorded fingerprint is not today's (or missing)."""
    from crossformer_bench.evaluation.fingerprint import row_fingerprint

    prints = config.get("fingerprints") or {}
    size = config.get("image_size", 128)
    return [
        e
        for e in env_ids
        if prints.get(e)
        != row_fingerprint(config["protocol"], e, size, config["benchmark_version"])
    ]


def _average(a) -> Score | None:
    return None if a is None else Score(a.score, None, a.trials)


def _mixed(seen: dict[tuple[str, str], list[Path]]) -> ReportError:
    parts = [f"{', '.join(map(str, runs))} ({p} protocol, v{v})" for (p, v), runs in seen.items()]
    return ReportError(
        "runs of different protocols or benchmark versions do not compare: " + "; ".join(parts)
    )


@dataclass(frozen=True)
class Report:
    """Every column, the rows any of them holds (in the spec's order), and the run settings."""

    columns: tuple[Column, ...]
    rows: tuple[spec.EnvSpec, ...]
    protocol: str
    benchmark_version: str
    # Each column against ``REFERENCE_COLUMN`` (by label), and the ``TRANSFER`` comparisons,
    # paired on the paper rows' shared seeds.
    paired: dict[str, Comparison]
    transfer: tuple[Comparison, ...]


def build_report(columns: Sequence[tuple[str, Sequence[str | Path]]]) -> Report:
    """The report of ``columns`` (label, run folders); refuses mixed protocols or versions and
    repeated labels."""
    labels = [label for label, _ in columns]
    if not columns:
        raise ReportError("a report needs at least one run folder")
    if len(set(labels)) != len(labels):
        raise ReportError(f"column labels repeat: {labels}")
    built, seen = [], {}
    for label, runs in columns:
        column, protocol, version = load_column(label, runs)
        built.append(column)
        seen.setdefault((protocol, version), []).extend(Path(r) for r in runs)
    if len(seen) > 1:
        raise _mixed(seen)
    ((protocol, version),) = seen
    held = {env_id for c in built for env_id in c.rows}
    rows = tuple(s for s in spec.ENVS.values() if s.id in held)
    merged = {c.label: _paper_rows(merge_runs(c.label, c.runs)) for c in built}
    paired = {}
    for c in built:
        if c.label != REFERENCE_COLUMN and REFERENCE_COLUMN in merged:
            comparison = _paired(merged[c.label], merged[REFERENCE_COLUMN])
            if comparison is not None:
                paired[c.label] = comparison
    transfer = [_paired(merged[a], merged[b]) for a, b in TRANSFER if a in merged and b in merged]
    return Report(tuple(built), rows, protocol, version, paired, tuple(t for t in transfer if t))


def _paper_rows(run: Run) -> Run:
    scores = {k: v for k, v in run.scores.items() if not spec.ENVS[k[0]].headroom}
    return Run(run.name, run.path, run.config, scores)


def _paired(a: Run, b: Run) -> Comparison | None:
    """``a`` against ``b`` on their shared seeds; None where they share none."""
    if not set(a.scores) & set(b.scores):
        return None
    try:
        return compare_runs(a, b, alpha=ALPHA)
    except CompareError as e:
        raise ReportError(f"columns {a.name!r} and {b.name!r}: {e}") from None


def _mark(report: Report, label: str, key: str) -> str:
    """``HIGHER``/``LOWER`` where column ``label`` differs from the reference on row (env id)
    or embodiment ``key`` (paired, Holm over rows; bootstrap for embodiments)."""
    c = report.paired.get(label)
    if c is None:
        return ""
    for r in c.rows:
        if r.env_id == key and r.p_holm < c.alpha:
            return f" {HIGHER if r.diff > 0 else LOWER}"
    for g in c.groups:
        if g.label == key and g.p_value < c.alpha:
            return f" {HIGHER if g.diff > 0 else LOWER}"
    return ""


def _cell(score: Score | None) -> str:
    if score is None:
        return ""
    ci = f" [{score.ci[0]:.2f}, {score.ci[1]:.2f}]" if score.ci else ""
    return f"{score.score:.2f}{ci} ({score.trials})"


def _coverage(column: Column, without: bool) -> str:
    """'K of N rows' when ``column`` lacks some of the paper rows its overall average (or, with
    ``without``, the average without the Go1) is over; empty when it holds them all."""
    exclude = spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE if without else ()
    held, n = spec.paper_coverage(column.rows, exclude)
    return f"{held} of {n} rows" if held < n else ""


def _average_cell(column: Column, without: bool) -> str:
    cell = _cell(column.average_without if without else column.average)
    coverage = _coverage(column, without)
    return f"{cell[:-1]}; {coverage})" if cell and coverage else cell


def _paper(value: float | None) -> str:
    return "N/A" if value is None else f"{value:.2f}"


def _paper_averages(rows: Sequence[spec.EnvSpec]) -> dict[str, tuple[float | None, float | None]]:
    """Each paper column's overall average over the paper rows among ``rows``, with and without
    the Go1, by the paper's arithmetic (trials as the paper counts them)."""
    out = {}
    for label, field in PAPER_COLUMNS:
        results = [
            TaskResult(r, r.paper_trials, getattr(r, field), None, 0, 0, 0)
            for r in rows
            if getattr(r, field) is not None and not r.headroom
        ]
        a = overall_average(results)
        b = overall_average(results, spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE)
        out[label] = (a and a.score, b and b.score)
    return out


def render_markdown(report: Report) -> str:
    proto = get_protocol(report.protocol)
    cols = report.columns
    head = " | ".join(c.label for c in cols)
    paper_head = " | ".join(f"Paper: {label}" for label, _ in PAPER_COLUMNS)
    n = 2 + len(cols) + len(PAPER_COLUMNS)
    lines = [
        f"# Report: {report.protocol} protocol",
        "",
        f"Protocol `{proto.name}` ({proto.description}); crossformer-bench "
        f"{report.benchmark_version}. Cells: score [{_ci_words(proto)}] (trials).",
        "",
        f"| Embodiment | Task | {head} | {paper_head} |",
        "|" + " --- |" * n,
    ]
    embodiments = list(dict.fromkeys(r.embodiment for r in report.rows))
    for embodiment in embodiments:
        group = [r for r in report.rows if r.embodiment == embodiment]
        for i, r in enumerate(group):
            ours = " | ".join(
                _cell(c.rows.get(r.id))
                + _mark(report, c.label, r.id)
                + (f" {STALE}" if r.id in c.stale else "")
                for c in cols
            )
            paper = " | ".join(_paper(getattr(r, f)) for _, f in PAPER_COLUMNS)
            if r.headroom:
                paper = " | ".join("" for _ in PAPER_COLUMNS)
            first = embodiment if i == 0 else ""
            lines.append(f"| {first} | {task_text(r)} | {ours} | {paper} |")
        if sum(not r.headroom for r in group) > 1:
            ours = " | ".join(
                _cell(c.embodiments.get(embodiment)) + _mark(report, c.label, embodiment)
                for c in cols
            )
            blanks = " | ".join("" for _ in PAPER_COLUMNS)
            lines.append(f"| | *{embodiment} average* | {ours} | {blanks} |")
    paper = _paper_averages(report.rows)
    excluded = ", ".join(spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE)
    for k, label in enumerate(("Average", f"Average without {excluded}")):
        ours = " | ".join(_average_cell(c, k == 1) for c in cols)
        theirs = " | ".join(
            "" if paper[lbl][k] is None else f"{paper[lbl][k]:.2f}" for lbl, _ in PAPER_COLUMNS
        )
        lines.append(f"| **{label}** | | {ours} | {theirs} |")
    notes = [
        "Averages: over the paper's rows (a row beside them, named by its env id, is shown but "
        "not averaged); an embodiment's score is pooled over its trials (its interval over "
        "those pooled trials); the overall average is the mean of the embodiment scores, as in "
        f"the paper, and again without {excluded}, which the paper leaves out of its best-prior "
        "average (no prior imitation method exists for it). An average marked 'K of N rows' "
        "covers only the paper rows its column holds (a column still being filled) and does "
        "not compare with one over the whole table.",
        "Paper columns: the real-robot scores of the paper's detailed table (best prior: Octo on "
        "the WidowX, OpenVLA on the Franka, ACT on ALOHA, ViNT on LoCoBot and the Tello); its "
        "averages are 0.68 / 0.51 / 0.73. Simulation scores and real-robot scores are different "
        "measurements: compare the ordering of the columns, not the numbers.",
    ]
    if any(c.stale for c in cols):
        notes.append(
            f"{STALE}: recorded on another version of the row's env or protocol (the run's "
            "fingerprint of it is not today's, or it kept none): not today's episodes."
        )
    if report.paired:
        notes.append(
            f"{HIGHER} / {LOWER}: higher / lower than the {REFERENCE_COLUMN} column on the seeds "
            f"both ran, at level {ALPHA}: per row McNemar's exact test (success) or Wilcoxon's "
            "signed-rank test, Holm-corrected over the column's rows; per embodiment a paired "
            "bootstrap over seeds within rows. Unmarked: the data cannot tell them apart."
        )
    for c in cols:
        runs = ", ".join(f"`{r}`" for r in c.runs)
        notes.append(f"{c.label}: {', '.join(c.policies)} ({runs}).")
    lines += [""] + [f"- {note}" for note in notes]
    lines += _transfer_lines(report)
    return "\n".join(lines) + "\n"


def _transfer_lines(report: Report) -> list[str]:
    """The transfer table: per embodiment and overall, ``a`` minus ``b`` paired."""
    if not report.transfer:
        return []
    lines = [
        "",
        "## Transfer, paired",
        "",
        "Per embodiment (trials pooled over its paper rows) and overall (the embodiments' mean): "
        "the difference on the seeds both columns ran, its 95% paired-bootstrap interval and "
        "two-sided p-value.",
        "",
        "| Comparison | Embodiment | Pairs | Difference [95%] | p | Verdict |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c in report.transfer:
        for i, g in enumerate(c.groups):
            name = f"{c.a} - {c.b}" if i == 0 else ""
            lines.append(
                f"| {name} | {g.label} | {g.pairs} | {g.diff:+.2f} [{g.ci[0]:+.2f}, "
                f"{g.ci[1]:+.2f}] | {g.p_value:.3g} | {g.verdict(c.alpha, c.a, c.b)} |"
            )
    return lines


def _ci_words(proto) -> str:
    if proto.confidence is None:
        return "no interval"
    return f"{proto.confidence:.0%} interval"


def write_csv(report: Report, path: str | Path) -> Path:
    """Long format: a line per column and row, then per column its embodiment and overall
    averages (``env_id`` empty, ``task`` naming the average)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["column", "env_id", "embodiment", "task", "score", "ci_low", "ci_high", "trials"]
        + [f for _, f in PAPER_COLUMNS]
    )

    no_paper = ("",) * len(PAPER_COLUMNS)

    def line(column, env_id, embodiment, task, score, paper=no_paper):
        lo, hi = score.ci if score.ci else ("", "")
        w.writerow([column, env_id, embodiment, task, score.score, lo, hi, score.trials, *paper])

    for c in report.columns:
        for r in report.rows:
            if r.id in c.rows:
                paper = tuple(
                    "" if getattr(r, f) is None else getattr(r, f) for _, f in PAPER_COLUMNS
                )
                line(c.label, r.id, r.embodiment, r.task, c.rows[r.id], paper)
        for embodiment, score in c.embodiments.items():
            line(c.label, "", embodiment, "embodiment average", score)
        for k, (task, score) in enumerate(
            (("average", c.average), ("average without Go1", c.average_without))
        ):
            if score is not None:
                coverage = _coverage(c, without=k == 1)
                line(c.label, "", "", f"{task} ({coverage})" if coverage else task, score)
    return atomic_write(path, buf.getvalue())


def _bars(ax, groups: Sequence[str], report: Report, paper_of=None) -> None:
    """Grouped bars: for each group (an embodiment) one bar per column, with whiskers where the
    score has an interval; ``paper_of(label, group)`` gives a paper marker."""
    cols = report.columns
    width = 0.8 / max(len(cols), 1)
    for k, c in enumerate(cols):
        xs, ys, errs = [], [], [[], []]
        for i, g in enumerate(groups):
            s = c.embodiments.get(g)
            if s is None:
                continue
            xs.append(i + (k - (len(cols) - 1) / 2) * width)
            ys.append(s.score)
            lo, hi = s.ci if s.ci else (s.score, s.score)
            errs[0].append(s.score - lo)
            errs[1].append(hi - s.score)
        ax.bar(xs, ys, width, label=c.label, color=f"C{k}")
        ax.errorbar(xs, ys, yerr=errs, fmt="none", color="k", capsize=2, lw=0.8)
    if paper_of is not None:
        for label, field in PAPER_COLUMNS:
            shift = {"paper_single_robot": -0.2, "paper_best_prior": 0.0}.get(field, 0.2)
            pts = [(i + shift, paper_of(field, g)) for i, g in enumerate(groups)]
            pts = [(i, v) for i, v in pts if v is not None]
            if pts:
                marker = {"paper_single_robot": "v", "paper_best_prior": "s"}.get(field, "o")
                ax.scatter(
                    *zip(*pts, strict=True),
                    marker=marker,
                    facecolor="white",
                    edgecolor="k",
                    zorder=3,
                    label=f"paper: {label}",
                )
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylim(0.0, 1.1)
    ax.set_ylabel("score")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))


def _paper_embodiment(report: Report, field: str, embodiment: str) -> float | None:
    rows = [
        r
        for r in report.rows
        if r.embodiment == embodiment and not r.headroom and getattr(r, field) is not None
    ]
    if not rows:
        return None
    trials = sum(r.paper_trials for r in rows)
    return math.fsum(getattr(r, field) * r.paper_trials for r in rows) / trials


def _save(fig, path: str | Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    return atomic_write(path, buf.getvalue())


def plot_figures(report: Report, out: str | Path) -> tuple[Path, Path]:
    """``figure4.png`` (each embodiment's average per column, the paper's three as markers) and
    ``figure5.png`` (the WidowX and LoCoBot averages per column)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = Path(out)
    embodiments = list(dict.fromkeys(r.embodiment for r in report.rows))
    fig = Figure(figsize=(max(6.0, 1.2 * len(embodiments) + 2), 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _bars(ax, embodiments, report, lambda f, g: _paper_embodiment(report, f, g))
    ax.set_title(f"Per embodiment ({report.protocol} protocol), after the paper's figure 4")
    fig4 = _save(fig, out / "figure4.png")
    fig = Figure(figsize=(6.0, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _bars(ax, list(FIG5_EMBODIMENTS), report)
    ax.set_title(
        "WidowX and LoCoBot, after the paper's figure 5\n"
        "(paper: CrossFormer 3x the aligned-action policy of Yang et al. overall)",
        fontsize=9,
    )
    fig5 = _save(fig, out / "figure5.png")
    return fig4, fig5


def write_report(report: Report, out: str | Path) -> list[Path]:
    """``report.md``, ``report.csv``, ``figure4.png`` and ``figure5.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    md = atomic_write(out / "report.md", render_markdown(report))
    table = write_csv(report, out / "report.csv")
    return [md, table, *plot_figures(report, out)]
