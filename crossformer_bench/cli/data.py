"""The ``data`` commands (list, info) and ``view``: the datasets, mixtures and one episode."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from crossformer_bench.cli._common import console, err_console
from crossformer_bench.spec import EMBODIMENTS


def data_list_cmd() -> None:
    """The datasets that can be generated, and the crossformer_paper mixture's weights."""
    from crossformer_bench.data.datasets import DATASETS
    from crossformer_bench.data.mixture import get_mixture

    table = Table(title="datasets")
    for col in ("dataset", "embodiment", "head", "stands in for", "recipe episodes", "envs"):
        table.add_column(col)
    for ds in DATASETS.values():
        table.add_row(
            ds.name,
            ds.embodiment,
            ds.head,
            ds.paper_dataset,
            str(ds.episodes),
            ", ".join(ds.env_ids),
        )
    console.print(table)
    print_mixture(get_mixture("crossformer_paper"))


def data_info_cmd(
    path: Annotated[
        Path, typer.Argument(exists=True, help="A dataset folder or a mixture folder.")
    ],
    mixture: Annotated[
        str, typer.Option(help="Mixture whose weights to show.")
    ] = "crossformer_paper",
) -> None:
    """Datasets, episodes, frames, size, mixture weights and action/proprio statistics."""
    from crossformer_bench.data.format import DatasetError, dataset_roots, read_manifest, read_stats
    from crossformer_bench.data.mixture import get_mixture

    try:
        roots = dataset_roots(path)
        if not roots:
            raise DatasetError(f"{path}: no dataset (no manifest.json here or one level down)")
        weights = get_mixture(mixture).weights
        table = Table(title=f"datasets in {path}")
        for col in (
            "dataset",
            "embodiment",
            "stands in for",
            "episodes",
            "frames",
            "shards",
            "MB",
            "success",
            f"{mixture} %",
        ):
            table.add_column(col, no_wrap=True)
        for name, root in roots.items():
            m = read_manifest(root)
            size = sum(f.stat().st_size for f in root.glob("shard_*.hdf5")) / 1e6
            rate = m.get("success_rate")
            table.add_row(
                name,
                m["embodiment"],
                m["paper_dataset"],
                str(m.get("episodes", 0)),
                str(m.get("frames", 0)),
                str(len(m["shards"])),
                f"{size:.1f}",
                f"{rate:.2f}" if rate else "-",
                f"{100 * weights.get(name, 0.0):.2f}",
            )
        console.print(table)
        for name, root in roots.items():
            _print_coverage(name, read_manifest(root))
        for name, root in roots.items():
            stats = read_stats(root)
            st = Table(title=f"{name} statistics")
            for col in ("key", "stat", "values"):
                st.add_column(col)
            for key, s in stats.items():
                for stat in ("mean", "std", "min", "max", "p01", "p99"):
                    st.add_row(key, stat, " ".join(f"{v:.3g}" for v in s[stat]))
            console.print(st)
    except DatasetError as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None


def _print_coverage(name: str, manifest: dict) -> None:
    """Episodes per (env, variant): the locations and layouts or object sets a dataset covers,
    and for navigation whether any evaluation location was recorded."""
    from crossformer_bench.data.generate import evaluation_locations

    variants = manifest.get("variants")
    if not variants:
        return
    table = Table(title=f"{name}: episodes per env and variant")
    for col in ("env", "variant", "episodes"):
        table.add_column(col)
    for env_id, per in variants.items():
        for variant, n in per.items():
            table.add_row(env_id, variant or "-", str(n))
    console.print(table)
    if manifest["head"] != "nav":
        return
    recorded = {v for per in variants.values() for v in per}
    leaked = sorted(recorded & evaluation_locations())
    if manifest.get("records_evaluation_locations"):
        leaked.append("(this dataset was made on the evaluation maps)")
    if leaked:
        console.print(f"[red]{name} records evaluation locations:[/] {', '.join(leaked)}")
    else:
        console.print(f"{name}: {len(recorded)} training layouts, no evaluation location.")


def view_cmd(
    path: Annotated[Path, typer.Argument(exists=True, help="A dataset folder.")],
    episode: Annotated[int, typer.Option(min=0, help="Episode number (demo_N).")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="The .rrd file; default <dataset>_demo_N.rrd.")
    ] = None,
) -> None:
    """Write a rerun recording of one episode (open it with `rerun FILE.rrd`)."""
    from crossformer_bench.data.format import DatasetError, read_manifest
    from crossformer_bench.data.viewer import view_episode

    try:
        out = out or Path(f"{read_manifest(path)['dataset']}_demo_{episode}.rrd")
        view_episode(path, episode, out)
    except DatasetError as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(f"Wrote {out} (open it with: rerun {out})")


def print_mixture(mixture, roots: dict[str, Path] | None = None) -> None:
    """Print a mixture's datasets, what each stands in for and its weights."""
    from crossformer_bench.data.mixture import describe

    rows, missing = describe(mixture)
    table = Table(title=f"mixture {mixture.name}: what stands in for what")
    for col in ("sim dataset", "embodiment", "stands in for", "paper weight %", "weight %"):
        table.add_column(col, no_wrap=True)
    for name, emb, paper, pw, w in rows:
        here = "" if roots is None or name in roots else " (not generated)"
        table.add_row(name + here, emb, paper, f"{pw:g}", f"{w:.2f}")
    console.print(table)
    zero_shot = [e.name for e in EMBODIMENTS.values() if e.zero_shot]
    console.print(
        f"No stand-in (weight renormalised away): {', '.join(missing)}.\n"
        f"Zero-shot, never in a mixture: {', '.join(zero_shot)}."
    )
