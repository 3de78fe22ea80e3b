"""Policy latency: each head's forward time at batch 1 next to its control period.

Usage: ``python bench/policy_latency.py [--checkpoint DIR | --config cpu] [--repeats 20]``.
For one embodiment of each head (WidowX, Franka, ALOHA, Go1, LoCoBot) it times the model's
forward on a full observation window and prints it beside the control period (ALOHA 50 ms,
WidowX 200 ms, Go1 50 ms, navigation 250 ms) as a ratio: below 1 the policy keeps up with the
robot when it is queried every step (ALOHA's temporal ensembling queries every step).
"""

from __future__ import annotations

import argparse
import time

import torch

from crossformer_bench import spec
from crossformer_bench.policies import get_learned
from crossformer_bench.policies.crossformer.modeling import example_batch

EMBODIMENTS = ("WidowX", "Franka", "ALOHA", "Go1", "LoCoBot")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--config", default="cpu")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    if args.checkpoint:
        from crossformer_bench.policies.crossformer.policy import load_model

        _, model = load_model(args.checkpoint)
        label = args.checkpoint
    else:
        model = (
            get_learned("crossformer")
            .build_model(get_learned("crossformer").get_config(args.config))
            .eval()
        )
        label = f"config {args.config} (untrained weights)"
    print(f"{label}: {torch.get_num_threads()} threads, batch 1, window {model.config.window}")
    print(f"{'embodiment':10s} {'head':10s} {'forward ms':>10s} {'period ms':>9s} {'ratio':>6s}")
    for emb in EMBODIMENTS:
        head = spec.EMBODIMENTS[emb].head
        batch = example_batch(model.config, emb, 1)
        with torch.no_grad():
            for _ in range(3):
                model.predict(batch, heads=[head])
            t = time.perf_counter()
            for _ in range(args.repeats):
                model.predict(batch, heads=[head])
        ms = (time.perf_counter() - t) / args.repeats * 1000
        period = 1000.0 / spec.EMBODIMENTS[emb].control_hz
        print(f"{emb:10s} {head:10s} {ms:10.1f} {period:9.0f} {ms / period:6.2f}")


if __name__ == "__main__":
    main()
