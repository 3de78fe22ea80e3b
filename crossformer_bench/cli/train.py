"""The training commands: an RL expert, a learned policy, checkpoint selection and export."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from crossformer_bench.cli._common import console, err_console, valid


def train_expert_cmd(
    robot: Annotated[
        str,
        typer.Argument(help="Which RL expert: go1 (the flat row), go1-robust (its robust row)."),
    ],
    minutes: Annotated[float, typer.Option(min=0.1, help="Wall-clock training time.")] = 20.0,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Run folder (checkpoints, learning curve); default runs/<expert>_expert."
        ),
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue the run in --out.")] = False,
    n_envs: Annotated[int, typer.Option(min=1, help="Parallel (DummyVecEnv) envs.")] = 8,
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    ship: Annotated[
        bool,
        typer.Option(
            help="Afterwards copy the policy into its assets/ folder and record its reference "
            "rewards (reference.json) on the paper seed."
        ),
    ] = False,
) -> None:
    """Train an RL expert with stable-baselines3 PPO (the Go1 walking experts)."""
    from crossformer_bench.envs.go1 import train as go1_train

    if robot not in go1_train.RECIPES:
        raise typer.BadParameter(
            f"unknown expert {robot!r}; valid:{valid(go1_train.RECIPES)}", param_hint="ROBOT"
        )
    run = go1_train.train(
        minutes=minutes, out=out, resume=resume, n_envs=n_envs, seed=seed, recipe=robot
    )
    console.print(f"Wrote {run}/: latest.zip, vecnormalize.json, learning_curve.csv/.png")
    if ship:
        dest = go1_train.ship(run, recipe=robot)
        console.print(f"Shipped the expert to {dest}/")


def train_cmd(
    data: Annotated[
        Path,
        typer.Option(
            exists=True,
            help="A mixture folder (from `generate`); LeRobot v3 datasets there (or the folder "
            "itself one) join it, converted once (docs/FORMATS.md).",
        ),
    ],
    out: Annotated[Path, typer.Option(help="Run folder (checkpoints, logs, learning curve).")],
    policy: Annotated[
        str,
        typer.Option(
            help="Trainable policy: crossformer, mlp, convbc, act, vint or aligned (`configs` "
            "lists)."
        ),
    ] = "crossformer",
    config: Annotated[
        str, typer.Option(help="Model config (see `crossformer-bench configs`).")
    ] = "cpu",
    mixture: Annotated[
        str,
        typer.Option(
            help="crossformer_paper, uniform, head:<head>, task:<env id>, "
            "scaled:<dataset>=<factor> or single:<dataset>."
        ),
    ] = "crossformer_paper",
    steps: Annotated[int, typer.Option(min=1, help="Total optimizer steps.")] = 20000,
    batch_size: Annotated[int, typer.Option(min=1)] = 32,
    lr: Annotated[float, typer.Option(min=0.0, help="Peak learning rate.")] = 3e-4,
    warmup: Annotated[int, typer.Option(min=0, help="Linear warmup steps.")] = 1000,
    schedule: Annotated[
        str,
        typer.Option(
            help="After warmup: rsqrt (the paper's decay), constant, or linear (to 0 at --steps: "
            "a cooldown from a constant run's weights, with --init-from)."
        ),
    ] = "rsqrt",
    layout: Annotated[
        str, typer.Option(help="per_head (one head a batch) or padded (every group a sample).")
    ] = "per_head",
    val_every: Annotated[
        int, typer.Option(min=1, help="Validate (and keep the best) every N steps.")
    ] = 500,
    checkpoint_minutes: Annotated[
        float, typer.Option(min=0.1, help="Save the training state this often.")
    ] = 5.0,
    workers: Annotated[int, typer.Option(min=0, help="DataLoader worker processes.")] = 1,
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    device: Annotated[str, typer.Option(help="auto (CUDA if present), cpu or cuda.")] = "auto",
    resume: Annotated[bool, typer.Option(help="Continue the run in --out from last/.")] = False,
    max_minutes: Annotated[
        float | None,
        typer.Option(min=0.01, help="Stop (validated) after this much training wall time."),
    ] = None,
    init_from: Annotated[
        Path | None,
        typer.Option(help="Start from this checkpoint's weights (same config), new optimizer."),
    ] = None,
    continue_from: Annotated[
        Path | None,
        typer.Option(
            exists=True,
            help="Go on from a committed copy of a run's continue/ folder (another machine): "
            "same arguments, its step, schedule and curve; a new --out.",
        ),
    ] = None,
    augment: Annotated[
        str,
        typer.Option(
            help="Image augmentation: crop (random resized crop, colour jitter), shift (whole "
            "pixels, up to 4) or none."
        ),
    ] = "crop",
    task_conditioning: Annotated[
        str,
        typer.Option(
            help="hindsight (the paper's: a future frame as the goal, language masked in half "
            "the samples) or protocol (each episode as its row's evaluation conditions it)."
        ),
    ] = "hindsight",
    weight_decay: Annotated[
        float, typer.Option(min=0.0, help="AdamW weight decay (not on norms and biases).")
    ] = 0.1,
    select_trials: Annotated[
        int | None,
        typer.Option(
            min=2,
            help="Keep a checkpoint at every validation and ship as best/ the one of the highest "
            "success on this many dev-protocol episodes a row (not the lowest validation MSE).",
        ),
    ] = None,
    select_skip: Annotated[
        list[str] | None,
        typer.Option(
            help="Env id of a row that choice does not score (repeatable), e.g. a long Go1 row."
        ),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="Override a model config field, KEY=VALUE (repeatable; VALUE read as JSON, "
            "else as text), e.g. --set encoder.tokens=grid --set layers=3.",
        ),
    ] = None,
) -> None:
    """Train a learned policy on a data mixture (shared trainer; see docs/training/index.md)."""
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.training import TrainConfig, train

    try:
        overrides = tuple(_config_override(item) for item in set_ or ())
        cfg = TrainConfig(
            out=str(out),
            data=str(data),
            policy=policy,
            config=config,
            mixture=mixture,
            steps=steps,
            batch_size=batch_size,
            lr=lr,
            warmup=warmup,
            schedule=schedule,
            layout=layout,
            val_every=val_every,
            checkpoint_minutes=checkpoint_minutes,
            workers=workers,
            seed=seed,
            device=device,
            max_minutes=max_minutes,
            init_from=None if init_from is None else str(init_from),
            continue_from=None if continue_from is None else str(continue_from),
            model_overrides=overrides,
            select_trials=select_trials,
            select_skip=tuple(select_skip or ()),
            augment=augment,
            task_conditioning=task_conditioning,
            weight_decay=weight_decay,
        )
        run = train(cfg, resume=resume)
    except (ValueError, FileExistsError, FileNotFoundError, DatasetError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(
        f"Wrote {run}/: best/ (the checkpoint), last/, metrics.csv, learning_curve.png, tb/"
    )


def _config_override(item: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of ``train --set``: VALUE as JSON where it parses, else as text."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ValueError(f"--set {item!r}: want KEY=VALUE, e.g. encoder.tokens=grid")
    try:
        return key, json.loads(text)
    except json.JSONDecodeError:
        return key, text


def select_cmd(
    run: Annotated[Path, typer.Argument(exists=True, help="A run folder with checkpoints/.")],
    trials: Annotated[int, typer.Option(min=2, help="Dev-protocol episodes a row.")] = 8,
    workers: Annotated[int, typer.Option(min=1, help="Parallel evaluation workers.")] = 1,
    skip: Annotated[
        list[str] | None,
        typer.Option(help="Env id of a row not to score (repeatable), e.g. a long Go1 row."),
    ] = None,
    since: Annotated[
        int, typer.Option(min=0, help="Score only the checkpoints from this step on.")
    ] = 0,
) -> None:
    """Score a run's kept checkpoints on the dev protocol; the best becomes RUN/best/."""
    from crossformer_bench.training.selection import select_checkpoint

    try:
        choice = select_checkpoint(
            run,
            trials,
            workers=workers,
            progress=console.print,
            skip=tuple(skip or ()),
            since=since,
        )
    except (ValueError, FileNotFoundError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(
        f"{run}/best/: step {choice['step']}, {choice['by']} {choice['score']} "
        f"({len(choice['rows'])} rows x {trials}; {run}/selection.csv)"
    )


def export_cmd(
    checkpoint: Annotated[Path, typer.Argument(help="A checkpoint folder (e.g. RUN/best).")],
    out: Annotated[Path, typer.Option(help="Where the copy goes (e.g. assets/NAME).")],
    dtype: Annotated[
        str, typer.Option(help="Weight dtype: float16 (half the size), bfloat16 or float32.")
    ] = "float16",
) -> None:
    """Copy a checkpoint with its weights stored as DTYPE, to ship it small; loading casts them
    back to the model's dtype."""
    from crossformer_bench.policies.checkpoint import CheckpointError, export_checkpoint

    try:
        path = export_checkpoint(checkpoint, out, dtype)
    except (CheckpointError, ValueError) as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
    console.print(f"Wrote {path}/ ({dtype} weights, {size:.1f} MB)")
