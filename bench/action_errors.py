"""Where a checkpoint's actions are wrong: validation MSE per action dimension and chunk step.

Usage: ``python bench/action_errors.py [--data data] [--dataset widowx_sim] [--windows 768]
[--by-row] POLICY=CHECKPOINT ...``. Each checkpoint predicts the same ``--windows`` validation
windows of the dataset (the episodes the trainer holds out; protocol task conditioning, no
augmentation), and one line a checkpoint prints the normalised MSE of the chunk's first action
per dimension and the MSE of each chunk step over all dimensions (``--by-row``: a line per env
row).

Why: one validation MSE averages the dimensions, and on the WidowX data the three rotations
(which the expert's noise alone moves) hold about 0.8-1.0 each whatever the model; a model 2x
worse on x, y and the gripper, the dimensions a grasp needs, is then only 10% worse overall
(docs/LEARNERS.md, "Ablations"). The trainer logs the first action's figures at every validation
(``dim/<head>/<name>`` in ``metrics.csv``); this script scores finished checkpoints on more
windows, and the chunk's later steps too.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.windows import TrainingWindows, collate_windows
from crossformer_bench.policies import POLICIES
from crossformer_bench.training.batching import to_model_batch
from crossformer_bench.training.trainer import mixture_roots


def errors(
    policy: str, checkpoint: str, data: str, dataset: str, n: int, row: str | None, batch: int = 64
):
    """(first-step MSE per dimension, MSE per chunk step) of ``checkpoint`` on ``n`` val windows
    (of the env ``row``'s episodes alone, if given)."""
    ckpt, model = POLICIES[policy].load_model(checkpoint)
    head = DATASETS[dataset].head
    h = spec.HEADS[head]
    roots, mixture = mixture_roots(data, f"single:{dataset}")
    windows = TrainingWindows(
        roots,
        mixture,
        window=model.config.data_window,
        seed=1,
        split="val",
        verify=False,
        task_conditioning="protocol",
    )
    order = np.random.default_rng(0).permutation(len(windows))
    if row is not None:
        order = np.array([i for i in order if windows.env_id_of(int(i)) == row], dtype=int)
    order = order[:n]
    squared = np.zeros((h.chunk, h.action_dim))
    count = np.zeros((h.chunk, h.action_dim))
    for i in range(0, len(order), batch):
        samples = [windows[int(j)] for j in order[i : i + batch]]
        b = to_model_batch(collate_windows(samples), ckpt.language, torch.device("cpu"))
        with torch.no_grad():
            pred = model.predict(b, heads=[head])[head][:, -1].numpy()
        steps = pred.shape[1]
        target = b["action"][:, -1, :steps, : h.action_dim].numpy()
        mask = b["action_pad_mask"][:, -1, :steps, : h.action_dim].numpy()
        squared[:steps] += (((pred - target) ** 2) * mask).sum(0)
        count[:steps] += mask.sum(0)
    mse = squared / np.maximum(count, 1)
    used = count.sum(1) > 0
    return mse[0], mse[used].mean(1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoints", nargs="+", metavar="POLICY=CHECKPOINT")
    p.add_argument("--data", default="data")
    p.add_argument("--dataset", default="widowx_sim")
    p.add_argument("--windows", type=int, default=768)
    p.add_argument("--by-row", action="store_true", help="a line per env row of the dataset")
    args = p.parse_args()
    torch.set_num_threads(1)
    head = DATASETS[args.dataset].head
    names = [n[:6] for n in spec.HEADS[head].action_names]
    print(f"{'checkpoint':48s} first action: " + " ".join(f"{n:>6s}" for n in names))
    for item in args.checkpoints:
        policy, sep, path = item.partition("=")
        if not sep or policy not in POLICIES:
            raise SystemExit(f"{item!r}: want POLICY=CHECKPOINT, POLICY one of {list(POLICIES)}")
        rows = DATASETS[args.dataset].env_ids
        for row in rows if args.by_row else [None]:
            first, steps = errors(policy, path, args.data, args.dataset, args.windows, row)
            label = path[-48:] if row is None else f"{path[-24:]} {row.split('/')[-1][:23]}"
            print(
                f"{label:48s}               "
                + " ".join(f"{v:6.3f}" for v in first)
                + "   chunk steps "
                + " ".join(f"{v:.3f}" for v in steps),
                flush=True,
            )


if __name__ == "__main__":
    main()
