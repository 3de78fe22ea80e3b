"""Per-task results, the paper-shaped Markdown table and the bar plot.

The table follows the paper's detailed results table: rows grouped by embodiment, the spec's task
text, each score with its trial count in parentheses. Beside the policy's column stand the
reference policies' (``REFERENCE_POLICIES``: random, the two blind floors, the expert) on the same
protocol, read from the board's rows (``leaderboard/board.csv``), so every table says how far a
score lies above what needs no perception and below what the task allows.

Averages follow the paper's arithmetic: an embodiment's score is pooled over all its trials, and
the overall average is the mean of the embodiment scores (this reproduces the paper's 0.68 / 0.51
/ 0.73). A second average leaves out ``spec.EXCLUDED_FROM_BEST_PRIOR_AVERAGE`` (Go1), as the
paper's best-prior-method average does.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crossformer_bench.evaluation.protocol import get_protocol
from crossformer_bench.evaluation.runner import RunConfig
from crossformer_bench.fileio import atomic_write, portable_path
from crossformer_bench.spec import (
    EXCLUDED_FROM_BEST_PRIOR_AVERAGE,
    NORMALIZED_REWARD,
    SUBGOAL_FRACTION,
    SUCCESS,
    EnvSpec,
)

# The reference policies every results table shows beside the policy evaluated, in column order.
REFERENCE_POLICIES = ("random", "mean-action", "replay", "expert")

METRIC_NOTES = {
    SUCCESS: "success rate",
    SUBGOAL_FRACTION: "proportion of subgoals reached on the path towards the goal",
    NORMALIZED_REWARD: "reward over the run normalized by the reward of the RL expert",
}


@dataclass(frozen=True)
class TaskResult:
    """One env's row: its score pooled over its episodes, with the protocol's interval."""

    spec: EnvSpec
    trials: int
    score: float
    ci: tuple[float, float] | None
    steps: int
    diverged: int
    clipped_steps: int
    partial: int | None = None  # episodes that reached the task's first stage, where it has one


@dataclass(frozen=True)
class Average:
    """An average row: its label, score and the number of trials behind it."""

    label: str
    score: float
    trials: int


def summarize(
    episodes: Iterable[dict[str, Any]], specs: Sequence[EnvSpec], protocol: str
) -> list[TaskResult]:
    """One ``TaskResult`` per spec that has episodes, in the order of ``specs``."""
    by_id: dict[str, list[dict[str, Any]]] = {s.id: [] for s in specs}
    for e in episodes:
        if e["env_id"] not in by_id:
            raise ValueError(f"episode of env {e['env_id']!r}, which is not among the specs given")
        by_id[e["env_id"]].append(e)
    proto = get_protocol(protocol)
    results = []
    for spec in specs:
        eps = by_id[spec.id]
        if not eps:
            continue
        scores = [float(e["score"]) for e in eps]
        results.append(
            TaskResult(
                spec=spec,
                trials=len(eps),
                score=math.fsum(scores) / len(scores),
                ci=proto.interval(spec.metric, scores),
                steps=sum(e["steps"] for e in eps),
                diverged=sum(1 for e in eps if e.get("diverged")),
                clipped_steps=sum(e.get("clipped_steps", 0) for e in eps),
                partial=None
                if all(e.get("partial_success") is None for e in eps)
                else sum(1 for e in eps if e.get("partial_success")),
            )
        )
    return results


def _by_embodiment(results: Sequence[TaskResult]) -> dict[str, list[TaskResult]]:
    groups: dict[str, list[TaskResult]] = {}
    for r in results:
        groups.setdefault(r.spec.embodiment, []).append(r)
    return groups


def _pooled(label: str, results: Sequence[TaskResult]) -> Average:
    trials = sum(r.trials for r in results)
    return Average(label, math.fsum(r.score * r.trials for r in results) / trials, trials)


def embodiment_averages(results: Sequence[TaskResult]) -> dict[str, Average]:
    """Each embodiment's score pooled over all of its trials."""
    return {e: _pooled(f"{e} average", rs) for e, rs in _by_embodiment(results).items()}


