"""``run_evaluation``: evaluate a policy on a suite and write every output, as ``evaluate`` does.

The ``crossformer-bench evaluate`` and ``references`` commands call it; so can Python users. It
checks the arguments (policy, checkpoint, server, image size, execution, latency, suite), runs
the episodes (``runner.evaluate``, resuming a run already in ``out``) and writes results.md,
results.png and, when the trial counts meet a board protocol, submission.csv.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from crossformer_bench import leaderboard
from crossformer_bench.evaluation.protocol import PROTOCOLS
from crossformer_bench.evaluation.results import (
    REFERENCE_POLICIES,
    TaskResult,
    plot_results,
    reference_scores,
    render_markdown,
    summarize,
)
from crossformer_bench.evaluation.runner import RunConfig, evaluate, parse_latency, plan
from crossformer_bench.fileio import atomic_write
from crossformer_bench.parallel import check_backend
from crossformer_bench.policies import PolicyLoadError, PolicyUnavailable, resolve_policy
from crossformer_bench.policies.config_checks import execution_text, parse_execution
from crossformer_bench.spec import ENVS, SUITES, EnvSpec, suite_env_specs

# notify(head, detail): a note for the user; a non-empty head is a warning's lead words.
Notify = Callable[[str, str], None]
# track(description) opens a context giving progress(done, total) while the episodes run.
Track = Callable[[str], AbstractContextManager[Callable[[int, int], None] | None]]


class EvaluationError(ValueError):
    """An argument ``run_evaluation`` refuses before any episode runs; ``option`` is the CLI
    option it came from (for the error's hint)."""

    def __init__(self, message: str, option: str | None = None):
        super().__init__(message)
        self.option = option


class NothingToEvaluate(EvaluationError):
    """The suite holds no built env."""


@dataclass
class EvaluationResult:
    """What ``run_evaluation`` wrote: the run folder, its episodes and per-row results."""

    out: Path
    config: RunConfig
    episodes: list[dict[str, Any]]
    results: list[TaskResult]
    table: str  # results.md's text
    missing: list[str] = field(default_factory=list)  # suite envs not built, skipped
    submission: Path | None = None  # submission.csv, when the protocol and trials allow one


def listed(names) -> str:
    """``names`` one a line, for an error's list of valid values."""
    return "\n  " + "\n  ".join(names)


def _quiet(head: str, detail: str) -> None:
    pass


def _untracked(description: str) -> AbstractContextManager[None]:
    return nullcontext(None)


def parameters(factory) -> dict[str, inspect.Parameter]:
    """A policy factory's keyword parameters (none known for a builtin or C factory)."""
    try:
        return dict(inspect.signature(factory).parameters)
    except (TypeError, ValueError):  # a builtin or C factory: let it take what it takes
        return {}


def resolve_suite(values: Sequence[str]) -> tuple[list[EnvSpec], list[str]]:
    """The built envs to run and the ids of the spec envs left out because they are not built."""
    for name in SUITES:
        if name in values:
            if len(values) > 1:
                raise EvaluationError(f"{name!r} names a whole suite; give it alone", "--suite")
            rows = suite_env_specs(name)
            return [s for s in rows if s.registered], [s.id for s in rows if not s.registered]
    specs: list[EnvSpec] = []
    for v in dict.fromkeys(values):
        if v == "extended":
            raise EvaluationError(
                "'extended' is a protocol: use --suite paper --protocol extended", "--suite"
            )
        if v not in ENVS:
            raise EvaluationError(
                f"unknown env id {v!r}; valid: a suite ({', '.join(SUITES)}) or an env id:"
                f"{listed(ENVS)}",
                "--suite",
            )
        if not ENVS[v].registered:
            built = [s.id for s in ENVS.values() if s.registered]
            raise EvaluationError(f"{v} is not built yet; built envs:{listed(built)}", "--suite")
        specs.append(ENVS[v])
    return specs, []


def server_metadata(policy: str, factory, url: str | None) -> dict | None:
    """For a policy that takes a url: check one is given and the server answers; its metadata."""
    takes = parameters(factory).get("url")
    if takes is None:
        if url is not None:
            raise EvaluationError(f"policy {policy!r} takes no --url", "--url")
        return None
    if url is None:
        raise EvaluationError(
            f"policy {policy!r} needs --url ws://HOST:PORT (a `crossformer-bench serve`)", "--url"
        )
    from crossformer_bench.policies.remote import fetch_metadata

    try:
        return fetch_metadata(url)
    except (ValueError, PolicyUnavailable) as e:
        raise EvaluationError(str(e), "--url") from None


def board_references(protocol: str):
    """The reference policies' scores on ``protocol`` from the board, or none and why."""
    try:
        refs = reference_scores(leaderboard.read_board(), protocol)
    except leaderboard.SubmissionError as e:
        return {}, f"No reference columns: the board could not be read ({e})."
    if not refs:
        return {}, (
            f"No reference columns: the board has no rows of {', '.join(REFERENCE_POLICIES)} "
            f"under the {protocol} protocol (`crossformer-bench references` puts them there)."
        )
    return refs, ""


def policy_checkpoint(
    policy: str, factory, value: str | None, notify: Notify = _quiet
) -> Path | None:
    """A checkpoint argument as a folder: an existing path, else a shipped name; none given, a
    policy that needs one gets its shipped default (``crossformer_bench.checkpoints``)."""
    from crossformer_bench.checkpoints import CheckpointNotFound, resolve_checkpoint

    takes = parameters(factory).get("checkpoint")
    needed = takes is not None and takes.default is inspect.Parameter.empty
    try:
        path = resolve_checkpoint(value, policy if needed else None)
    except CheckpointNotFound as e:
        raise EvaluationError(str(e), "--checkpoint") from None
    if value is None and path is not None:
        notify("", f"--checkpoint {path.name}: {policy}'s shipped checkpoint")
    if path is None and needed:
        raise EvaluationError(
            f"policy {policy!r} needs a --checkpoint (a folder from `crossformer-bench train`, "
            "or a shipped one's name: `crossformer-bench checkpoints`); it ships none",
            "--checkpoint",
        )
    return path


def policy_image_size(factory, checkpoint: Path | None, asked: int | None) -> int:
    """The evaluation's image size: a checkpoint's training size (a policy trained at one size
    never silently sees another), else ``asked`` or 128."""
    trained_at = getattr(factory, "checkpoint_image_size", None)
    if checkpoint is None or trained_at is None:
        return asked or 128
    from crossformer_bench.policies.checkpoint import CheckpointError

    try:
        size = trained_at(checkpoint)
    except CheckpointError as e:
        raise EvaluationError(str(e), "--checkpoint") from None
    if asked is not None and asked != size:
        raise EvaluationError(
            f"{checkpoint} was trained at {size} px; evaluating it at {asked} px is refused",
            "--image-size",
        )
    return size


def run_evaluation(
    policy: str,
    suite: Sequence[str] | str | None = None,
    *,
    protocol: str = "paper",
    trials: int | None = None,
    checkpoint: str | Path | None = None,
    out: str | Path | None = None,
    workers: int = 1,
    envs_per_worker: int = 1,
    image_size: int | None = None,
    name: str | None = None,
    record: str | Path | None = None,
    url: str | None = None,
    execute: Sequence[str] | None = None,
    localizer: str = "truth",
    latency_ms: str | None = None,
    backend: str = "process",
    ray_address: str | None = None,
    notify: Notify = _quiet,
    track: Track = _untracked,
) -> EvaluationResult:
    """Evaluate ``policy`` on ``suite`` under ``protocol`` into ``out``, as ``crossformer-bench
    evaluate`` does with the same options, and return what it wrote.

    ``suite``: a suite name (``paper``, ``headroom``, ``all``, a robot's) or env ids (also
    comma-separated); default ``paper``. ``out`` defaults to ``results/<policy>-<protocol>``; a
    run already there resumes. ``notify(head, detail)`` gets the notes the CLI prints (a
    non-empty ``head`` leads a warning); ``track(description)`` a context yielding a
    ``progress(done, total)`` callback for the episodes. Raises ``EvaluationError`` for a refused
    argument (``NothingToEvaluate`` for a suite of no built env) and the runner's errors
    (``RunConfigMismatch``, ``EpisodeLogError``, ``RunLocked``, ``RayUnavailable``).
    """
    try:
        check_backend(backend)
    except ValueError as e:
        raise EvaluationError(str(e), "--backend") from None
    try:
        factory, _ = resolve_policy(policy)
    except PolicyLoadError as e:
        raise EvaluationError(str(e), "--policy") from None
    if protocol not in PROTOCOLS:
        raise EvaluationError(
            f"unknown protocol {protocol!r}; valid protocols:{listed(PROTOCOLS)}", "--protocol"
        )
    if checkpoint is not None and parameters(factory).get("checkpoint") is None:
        raise EvaluationError(f"policy {policy!r} takes no checkpoint", "--checkpoint")
    value = None if checkpoint is None else str(checkpoint)
    folder = policy_checkpoint(policy, factory, value, notify)
    metadata = server_metadata(policy, factory, url)
    served_at = (metadata or {}).get("image_size")
    if served_at is not None:  # a served checkpoint's training size: the envs must match it
        if image_size is not None and image_size != served_at:
            raise EvaluationError(
                f"the policy at {url} was trained at {served_at} px; {image_size} px is refused",
                "--image-size",
            )
        image_size = int(served_at)
    image_size = policy_image_size(factory, folder, image_size)
    try:
        heads = [execute] if isinstance(execute, str) else list(execute or [])
        execution = execution_text(parse_execution(",".join(heads))) or None
    except ValueError as e:
        raise EvaluationError(str(e), "--execute") from None
    if localizer not in ("truth", "policy"):
        raise EvaluationError(
            f"unknown localizer {localizer!r}; valid: truth, policy", "--localizer"
        )
    try:
        latency = parse_latency(latency_ms)
    except ValueError as e:
        raise EvaluationError(str(e), "--latency-ms") from None
    if localizer == "policy" and not hasattr(factory, "localizer"):
        raise EvaluationError(
            f"policy {policy!r} has no localizer (the vint policy has one)", "--localizer"
        )
    proto = PROTOCOLS[protocol]
    items = [suite] if isinstance(suite, str) else list(suite or [])
    specs, missing = resolve_suite([v for item in items for v in item.split(",") if v] or ["paper"])
    try:
        plan(specs, proto, trials)
    except ValueError as e:
        raise EvaluationError(str(e), "--trials") from None
    if missing:
        notify("Not built yet, skipped:", f" {', '.join(missing)}")
    if not specs:
        raise NothingToEvaluate("No built env in the suite: nothing to evaluate.")
    out = Path(out) if out is not None else Path("results") / f"{policy}-{protocol}"
    config = RunConfig(
        policy=policy,
        protocol=protocol,
        trials=trials,
        checkpoint=str(folder.resolve()) if folder else None,
        image_size=image_size,
        url=url,
        execution=execution,
        localizer=None if localizer == "truth" else localizer,
        latency=latency,
    )
    with track(f"{policy} / {protocol}") as progress:
        episodes = evaluate(
            specs,
            config,
            out,
            workers=workers,
            progress=progress,
            record=record,
            backend=backend,
            address=ray_address,
            envs_per_worker=envs_per_worker,
        )
    return _write_outputs(out, config, specs, missing, episodes, metadata, name, notify)


def _write_outputs(out, config, specs, missing, episodes, metadata, name, notify):
    """After the episodes: the server's metadata into run.json, results.md, results.png and the
    submission when the protocol and trial counts allow one."""
    if metadata is not None:
        run_json = out / "run.json"
        stored = json.loads(run_json.read_text())
        stored["server_metadata"] = metadata
        atomic_write(run_json, json.dumps(stored, indent=2, default=str) + "\n")
    failed = [e for e in episodes if e.get("error")]
    if failed:
        notify(
            f"{len(failed)} episodes failed on the policy's side",
            f" (score 0), e.g. {failed[0]['env_id']} seed {failed[0]['seed']}: "
            f"{failed[0]['error']}",
        )
    protocol, proto = config.protocol, PROTOCOLS[config.protocol]
    results = summarize(episodes, specs, protocol)
    references, reference_note = board_references(protocol)
    table = render_markdown(results, config, missing, references, reference_note)
    atomic_write(out / "results.md", table)
    plot_results(results, out / "results.png", f"{config.policy}: {protocol} protocol")
    unmet = [f"{r.spec.id} ({r.trials})" for r in results if not proto.accepts(r.spec, r.trials)]
    submission = None
    if not proto.leaderboard:
        notify(
            "submission.csv not written:",
            f" {protocol!r} is a tuning protocol, never on the board",
        )
    elif unmet:
        notify(
            "submission.csv not written:",
            f" trial counts do not meet protocol {protocol!r}: {', '.join(unmet)}",
        )
    else:
        from crossformer_bench.evaluation.machine import run_isa

        prints = json.loads((out / "run.json").read_text()).get("fingerprints")
        submission = leaderboard.write_submission(
            out / "submission.csv",
            results,
            config,
            name or out.name,
            ENVS,
            cpu=run_isa(out),
            fingerprints=prints,
        )
    return EvaluationResult(out, config, episodes, results, table, missing, submission)
