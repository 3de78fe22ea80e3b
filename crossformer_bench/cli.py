"""The ``crossformer-bench`` command: list the envs, evaluate a policy, check leaderboard files."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markdown import Markdown
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from crossformer_bench import leaderboard
from crossformer_bench.evaluation import (
    PROTOCOLS,
    RunConfig,
    evaluate,
    plot_results,
    render_markdown,
    summarize,
)
from crossformer_bench.evaluation.runner import EpisodeLogError, RunConfigMismatch, plan
from crossformer_bench.fileio import atomic_write
from crossformer_bench.policies import POLICIES
from crossformer_bench.spec import EMBODIMENTS, ENVS, EnvSpec, paper_env_specs

app = typer.Typer(
    help="CrossFormer's evaluation, rebuilt in MuJoCo: list the envs, evaluate a policy.",
    no_args_is_help=True,
    add_completion=False,
)
leaderboard_app = typer.Typer(help="Check leaderboard submission CSVs.", no_args_is_help=True)
app.add_typer(leaderboard_app, name="leaderboard")
# Piped output (CI logs, files) gets a wide console so tables keep whole ids and words.
console = Console(width=None if sys.stdout.isatty() else 160)
err_console = Console(stderr=True)


@app.command("list")
def list_envs() -> None:
    """List every env of the benchmark, built or not, and the policies."""
    table = Table(title="crossformer-bench envs")
    table.add_column("env id", no_wrap=True)
    for col in ("embodiment", "head", "task modality", "paper trials", "metric", "built"):
        table.add_column(col, no_wrap=True)
    for s in ENVS.values():
        table.add_row(
            s.id,
            s.embodiment + (" (zero-shot)" if EMBODIMENTS[s.embodiment].zero_shot else ""),
            s.head,
            s.modality,
            f"{s.paper_trials} {s.trial_unit}" if s.evaluated else "data only",
            s.metric,
            "yes" if s.registered else "no",
        )
    console.print(table)
    policies = Table(title="policies (--policy)")
    policies.add_column("name", no_wrap=True)
    policies.add_column("what it is")
    for name, factory in POLICIES.items():
        policies.add_row(name, (factory.__doc__ or "").strip().splitlines()[0])
    console.print(policies)


def _valid(names) -> str:
    return "\n  " + "\n  ".join(names)


def _resolve_suite(values: list[str]) -> tuple[list[EnvSpec], list[str]]:
    """The built envs to run and the ids of the spec envs left out because they are not built."""
    if "paper" in values:
        if len(values) > 1:
            raise typer.BadParameter("'paper' means every env; give it alone", param_hint="--suite")
        return [s for s in paper_env_specs() if s.registered], [
            s.id for s in paper_env_specs() if not s.registered
        ]
    specs: list[EnvSpec] = []
    for v in dict.fromkeys(values):
        if v == "extended":
            raise typer.BadParameter(
                "'extended' is a protocol: use --suite paper --protocol extended",
                param_hint="--suite",
            )
        if v not in ENVS:
            raise typer.BadParameter(
                f"unknown env id {v!r}; valid: 'paper' or an env id:{_valid(ENVS)}",
                param_hint="--suite",
            )
        if not ENVS[v].registered:
            built = [s.id for s in ENVS.values() if s.registered]
            raise typer.BadParameter(
                f"{v} is not built yet; built envs:{_valid(built)}", param_hint="--suite"
            )
        specs.append(ENVS[v])
    return specs, []


@app.command("evaluate")
def evaluate_cmd(
    policy: Annotated[str, typer.Option(help=f"Policy name: {', '.join(POLICIES)}.")],
    suite: Annotated[
        list[str] | None,
        typer.Option(
            help="'paper' (every env of the spec; the built ones run, the missing ones are "
            "listed) or env ids (see `crossformer-bench list`): --suite ID1 ID2, "
            "--suite ID1,ID2 or --suite ID1 --suite ID2.",
        ),
    ] = None,
    protocol: Annotated[
        str, typer.Option(help=f"Evaluation protocol: {', '.join(PROTOCOLS)}.")
    ] = "paper",
    trials: Annotated[
        int | None,
        typer.Option(min=1, help="Trials per env, overriding the protocol's count."),
    ] = None,
    checkpoint: Annotated[
        Path | None, typer.Option(exists=True, help="Checkpoint the policy loads.")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Output folder; default results/<policy>-<protocol>. Reruns resume."),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Parallel worker processes.")] = 1,
    image_size: Annotated[int, typer.Option(min=8, help="Camera image size (pixels).")] = 128,
    name: Annotated[
        str | None, typer.Option(help="Submission name in submission.csv; default the --out name.")
    ] = None,
    env_ids: Annotated[
        list[str] | None,
        typer.Argument(
            help="More env ids, as --suite takes them, so `--suite ID1 ID2 ...` works too.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Evaluate a policy; writes episodes.jsonl, results.md, results.png and submission.csv."""
    if policy not in POLICIES:
        raise typer.BadParameter(
            f"unknown policy {policy!r}; valid policies:{_valid(POLICIES)}", param_hint="--policy"
        )
    if protocol not in PROTOCOLS:
        raise typer.BadParameter(
            f"unknown protocol {protocol!r}; valid protocols:{_valid(PROTOCOLS)}",
            param_hint="--protocol",
        )
    if (
        checkpoint is not None
        and "checkpoint" not in inspect.signature(POLICIES[policy]).parameters
    ):
        raise typer.BadParameter(
            f"policy {policy!r} takes no checkpoint", param_hint="--checkpoint"
        )
    proto = PROTOCOLS[protocol]
    wanted = [v for item in (suite or []) + (env_ids or []) for v in item.split(",") if v]
    specs, missing = _resolve_suite(wanted or ["paper"])
    try:
        plan(specs, proto, trials)
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--trials") from None
    if missing:
        err_console.print(f"[yellow]Not built yet, skipped:[/] {', '.join(missing)}")
    if not specs:
        err_console.print("[red]No built env in the suite: nothing to evaluate.[/]")
        raise typer.Exit(1)
    out = out or Path("results") / f"{policy}-{protocol}"
    config = RunConfig(
        policy=policy,
        protocol=protocol,
        trials=trials,
        checkpoint=str(checkpoint.resolve()) if checkpoint else None,
        image_size=image_size,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=err_console) as bar:
        task = bar.add_task(f"{policy} / {protocol}", total=None)
        try:
            episodes = evaluate(
                specs,
                config,
                out,
                workers=workers,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
            )
        except (RunConfigMismatch, EpisodeLogError) as e:
            err_console.print(f"[red]error:[/] {e}")
            raise typer.Exit(1) from None

    results = summarize(episodes, specs, protocol)
    table = render_markdown(results, config, missing)
    atomic_write(out / "results.md", table)
    plot_results(results, out / "results.png", f"{policy}: {protocol} protocol")
    unmet = [f"{r.spec.id} ({r.trials})" for r in results if not proto.accepts(r.spec, r.trials)]
    if unmet:
        err_console.print(
            f"[yellow]submission.csv not written:[/] trial counts do not meet protocol "
            f"{protocol!r}: {', '.join(unmet)}"
        )
    else:
        leaderboard.write_submission(
            out / "submission.csv", results, config, name or out.name, ENVS
        )
    console.print(Markdown(table))
    console.print(
        f"Wrote {out}/: episodes.jsonl, results.md, results.png"
        + ("" if unmet else ", submission.csv")
    )


