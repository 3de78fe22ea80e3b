"""This CPU's row floors for the shipped checkpoints' layers (batch invariance's padding).

Usage: ``python bench/row_floors.py [--out bench/results/row_floors.json] [NAME ...]``. Each
shipped checkpoint (or the named ones) acts one step on one evaluated row of every head its data
trained, with one torch thread, so ``policies/batch_invariance.py`` probes every layer shape the
policy meets; the floors it found (rows of a matrix product, images of a convolution; ``None``:
one row a call) are printed per kernel and shape, and kept in ``--out`` under this machine's CPU
kind (``amd-avx2``, ``intel-avx512``, ...), beside the kinds other machines recorded. The floors
differ by CPU, which is why they are found at run time and not written down.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import gymnasium as gym
import torch
from rich.console import Console
from rich.table import Table

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.evaluation.machine import isa_label, machine_info
from crossformer_bench.fileio import atomic_write
from crossformer_bench.policies import ChunkExecutor, make_policy
from crossformer_bench.policies import batch_invariance as bi
from crossformer_bench.policies.checkpoint import FORMAT
from crossformer_bench.spec import EMBODIMENTS, ENVS


def _rows_of(meta: dict) -> list[str]:
    """One evaluated row for each head the checkpoint's data trained."""
    heads = {get_dataset(d).head for d in meta["datasets"]}
    rows: dict[str, str] = {}
    for s in ENVS.values():
        head = EMBODIMENTS[s.embodiment].head
        if not s.data_only and head in heads:
            rows.setdefault(head, s.id)
    return list(rows.values())


def probe_shipped(names: list[str]) -> dict[str, int | None]:
    """Every floor the shipped checkpoints' layers meet (``names``' only, if given), as
    ``"kernel shape": floor``."""
    torch.set_num_threads(1)
    for config in sorted(ASSETS_DIR.glob("*/config.json")):
        meta = json.loads(config.read_text())
        if meta.get("format") != FORMAT or (names and config.parent.name not in names):
            continue
        for env_id in _rows_of(meta):
            env = gym.make(env_id, image_size=meta["image_size"])
            try:
                policy = make_policy(meta["policy"], env, checkpoint=str(config.parent))
                executor = ChunkExecutor(policy, **policy.chunk_execution())
                obs, info = env.reset(seed=0)
                executor.reset(info["task"], seed=0)
                executor(obs)
            finally:
                env.close()
    return {
        " ".join(map(str, key[:-1])): floor
        for key, floor in sorted(bi.probed_floors().items(), key=str)
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="shipped checkpoints (default: all)")
    parser.add_argument("--out", type=Path, default=Path("bench/results/row_floors.json"))
    args = parser.parse_args()
    info = machine_info()
    kind = isa_label(info)
    floors = probe_shipped(args.names)
    table = Table(title=f"row floors on this CPU ({kind}: {info['cpu']}), one torch thread")
    for col in ("kernel, weight shape, ...", "floor"):
        table.add_column(col)
    for key, floor in floors.items():
        table.add_row(key, "one row a call" if floor is None else str(floor))
    console = Console()
    console.print(table)
    counts = Counter("none" if f is None else str(f) for f in floors.values())
    console.print(
        f"{len(floors)} layer shapes; floors: "
        + ", ".join(f"{k}: {n}" for k, n in sorted(counts.items()))
    )
    record = json.loads(args.out.read_text()) if args.out.exists() else {}
    record[kind] = {
        "cpu": info["cpu"],
        "isa": info["isa"],
        "torch": torch.__version__,
        "floors": floors,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(args.out, json.dumps(record, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
