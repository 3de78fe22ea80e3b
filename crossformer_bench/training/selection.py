"""Checkpoint choice by closed-loop success on the ``dev`` protocol, not by validation MSE.

Two CrossFormer checkpoints at equal navigation MSE scored 0.98 and 0.63 on ObstacleAvoidance:
offline action error does not rank policies. A run that keeps its checkpoints
(``TrainConfig.select_trials``: ``checkpoints/step_<N>/`` at every validation) is scored here,
each checkpoint on ``trials`` dev episodes of every evaluated row its datasets record (those of
its mixture's env ids, where it names some), and the
one of the highest mean score (ties: the later step) becomes ``best/``, its ``config.json``
saying how it was chosen. The dev protocol's seeds are its own, so nothing reported on the
paper or extended protocol is chosen on its own episodes. Writes ``selection.csv`` (one row per
checkpoint and env) and keeps each checkpoint's episodes under ``selection/step_<N>/`` (a rerun
resumes them).
"""

from __future__ import annotations

import csv
import io
import json
import shutil
from pathlib import Path
from typing import Any

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.fileio import atomic_dir, atomic_write

CHECKPOINTS = "checkpoints"
SELECTION_FILE = "selection.csv"
PROTOCOL = "dev"


def dataset_rows(datasets: list[str], env_ids: list[str] | None = None) -> list[spec.EnvSpec]:
    """The evaluated, built rows (paper and headroom) that the ``datasets`` record, only those
    of ``env_ids`` when given (a ``task:`` mixture's)."""
    envs = {e for d in datasets if d in DATASETS for e in DATASETS[d].env_ids}
    if env_ids is not None:
        envs &= set(env_ids)
    return [s for s in spec.ENVS.values() if s.id in envs and not s.data_only and s.registered]


def rows_to_score(
    where: str | Path,
    datasets: list[str],
    env_ids: list[str] | None = None,
    skip: tuple[str, ...] = (),
) -> list[spec.EnvSpec]:
    """The rows checkpoints are scored on: ``dataset_rows`` less ``skip``; a skipped id the run
    would not score is a clear error (raised before training, too, by the trainer)."""
    rows = dataset_rows(datasets, env_ids)
    unknown = sorted(set(skip) - {r.id for r in rows})
    if unknown:
        raise ValueError(
            f"{where}: --skip names rows it does not score: {', '.join(unknown)} "
            f"(its rows: {', '.join(r.id for r in rows)})"
        )
    rows = [r for r in rows if r.id not in skip]
    if not rows:
        raise ValueError(f"{where}: its datasets record no evaluated row to score checkpoints on")
    return rows


def checkpoint_step(ckpt: Path) -> int:
    """The step of a kept checkpoint ``step_<N>``."""
    return int(ckpt.name[5:])


def kept_checkpoints(run: str | Path) -> list[Path]:
    """The run's kept checkpoints, oldest first."""
    folder = Path(run) / CHECKPOINTS
    found = [p for p in folder.glob("step_*") if p.is_dir() and p.name[5:].isdigit()]
    return sorted(found, key=checkpoint_step)


def score_checkpoint(
    ckpt: Path,
    rows: list[spec.EnvSpec],
    trials: int,
    out: Path,
    workers: int = 1,
    envs_per_worker: int = 4,
) -> dict[str, float]:
    """Mean score of ``ckpt`` on each of ``rows`` over ``trials`` dev episodes."""
    from crossformer_bench.evaluation import RunConfig, evaluate
    from crossformer_bench.policies.checkpoint import read_meta

    meta = read_meta(ckpt)
    config = RunConfig(
        policy=meta["policy"],
        protocol=PROTOCOL,
        trials=trials,
        checkpoint=str(ckpt.resolve()),
        image_size=int(meta["image_size"]),
    )
    episodes = evaluate(rows, config, out, workers=workers, envs_per_worker=envs_per_worker)
    scores: dict[str, list[float]] = {r.id: [] for r in rows}
    for e in episodes:
        scores[e["env_id"]].append(float(e["score"]))
    return {k: sum(v) / len(v) for k, v in scores.items()}


def select_checkpoint(
    run: str | Path,
    trials: int = 8,
    workers: int = 1,
    envs_per_worker: int = 4,
    progress=print,
    skip: tuple[str, ...] = (),
    since: int = 0,
) -> dict[str, Any]:
    """Score every kept checkpoint of ``run`` on the dev protocol and make the best ``best/``
    (see the module docstring); returns the choice. ``skip`` leaves rows out (env ids), e.g.
    Go1-Walk, whose dev episodes are 25 minutes of simulation each; ``since`` leaves out the
    checkpoints before that step (a long run's early ones, which cost as much to score)."""
    run = Path(run)
    ckpts = kept_checkpoints(run)
    if not ckpts:
        raise FileNotFoundError(
            f"{run}: no kept checkpoints ({CHECKPOINTS}/step_*); train with select_trials set"
        )
    last = ckpts[-1]
    ckpts = [c for c in ckpts if checkpoint_step(c) >= since]
    if not ckpts:
        raise ValueError(
            f"{run}: no kept checkpoint at or after step {since} (the last: {last.name})"
        )
    from crossformer_bench.policies.checkpoint import read_meta

    meta = read_meta(ckpts[-1])
    rows = rows_to_score(run, meta["datasets"], meta.get("env_ids"), skip)
    table = []
    for ckpt in ckpts:
        per_row = score_checkpoint(
            ckpt, rows, trials, run / "selection" / ckpt.name, workers, envs_per_worker
        )
        mean = sum(per_row.values()) / len(per_row)
        step = checkpoint_step(ckpt)
        table.append((mean, step, ckpt, per_row))
        progress(f"{ckpt.name}: dev mean {mean:.3f} over {len(rows)} rows x {trials} trials")
    mean, step, ckpt, per_row = max(table, key=lambda t: (t[0], t[1]))
    buf = io.StringIO()
    out = csv.writer(buf, lineterminator="\n")
    out.writerow(["step", "env_id", "trials", "score"])
    for _, s, _, scores in table:
        for env_id, score in scores.items():
            out.writerow([s, env_id, trials, f"{score:.4f}"])
    atomic_write(run / SELECTION_FILE, buf.getvalue())
    choice = {
        "by": f"mean {PROTOCOL} score",
        "protocol": PROTOCOL,
        "trials_per_row": trials,
        "rows": [r.id for r in rows],
        "skipped": sorted(skip),
        "since": since,
        "step": step,
        "score": round(mean, 4),
        "candidates": len(table),
    }
    with atomic_dir(run / "best") as tmp:
        for f in ckpt.iterdir():
            shutil.copy2(f, tmp / f.name)
        cfg = tmp / "config.json"
        meta = json.loads(cfg.read_text())
        meta["selected_by"] = choice
        cfg.write_text(json.dumps(meta, indent=2) + "\n")
    return choice
