"""Headroom, measured: a small behaviour-cloning policy per row family, trained for about 20 CPU
minutes on that family's data alone, scored on the family's evaluated rows.

Usage: ``python bench/reference_bc.py --data data/crossformer_paper [--root runs/reference_bc]
[--families widowx_sim franka_sim ...] [--minutes 20] [--steps 3000] [--mlp-steps 3000]
[--trials 24] [--go1-trials 2] [--workers 2]``. For each family (a sim dataset of the generated
``--data`` folder) it trains a small policy on that dataset alone (``single:<dataset>``, seed
0): the conv BC policy (``convbc``, its one head) where the rows need vision (``--steps``
steps or ``--minutes`` of training, whichever ends first: ALOHA's three views make its steps the
slowest), the proprio
MLP (``mlp``, its one head: 0.56M parameters for Go1, the size the headroom issue calibrated
the Go1 row with) where the observation is proprio alone (``--mlp-steps``). It evaluates the
best checkpoint on its embodiment's evaluated rows (both Go1 rows for either Go1 family; for a
navigation family also the zero-shot rows of its head: the Tello) under the extended
protocol's first ``--trials`` seeds (Go1 rows: ``--go1-trials`` 25-minute runs). Every stage
resumes: rerun the same command after a stop.
Prints one line per row (score with its 95% interval and trial count, next to the reference
policies' rows on the board) and writes ``results.json`` under ``--root``. The aim (the headroom
issue): no row at 1.0 after 20 minutes of CPU training, none at 0 for the expert.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from crossformer_bench import leaderboard, spec
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.evaluation import RunConfig, evaluate, reference_scores
from crossformer_bench.evaluation.results import summarize
from crossformer_bench.training.trainer import single_dataset_run, train

FAMILIES = tuple(
    name for name, ds in DATASETS.items() if any(not spec.ENVS[i].data_only for i in ds.env_ids)
)


def family_rows(family: str) -> list[spec.EnvSpec]:
    """The evaluated rows a policy trained on ``family`` alone is scored on: its embodiment's
    (so the Go1 families meet both Go1 rows) and the zero-shot rows of its head (the Tello)."""
    ds = DATASETS[family]
    return [
        s
        for s in spec.suite_env_specs("all")
        if s.registered
        and (
            s.embodiment == ds.embodiment
            or (spec.EMBODIMENTS[s.embodiment].zero_shot and s.head == ds.head)
        )
    ]


def reference_model(family: str, args) -> tuple[str, str, int, tuple]:
    """(policy, config, steps, model overrides) of ``family``'s reference BC policy."""
    emb = spec.EMBODIMENTS[DATASETS[family].embodiment]
    overrides = (("heads", (emb.head,)), ("image_size", args.image_size))
    if emb.cameras:
        return "convbc", args.config, args.steps, overrides
    return "mlp", "cpu", args.mlp_steps, overrides


def run_family(family: str, args) -> dict:
    root = args.root / family
    run = root / "run"
    policy, config, steps, overrides = reference_model(family, args)
    t0 = time.monotonic()
    cfg = single_dataset_run(run, args.data, family, config, steps, policy, overrides)
    train(replace(cfg, max_minutes=args.minutes), resume=(run / "last").exists())
    train_s = time.monotonic() - t0
    rows = {}
    for row in family_rows(family):
        trials = args.go1_trials if row.embodiment == "Go1" else args.trials
        run_config = RunConfig(
            policy,
            "extended",
            trials=trials,
            checkpoint=str(run / "best"),
            image_size=args.image_size,
        )
        episodes = evaluate(
            [row], run_config, root / "eval" / row.id.split("/")[-1], workers=args.workers
        )
        (r,) = summarize(episodes, [row], "extended")
        rows[row.id] = {"trials": r.trials, "score": r.score, "ci": r.ci}
    meta = json.loads((run / "best" / "config.json").read_text())
    return {
        "policy": policy,
        "config": config,
        "steps": json.loads((run / "run.json").read_text())["config"]["steps"],
        "trained_steps": json.loads((run / "last" / "state.json").read_text())["step"],
        "best_step": meta.get("step"),
        "val_mse": meta.get("val_mse"),
        "train_wall_s": meta.get("train_wall_s"),
        "train_s_this_run": round(train_s),
        "rows": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("data/crossformer_paper"))
    parser.add_argument("--root", type=Path, default=Path("runs/reference_bc"))
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    parser.add_argument("--steps", type=int, default=3000, help="conv BC steps a family")
    parser.add_argument(
        "--minutes", type=float, default=20.0, help="training wall-time budget a family"
    )
    parser.add_argument("--mlp-steps", type=int, default=3000, help="MLP steps a family")
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--go1-trials", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--config", default="cpu", help="model config (`crossformer-bench configs`)"
    )
    parser.add_argument("--image-size", type=int, default=64, help="the config's image size")
    args = parser.parse_args()
    path = args.root / "results.json"
    earlier = json.loads(path.read_text()) if path.exists() else {}
    results = {f: run_family(f, args) for f in args.families}
    args.root.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(earlier | results, indent=2) + "\n")  # other families kept
    refs = reference_scores(leaderboard.read_board(), "extended")
    print("\nreference BC, one small policy a family (results.json: steps, wall time)")
    print(
        "| " + " | ".join(["row", "family", "policy", "BC score [95% CI] (trials)", *refs]) + " |"
    )
    print("|" + " --- |" * (4 + len(refs)))
    for family, res in results.items():
        for env_id, r in res["rows"].items():
            ci = f" [{r['ci'][0]:.2f}, {r['ci'][1]:.2f}]" if r["ci"] else ""
            cells = [f"{refs[p][env_id].score:.2f}" if env_id in refs[p] else "" for p in refs]
            score = f"{r['score']:.2f}{ci} ({r['trials']})"
            policy = f"{res['policy']}/{res['config']}"
            print("| " + " | ".join([env_id, family, policy, score, *cells]) + " |")


if __name__ == "__main__":
    main()
