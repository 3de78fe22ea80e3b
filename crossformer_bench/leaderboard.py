"""Leaderboard submission CSVs (format in ``leaderboard/SCHEMA.md``): write one, validate any.

``validate`` reports every problem of a file as ``FILE:LINE: problem`` in one ``SubmissionError``.
``write_submission`` validates what it is about to write and writes it atomically, so a file
already on disk is never replaced by a broken one. Every file that comes in (``validate``,
``add``, ``read_board``) and every file written goes through ``load``: one screen of the bytes
(``_screen``), then the schema (``parse``).
"""

from __future__ import annotations

import csv
import datetime
import io
import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from crossformer_bench.evaluation.protocol import PROTOCOLS, SCORE_RANGE
from crossformer_bench.evaluation.results import TaskResult
from crossformer_bench.evaluation.runner import RunConfig
from crossformer_bench.fileio import atomic_write, portable_path
from crossformer_bench.spec import ENVS, SUCCESS, TOPOLOGICAL_MAP, EnvSpec, paper_coverage

# The protocols whose runs may be submitted (not the tuning protocol).
BOARD_PROTOCOLS = tuple(name for name, p in PROTOCOLS.items() if p.leaderboard)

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
    "localizer",
    "cpu",
    "latency",
    "fingerprint",
)
# Columns a file may leave out (older submissions): a missing one reads as empty.
OPTIONAL_COLUMNS = ("localizer", "cpu", "latency", "fingerprint")
# A row's protocol fingerprint (``evaluation.fingerprint``): 12 hex digits, or empty for a row
# recorded before runs kept one.
FINGERPRINT = re.compile(r"[0-9a-f]{12}")
# Inference latency in the loop (``evaluate --latency-ms``): empty for none, milliseconds, or
# ``measured``.
LATENCY = re.compile(r"measured|\d+(\.\d+)?")
# The kinds of CPU that recorded a run (``evaluation.machine.run_isa``: vendor and vector
# instruction set, ``intel-avx512``, joined by ``+``): MKL and oneDNN pick kernels by them, so a
# learned policy's episodes can differ between kinds; empty for rows recorded before the board
# said.
CPU_KIND = re.compile(
    r"((intel|amd|other)-(avx512|avx2|other))(\+(intel|amd|other)-(avx512|avx2|other))*"
)
# Columns every row of one submission must agree on: a submission is one evaluation run.
RUN_COLUMNS = (
    "policy",
    "checkpoint",
    "protocol",
    "image_size",
    "benchmark_version",
    "localizer",
    "latency",
)
# Where a navigation row's localisation came from: empty for the ground truth (the default),
# ``policy`` for the policy's own localizer (``evaluate --localizer policy``).
LOCALIZERS = ("", "policy")
MIN_IMAGE_SIZE = 8
# A success score must be k / trials; 0.005 admits scores rounded to two decimals.
SUCCESS_TOLERANCE = 0.005


class SubmissionError(ValueError):
    """A submission file breaks the schema; the message lists each problem with file and line."""


def submission_rows(
    results: Sequence[TaskResult],
    config: RunConfig,
    submission: str,
    date: str | None = None,
    cpu: str = "",
    fingerprints: Mapping[str, str] | None = None,
) -> list[dict[str, str]]:
    """The CSV rows (as strings) for the results of one run (``cpu``: its ``CPU_KINDS``;
    ``fingerprints``: its ``run.json``'s, by env id, else computed here)."""
    from crossformer_bench.evaluation.fingerprint import row_fingerprint

    date = date or datetime.date.today().isoformat()
    rows = []
    for r in results:
        ci = ("", "") if r.ci is None else (f"{r.ci[0]:.6g}", f"{r.ci[1]:.6g}")
        rows.append(
            {
                "submission": submission,
                "policy": config.policy,
                "checkpoint": portable_path(config.checkpoint) if config.checkpoint else "",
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
                "localizer": config.localizer or "",
                "cpu": cpu,
                "latency": config.latency or "",
                "fingerprint": (fingerprints or {}).get(r.spec.id)
                or row_fingerprint(
                    config.protocol, r.spec.id, config.image_size, config.benchmark_version
                ),
            }
        )
    return rows


