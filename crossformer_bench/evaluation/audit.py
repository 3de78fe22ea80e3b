"""Audit a recorded run on this machine: re-run a sample of its episodes and compare.

A board row was recorded on one CPU; MKL and oneDNN pick kernels by instruction set, so the same
code elsewhere can run some episodes otherwise. ``audit_run`` re-runs ``episodes`` of a run's
recorded episodes (spread evenly over its rows and seeds) with the run's own configuration
(policy, checkpoint, protocol, image size, execution, localizer from ``run.json``), writes them
to ``<run>/audit/episodes.jsonl`` with the comparison in ``audit.json``, and reports how many
match the record exactly (every field but ``wall_s``) and whether the re-run's scores are
consistent with the record: a paired test over the same seeds, exact McNemar (a two-sided
binomial test on the discordant pairs) for success rows, Wilcoxon's signed-rank test for
fractional scores. ``machine.json`` beside a run's ``run.json`` names the CPU that recorded it
(``machine_info``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from crossformer_bench import spec
from crossformer_bench.evaluation.compare import paired_test
from crossformer_bench.evaluation.machine import MACHINE_FILE, machine_info
from crossformer_bench.evaluation.runner import (
    CONFIG_FILE,
    EPISODES_FILE,
    Job,
    RunConfig,
    _run_jobs,
    read_episodes,
)
from crossformer_bench.fileio import atomic_write

AUDIT_DIR = "audit"
# What run.json holds beside the configuration: the rows' fingerprints, a server's metadata.
RUN_NOTES = {"fingerprints", "server_metadata"}
# Fields of a record that depend on the machine's speed, not on what the episode did.
TIMING_FIELDS = ("wall_s",)


def read_config(run: Path) -> RunConfig:
    """A run folder's ``run.json`` as a ``RunConfig``; a missing or malformed one is an error."""
    path = run / CONFIG_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: missing; {run} is not an evaluation run folder") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON ({e})") from None
    names = {f.name for f in fields(RunConfig)}
    if not isinstance(data, dict) or not {"policy", "protocol"} <= set(data) <= names | RUN_NOTES:
        raise ValueError(f"{path}: not an evaluation run's configuration")
    return RunConfig(**{k: v for k, v in data.items() if k in names})


def local_checkpoint(path: str, run: Path) -> str:
    """The run's checkpoint on this machine: its recorded path, or, where a clone elsewhere
    recorded it (``/elsewhere/assets/act_cpu``), the same trailing path under the working
    directory (``assets/act_cpu``)."""
    if Path(path).exists():
        return path
    parts = Path(path).parts
    for i in range(1, len(parts)):
        here = Path(*parts[i:])
        if here.exists():
            return str(here)
    raise ValueError(f"{run / CONFIG_FILE}: its checkpoint {path} is not on this machine")


