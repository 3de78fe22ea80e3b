"""The ``evaluate`` command: options in, ``run_evaluation`` (the library's), the table out."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.markdown import Markdown
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from crossformer_bench.cli._common import (
    CHECKPOINT_HELP,
    BackendOption,
    RayAddressOption,
    bad_parameter,
    check_backend_options,
    console,
    err_console,
    notice,
)
from crossformer_bench.evaluation import PROTOCOLS
from crossformer_bench.evaluation.pipeline import (
    EvaluationError,
    EvaluationResult,
    NothingToEvaluate,
    run_evaluation,
)
from crossformer_bench.evaluation.runner import EpisodeLogError, RunConfigMismatch, RunLocked
from crossformer_bench.parallel import RayUnavailable
from crossformer_bench.policies import POLICIES


def evaluate_cmd(
    policy: Annotated[
        str,
        typer.Option(
            help=f"{', '.join(POLICIES)}, an installed plugin, or package.module:Factory."
        ),
    ],
    suite: Annotated[
        list[str] | None,
        typer.Option(
            help="'paper' (the paper's table: its 13 rows; the built ones run, the missing ones "
            "are listed), 'headroom' (the harder rows added beside it), 'all' (both) or env ids "
            "(see `crossformer-bench list`): --suite ID1 ID2, --suite ID1,ID2 or --suite ID1 "
            "--suite ID2.",
        ),
    ] = None,
    protocol: Annotated[
        str, typer.Option(help=f"Evaluation protocol: {', '.join(PROTOCOLS)}.")
    ] = "paper",
    trials: Annotated[
        int | None,
        typer.Option(min=1, help="Trials per env, overriding the protocol's count."),
    ] = None,
    checkpoint: Annotated[str | None, typer.Option(help=CHECKPOINT_HELP)] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Output folder; default results/<policy>-<protocol>. Reruns resume."),
    ] = None,
    workers: Annotated[
        int, typer.Option(min=1, help="Parallel workers (processes, or Ray tasks in flight).")
    ] = 1,
    envs_per_worker: Annotated[
        int,
        typer.Option(
            min=1,
            help="Episodes of one env each worker runs side by side, with one batched policy "
            "call a step (learned policies: one forward pass); the same episodes as 1.",
        ),
    ] = 1,
    image_size: Annotated[
        int | None,
        typer.Option(
            min=8,
            help="Camera image size (pixels); default 128, or the size a --checkpoint was "
            "trained at (another size is refused).",
        ),
    ] = None,
    name: Annotated[
        str | None, typer.Option(help="Submission name in submission.csv; default the --out name.")
    ] = None,
    record: Annotated[
        Path | None,
        typer.Option(help="Write a rerun recording (.rrd) of each episode into this folder."),
    ] = None,
    url: Annotated[
        str | None,
        typer.Option(help="--policy remote: the policy server, ws://HOST:PORT."),
    ] = None,
    execute: Annotated[
        list[str] | None,
        typer.Option(
            help="How a learned policy's chunks run, per head, instead of its config's: "
            "HEAD=N (the first N actions of each chunk), HEAD=all or HEAD=ensemble "
            "(repeatable or comma-separated, e.g. --execute nav=2). Recorded in run.json.",
        ),
    ] = None,
    localizer: Annotated[
        str,
        typer.Option(
            help="Navigation envs' localizer: truth (the robot's pose) or policy (the policy's "
            "own, e.g. the vint policy's distance head). The metric is ground truth either way.",
        ),
    ] = "truth",
    latency_ms: Annotated[
        str | None,
        typer.Option(
            help="Inference latency in the loop: the env keeps stepping (the rest of the last "
            "chunk) for this many ms of each query, at the row's control rate; 'measured' takes "
            "each forward pass's own time. Recorded in run.json.",
        ),
    ] = None,
    backend: BackendOption = "process",
    ray_address: RayAddressOption = None,
    env_ids: Annotated[
        list[str] | None,
        typer.Argument(
            help="More env ids, as --suite takes them, so `--suite ID1 ID2 ...` works too.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Evaluate a policy; writes episodes.jsonl, results.md, results.png and submission.csv."""
    check_backend_options(backend, ray_address)
    evaluate_and_print(
        policy,
        [*(suite or []), *(env_ids or [])],
        protocol=protocol,
        trials=trials,
        checkpoint=checkpoint,
        out=out,
        workers=workers,
        envs_per_worker=envs_per_worker,
        image_size=image_size,
        name=name,
        record=record,
        url=url,
        execute=execute,
        localizer=localizer,
        latency_ms=latency_ms,
        backend=backend,
        ray_address=ray_address,
    )


def evaluate_and_print(policy: str, suite: list[str], **options) -> EvaluationResult:
    """``run_evaluation`` with a progress bar and its notes on stderr, then the results table
    and what was written; a refusal is a usage error, a failed run exits 1."""
    try:
        result = run_evaluation(policy, suite, notify=notice, track=_progress_bar, **options)
    except NothingToEvaluate as e:
        err_console.print(f"[red]{e}[/]")
        raise typer.Exit(1) from None
    except EvaluationError as e:
        raise bad_parameter(e) from None
    console.print(Markdown(result.table))
    console.print(
        f"Wrote {result.out}/: episodes.jsonl, results.md, results.png"
        + (", submission.csv" if result.submission else "")
    )
    return result


@contextmanager
def _progress_bar(description: str) -> Iterator:
    """A progress bar on stderr for the episodes; a run the runner refuses exits 1."""
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=err_console) as bar:
        task = bar.add_task(description, total=None)
        try:
            yield lambda done, total: bar.update(task, completed=done, total=total)
        except (RunConfigMismatch, EpisodeLogError, RunLocked, RayUnavailable) as e:
            err_console.print(f"[red]error:[/] {e}")
            raise typer.Exit(1) from None
