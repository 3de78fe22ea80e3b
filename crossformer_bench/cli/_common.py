"""What the command modules share: the consoles, the worker-backend options and their check."""

from __future__ import annotations

import sys
from typing import Annotated

import typer
from rich.console import Console

from crossformer_bench.evaluation.pipeline import EvaluationError
from crossformer_bench.evaluation.pipeline import listed as valid
from crossformer_bench.parallel import BACKENDS, RayUnavailable, check_backend, import_ray

# Piped output (CI logs, files) gets a wide console so tables keep whole ids and words.
console = Console(width=None if sys.stdout.isatty() else 160)
err_console = Console(stderr=True, width=None if sys.stderr.isatty() else 160)

# The evaluate and generate commands' worker backend (crossformer_bench/parallel.py).
BackendOption = Annotated[
    str,
    typer.Option(
        help="Where the workers run: process (processes on this machine) or ray (Ray tasks on a "
        "local Ray, or on the cluster at --ray-address; see docs/RAY.md)."
    ),
]
RayAddressOption = Annotated[
    str | None,
    typer.Option(
        help="--backend ray: the cluster's HOST:PORT (e.g. HEAD:6379); default $RAY_ADDRESS, else "
        "a local Ray started for the run."
    ),
]


CHECKPOINT_HELP = (
    "Checkpoint the policy loads: a folder, or a shipped checkpoint's name (an existing path "
    "wins; see `crossformer-bench checkpoints`). Default: the policy's shipped one, if any."
)


def bad_parameter(e: EvaluationError) -> typer.BadParameter:
    """A library refusal as the usage error (exit 2) naming its option."""
    return typer.BadParameter(str(e), param_hint=e.option)


def notice(head: str, detail: str) -> None:
    """Print a library note on stderr, a warning's lead words in yellow."""
    err_console.print(f"[yellow]{head}[/]{detail}" if head else detail)


def check_backend_options(backend: str, ray_address: str | None) -> None:
    """A known --backend, --ray-address only with ray, and ray installed when it is asked for."""
    try:
        check_backend(backend)
    except ValueError:
        raise typer.BadParameter(
            f"unknown backend {backend!r}; valid backends:{valid(BACKENDS)}",
            param_hint="--backend",
        ) from None
    if ray_address is not None and backend != "ray":
        raise typer.BadParameter("--ray-address is for --backend ray", param_hint="--ray-address")
    if backend == "ray":
        try:
            import_ray()
        except RayUnavailable as e:
            raise typer.BadParameter(str(e), param_hint="--backend") from None
