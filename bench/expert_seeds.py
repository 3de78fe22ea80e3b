"""The experts on seeds no protocol uses: does every row's expert solve (nearly) every state?

Usage: ``python bench/expert_seeds.py [--seeds 500] [--go1-runs 10] [--start 5000000]
[--workers 2] [--image-size 32] [--out runs/expert_seeds.json] [ENV_ID ...]``. Each evaluated
row's reference expert (``--policy expert``) runs ``--seeds`` episodes (the Go1 rows
``--go1-runs`` of their 25-minute runs) from seed ``--start`` on: above the protocols' blocks
(paper 0.., extended 1,000,000.., dev 2,000,000..) and below the data generator's (10,000,000..).
Prints one line a row: successes, their share, and the failing seeds, which ``--out`` keeps as
JSON. A row whose expert fails some states has broken states or a brittle expert: a learned
policy is then scored on states nobody solves.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from crossformer_bench import spec
from crossformer_bench.evaluation.runner import Job, RunConfig, _run_jobs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("envs", nargs="*", help="env ids (default: every evaluated row)")
    parser.add_argument("--seeds", type=int, default=500)
    parser.add_argument("--go1-runs", type=int, default=10)
    parser.add_argument("--start", type=int, default=5_000_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--image-size", type=int, default=32)
    parser.add_argument("--out", type=Path, default=Path("runs/expert_seeds.json"))
    args = parser.parse_args()
    rows = [spec.ENVS[e] for e in args.envs] or [
        s for s in spec.suite_env_specs("all") if s.registered
    ]
    config = RunConfig(policy="expert", protocol="paper", image_size=args.image_size)
    earlier = json.loads(args.out.read_text()) if args.out.exists() else {}
    results = {}
    for row in rows:
        n = args.go1_runs if row.embodiment == "Go1" else args.seeds
        jobs = [Job(row, args.start + i, config) for i in range(n)]
        records = list(_run_jobs(jobs, args.workers))
        failed = sorted(r["seed"] for r in records if not r["success"])
        ok = len(records) - len(failed)
        results[row.id] = {"episodes": len(records), "successes": ok, "failed_seeds": failed}
        shown = ", ".join(map(str, failed[:10])) + (" ..." if len(failed) > 10 else "")
        print(f"{row.id}: {ok}/{len(records)} ({ok / len(records):.1%}) failed: {shown or '-'}")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(earlier | results, indent=2) + "\n")


if __name__ == "__main__":
    main()
