"""Training-window loader speed: samples/s of ``TrainingWindows`` with 0 and 2 DataLoader workers.

Usage: ``python bench/loader_speed.py data/crossformer_paper [--batch 32] [--batches 40]``. Prints
samples/s for each worker count and the ratio to the training step's rate measured on this CPU
(about 24 samples/s for a 4-layer 256-wide transformer at batch 32): above 1, training is not
input-bound.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from torch.utils.data import DataLoader

from crossformer_bench.data.format import dataset_roots
from crossformer_bench.data.mixture import get_mixture
from crossformer_bench.data.windows import TrainingWindows, collate_windows, mixture_sampler

TRAIN_SAMPLES_PER_S = 24.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--mixture", default="crossformer_paper")
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--batches", type=int, default=40)
    args = parser.parse_args()
    roots = dataset_roots(args.root)
    mixture = get_mixture(args.mixture).restricted(roots)
    windows = TrainingWindows(roots, mixture, verify=False)
    print(f"{len(windows)} frames in {len(roots)} datasets; batch {args.batch}")
    for workers in (0, 2):
        n = args.batch * args.batches
        loader = DataLoader(
            windows,
            batch_size=args.batch,
            sampler=mixture_sampler(windows, n),
            num_workers=workers,
            collate_fn=collate_windows,
        )
        it = iter(loader)
        next(it)  # worker start-up and first file opens are not the steady state
        start = time.perf_counter()
        count = 0
        for batch in it:
            count += len(batch["dataset"])
        rate = count / (time.perf_counter() - start)
        print(
            f"workers={workers}: {rate:.0f} samples/s, {rate / TRAIN_SAMPLES_PER_S:.1f}x training"
        )


if __name__ == "__main__":
    main()
