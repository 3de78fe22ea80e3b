"""Leaderboard submission CSVs (format in ``leaderboard/SCHEMA.md``): write one, validate any.

``validate`` reports every problem of a file as ``FILE:LINE: problem`` in one ``SubmissionError``.
``write_submission`` validates what it is about to write and writes it atomically, so a file
already on disk is never replaced by a broken one.
"""

from __future__ import annotations

import csv
import datetime
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from crossformer_bench.evaluation.protocol import PROTOCOLS, SCORE_RANGE
from crossformer_bench.evaluation.results import TaskResult
from crossformer_bench.evaluation.runner import RunConfig
from crossformer_bench.fileio import atomic_write
from crossformer_bench.spec import ENVS, SUCCESS, EnvSpec

COLUMNS = (
    "submission",
    "policy",
    "checkpoint",
    "env_id",
    "protocol",
    "metric",
    "trials",
    "score",
    "ci_low",
    "ci_high",
    "image_size",
    "benchmark_version",
    "date",
)
# Columns every row of one submission must agree on: a submission is one evaluation run.
RUN_COLUMNS = ("policy", "checkpoint", "protocol", "image_size", "benchmark_version")
MIN_IMAGE_SIZE = 8
# A success score must be k / trials; 0.005 admits scores rounded to two decimals.
SUCCESS_TOLERANCE = 0.005


class SubmissionError(ValueError):
    """A submission file breaks the schema; the message lists each problem with file and line."""


def submission_rows(
    results: Sequence[TaskResult], config: RunConfig, submission: str, date: str | None = None
) -> list[dict[str, str]]:
    """The CSV rows (as strings) for the results of one run."""
    date = date or datetime.date.today().isoformat()
    rows = []
    for r in results:
        ci = ("", "") if r.ci is None else (f"{r.ci[0]:.6g}", f"{r.ci[1]:.6g}")
        rows.append(
            {
                "submission": submission,
                "policy": config.policy,
                "checkpoint": config.checkpoint or "",
                "env_id": r.spec.id,
                "protocol": config.protocol,
                "metric": r.spec.metric,
                "trials": str(r.trials),
                "score": f"{r.score:.6g}",
                "ci_low": ci[0],
                "ci_high": ci[1],
                "image_size": str(config.image_size),
                "benchmark_version": config.benchmark_version,
                "date": date,
            }
        )
    return rows


def write_submission(
    path: str | Path,
    results: Sequence[TaskResult],
    config: RunConfig,
    submission: str,
    envs: Mapping[str, EnvSpec] = ENVS,
) -> Path:
    """Write the submission CSV for ``results`` after validating it (``envs``: the known envs)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(submission_rows(results, config, submission))
    text = buf.getvalue()
    parse(text, str(path), envs)
    return atomic_write(path, text)


def validate(path: str | Path, envs: Mapping[str, EnvSpec] = ENVS) -> list[dict[str, Any]]:
    """Check a submission file; return its typed rows or raise ``SubmissionError``."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SubmissionError(f"{path}: cannot read: {e}") from None
    return parse(text, str(path), envs)


def parse(text: str, source: str, envs: Mapping[str, EnvSpec] = ENVS) -> list[dict[str, Any]]:
    """Parse and check submission CSV ``text``; ``source`` names it in error messages."""
    reader = csv.DictReader(io.StringIO(text))
    header = reader.fieldnames
    if not header:
        raise SubmissionError(f"{source}:1: empty file; the header must be: {','.join(COLUMNS)}")
    missing = [c for c in COLUMNS if c not in header]
    unknown = [c for c in header if c not in COLUMNS]
    repeated = sorted({c for c in header if header.count(c) > 1})
    header_problems = [
        f"{label} column(s): {', '.join(cols)}"
        for label, cols in (("missing", missing), ("unknown", unknown), ("repeated", repeated))
        if cols
    ]
    if header_problems:
        raise SubmissionError(f"{source}:1: {'; '.join(header_problems)}")

    errors: list[str] = []
    rows: list[dict[str, Any]] = []
    first_line: dict[tuple[str, str], int] = {}
    run_of: dict[str, tuple[int, dict[str, Any]]] = {}
    for raw in reader:
        line = reader.line_num
        if None in raw or None in raw.values():
            errors.append(f"{source}:{line}: row has a different number of fields than the header")
            continue
        row, problems = _check_row(raw, envs)
        errors += [f"{source}:{line}: {p}" for p in problems]
        if problems:
            continue
        key = (row["submission"], row["env_id"])
        if key in first_line:
            errors.append(
                f"{source}:{line}: duplicate row for submission {key[0]!r} and env_id "
                f"{key[1]!r} (first on line {first_line[key]})"
            )
            continue
        first_line[key] = line
        if row["submission"] in run_of:
            first, other = run_of[row["submission"]]
            differ = [c for c in RUN_COLUMNS if row[c] != other[c]]
            if differ:
                errors.append(
                    f"{source}:{line}: {', '.join(differ)} differ from line {first} of the same "
                    f"submission {row['submission']!r} (a submission is one run)"
                )
        else:
            run_of[row["submission"]] = (line, row)
        rows.append(row)
    if errors:
        raise SubmissionError("\n".join(errors))
    if not rows:
        raise SubmissionError(f"{source}: no rows")
    return rows


