"""The listing commands: the envs and policies, the shipped checkpoints, the learned configs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from crossformer_bench.cli._common import console
from crossformer_bench.policies import available_policies
from crossformer_bench.spec import EMBODIMENTS, ENVS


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
            f"{s.paper_trials} {s.trial_unit}" + (" (headroom)" if s.headroom else "")
            if not s.data_only
            else "data only",
            s.metric,
            "yes" if s.registered else "no",
        )
    console.print(table)
    policies = Table(title="policies (--policy NAME, or --policy package.module:Factory)")
    policies.add_column("name", no_wrap=True)
    policies.add_column("from", no_wrap=True)
    policies.add_column("what it is")
    for name, (factory, origin) in available_policies().items():
        doc = (factory.__doc__ or "").strip().splitlines() if factory else []
        policies.add_row(name, origin if factory else "[red]broken[/]", doc[0] if doc else origin)
    console.print(policies)


def checkpoints_table(board: Path | None = None) -> tuple[Table, str]:
    """The shipped checkpoints as one table, and a line that says where its board scores are
    from; `checkpoints` prints them and the packaging docs show them as printed."""
    from crossformer_bench import checkpoints as shipped
    from crossformer_bench.leaderboard import BOARD, BOARD_FILE, SubmissionError
    from crossformer_bench.policies.checkpoint import training_time

    board_file = (board or BOARD) / BOARD_FILE
    try:
        scores = shipped.board_scores(board)
    except SubmissionError as e:
        scores, note = None, f"No board scores: {board_file} does not read ({e})."
    else:
        note = f"Board scores (overall average of the rows) from {board_file}."
        if scores is None:
            note = f"No board scores: no {board_file}" + (
                "" if board else " (a wheel install has no leaderboard/: --board DIR reads one)"
            )
    table = Table(title="shipped checkpoints (--checkpoint NAME)")
    for col in ("name", "policy", "config", "parameters", "data", "training", "board"):
        fixed = col in ("name", "policy", "config", "parameters")
        table.add_column(col, no_wrap=fixed, overflow="ellipsis" if fixed else "fold")
    for c in shipped.shipped_checkpoints().values():
        try:
            default = shipped.default_checkpoint(c.policy)
        except shipped.CheckpointNotFound:
            default = None
        data = c.meta.get("mixture", "").replace(",", ", ")  # a scaled mixture wraps at its factors
        if len(c.datasets) > 1:
            data += f" ({len(c.datasets)} datasets)"
        init_step = (c.meta.get("init_from") or {}).get("step")
        table.add_row(
            c.name,
            c.policy + (" (default)" if default and default.name == c.name else ""),
            c.config,
            f"{c.parameters() / 1e6:.2f}M",
            data,
            training_time(c.meta)
            + f", {c.meta.get('step', '?')} steps"
            + (f" from step {init_step}" if init_step is not None else ""),
            "\n".join((scores or {}).get(c.name, [])) or ("none" if scores is not None else "-"),
        )
    return table, note


def checkpoints_cmd(
    board: Annotated[
        Path | None, typer.Option(help="The board folder; default the project's leaderboard/.")
    ] = None,
) -> None:
    """List the shipped checkpoints: `--checkpoint NAME` loads one, wherever the package is
    installed; a learned policy's default is marked."""
    table, note = checkpoints_table(board)
    console.print(table)
    console.print(note)


def configs_cmd() -> None:
    """Each learned policy's named configs with their parameter counts."""
    from crossformer_bench.policies import LEARNED

    table = Table(title="learned policy configs")
    for col in ("policy", "config", "parameters", "image px", "window", "layers", "width"):
        table.add_column(col, no_wrap=True)
    for learned in LEARNED.values():
        for name in learned.configs:
            cfg = learned.get_config(name)
            n = learned.parameter_count(cfg)
            table.add_row(
                learned.name,
                name,
                f"{n / 1e6:.2f}M",
                str(cfg.image_size),
                str(cfg.window),
                _layers(cfg),
                str(
                    next(
                        getattr(cfg, f) for f in ("token_dim", "width", "hidden") if hasattr(cfg, f)
                    )
                ),
            )
    console.print(table)


def _layers(cfg) -> str:
    """A config's depth: its layers, an encoder-decoder's (ACT) as enc + dec, a conv net's as
    conv stages + MLP layers."""
    if hasattr(cfg, "layers"):
        return str(cfg.layers)
    if hasattr(cfg, "widths"):
        return f"{len(cfg.widths)} conv + {cfg.mlp_layers}"
    return f"{cfg.encoder_layers} + {cfg.decoder_layers}"