def overall_average(
    results: Sequence[TaskResult], exclude: Sequence[str] = (), label: str = "Average"
) -> Average | None:
    """The mean of the embodiment scores, leaving out ``exclude``; ``None`` if nothing is left."""
    groups = [a for e, a in embodiment_averages(results).items() if e not in exclude]
    if not groups:
        return None
    score = math.fsum(a.score for a in groups) / len(groups)
    return Average(label, score, sum(a.trials for a in groups))


@dataclass(frozen=True)
class Reference:
    """A reference policy's score on one env, from a board row."""

    score: float
    trials: int
    benchmark_version: str


def reference_scores(
    board_rows: Iterable[dict[str, Any]], protocol: str
) -> dict[str, dict[str, Reference]]:
    """The board's rows of the reference policies (no checkpoint) on ``protocol``, as
    ``{policy: {env_id: Reference}}`` in ``REFERENCE_POLICIES`` order."""
    out: dict[str, dict[str, Reference]] = {p: {} for p in REFERENCE_POLICIES}
    for row in board_rows:
        if row["policy"] in out and row["protocol"] == protocol and not row["checkpoint"]:
            out[row["policy"]][row["env_id"]] = Reference(
                float(row["score"]), int(row["trials"]), str(row["benchmark_version"])
            )
    return {p: by_env for p, by_env in out.items() if by_env}


def task_text(spec: EnvSpec) -> str:
    """The task as the paper's table words it; a row added beside the paper's says which it is."""
    text = spec.task[:1].upper() + spec.task[1:]
    return f"{text} ({spec.id.split('/')[-1]})" if spec.headroom else text