def _check_row(
    raw: dict[str, str], envs: Mapping[str, EnvSpec]
) -> tuple[dict[str, Any], list[str]]:
    """Type and range checks of one row; returns the typed row and its problems."""
    problems: list[str] = []
    row: dict[str, Any] = {k: raw[k].strip() for k in COLUMNS}
    for col in ("submission", "policy", "env_id", "protocol", "metric", "benchmark_version"):
        if not row[col]:
            problems.append(f"{col} is empty")

    def number(col: str, kind: type, empty_ok: bool = False):
        value = row[col]
        if value == "" and empty_ok:
            return None
        try:
            out = kind(value)
        except ValueError:
            problems.append(
                f"{col} must be {'an integer' if kind is int else 'a number'}, got {value!r}"
            )
            return None
        if kind is float and not math.isfinite(out):
            problems.append(f"{col} must be finite, got {value!r}")
            return None
        return out

    row["trials"] = number("trials", int)
    row["score"] = number("score", float)
    row["ci_low"] = number("ci_low", float, empty_ok=True)
    row["ci_high"] = number("ci_high", float, empty_ok=True)
    row["image_size"] = number("image_size", int)
    if row["image_size"] is not None and row["image_size"] < MIN_IMAGE_SIZE:
        problems.append(f"image_size must be >= {MIN_IMAGE_SIZE}, got {row['image_size']}")
    try:
        datetime.date.fromisoformat(row["date"])
    except ValueError:
        problems.append(f"date must be YYYY-MM-DD, got {row['date']!r}")

    spec = envs.get(row["env_id"])
    protocol = PROTOCOLS.get(row["protocol"])
    if row["env_id"] and spec is None:
        problems.append(f"unknown env_id {row['env_id']!r}; valid ids: {', '.join(envs)}")
    if row["protocol"] and protocol is None:
        problems.append(f"unknown protocol {row['protocol']!r}; valid: {', '.join(PROTOCOLS)}")
    if spec is None or protocol is None or problems:
        return row, problems

    if row["metric"] != spec.metric:
        problems.append(f"metric of {spec.id} is {spec.metric!r}, got {row['metric']!r}")
    trials, score = row["trials"], row["score"]
    if not protocol.accepts(spec, trials):
        problems.append(
            f"trials must be {protocol.rule(spec)} for {spec.id} under protocol "
            f"{protocol.name!r}, got {trials}"
        )
    lo, hi = SCORE_RANGE[spec.metric]
    if not lo <= score <= hi:
        problems.append(f"score must be in [{lo}, {hi}] for metric {spec.metric!r}, got {score}")
    elif spec.metric == SUCCESS and trials >= 1:
        if abs(score - round(score * trials) / trials) > SUCCESS_TOLERANCE:
            problems.append(f"score {score} is not a whole number of successes out of {trials}")
    ci = (row["ci_low"], row["ci_high"])
    if protocol.confidence is None:
        if ci != (None, None):
            problems.append(f"ci_low and ci_high must be empty under protocol {protocol.name!r}")
    elif None in ci:
        problems.append(f"ci_low and ci_high are required under protocol {protocol.name!r}")
    elif not lo <= ci[0] <= score <= ci[1] <= hi:
        problems.append(
            f"need {lo} <= ci_low <= score <= ci_high <= {hi}, got {ci[0]}, {score}, {ci[1]}"
        )
    return row, problems
