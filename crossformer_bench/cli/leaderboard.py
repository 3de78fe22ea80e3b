"""The ``leaderboard`` commands (validate, add, show) and ``references``, which fills the board's
reference rows."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Annotated

import typer

from crossformer_bench import leaderboard
from crossformer_bench.cli._common import console, err_console, valid
from crossformer_bench.cli.evaluate import evaluate_and_print
from crossformer_bench.evaluation import PROTOCOLS, REFERENCE_POLICIES
from crossformer_bench.spec import ENVS, SUITES


def validate_cmd(
    files: Annotated[list[Path], typer.Argument(help="Submission CSV files.")],
) -> None:
    """Check submission CSVs against leaderboard/SCHEMA.md; exit 1 if any is invalid."""
    failed = False
    for path in files:
        try:
            rows = leaderboard.validate(path, ENVS)
        except leaderboard.SubmissionError as e:
            err_console.print(f"[red]invalid:[/] {e}", highlight=False)
            failed = True
        else:
            console.print(f"ok: {path} ({len(rows)} rows)")
    if failed:
        raise typer.Exit(1)


def leaderboard_add_cmd(
    file: Annotated[Path, typer.Argument(help="A submission CSV (evaluate's submission.csv).")],
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
    replace: Annotated[
        bool,
        typer.Option(
            help="Replace the board's rows of the same policy, checkpoint, env and protocol."
        ),
    ] = False,
    stale: Annotated[
        bool,
        typer.Option(
            help="Keep rows whose protocol fingerprint is not today's (marked stale in show and "
            "report) instead of refusing them."
        ),
    ] = False,
) -> None:
    """Validate a submission and add its rows to the board (refused files leave it unchanged)."""
    n = add_to_board(file, board, replace, stale)
    console.print(f"added {n} rows from {file} to {board / leaderboard.BOARD_FILE}")


def add_to_board(file: Path, board: Path, replace: bool, stale: bool = False) -> int:
    """``leaderboard.add``; a refusal is printed and exits 1."""
    try:
        return leaderboard.add(file, board, ENVS, replace=replace, stale=stale)
    except leaderboard.SubmissionError as e:
        err_console.print(f"[red]refused:[/] {e}", highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None


def read_board_or_exit(board: Path) -> list[dict]:
    """``leaderboard.read_board``; a board it refuses is printed and exits 1."""
    try:
        return leaderboard.read_board(board, ENVS)
    except leaderboard.SubmissionError as e:
        err_console.print(f"[red]the board is broken:[/] {e}", highlight=False)
        raise typer.Exit(1) from None


def leaderboard_show_cmd(
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
    format: Annotated[str, typer.Option("--format", help="md or csv.")] = "md",
) -> None:
    """The board sorted by overall average, with the per-embodiment averages the paper reports."""
    if format not in ("md", "csv"):
        raise typer.BadParameter(f"format must be md or csv, got {format!r}", param_hint="--format")
    rows = read_board_or_exit(board)
    if not rows:
        console.print(f"{board / leaderboard.BOARD_FILE}: no submissions yet")
        return
    print(leaderboard.render_board(rows, format, ENVS), end="")


def references_cmd(
    protocol: Annotated[
        str, typer.Option(help=f"Evaluation protocol: {', '.join(PROTOCOLS)}.")
    ] = "paper",
    suite: Annotated[
        str, typer.Option(help="Suite: paper, headroom, all or one robot's (e.g. go1).")
    ] = "all",
    policies: Annotated[
        list[str] | None,
        typer.Option(
            "--policy",
            help=f"Only these (repeatable; default all: {', '.join(REFERENCE_POLICIES)}).",
        ),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Parallel worker processes.")] = 1,
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
    stale: Annotated[
        bool,
        typer.Option(
            "--stale",
            help="Rerun only the board's stale reference rows (recorded on another version of "
            "their env), each under its own submission; --protocol and --suite are not used.",
        ),
    ] = False,
) -> None:
    """Run the reference policies (random, mean-action, replay, expert) on a suite and put their
    rows on the board, replacing older rows of theirs: the columns every results table shows."""
    if stale:
        refresh_stale_references(board, workers, policies)
        return
    if suite not in SUITES:
        raise typer.BadParameter(f"unknown suite {suite!r}; valid:{valid(SUITES)}")
    unknown = [p for p in policies or () if p not in REFERENCE_POLICIES]
    if unknown:
        raise typer.BadParameter(
            f"not reference policies: {', '.join(unknown)}; valid:{valid(REFERENCE_POLICIES)}",
            param_hint="--policy",
        )
    for policy in [p for p in REFERENCE_POLICIES if not policies or p in policies]:
        name = f"{policy}-{protocol}-{suite}"
        out = Path("results") / "references" / name
        evaluate_and_print(policy, [suite], protocol=protocol, out=out, workers=workers, name=name)
        n = add_to_board(out / "submission.csv", board, replace=True)
        console.print(f"{policy}: {n} rows on {board / leaderboard.BOARD_FILE}")


def stale_references(rows: list[dict]) -> dict[tuple[str, str, str], list[dict]]:
    """The board's stale reference rows grouped by (submission, policy, protocol)."""
    stale: dict[tuple[str, str, str], list[dict]] = {}
    for r in rows:
        if r["policy"] in REFERENCE_POLICIES and leaderboard.is_stale(r, ENVS):
            stale.setdefault((r["submission"], r["policy"], r["protocol"]), []).append(r)
    return stale


def refresh_stale_references(board: Path, workers: int, policies: list[str] | None) -> None:
    """Rerun each stale reference row on today's env and replace it, keeping its submission."""
    rows = read_board_or_exit(board)
    todo = {k: v for k, v in stale_references(rows).items() if not policies or k[1] in policies}
    if not todo:
        console.print(f"no stale reference rows on {board / leaderboard.BOARD_FILE}")
        return
    for (name, policy, protocol), stale_rows in todo.items():
        env_ids = [r["env_id"] for r in stale_rows]
        today = "".join(leaderboard.current_fingerprint(r, ENVS) for r in stale_rows)
        # one folder per set of today's versions: a crashed refresh resumes, a later one is new
        tag = hashlib.sha256(today.encode()).hexdigest()[:8]
        out = Path("results") / "references" / f"{name}-refresh-{tag}"
        console.print(f"{name}: rerunning {policy} on {', '.join(env_ids)} ({protocol})")
        evaluate_and_print(policy, env_ids, protocol=protocol, out=out, workers=workers, name=name)
        n = add_to_board(out / "submission.csv", board, replace=True)
        console.print(f"{policy}: {n} rows replaced on {board / leaderboard.BOARD_FILE}")