EXPERT_TRAINERS = ("go1",)


@app.command("train-expert")
def train_expert_cmd(
    robot: Annotated[str, typer.Argument(help=f"Which RL expert: {', '.join(EXPERT_TRAINERS)}.")],
    minutes: Annotated[float, typer.Option(min=0.1, help="Wall-clock training time.")] = 20.0,
    out: Annotated[Path, typer.Option(help="Run folder (checkpoints, learning curve).")] = Path(
        "runs/go1_expert"
    ),
    resume: Annotated[bool, typer.Option(help="Continue the run in --out.")] = False,
    n_envs: Annotated[int, typer.Option(min=1, help="Parallel (DummyVecEnv) envs.")] = 8,
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    ship: Annotated[
        bool,
        typer.Option(
            help="Afterwards copy the policy into assets/go1_expert and record its reference "
            "rewards (reference.json) on the paper seed."
        ),
    ] = False,
) -> None:
    """Train an RL expert with stable-baselines3 PPO (the Go1 walking expert)."""
    if robot not in EXPERT_TRAINERS:
        raise typer.BadParameter(
            f"unknown expert {robot!r}; valid:{_valid(EXPERT_TRAINERS)}", param_hint="ROBOT"
        )
    from crossformer_bench.envs.go1 import train as go1_train

    run = go1_train.train(minutes=minutes, out=out, resume=resume, n_envs=n_envs, seed=seed)
    console.print(f"Wrote {run}/: latest.zip, vecnormalize.json, learning_curve.csv/.png")
    if ship:
        dest = go1_train.ship(run)
        console.print(f"Shipped the expert to {dest}/")


@leaderboard_app.command("validate")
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
