"""The analysis commands: audit a run, compare runs, plan trial counts, report the comparison."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markdown import Markdown
from rich.table import Table

from crossformer_bench.cli._common import console, err_console
from crossformer_bench.evaluation import PROTOCOLS
from crossformer_bench.fileio import atomic_write


def kernels_hint(report: dict) -> str:
    """What to set to re-run a record on its own kernels, where this machine ran others: an
    AVX-512 machine capped to AVX2 reproduces an AVX2 machine's episodes (REPRODUCIBILITY.md)."""
    from crossformer_bench.evaluation.machine import KERNEL_CAPS, caps_command, isa_label

    recorded = {isa_label(m) for m in report.get("recorded_on") or []}
    here = isa_label(report["audited_on"])
    if len(recorded) != 1 or here in recorded:
        return ""
    (kind,) = recorded
    width = kind.rsplit("-", 1)[-1]
    line = f"Recorded on {kind} kernels, re-run here on {here}."
    if width in KERNEL_CAPS and here.endswith("-avx512"):
        line += f" To run the record's kernels: {caps_command(width)} crossformer-bench audit ..."
    return line


def audit_cmd(
    run: Annotated[Path, typer.Argument(exists=True, help="An evaluation run folder.")],
    episodes: Annotated[int, typer.Option(min=1, help="Recorded episodes to re-run.")] = 24,
    workers: Annotated[int, typer.Option(min=1, help="Parallel workers.")] = 1,
    envs_per_worker: Annotated[int, typer.Option(min=1, help="Episodes a worker batches.")] = 1,
    env: Annotated[
        list[str] | None, typer.Option(help="Sample only these rows (env ids; repeatable).")
    ] = None,
) -> None:
    """Re-run a sample of a recorded run's episodes here: exact matches and a paired test."""
    from crossformer_bench.evaluation.audit import audit_run
    from crossformer_bench.evaluation.runner import EpisodeLogError

    try:
        report = audit_run(
            run, episodes, workers=workers, envs_per_worker=envs_per_worker, envs=env
        )
    except (ValueError, EpisodeLogError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    table = Table(title=f"audit of {run}: {report['exact']} of {report['episodes']} exact")
    for col in ("env", "episodes", "exact", "recorded", "re-run", "paired p"):
        table.add_column(col, no_wrap=True)
    for r in report["rows"]:
        table.add_row(
            r["env_id"],
            str(r["episodes"]),
            str(r["exact"]),
            f"{r['recorded']:.2f}",
            f"{r['rerun']:.2f}",
            f"{r['p_value']:.3f}",
        )
    console.print(table)
    if report["fields_differ"]:
        counts = ", ".join(f"{k} in {n}" for k, n in sorted(report["fields_differ"].items()))
        console.print(f"Fields that differ from the record: {counts}")
    verdict = "consistent with" if report["consistent"] else "NOT consistent with"
    console.print(
        f"Scores here are {verdict} the record (paired test, alpha {report['alpha']}); "
        f"{run}/audit/audit.json"
    )
    if hint := kernels_hint(report):
        console.print(hint)


def compare_cmd(
    runs: Annotated[
        list[str],
        typer.Argument(
            help="Two or more run folders or board entries; each is compared to the first."
        ),
    ],
    alpha: Annotated[float, typer.Option(min=0.0, max=1.0, help="Test level.")] = 0.05,
    markdown: Annotated[
        Path | None, typer.Option(help="Also write the tables as Markdown to this file.")
    ] = None,
) -> None:
    """Paired tests on the seeds the runs share: which is better per row, embodiment, overall."""
    from crossformer_bench.evaluation.compare import (
        HEADER,
        CompareError,
        compare_runs,
        comparison_rows,
        load_run,
        render_markdown,
    )

    if len(runs) < 2:
        err_console.print("[red]error:[/] compare needs at least two runs")
        raise typer.Exit(1)
    try:
        loaded = [load_run(r) for r in runs]
        results = [compare_runs(loaded[0], other, alpha=alpha) for other in loaded[1:]]
    except CompareError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    for c in results:
        table = Table(title=f"A = {c.a} vs B = {c.b} ({c.protocol}, paired, Holm over rows)")
        for col in HEADER:
            table.add_column(col, no_wrap=True)
        for row in comparison_rows(c):
            table.add_row(*row)
        console.print(table)
    if markdown is not None:
        atomic_write(markdown, "\n".join(render_markdown(c) for c in results))
        console.print(f"Wrote {markdown}")


def plan_cmd(
    p0: Annotated[float, typer.Option("--p0", help="The baseline's success rate.")],
    delta: Annotated[float, typer.Option(help="The change in success rate to detect.")],
    paired: Annotated[
        bool, typer.Option(help="Both policies on the same seeds (McNemar's test).")
    ] = False,
    discordant: Annotated[
        float | None,
        typer.Option(
            help="Paired: the chance the two policies disagree on a seed (default |delta|, the "
            "least possible)."
        ),
    ] = None,
    power: Annotated[float, typer.Option(help="The chance of detecting delta.")] = 0.8,
    alpha: Annotated[float, typer.Option(help="Two-sided significance level.")] = 0.05,
    method: Annotated[
        str, typer.Option(help="normal (approximation) or simulation (exact test, fixed seed).")
    ] = "normal",
    simulations: Annotated[int, typer.Option(help="Simulated experiments a trial count.")] = 2000,
) -> None:
    """Trials a row needed to detect a success-rate change DELTA from P0, and the smallest change
    the extended protocol's trials detect."""
    from crossformer_bench.evaluation import planning

    extended = PROTOCOLS["extended"].min_trials
    try:
        needed = planning.trials_needed(
            p0, delta, alpha, power, paired, discordant, method, simulations
        )
        smallest = planning.detectable_delta(
            p0, extended, alpha, power, paired, discordant, method, simulations
        )
    except ValueError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    design = "paired (same seeds)" if paired else "unpaired (independent episodes)"
    if discordant is not None:
        design += f", discordant {discordant:g}"
    elif paired:
        design += f", discordant {abs(delta):g} (the least possible: |delta|)"
    console.print(f"design: {design}")
    achieved = f" (simulated power {needed.achieved_power:.3f})" if needed.achieved_power else ""
    console.print(f"method: {method}: {needed.test}")
    who = "both policies on the same seeds" if paired else "for each policy"
    console.print(
        f"needed: {needed.trials} trials a row, {who}, to detect {p0:g} -> {p0 + delta:g} with "
        f"power {power:g} at two-sided alpha {alpha:g}{achieved}"
    )
    rise = "none up to a success rate of 1" if smallest is None else f"+{smallest:.3f}"
    console.print(
        f"extended protocol ({extended} trials a row): smallest rise over {p0:g} detected with "
        f"power {power:g}: {rise}"
        + ("" if discordant is not None or not paired else " (discordant = the rise)")
    )


def report_cmd(
    columns: Annotated[
        list[str],
        typer.Argument(
            help="Columns, in order: an `evaluate` output folder (labelled by its policy), or "
            "LABEL=RUN[,RUN...] gathering several runs, each holding its own rows (e.g. "
            "Single-Robot=results/sr-widowx,results/sr-aloha).",
            show_default=False,
        ),
    ],
    out: Annotated[Path, typer.Option(help="Folder for report.md, report.csv and the plots.")],
) -> None:
    """The paper's comparison from our runs: its detailed table (scores with intervals and trial
    counts, embodiment and overall averages, the Go1 out of the second average) beside the
    paper's three columns, a CSV, and bar plots after its figures 4 and 5."""
    from crossformer_bench.evaluation.report import (
        ColumnError,
        ReportError,
        build_report,
        parse_columns,
        write_report,
    )

    try:
        parsed = parse_columns(columns)
    except ColumnError as e:
        raise typer.BadParameter(str(e)) from None
    try:
        report = build_report(parsed)
        written = write_report(report, out)
    except ReportError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    console.print(Markdown((out / "report.md").read_text()))
    console.print(f"Wrote {', '.join(str(p) for p in written)}")