def write_submission(
    path: str | Path,
    results: Sequence[TaskResult],
    config: RunConfig,
    submission: str,
    envs: Mapping[str, EnvSpec] = ENVS,
    cpu: str = "",
    fingerprints: Mapping[str, str] | None = None,
) -> Path:
    """Write the submission CSV for ``results`` after validating it (``envs``: the known envs)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(
        submission_rows(results, config, submission, cpu=cpu, fingerprints=fingerprints)
    )
    text = buf.getvalue()
    load(text.encode("utf-8"), str(path), envs)
    return atomic_write(path, text)


def validate(path: str | Path, envs: Mapping[str, EnvSpec] = ENVS) -> list[dict[str, Any]]:
    """Check a submission file; return its typed rows or raise ``SubmissionError``."""
    return read_file(path, envs)


def read_file(
    path: str | Path, envs: Mapping[str, EnvSpec] = ENVS, board: bool = False
) -> list[dict[str, Any]]:
    """A submission file's rows (``board``: the board's, which may have none) through ``load``;
    a file over the size limit is refused unread."""
    path = Path(path)
    max_bytes = _limits(board)[0]
    try:
        with path.open("rb") as f:
            size = os.fstat(f.fileno()).st_size
            data = f.read(max_bytes + 1) if size <= max_bytes else b""
    except OSError as e:
        raise SubmissionError(f"{path}: cannot read: {e}") from None
    if size > max_bytes:
        raise SubmissionError(f"{path}: {size} bytes, more than the {max_bytes} allowed")
    return load(data, str(path), envs, board)


def load(
    data: bytes, source: str, envs: Mapping[str, EnvSpec] = ENVS, board: bool = False
) -> list[dict[str, Any]]:
    """The one check of a file's bytes: ``_screen`` (size, encoding, control characters,
    formula cells) then ``parse`` (the schema); ``board``: the board's limits, rows optional."""
    return parse(_screen(data, source, *_limits(board)), source, envs, empty_ok=board)


def parse(
    text: str, source: str, envs: Mapping[str, EnvSpec] = ENVS, empty_ok: bool = False
) -> list[dict[str, Any]]:
    """Parse and check submission CSV ``text``; ``source`` names it in error messages. Each
    row also carries its ``line`` in the file. ``empty_ok``: no rows (or no text) is no error.
    Text from outside goes through ``load`` instead, which screens it first."""
    reader = csv.DictReader(io.StringIO(text))
    header = reader.fieldnames
    if not header and empty_ok and not text.strip():
        return []
    if not header:
        raise SubmissionError(f"{source}:1: empty file; the header must be: {','.join(COLUMNS)}")
    missing = [c for c in COLUMNS if c not in header and c not in OPTIONAL_COLUMNS]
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
        row["line"] = line
        rows.append(row)
    if errors:
        raise SubmissionError("\n".join(errors))
    if not rows and not empty_ok:
        raise SubmissionError(f"{source}: no rows")
    return rows


def _check_row(
    raw: dict[str, str], envs: Mapping[str, EnvSpec]
) -> tuple[dict[str, Any], list[str]]:
    """Type and range checks of one row; returns the typed row and its problems."""
    problems: list[str] = []
    row: dict[str, Any] = {k: (raw.get(k) or "").strip() for k in COLUMNS}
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
        problems.append(
            f"unknown protocol {row['protocol']!r}; valid: {', '.join(BOARD_PROTOCOLS)}"
        )
    if protocol is not None and not protocol.leaderboard:
        problems.append(f"protocol {protocol.name!r} is for tuning and never on the board")
    if row["localizer"] not in LOCALIZERS:
        problems.append(
            f"localizer must be empty (ground truth) or 'policy', got {row['localizer']!r}"
        )
    if spec is None or protocol is None or problems:
        return row, problems
    if row["cpu"] and not CPU_KIND.fullmatch(row["cpu"]):
        problems.append(f"cpu must be empty or like intel-avx512 or amd-avx2, got {row['cpu']!r}")
    if row["fingerprint"] and not FINGERPRINT.fullmatch(row["fingerprint"]):
        problems.append(f"fingerprint must be empty or 12 hex digits, got {row['fingerprint']!r}")
    if row["latency"] and not LATENCY.fullmatch(row["latency"]):
        problems.append(
            f"latency must be empty, milliseconds or 'measured', got {row['latency']!r}"
        )
    if row["localizer"] and spec.modality != TOPOLOGICAL_MAP:
        problems.append(f"localizer is for navigation envs only; {spec.id} has none")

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


