"""What memorising the test maps is worth: the same policy trained on the navigation data as the
recipe records it (procedural training layouts) and on data recorded on the evaluation locations
themselves (the old leak), both scored on the evaluation locations.

Usage: ``python bench/nav_memorisation.py --root runs/nav_memorisation [--steps 1500]
[--episodes 144] [--trials 30] [--workers 2] [--envs-per-worker 1] [--config cpu
--image-size 64] [--skills cornering ...]``. Every stage resumes: rerun the same command after
a stop. For each arm it generates ``locobot_sim`` (``GenerateConfig.nav_layouts``), trains the
CrossFormer CPU config on it alone (``single:locobot_sim``, same seed and steps), and evaluates
the best checkpoint on the three LoCoBot rows (or the ``--skills`` named) under the extended
protocol's seeds (``--trials`` per row, both locations). Prints the score (subgoal fraction,
95% t-interval) and the success rate per skill and arm, the difference, and writes
``results.json`` under ``--root``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from crossformer_bench import spec
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.evaluation.protocol import get_protocol, wilson_interval
from crossformer_bench.evaluation.results import summarize
from crossformer_bench.training.trainer import single_dataset_run, train

ARMS = {"training layouts": "training", "evaluation locations": "evaluation"}
ROWS = [s for s in spec.paper_env_specs() if s.embodiment == "LoCoBot"]


def run_arm(root: Path, layouts: str, rows: list, args) -> dict:
    arm = root / layouts
    data = arm / "data" / "locobot_sim"
    cfg = GenerateConfig(
        "locobot_sim", args.episodes, image_size=args.image_size, nav_layouts=layouts
    )
    manifest = generate(cfg, data, workers=args.workers)
    run = arm / "run"
    train(
        single_dataset_run(run, arm / "data", "locobot_sim", args.config, args.steps),
        resume=(run / "last").exists(),
    )
    config = RunConfig(
        "crossformer",
        "extended",
        trials=args.trials,
        checkpoint=str(run / "best"),
        image_size=args.image_size,
    )
    episodes = evaluate(
        rows, config, arm / "eval", workers=args.workers, envs_per_worker=args.envs_per_worker
    )
    scores = {}
    for r in summarize(episodes, rows, "extended"):
        eps = [e for e in episodes if e["env_id"] == r.spec.id]
        wins = sum(bool(e["success"]) for e in eps)
        scores[r.spec.task] = {
            "env_id": r.spec.id,
            "trials": r.trials,
            "score": r.score,
            "score_ci": r.ci,
            "success": wins / len(eps),
            "success_ci": wilson_interval(wins, len(eps), 0.95),
        }
    return {"episodes": manifest["episodes"], "frames": manifest["frames"], "rows": scores}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=Path("runs/nav_memorisation"))
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--episodes", type=int, default=get_dataset("locobot_sim").episodes)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--envs-per-worker", type=int, default=1, help="episodes a worker steps side by side"
    )
    parser.add_argument(
        "--config", default="cpu", help="model config (`crossformer-bench configs`)"
    )
    parser.add_argument("--image-size", type=int, default=64, help="the config's image size")
    parser.add_argument(
        "--skills",
        nargs="+",
        choices=[r.task for r in ROWS],
        default=[r.task for r in ROWS],
        help="the LoCoBot rows to score (default: all three)",
    )
    args = parser.parse_args()
    get_protocol("extended")
    rows = [r for r in ROWS if r.task in args.skills]
    results = {arm: run_arm(args.root, layouts, rows, args) for arm, layouts in ARMS.items()}
    (args.root / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"\n{args.steps} steps, {args.episodes} episodes a dataset, {args.trials} trials a row")
    print("| skill | trained on | score (95% CI) | success (95% CI) |")
    print("| --- | --- | --- | --- |")
    for row in rows:
        for arm in ARMS:
            r = results[arm]["rows"][row.task]
            lo, hi = r["score_ci"]
            slo, shi = r["success_ci"]
            print(
                f"| {row.task} | {arm} | {r['score']:.2f} [{lo:.2f}, {hi:.2f}] | "
                f"{r['success']:.2f} [{slo:.2f}, {shi:.2f}] ({r['trials']}) |"
            )
        gap = results["evaluation locations"]["rows"][row.task]["score"]
        gap -= results["training layouts"]["rows"][row.task]["score"]
        print(f"| {row.task} | memorising the test maps is worth | {gap:+.2f} | |")


if __name__ == "__main__":
    main()
