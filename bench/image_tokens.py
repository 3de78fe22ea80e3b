"""How fast the CrossFormer fits a single-arm dataset with grid image tokens (a token per cell of
the encoder's feature map, the paper's) against projected ones (the map flattened and linearly
projected to as many tokens: ``EncoderConfig.tokens``).

Usage: ``python bench/image_tokens.py --data data/crossformer_paper [--dataset widowx_sim]
[--episodes 20] [--steps 600] [--window 1] [--config small]``. Trains the config's model from
the same seed on the first ``--episodes`` training episodes of the dataset (no augmentation, a
constant learning rate, batch 32), once per token kind, and prints the fit (R^2 of each action
dimension, first action of the chunk, on those same windows) every 100 steps, side by side.
This is a fitting test, not a generalisation one: a model that cannot fit 20 episodes in 600
steps has no chance on 400. Measured on widowx_sim with the defaults
(docs/training/crossformer.md, "Image tokens"):
after 600 steps grid tokens fitted the TCP's x, y, z motion to R^2 0.06 / 0.02 / 0.27 and the
gripper to 0.18, projected ones to 0.51 / 0.78 / 0.50 and 0.63.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import torch

from crossformer_bench.data.windows import TrainingWindows, collate_windows
from crossformer_bench.policies.crossformer.configuration import IMAGE_TOKENS, get_config
from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
from crossformer_bench.policies.language import LanguageEncoder
from crossformer_bench.training.batching import to_model_batch
from crossformer_bench.training.trainer import dataset_instructions, mixture_roots


def fit(windows, indices, language, config, steps: int, seed: int = 0):
    """Train ``config``'s model on ``indices`` of ``windows``; yields (step, R^2 per dim)."""
    torch.manual_seed(seed)
    model = CrossFormerModel(config)
    head = windows.head_of(indices[0])
    opt = torch.optim.AdamW(model.parameters(), lr=3e-4, weight_decay=0.1)
    samples = {i: windows[i] for i in indices}
    rng = np.random.default_rng(seed)
    cpu = torch.device("cpu")

    def batch(ids):
        return to_model_batch(collate_windows([samples[i] for i in ids]), language, cpu)

    def r2():
        model.eval()
        preds, targets = [], []
        with torch.no_grad():
            for i in range(0, len(indices), 64):
                b = batch(indices[i : i + 64])
                preds.append(model.predict(b, heads=[head])[head][:, -1, 0].numpy())
                targets.append(b["action"][:, -1, 0, : preds[-1].shape[-1]].numpy())
        model.train()
        p, t = np.concatenate(preds), np.concatenate(targets)
        return 1 - ((p - t) ** 2).mean(0) / np.maximum(t.var(0), 1e-8)

    for step in range(1, steps + 1):
        loss, _ = model(batch(rng.choice(indices, 32)))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        if step % 100 == 0 or step == steps:
            yield step, r2()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default="data/crossformer_paper")
    p.add_argument("--dataset", default="widowx_sim")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--window", type=int, default=1)
    p.add_argument("--config", default="small")
    args = p.parse_args()
    roots, mixture = mixture_roots(args.data, f"single:{args.dataset}")
    windows = TrainingWindows(roots, mixture, window=args.window, seed=0, split="train")
    indices = [i for i in range(len(windows)) if windows.episode_of(i) < args.episodes]
    language = LanguageEncoder()
    language.embed(dataset_instructions(roots))
    print(f"{args.dataset}: {len(indices)} windows of {args.episodes} episodes")
    base = get_config(args.config, window=args.window)
    curves = {}
    for kind in IMAGE_TOKENS:
        config = replace(base, encoder=replace(base.encoder, tokens=kind))
        curves[kind] = dict(fit(windows, indices, language, config, args.steps))
    np.set_printoptions(precision=2, suppress=True)
    for step in curves[IMAGE_TOKENS[0]]:
        row = "  ".join(f"{k} {curves[k][step]}" for k in IMAGE_TOKENS)
        print(f"step {step:5d}  R^2 per action dim  {row}")
    last = {k: float(np.mean(v[args.steps][:3])) for k, v in curves.items()}
    print(f"mean R^2 of the TCP motion (x, y, z) after {args.steps} steps: {last}")


if __name__ == "__main__":
    main()
