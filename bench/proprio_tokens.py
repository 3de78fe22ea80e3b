"""How the CrossFormer's proprio tokenizer fits Go1: one linear map shared by every scalar (the
first version), a linear map per scalar, and a small MLP per scalar (the model's default).

Usage: ``python bench/proprio_tokens.py --data data/crossformer_paper [--steps 2000]
[--window 1] [--root runs/proprio_tokens] [--dataset go1_sim] [--config cpu]``. Trains the
CrossFormer config with the dataset's head alone on that dataset (``single:go1_sim``, seed 0,
the same steps, batch and schedule for each variant), one variant after the other, and prints
each one's validation action MSE at every validation step side by side. Each run resumes
(rerun the same command).
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import replace
from pathlib import Path

import torch
from torch import nn

import crossformer_bench.policies.crossformer.modeling as modeling
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.training.trainer import METRICS_FILE, single_dataset_run, train


class SharedLinear(nn.Module):
    """The first tokenizer: ``x * w + b`` with one ``w`` for all scalars (tokens on one line)."""

    def __init__(self, dims: int, token_dim: int, hidden: int):
        super().__init__()
        self.proj = nn.Linear(1, token_dim)

    def forward(self, proprio: torch.Tensor) -> torch.Tensor:
        return self.proj(proprio[..., None])


VARIANTS = {"shared linear": (SharedLinear, 0), "per-scalar linear": (None, 0)}


def val_mse(run: Path) -> dict[int, float]:
    with (run / METRICS_FILE).open() as f:
        return {
            int(r["step"]): float(r["value"])
            for r in csv.DictReader(f)
            if r["split"] == "val" and r["metric"] == "mse"
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/crossformer_paper")
    parser.add_argument("--root", default="runs/proprio_tokens")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--window", type=int, default=1)
    parser.add_argument("--dataset", default="go1_sim", help="a dataset with proprio")
    parser.add_argument("--config", default="cpu")
    parser.add_argument("--hidden", type=int, default=32, help="the per-scalar MLP's width")
    args = parser.parse_args()
    variants = {**VARIANTS, f"per-scalar MLP ({args.hidden})": (None, args.hidden)}
    default = modeling.ProprioTokenizer
    curves = {}
    for name, (cls, hidden) in variants.items():
        modeling.ProprioTokenizer = cls or default
        run = Path(args.root) / name.replace(" ", "_").replace("(", "").replace(")", "")
        overrides = (
            ("heads", (DATASETS[args.dataset].head,)),
            ("readout_steps", {}),
            ("window", args.window),
            ("proprio_hidden", hidden),
        )
        cfg = single_dataset_run(
            run, args.data, args.dataset, args.config, args.steps, "crossformer", overrides
        )
        if not (run / "best").exists():
            train(replace(cfg, val_every=max(1, args.steps // 4)), resume=(run / "last").exists())
        curves[name] = val_mse(run)
    modeling.ProprioTokenizer = default
    steps = sorted(set().union(*curves.values()))
    print(f"validation action MSE on {args.dataset}, window {args.window}, batch 32")
    print(f"{'step':>6}  " + "  ".join(f"{n:>22}" for n in curves))
    for s in steps:
        print(f"{s:>6}  " + "  ".join(f"{curves[n].get(s, float('nan')):>22.4f}" for n in curves))


if __name__ == "__main__":
    main()
