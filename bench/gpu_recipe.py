"""The GPU recipe: on a fresh machine with one GPU, generate a mixture, train, export, in minutes.

Usage: ``python bench/gpu_recipe.py [--out $OUT] [--mixture crossformer_paper] [--policy
crossformer] [--config cpu] [--minutes 5] [--batch-size 256] [--episodes-scale 1.0]
[--workers N] [--device auto]``. Three stages, each timed, all under ``--out``:

1. ``data/``: every dataset of the mixture from the experts (``generate``), on ``--workers``
   processes (default: every core), ``--episodes-scale`` times each dataset's default count;
2. ``run/``: ``train`` for ``--minutes`` of training wall time on ``--device`` (``auto``: CUDA
   when present, with bfloat16 autocast; the same code on the CPU) at ``--batch-size``;
3. ``checkpoint/``: the run's ``best/`` exported as float16 safetensors (``export``), and
   ``recipe.json``: the stages' wall times, the device, the steps, the checkpoint's size.

The default sizes aim at nine minutes of wall time on 16 cores and one H100 (about two minutes
of generation, five of training, validation and export after). A stage resumes when rerun with
the same ``--out``. Tests run it on the CPU at a tiny size (``tests/test_bench.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.data.mixture import get_mixture
from crossformer_bench.policies.checkpoint import export_checkpoint, read_meta
from crossformer_bench.training.trainer import TrainConfig, pick_device, train

MAX_CHECKPOINT_MIB = 16


def generate_mixture(out: Path, mixture: str, scale: float, image_size: int, workers: int):
    """Every dataset of ``mixture`` under ``out/<dataset>`` (``scale`` x its default episodes)."""
    for name in get_mixture(mixture).weights:
        episodes = max(2, round(DATASETS[name].episodes * scale))
        generate(GenerateConfig(name, episodes, image_size=image_size), out / name, workers)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path(os.environ.get("OUT", "runs/gpu_recipe")))
    ap.add_argument("--mixture", default="crossformer_paper")
    ap.add_argument("--policy", default="crossformer")
    ap.add_argument("--config", default="cpu")
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--batch-size", type=int, default=256)
    ap.add_argument("--episodes-scale", type=float, default=1.0)
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--loader-workers", type=int, default=4)
    ap.add_argument("--device", default="auto")
    ap.add_argument("--val-every", type=int, default=500)
    args = ap.parse_args(argv)
    out: Path = args.out
    times = {}
    t = time.perf_counter()
    generate_mixture(out / "data", args.mixture, args.episodes_scale, args.image_size, args.workers)
    times["generate_s"] = round(time.perf_counter() - t, 1)
    t = time.perf_counter()
    cfg = TrainConfig(
        out=str(out / "run"),
        data=str(out / "data"),
        policy=args.policy,
        config=args.config,
        mixture=args.mixture,
        steps=args.steps,
        batch_size=args.batch_size,
        warmup=min(1000, max(1, args.steps // 10)),
        val_every=args.val_every,
        max_minutes=args.minutes,
        workers=args.loader_workers,
        device=args.device,
    )
    train(cfg, resume=(out / "run" / "last").exists())
    times["train_s"] = round(time.perf_counter() - t, 1)
    t = time.perf_counter()
    ckpt = export_checkpoint(out / "run" / "best", out / "checkpoint")
    times["export_s"] = round(time.perf_counter() - t, 1)
    size = max(f.stat().st_size for f in ckpt.iterdir()) / 2**20
    if size > MAX_CHECKPOINT_MIB:
        raise SystemExit(f"{ckpt}: a file of {size:.1f} MiB, over {MAX_CHECKPOINT_MIB} MiB")
    meta = read_meta(ckpt)
    report = {
        **times,
        "total_s": round(sum(times.values()), 1),
        "device": str(pick_device(args.device)),
        "policy": args.policy,
        "config": args.config,
        "mixture": args.mixture,
        "step": meta.get("step"),
        "val_mse": meta.get("val_mse"),
        "largest_file_mib": round(size, 2),
    }
    (out / "recipe.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))
    return report


if __name__ == "__main__":
    main()
