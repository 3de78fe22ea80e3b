"""The dataset-writing commands: ``generate`` from the experts, ``export-data`` to other formats."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from crossformer_bench.cli._common import (
    BackendOption,
    RayAddressOption,
    check_backend_options,
    console,
    err_console,
)
from crossformer_bench.cli.data import print_mixture
from crossformer_bench.parallel import RayUnavailable


def generate_cmd(
    dataset: Annotated[
        str | None, typer.Argument(help="Dataset name (see `crossformer-bench data list`).")
    ] = None,
    mixture: Annotated[
        str | None,
        typer.Option(help="Generate every dataset of this mixture (e.g. crossformer_paper)."),
    ] = None,
    episodes: Annotated[
        int | None,
        typer.Option(min=1, help="Episodes per dataset; default the recipe's count for each."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Dataset folder (a mixture: one subfolder per dataset). Reruns resume."),
    ] = None,
    workers: Annotated[
        int, typer.Option(min=1, help="Parallel workers (processes, or Ray tasks in flight).")
    ] = 1,
    noise: Annotated[float, typer.Option(min=0.0, help="Expert action-noise scale.")] = 0.1,
    image_size: Annotated[int, typer.Option(min=8, help="Stored image size (pixels).")] = 64,
    keep_failures: Annotated[
        bool, typer.Option(help="Keep failed episodes too (default: successes only).")
    ] = False,
    shard_episodes: Annotated[int, typer.Option(min=1, help="Episodes per shard file.")] = 10,
    backend: BackendOption = "process",
    ray_address: RayAddressOption = None,
) -> None:
    """Record datasets from the experts into HDF5 shards (resumable; see docs/DATASETS.md)."""
    check_backend_options(backend, ray_address)
    from crossformer_bench.data.datasets import get_dataset
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.data.generate import GenerateConfig, generate
    from crossformer_bench.data.mixture import get_mixture

    if (dataset is None) == (mixture is None):
        raise typer.BadParameter("give a DATASET or --mixture, not both", param_hint="DATASET")
    try:
        if mixture is not None:
            mix = get_mixture(mixture)
            names = list(mix.weights)
            root = out or Path("data") / mixture
            targets = {n: root / n for n in names}
            print_mixture(mix)
        else:
            names = [get_dataset(dataset).name]
            targets = {names[0]: out or Path("data") / names[0]}
    except ValueError as e:
        raise typer.BadParameter(str(e)) from None
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    summary = Table(title="generated")
    for col in ("dataset", "episodes", "frames", "success rate", "folder"):
        summary.add_column(col, no_wrap=True)
    with Progress(*columns, console=err_console) as bar:
        for name, folder in targets.items():
            n = episodes or get_dataset(name).episodes
            cfg = GenerateConfig(
                name,
                n,
                noise=noise,
                image_size=image_size,
                keep_failures=keep_failures,
                shard_episodes=shard_episodes,
            )
            task = bar.add_task(name, total=n)
            try:
                m = generate(
                    cfg,
                    folder,
                    workers=workers,
                    progress=lambda done, total, t=task: bar.update(t, completed=done, total=total),
                    backend=backend,
                    address=ray_address,
                )
            except (DatasetError, RayUnavailable) as e:
                err_console.print(f"[red]error:[/] {e}")
                raise typer.Exit(1) from None
            rate = m["success_rate"]
            summary.add_row(
                name,
                str(m["episodes"]),
                str(m["frames"]),
                f"{rate:.2f}" if rate else "-",
                str(folder),
            )
    console.print(summary)


def export_data_cmd(
    data: Annotated[
        Path, typer.Argument(help="A dataset folder or a mixture folder (generate's).")
    ],
    out: Annotated[
        Path,
        typer.Option(
            help="The new folder (missing or empty; a mixture: one "
            "subfolder per dataset and mixture.json)."
        ),
    ],
    format_: Annotated[
        str,
        typer.Option(
            "--format", help="lerobot (LeRobot dataset v3) or rlds (TFDS folders; the rlds extra)."
        ),
    ] = "lerobot",
    mixture: Annotated[
        str, typer.Option(help="A mixture folder: export this mixture's datasets and weights.")
    ] = "crossformer_paper",
    images: Annotated[
        str, typer.Option(help="lerobot: video (an MP4 per camera) or parquet (PNG frames).")
    ] = "video",
    codec: Annotated[
        str, typer.Option(help="libsvtav1 (AV1, LeRobot's default) or libx264 (H.264).")
    ] = "libsvtav1",
    crf: Annotated[int, typer.Option(min=0, max=63, help="Video quality: lower is better.")] = 30,
    encoder_threads: Annotated[
        int | None, typer.Option(min=1, help="Threads per video encoder (default: the codec's).")
    ] = None,
) -> None:
    """Export datasets to LeRobot v3 or RLDS, for other training stacks (docs/FORMATS.md)."""
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.data.lerobot import ExportConfig, export_data

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    try:
        config = ExportConfig(images=images, codec=codec, crf=crf, encoder_threads=encoder_threads)
        with Progress(*columns, TimeRemainingColumn(), console=err_console) as bar:
            tasks: dict[str, Any] = {}

            def progress(name: str, done: int, total: int) -> None:
                if name not in tasks:
                    tasks[name] = bar.add_task(name, total=total)
                bar.update(tasks[name], completed=done, total=total)

            written = export_data(data, out, format_, mixture, config, progress)
    except (ValueError, OSError, ImportError, DatasetError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    table = Table(title=f"exported ({format_})")
    for col in ("dataset", "episodes", "frames", "folder"):
        table.add_column(col, no_wrap=True)
    for name, summary in written.items():
        table.add_row(
            name, str(summary["episodes"]), str(summary["frames"]), str(summary["folder"])
        )
    console.print(table)