# ----- the board -----------------------------------------------------------------------------
BOARD = Path(__file__).resolve().parents[1] / "leaderboard"
BOARD_FILE = "board.csv"
MAX_BYTES = 1_000_000  # a submission file larger than this is refused unread
MAX_ROWS = 5_000
# The board holds many submissions: its own limits, so that it keeps reading as it grows.
BOARD_MAX_BYTES = 50 * MAX_BYTES
BOARD_MAX_ROWS = 50 * MAX_ROWS
# A cell a spreadsheet would run as a formula (OWASP CSV injection), unless it is a plain number.
FORMULA_START = ("=", "+", "-", "@")


def _limits(board: bool) -> tuple[int, int]:
    """The most bytes and rows a submission file (or the board) may hold."""
    return (BOARD_MAX_BYTES, BOARD_MAX_ROWS) if board else (MAX_BYTES, MAX_ROWS)


def _screen(data: bytes, source: str, max_bytes: int = MAX_BYTES, max_rows: int = MAX_ROWS) -> str:
    """The file's text, or ``SubmissionError`` for a file no parser should be handed: too big,
    not UTF-8, control characters, or cells that a spreadsheet would run as formulas."""
    if len(data) > max_bytes:
        raise SubmissionError(f"{source}: {len(data)} bytes, more than the {max_bytes} allowed")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise SubmissionError(
            f"{source}:{line}: not UTF-8 ({e.reason} at byte {e.start})"
        ) from None
    if text.startswith("\ufeff"):
        raise SubmissionError(f"{source}:1: starts with a byte-order mark; save as plain UTF-8")
    errors = []
    lines = text.split("\n")
    for n, line in enumerate(lines, start=1):
        line = line.removesuffix("\r")  # CRLF line ends are fine; a CR elsewhere is not
        bad = sorted({c for c in line if ord(c) < 32 or 127 <= ord(c) < 160})
        if bad:
            shown = ", ".join(f"U+{ord(c):04X}" for c in bad)
            errors.append(f"{source}:{n}: control character(s) {shown}")
    reader = csv.reader(io.StringIO(text))
    try:
        for record in reader:
            n = reader.line_num
            for cell in record:
                if "\n" in cell or "\r" in cell:
                    errors.append(f"{source}:{n}: a cell holds a line break")
                cell = cell.strip()
                if cell.startswith(FORMULA_START) and not _plain_number(cell):
                    errors.append(
                        f"{source}:{n}: cell {cell[:40]!r} starts with {cell[0]!r}, as a "
                        "spreadsheet formula would"
                    )
    except csv.Error as e:
        errors.append(f"{source}:{reader.line_num}: not CSV: {e}")
    if sum(1 for line in lines[1:] if line.strip()) > max_rows:
        errors.append(f"{source}: more than {max_rows} rows")
    if errors:
        raise SubmissionError("\n".join(errors))
    return text


def _plain_number(cell: str) -> bool:
    try:
        return math.isfinite(float(cell))
    except ValueError:
        return False


def read_board(board: str | Path = BOARD, envs: Mapping[str, EnvSpec] = ENVS) -> list[dict]:
    """The board's rows (typed), checked as a submission is (``load``); an empty board has none."""
    path = Path(board) / BOARD_FILE
    if not path.exists():
        return []
    return read_file(path, envs, board=True)


