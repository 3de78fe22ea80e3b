"""Score against inference latency: shipped checkpoints evaluated with the world moving while
they compute (``evaluate --latency-ms``), one run per (policy, row, latency).

Usage: ``python bench/latency_sweep.py [--latencies 0,50,100,200] [--trials 12] [--workers 1]
[--root runs/latency] [--out docs/results] POLICY:CHECKPOINT:ENV_ID[:TRIALS] ...``, e.g.
``crossformer:assets/crossformer_cpu:CrossFormer/LoCoBot-ObstacleAvoidance-v0`` (``TRIALS``: that
target's trial count instead of ``--trials``). Each run
resumes in its own folder under ``--root``; the episodes are the ``dev`` protocol's (tuning
seeds, never the board's), the same seeds at every latency, so neighbouring latencies compare
paired. Writes ``latency.png`` (score with its 95% interval against latency, a line per policy
and row) and ``latency.md`` (the table, with each latency's paired test against 0 ms) to
``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from crossformer_bench import spec
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.evaluation.compare import compare_runs, load_run
from crossformer_bench.evaluation.results import summarize
from crossformer_bench.evaluation.runner import parse_latency
from crossformer_bench.fileio import atomic_write

PROTOCOL = "dev"


def _run_dir(root: Path, policy: str, env_id: str, ms: str) -> Path:
    return root / f"{policy}-{env_id.split('/')[-1]}-{ms}ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", help="POLICY:CHECKPOINT:ENV_ID[:TRIALS]")
    parser.add_argument("--latencies", default="0,50,100,200")
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--root", type=Path, default=Path("runs/latency"))
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    args = parser.parse_args()
    latencies = [m.strip() for m in args.latencies.split(",")]
    rows = []
    for target in args.targets:
        policy, checkpoint, env_id, *count = target.split(":")
        trials = int(count[0]) if count else args.trials
        env = spec.ENVS[env_id]
        runs = []
        for ms in latencies:
            config = RunConfig(
                policy=policy,
                protocol=PROTOCOL,
                trials=trials,
                checkpoint=str(Path(checkpoint).resolve()),
                image_size=args.image_size,
                latency=parse_latency(ms),
            )
            out = _run_dir(args.root, policy, env_id, ms)
            episodes = evaluate([env], config, out, workers=args.workers)
            (result,) = summarize(episodes, [env], PROTOCOL)
            runs.append((ms, out, result))
            print(f"{policy} {env_id} {ms} ms: {result.score:.2f} {result.ci} ({result.trials})")
        base = load_run(runs[0][1])
        for ms, out, result in runs:
            p = compare_runs(load_run(out), base).rows[0].p_value if ms != latencies[0] else None
            rows.append((policy, env_id, ms, result, p))
    _write(rows, args.out)


def _write(rows, out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    lines = [
        "# Latency in the loop",
        "",
        f"Score against inference latency (`evaluate --latency-ms`; {PROTOCOL} protocol seeds, "
        "the same at every latency; made by `bench/latency_sweep.py`). p: the paired test "
        "(McNemar / Wilcoxon) against the first latency on the same seeds.",
        "",
        "![Score against latency](latency.png)",
        "",
        "| Policy | Row | Latency (ms) | Score [95%] | Trials | p vs first |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    fig = Figure(figsize=(6.0, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for k, key in enumerate(dict.fromkeys((p, e) for p, e, *_ in rows)):
        mine = [r for r in rows if (r[0], r[1]) == key]
        xs = [float(ms) for _, _, ms, _, _ in mine]
        ys = [r.score for *_, r, _ in mine]
        lo = [r.score - r.ci[0] for *_, r, _ in mine]
        hi = [r.ci[1] - r.score for *_, r, _ in mine]
        label = f"{key[0]} · {key[1].split('/')[-1]}"
        ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=3, label=label, color=f"C{k}")
        for policy, env_id, ms, r, p in mine:
            ptext = "" if p is None else f"{p:.3g}"
            lines.append(
                f"| {policy} | {env_id.split('/')[-1]} | {ms} | {r.score:.2f} "
                f"[{r.ci[0]:.2f}, {r.ci[1]:.2f}] | {r.trials} | {ptext} |"
            )
    ax.set_xlabel("inference latency (ms)")
    ax.set_ylabel("score")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax.set_title("Score against latency in the loop")
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "latency.png", dpi=110, bbox_inches="tight")
    atomic_write(out / "latency.md", "\n".join(lines) + "\n")
    print(f"Wrote {out / 'latency.png'} and {out / 'latency.md'}")


if __name__ == "__main__":
    main()
