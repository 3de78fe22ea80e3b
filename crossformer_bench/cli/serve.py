"""The ``serve`` command: a policy over a websocket in openpi's protocol."""

from __future__ import annotations

from typing import Annotated

import typer

from crossformer_bench.cli._common import CHECKPOINT_HELP, bad_parameter, console, notice
from crossformer_bench.evaluation.pipeline import (
    EvaluationError,
    parameters,
    policy_checkpoint,
    policy_image_size,
)
from crossformer_bench.policies import POLICIES, PolicyLoadError, resolve_policy


def serve_cmd(
    policy: Annotated[str, typer.Option(help=f"The policy to serve: {', '.join(POLICIES)}, ...")],
    checkpoint: Annotated[str | None, typer.Option(help=CHECKPOINT_HELP)] = None,
    port: Annotated[int, typer.Option(min=0, max=65535, help="TCP port (0: any free one).")] = 8000,
    host: Annotated[
        str, typer.Option(help="Interface to bind; 0.0.0.0 serves other machines too.")
    ] = "127.0.0.1",
) -> None:
    """Serve a policy over a websocket in openpi's protocol (see crossformer_bench/serve.py);
    evaluate it from anywhere with `evaluate --policy remote --url ws://HOST:PORT`."""
    from crossformer_bench.serve import PolicyServer

    try:
        factory, _ = resolve_policy(policy)
    except PolicyLoadError as e:
        raise typer.BadParameter(str(e), param_hint="--policy") from None
    if "url" in parameters(factory):
        raise typer.BadParameter("a remote policy cannot be served again", param_hint="--policy")
    try:
        folder = policy_checkpoint(policy, factory, checkpoint, notice)
        size = policy_image_size(factory, folder, None) if folder else None
    except EvaluationError as e:
        raise bad_parameter(e) from None
    kwargs = {"checkpoint": str(folder.resolve())} if folder else {}
    server = PolicyServer(policy, kwargs, host=host, port=port, image_size=size).start()
    console.print(f"serving {policy!r} on ws://{host}:{server.port} (Ctrl-C stops)")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        server.shutdown()