def _entry(row: Mapping) -> tuple[str, ...]:
    """What the board holds once: a policy (with its checkpoint: two checkpoints of one policy,
    such as a CrossFormer and a single-robot baseline, are two entries) on an env under a
    protocol, localised by the ground truth or by the policy (ViNT's both ways), at a latency."""
    keys = ("policy", "checkpoint", "env_id", "protocol", "localizer", "latency")
    return tuple(row.get(k) or "" for k in keys)


def current_fingerprint(row: Mapping, envs: Mapping[str, EnvSpec] = ENVS) -> str:
    """Today's fingerprint of a row's (protocol, env, image size, version)."""
    from crossformer_bench.evaluation.fingerprint import row_fingerprint

    return row_fingerprint(
        row["protocol"], row["env_id"], row["image_size"], row["benchmark_version"], envs
    )


def is_stale(row: Mapping, envs: Mapping[str, EnvSpec] = ENVS) -> bool:
    """A row whose episodes are not today's: no fingerprint, or another than today's."""
    return row.get("fingerprint") != current_fingerprint(row, envs)


def add(
    path: str | Path,
    board: str | Path = BOARD,
    envs: Mapping[str, EnvSpec] = ENVS,
    replace: bool = False,
    stale: bool = False,
) -> int:
    """Validate submission file ``path`` and append its rows to the board; returns the count.

    Refused (``SubmissionError`` naming the line) when the file is hostile or malformed (see
    ``load``), or when a row repeats an entry (``_entry``) already on the board or reuses a
    submission name, or when the board would grow past its limits. ``replace`` first drops the
    board's rows of the file's entries instead (a rerun of a reference policy after an env
    changed; a rerun of some of a submission's rows keeps its name, as long as its policy and
    checkpoint are the same). A row whose fingerprint is not today's for its protocol, env and
    image size (an env's ranges or scene changed since it was recorded, or it has none) is
    refused unless ``stale`` keeps it, marked stale by ``show`` and ``report``.
    The board is written through a temp file and a rename, so it is never half written, and left
    byte-identical on any refusal."""
    path = Path(path)
    rows = read_file(path, envs)
    existing = read_board(board, envs)
    if replace:
        mine = {_entry(r) for r in rows}
        existing = [r for r in existing if _entry(r) not in mine]
    taken = {_entry(r): r["submission"] for r in existing}
    ours = {(r["submission"], r["policy"], r["checkpoint"]) for r in rows} if replace else set()
    names = {
        r["submission"]
        for r in existing
        if (r["submission"], r["policy"], r["checkpoint"]) not in ours
    }
    errors, seen = [], {}
    for row in rows:
        line = row["line"]
        key = _entry(row)
        if not stale and is_stale(row, envs):
            errors.append(
                f"{path}:{line}: fingerprint {row['fingerprint'] or '(none)'} of {row['env_id']} "
                f"is not today's {current_fingerprint(row, envs)}: its episodes were recorded on "
                "another version of the env or protocol (rerun it, or pass --stale to keep it "
                "marked stale)"
            )
        if key in taken:
            policy, checkpoint, env_id, protocol, localizer, latency = key
            of = f" of checkpoint {checkpoint!r}" if checkpoint else ""
            by = f" with localizer {localizer!r}" if localizer else ""
            by += f" at {latency} ms latency" if latency else ""
            errors.append(
                f"{path}:{line}: the board already has policy {policy!r}{of} on {env_id} under "
                f"protocol {protocol!r}{by} (submission {taken[key]!r})"
            )
        elif key in seen:
            errors.append(
                f"{path}:{line}: repeats policy, checkpoint, env, protocol and localizer of line "
                f"{seen[key]}"
            )
        if row["submission"] in names:
            errors.append(f"{path}:{line}: submission name {row['submission']!r} is taken")
        seen.setdefault(key, line)
    if errors:
        raise SubmissionError("\n".join(errors))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in [*existing, *rows]:
        writer.writerow({c: "" if r[c] is None else str(r[c]) for c in COLUMNS})
    target = Path(board) / BOARD_FILE
    try:  # the board as show will read it: never write one it refuses
        load(buf.getvalue().encode("utf-8"), str(target), envs, board=True)
    except SubmissionError as e:
        raise SubmissionError(f"{path}: the board would not read back: {e}") from None
    Path(board).mkdir(parents=True, exist_ok=True)
    atomic_write(target, buf.getvalue())
    return len(rows)


