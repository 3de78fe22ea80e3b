"""How a learned policy's chunks should run, by measurement: one checkpoint, one head, several
execution modes (``evaluate --execute``), scored side by side on that head's rows.

Usage: ``python bench/execution_modes.py --checkpoint CKPT --head single_arm [--modes 1,2,4]
[--trials 24] [--workers 2] [--envs-per-worker 4] [--root runs/execution_modes] [ENV_ID ...]``.
A mode is N (the first N actions of each chunk, then a new query), ``all`` or ``ensemble``
(query every step, average the overlapping predictions as ACT does). Default rows: the paper's
rows of the head (Go1 with ``--go1-trials``). Each mode's run
resumes in its own folder under ``--root``. Prints, per row and mode, the score with its 95%
interval and the wall time per episode. The episodes are the ``dev`` protocol's (``--protocol``):
tuning seeds, so a mode is never chosen on the episodes its score is then reported on.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from crossformer_bench import spec
from crossformer_bench.evaluation import PROTOCOLS, RunConfig, evaluate
from crossformer_bench.evaluation.results import summarize
from crossformer_bench.policies.checkpoint import read_meta
from crossformer_bench.policies.config_checks import execution_text, parse_execution


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--policy", default="crossformer")
    parser.add_argument("--head", required=True, choices=list(spec.HEADS))
    parser.add_argument("--modes", default="1,2,4", help="comma-separated: N, all, ensemble")
    parser.add_argument("--protocol", default="dev", choices=list(PROTOCOLS))
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--go1-trials", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--envs-per-worker", type=int, default=1)
    parser.add_argument("--root", type=Path, default=Path("runs/execution_modes"))
    parser.add_argument("env_ids", nargs="*")
    args = parser.parse_args()
    rows = (
        [spec.ENVS[i] for i in args.env_ids]
        if args.env_ids
        else [s for s in spec.paper_env_specs() if s.head == args.head and s.registered]
    )
    image_size = int(read_meta(args.checkpoint, args.policy)["image_size"])
    results: dict[str, dict] = {}
    for mode in args.modes.split(","):
        text = execution_text(parse_execution(f"{args.head}={mode}"))
        results[mode] = {}
        for row in rows:
            trials = args.go1_trials if row.embodiment == "Go1" else args.trials
            cfg = RunConfig(
                args.policy,
                args.protocol,
                trials=trials,
                checkpoint=str(Path(args.checkpoint).resolve()),
                image_size=image_size,
                execution=text,
            )
            episodes = evaluate(
                [row],
                cfg,
                args.root / mode.replace("/", "_") / row.id.split("/")[-1],
                workers=args.workers,
                envs_per_worker=args.envs_per_worker,
            )
            (r,) = summarize(episodes, [row], args.protocol)
            wall = sum(e["wall_s"] for e in episodes) / max(1, len(episodes))
            results[mode][row.id] = (r, wall)
    seeds = f"{args.protocol} seeds"
    print(f"\n{args.policy} {args.checkpoint}: {args.head} chunks run per mode ({seeds})")
    print("| row | " + " | ".join(f"{args.head}={m}" for m in results) + " |")
    print("|" + " --- |" * (1 + len(results)))
    for row in rows:
        cells = []
        for mode in results:
            r, wall = results[mode][row.id]
            ci = f" [{r.ci[0]:.2f}, {r.ci[1]:.2f}]" if r.ci else ""
            cells.append(f"{r.score:.2f}{ci} ({r.trials}), {wall:.1f} s/episode")
        print(f"| {row.id.removeprefix('CrossFormer/')} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
