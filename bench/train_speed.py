"""Training speed of the CrossFormer model: the paper's padded layout against per-head batches,
and against other learned policies.

Usage: ``python bench/train_speed.py data/crossformer_paper [--config cpu] [--steps 20]
[--against convbc:cpu ...]``.
Runs whole training steps (loading, augmentation, forward, backward, AdamW) in both layouts of
``crossformer_bench.training.batching`` on the same data, one after the other in this run, and
prints samples/s for each and their ratio; ``--workers 0 1`` also compares building the batches
in the training process against a loader worker. The padded layout gives every sample every
token group (the paper pads to all of them, masked); per-head batches build only the drawn
head's groups. ``--against POLICY:CONFIG`` measures those policies too, per-head batches on
the same data and batch size in the same run, and prints their rate over the CrossFormer's
(``--mixture single:widowx_sim`` measures single-arm windows alone).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.format import dataset_roots
from crossformer_bench.data.mixture import get_mixture
from crossformer_bench.data.windows import TrainingWindows
from crossformer_bench.policies import get_learned
from crossformer_bench.policies.language import LanguageEncoder
from crossformer_bench.training.batching import (
    LAYOUTS,
    MixtureBatchSampler,
    TrainingBatches,
    to_model_batch,
)
from crossformer_bench.training.trainer import dataset_instructions


def measure(
    windows, language, config, layout, steps, batch, workers, warmup=3, policy="crossformer"
) -> float:
    return profile(windows, language, config, layout, steps, batch, workers, warmup, policy)[0]


def profile(
    windows, language, config, layout, steps, batch, workers, warmup=3, policy="crossformer"
):
    """Samples/s of whole training steps, and the seconds a step spends waiting for its batch,
    in each of the model's top-level modules' forward passes, in backward and in AdamW."""
    torch.manual_seed(0)
    model = get_learned(policy).build_model(config)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-4)
    sampler = MixtureBatchSampler(windows, batch, layout, seed=0, start=0, stop=warmup + steps)
    batches = TrainingBatches(windows, sampler, augment_seed=0)
    loader = DataLoader(batches, batch_size=None, num_workers=workers)
    spent: dict[str, float] = {}
    began: dict[str, float] = {}
    timing = [False]

    def add(name, seconds):
        if timing[0]:
            spent[name] = spent.get(name, 0.0) + seconds

    parts = []
    for name, child in model.named_children():  # a dict or list of modules: each of them
        if isinstance(child, torch.nn.ModuleDict | torch.nn.ModuleList):
            parts += [(f"{name}.{sub}", m) for sub, m in child.named_children()]
        else:
            parts.append((name, child))
    for name, child in parts:
        child.register_forward_pre_hook(
            lambda m, a, n=name: began.__setitem__(n, time.perf_counter())
        )
        child.register_forward_hook(
            lambda m, a, o, n=name: add(f"forward {n}", time.perf_counter() - began[n])
        )
    start = None
    mark = time.perf_counter()
    for i, raw in enumerate(loader):
        if i == warmup:
            start = mark = time.perf_counter()
            timing[0] = True
        now = time.perf_counter()
        add("waiting for the batch", now - mark)
        b = to_model_batch(raw, language, torch.device("cpu"))
        loss, _ = model(b, all_groups=layout == "padded")
        opt.zero_grad()
        t = time.perf_counter()
        loss.backward()
        add("backward", time.perf_counter() - t)
        t = time.perf_counter()
        opt.step()
        add("optimizer", time.perf_counter() - t)
        mark = time.perf_counter()
    total = time.perf_counter() - start
    return steps * batch / total, {k: v / steps for k, v in spent.items()}, total / steps


def print_profile(label: str, phases: dict[str, float], step_s: float) -> None:
    print(f"  {label}: {1000 * step_s:.0f} ms a step")
    for name, s in sorted(phases.items(), key=lambda kv: -kv[1]):
        print(f"    {name:32s} {1000 * s:7.1f} ms  {100 * s / step_s:5.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--mixture", default="crossformer_paper")
    parser.add_argument("--config", default="cpu")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument(
        "--workers",
        type=int,
        nargs="+",
        default=[1],
        help="loader workers, as `train --workers` (0: loading and augmentation in the training "
        "process); several values are measured one after the other",
    )
    parser.add_argument("--against", nargs="*", default=[], metavar="POLICY:CONFIG")
    parser.add_argument(
        "--profile", action="store_true", help="where a per-head step's time goes, per policy"
    )
    args = parser.parse_args()
    roots = dataset_roots(args.root)
    mixture = get_mixture(args.mixture).restricted(roots)
    config = get_learned("crossformer").get_config(args.config)
    windows = TrainingWindows(roots, mixture, window=config.window, verify=False)
    language = LanguageEncoder()
    language.embed(dataset_instructions(roots))
    print(f"config {args.config}, {len(roots)} datasets, batch {args.batch}, {args.steps} steps")
    rates = {}
    for workers in args.workers:
        for layout in LAYOUTS:
            r = measure(windows, language, config, layout, args.steps, args.batch, workers)
            rates[layout, workers] = r
            print(f"  {layout:9s} workers {workers}: {r:7.1f} samples/s")
        ratio = rates["per_head", workers] / rates["padded", workers]
        print(f"per_head / padded, workers {workers}: {ratio:.2f}x")
    if len(args.workers) > 1:
        w0, w1 = args.workers[0], args.workers[-1]
        for layout in LAYOUTS:
            ratio = rates[layout, w1] / rates[layout, w0]
            print(f"{layout}: workers {w1} / workers {w0}: {ratio:.2f}x")
    heads = {DATASETS[n].head for n in roots if n in mixture.weights}
    w = args.workers[-1]
    for item in args.against:
        policy, _, name = item.partition(":")
        other = get_learned(policy).get_config(name or "cpu", heads=tuple(sorted(heads)))
        win = TrainingWindows(roots, mixture, window=other.window, verify=False)
        r, phases, step_s = profile(
            win, language, other, "per_head", args.steps, args.batch, w, policy=policy
        )
        print(f"  {item} per_head workers {w}: {r:7.1f} samples/s")
        print(f"{item} / crossformer:{args.config}: {r / rates['per_head', w]:.2f}x")
        if args.profile:
            print_profile(item, phases, step_s)
    if args.profile:
        _, phases, step_s = profile(
            windows, language, config, "per_head", args.steps, args.batch, w
        )
        print_profile(f"crossformer:{args.config}", phases, step_s)


if __name__ == "__main__":
    main()