def standings(rows: Sequence[dict], envs: Mapping[str, EnvSpec] = ENVS) -> list[dict[str, Any]]:
    """One entry per submission: its per-embodiment averages (pooled over trials), the overall
    average (the mean of the embodiment scores, as the paper reports) and how many of the paper's
    rows it covers. Submissions over all the paper's rows rank first, best first; a partial one
    ranks after them (more rows first, then by average), since its mean does not compare."""
    from crossformer_bench.evaluation.results import embodiment_averages, overall_average

    by_sub: dict[str, list[dict]] = {}
    for r in rows:
        by_sub.setdefault(r["submission"], []).append(r)
    out = []
    for name, sub in by_sub.items():
        paper_rows, paper_total = paper_coverage({r["env_id"] for r in sub})
        results = [
            TaskResult(envs[r["env_id"]], r["trials"], r["score"], None, 0, 0, 0) for r in sub
        ]
        out.append(
            {
                "submission": name,
                "policy": sub[0]["policy"],
                "localizer": sub[0].get("localizer", ""),
                "protocol": sub[0]["protocol"],
                "tasks": len(sub),
                "paper_rows": paper_rows,
                "paper_total": paper_total,
                "overall": overall_average(results).score,
                "embodiments": {e: a.score for e, a in embodiment_averages(results).items()},
                "latency": sub[0].get("latency", ""),
                "stale": sum(is_stale(r, envs) for r in sub),
            }
        )
    return sorted(out, key=lambda s: (-s["paper_rows"], -s["overall"]))


def _score_cell(value: float) -> str:
    """Three decimals, never '-0.000' (a score a hair below zero from the Go1 metric's rounding)."""
    return f"{round(value, 3) + 0.0:.3f}"


def _average_cell(entry: Mapping[str, Any]) -> str:
    """The overall average, marked 'K of N paper rows' when the submission covers only part."""
    cell = _score_cell(entry["overall"])
    if entry["paper_rows"] < entry["paper_total"]:
        cell += f" ({entry['paper_rows']} of {entry['paper_total']} paper rows)"
    return cell


def _policy_cell(entry: Mapping[str, Any]) -> str:
    """The policy, marked where it navigated by its own localizer rather than the ground truth,
    ran with latency in the loop, or has rows whose fingerprint is not today's."""
    cell = entry["policy"] + (" (own localizer)" if entry["localizer"] else "")
    if entry.get("latency"):
        latency = entry["latency"]
        cell += f" ({latency if latency == 'measured' else latency + ' ms'} latency)"
    if entry.get("stale"):
        cell += f" (stale: {entry['stale']} of {entry['tasks']} rows)"
    return cell


def render_board(rows: Sequence[dict], fmt: str = "md", envs: Mapping[str, EnvSpec] = ENVS) -> str:
    """The standings as a markdown table or CSV (embodiment columns in the spec's order)."""
    if fmt not in ("md", "csv"):
        raise ValueError(f"format must be 'md' or 'csv', got {fmt!r}")
    table = standings(rows, envs)
    embodiments = list(dict.fromkeys(s.embodiment for s in envs.values()))
    present = [e for e in embodiments if any(e in s["embodiments"] for s in table)]
    head = ["rank", "submission", "policy", "protocol", "tasks", "average", *present]
    body = [
        [str(i), s["submission"], _policy_cell(s), s["protocol"], str(s["tasks"]),
         _average_cell(s), *(_score_cell(s["embodiments"][e]) if e in s["embodiments"] else ""
                             for e in present)]
        for i, s in enumerate(table, start=1)
    ]  # fmt: skip
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerows([head, *body])
        return buf.getvalue()
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines) + "\n"