def render_markdown(
    results: Sequence[TaskResult],
    config: RunConfig,
    missing: Sequence[str] = (),
    references: dict[str, dict[str, Reference]] | None = None,
    reference_note: str = "",
) -> str:
    """The results table with a header naming the run, the reference policies' columns
    (``reference_scores``; ``reference_note`` says why there are none) and notes on metrics,
    failures and gaps."""
    proto = get_protocol(config.protocol)
    with_ci = proto.confidence is not None
    ci_head = f" {proto.confidence:.0%} CI |" if with_ci else ""
    refs = {p: r for p, r in (references or {}).items() if p != config.policy}
    ref_head = "".join(f" {p} |" for p in refs)
    lines = [
        f"# {config.policy}: {proto.name} protocol",
        "",
        f"Policy `{config.policy}`"
        + (f", checkpoint `{portable_path(config.checkpoint)}`" if config.checkpoint else "")
        + (f"; navigation localised by the {config.localizer}" if config.localizer else "")
        + f"; protocol `{proto.name}` ({proto.description}); image size {config.image_size}; "
        f"crossformer-bench {config.benchmark_version}.",
        "",
        f"| Embodiment | Task | {config.policy} |{ci_head}{ref_head}",
        "| --- | --- | --- |" + (" --- |" if with_ci else "") + " --- |" * len(refs),
    ]

    def row(
        first: str,
        second: str,
        score: float,
        trials: int,
        ci: tuple[float, float] | None = None,
        env_id: str | None = None,
    ) -> str:
        ci_cell = (f" [{ci[0]:.2f}, {ci[1]:.2f}] |" if ci else " |") if with_ci else ""
        ref_cells = ""
        for by_env in refs.values():
            ref = by_env.get(env_id) if env_id else None
            ref_cells += f" {ref.score:.2f} ({ref.trials}) |" if ref else " |"
        return f"| {first} | {second} | {score:.2f} ({trials}) |{ci_cell}{ref_cells}"

    averages = embodiment_averages(results)
    for embodiment, group in _by_embodiment(results).items():
        for i, r in enumerate(group):
            first = embodiment if i == 0 else ""
            lines.append(row(first, task_text(r.spec), r.score, r.trials, r.ci, r.spec.id))
        if len(group) > 1:
            a = averages[embodiment]
            lines.append(row("", f"*{a.label}*", a.score, a.trials))
    excluded = [e for e in EXCLUDED_FROM_BEST_PRIOR_AVERAGE if e in averages]
    totals = [overall_average(results)]
    if excluded:
        label = f"Average without {', '.join(excluded)}"
        totals.append(overall_average(results, excluded, label))
    for t in totals:
        if t is not None:
            lines.append(row(f"**{t.label}**", "", t.score, t.trials))

    metrics = dict.fromkeys(r.spec.metric for r in results)
    notes = [
        "Scores: per task the mean over its trials (count in parentheses); "
        + "; ".join(f"{m}: {METRIC_NOTES[m]}" for m in metrics)
        + ".",
        "Averages: an embodiment's score is pooled over its trials; the overall average is the "
        "mean of the embodiment scores, as in the paper.",
    ]
    if excluded:
        notes.append(
            f"{', '.join(excluded)} is left out of the second average, as the paper leaves it out "
            "of its best-prior-method average (no prior imitation method exists for it)."
        )
    staged = [r for r in results if r.partial is not None and r.spec.metric == SUCCESS]
    if staged:
        notes.append(
            "Partial success (the task's first stage, as each env's docstring defines it: a grasp, "
            "the sponge picked up, the pot tipped, the cap off, the knife drawn): "
            + "; ".join(f"{task_text(r.spec)} {r.partial}/{r.trials}" for r in staged)
            + "."
        )
    for r in results:
        if r.diverged:
            notes.append(f"{r.spec.id}: {r.diverged} of {r.trials} episodes diverged (score 0).")
        if r.clipped_steps:
            notes.append(
                f"{r.spec.id}: actions clipped to the action space on {r.clipped_steps} of "
                f"{r.steps} steps."
            )
    if refs:
        versions = sorted(
            {x.benchmark_version for by_env in refs.values() for x in by_env.values()}
        )
        notes.append(
            f"Reference columns ({', '.join(refs)}): their rows on the board "
            f"(`leaderboard/board.csv`) under the {proto.name} protocol, crossformer-bench "
            f"{', '.join(versions)}; a blank cell: no row for that task. `mean-action` and "
            "`replay` never look at the observation: a score near theirs measures no perception."
        )
        if versions != [config.benchmark_version]:
            notes.append(
                f"The reference rows were run on another crossformer-bench version than this "
                f"run ({config.benchmark_version}): compare with care."
            )
    elif reference_note:
        notes.append(reference_note)
    if missing:
        notes.append("Not evaluated (env not built yet): " + ", ".join(missing) + ".")
    lines += [""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def plot_results(results: Sequence[TaskResult], path: str | Path, title: str) -> Path:
    """A bar per task, coloured by embodiment, with interval whiskers when the protocol has them
    and the paper's real-robot CrossFormer score as a marker for reference."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    fig = Figure(figsize=(max(6.0, 0.7 * len(results) + 2), 4.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    embodiments = list(dict.fromkeys(r.spec.embodiment for r in results))
    colors = {e: f"C{i}" for i, e in enumerate(embodiments)}
    x = range(len(results))
    ax.bar(x, [r.score for r in results], color=[colors[r.spec.embodiment] for r in results])
    for i, r in enumerate(results):
        if r.ci is not None:
            ax.errorbar(
                i, r.score, yerr=[[r.score - r.ci[0]], [r.ci[1] - r.score]], color="k", capsize=3
            )
    paper = [
        (i, r.spec.paper_score) for i, r in enumerate(results) if r.spec.paper_score is not None
    ]
    if paper:
        ax.scatter(
            *zip(*paper, strict=True),
            marker="o",
            s=30,
            facecolor="white",
            edgecolor="k",
            zorder=3,
            label="CrossFormer, paper (real robot)",
        )
    ax.set_xticks(
        list(x),
        [r.spec.id.split("/")[-1].removesuffix("-v0") for r in results],
        rotation=45,
        ha="right",
        fontsize=8,
    )
    ax.set_ylabel("score")
    scores = [r.score for r in results]
    ax.set_ylim(min(0.0, *scores), max(1.05, *(1.05 * s for s in scores)))
    ax.set_title(title)
    handles = [Patch(color=colors[e], label=e) for e in embodiments]
    ax.legend(
        handles=handles + ax.get_legend_handles_labels()[0],
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    return atomic_write(path, buf.getvalue())