def sample_episodes(episodes: list[dict[str, Any]], n: int) -> list[dict[str, Any]]:
    """``n`` of ``episodes`` spread evenly over each row's (round-robin over rows, each row's
    seeds taken at even strides), in record order."""
    by_env: dict[str, list[dict[str, Any]]] = {}
    for e in episodes:
        by_env.setdefault(e["env_id"], []).append(e)
    rows = list(by_env.values())
    share = [n // len(rows) + (i < n % len(rows)) for i in range(len(rows))]
    picked = []
    for eps, k in zip(rows, share, strict=True):
        k = min(k, len(eps))
        picked += [eps[(j * len(eps)) // k] for j in range(k)] if k else []
    order = {id(e): i for i, e in enumerate(episodes)}
    return sorted(picked, key=lambda e: order[id(e)])


def paired_p(metric: str, recorded: list[float], rerun: list[float]) -> float:
    """The two-sided p-value that re-run and recorded scores of the same seeds differ
    (``compare.paired_test``: exact McNemar for success, Wilcoxon signed-rank otherwise)."""
    return paired_test(metric, recorded, rerun)[0]


@dataclass(frozen=True)
class RowAudit:
    """One row's audit: episodes re-run, exact matches, mean scores, the paired test."""

    env_id: str
    episodes: int
    exact: int
    recorded: float
    rerun: float
    p_value: float


def _differing(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """The fields (timing aside) in which two records of one episode differ."""
    return sorted(k for k in set(a) | set(b) if k not in TIMING_FIELDS and a.get(k) != b.get(k))


def audit_run(
    run: str | Path,
    episodes: int = 24,
    workers: int = 1,
    envs_per_worker: int = 1,
    alpha: float = 0.05,
    specs: Mapping[str, spec.EnvSpec] | None = None,
    envs: list[str] | None = None,
) -> dict[str, Any]:
    """Re-run ``episodes`` of the run's episodes here and compare (see the module docstring);
    ``specs`` (default ``spec.ENVS``) are the rows the run may hold, ``envs`` the ones to sample
    (default: all of the run's)."""
    run = Path(run)
    config = read_config(run)
    log = run / EPISODES_FILE
    recorded = read_episodes(log)[0] if log.exists() else []  # read only: the record stays
    if not recorded:
        raise ValueError(f"{run / EPISODES_FILE}: no recorded episode to audit")
    specs = spec.ENVS if specs is None else specs
    unknown = sorted({e["env_id"] for e in recorded} - set(specs))
    if unknown:
        raise ValueError(f"{run}: episodes of envs this benchmark does not have: {unknown}")
    if config.checkpoint:
        config = replace(config, checkpoint=local_checkpoint(config.checkpoint, run))
    if envs:
        missing = sorted(set(envs) - {e["env_id"] for e in recorded})
        if missing:
            raise ValueError(f"{run}: no recorded episodes of {missing}")
        recorded = [e for e in recorded if e["env_id"] in envs]
    sample = sample_episodes(recorded, episodes)
    jobs = [Job(specs[e["env_id"]], e["seed"], config) for e in sample]
    out = run / AUDIT_DIR
    out.mkdir(parents=True, exist_ok=True)
    results = list(_run_jobs(jobs, workers, envs_per_worker=envs_per_worker))
    atomic_write(out / EPISODES_FILE, "".join(json.dumps(r) + "\n" for r in results))
    rerun = {(r["env_id"], r["seed"]): r for r in results}
    differ = {k: _differing(e, rerun[k]) for e in sample for k in [(e["env_id"], e["seed"])]}
    rows = []
    for env_id in dict.fromkeys(e["env_id"] for e in sample):
        mine = [e for e in sample if e["env_id"] == env_id]
        again = [rerun[(e["env_id"], e["seed"])] for e in mine]
        a = [float(e["score"]) for e in mine]
        b = [float(e["score"]) for e in again]
        rows.append(
            RowAudit(
                env_id,
                len(mine),
                sum(not differ[e["env_id"], e["seed"]] for e in mine),
                sum(a) / len(a),
                sum(b) / len(b),
                paired_p(specs[env_id].metric, a, b),
            )
        )
    recorded_on = None
    if (run / MACHINE_FILE).exists():
        recorded_on = json.loads((run / MACHINE_FILE).read_text())["machines"]
    fields_differ: dict[str, int] = {}
    for keys in differ.values():
        for k in keys:
            fields_differ[k] = fields_differ.get(k, 0) + 1
    report = {
        "run": str(run),
        "episodes": len(sample),
        "exact": sum(r.exact for r in rows),
        "fields_differ": fields_differ,
        "consistent": all(r.p_value >= alpha for r in rows),
        "alpha": alpha,
        "rows": [r.__dict__ for r in rows],
        "recorded_on": recorded_on,
        "audited_on": machine_info(),
    }
    atomic_write(out / "audit.json", json.dumps(report, indent=2) + "\n")
    return report
