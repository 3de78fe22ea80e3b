"""The ``crossformer-bench`` command: list the envs, evaluate a policy, check leaderboard files."""

from __future__ import annotations

import inspect
import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markdown import Markdown
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from crossformer_bench import leaderboard
from crossformer_bench.evaluation import (
    PROTOCOLS,
    REFERENCE_POLICIES,
    RunConfig,
    evaluate,
    plot_results,
    reference_scores,
    render_markdown,
    summarize,
)
from crossformer_bench.evaluation.runner import (
    EpisodeLogError,
    RunConfigMismatch,
    RunLocked,
    parse_latency,
    plan,
)
from crossformer_bench.fileio import atomic_write
from crossformer_bench.parallel import BACKENDS, RayUnavailable, check_backend, import_ray
from crossformer_bench.policies import (
    POLICIES,
    PolicyLoadError,
    PolicyUnavailable,
    available_policies,
    resolve_policy,
)
from crossformer_bench.policies.config_checks import execution_text, parse_execution
from crossformer_bench.spec import EMBODIMENTS, ENVS, SUITES, EnvSpec, suite_env_specs

app = typer.Typer(
    help="CrossFormer's evaluation, rebuilt in MuJoCo: list the envs, evaluate a policy.",
    no_args_is_help=True,
    add_completion=False,
)
leaderboard_app = typer.Typer(
    help="Check leaderboard submissions, add them to the board, show it.", no_args_is_help=True
)
app.add_typer(leaderboard_app, name="leaderboard")
# Piped output (CI logs, files) gets a wide console so tables keep whole ids and words.
console = Console(width=None if sys.stdout.isatty() else 160)
err_console = Console(stderr=True, width=None if sys.stderr.isatty() else 160)


@app.command("list")
def list_envs() -> None:
    """List every env of the benchmark, built or not, and the policies."""
    table = Table(title="crossformer-bench envs")
    table.add_column("env id", no_wrap=True)
    for col in ("embodiment", "head", "task modality", "paper trials", "metric", "built"):
        table.add_column(col, no_wrap=True)
    for s in ENVS.values():
        table.add_row(
            s.id,
            s.embodiment + (" (zero-shot)" if EMBODIMENTS[s.embodiment].zero_shot else ""),
            s.head,
            s.modality,
            f"{s.paper_trials} {s.trial_unit}" + (" (headroom)" if s.beside_paper else "")
            if s.evaluated
            else "data only",
            s.metric,
            "yes" if s.registered else "no",
        )
    console.print(table)
    policies = Table(title="policies (--policy NAME, or --policy package.module:Factory)")
    policies.add_column("name", no_wrap=True)
    policies.add_column("from", no_wrap=True)
    policies.add_column("what it is")
    for name, (factory, origin) in available_policies().items():
        doc = (factory.__doc__ or "").strip().splitlines() if factory else []
        policies.add_row(name, origin if factory else "[red]broken[/]", doc[0] if doc else origin)
    console.print(policies)


@app.command("checkpoints")
def checkpoints_cmd(
    board: Annotated[
        Path | None, typer.Option(help="The board folder; default the project's leaderboard/.")
    ] = None,
) -> None:
    """List the shipped checkpoints: `--checkpoint NAME` loads one, wherever the package is
    installed; a learned policy's default is marked."""
    from crossformer_bench import checkpoints as shipped
    from crossformer_bench.leaderboard import BOARD, BOARD_FILE, SubmissionError

    board_file = (board or BOARD) / BOARD_FILE
    try:
        scores = shipped.board_scores(board)
    except SubmissionError as e:
        scores, note = None, f"No board scores: {board_file} does not read ({e})."
    else:
        note = f"Board scores (overall average of the rows) from {board_file}."
        if scores is None:
            note = f"No board scores: no {board_file}" + (
                "" if board else " (a wheel install has no leaderboard/: --board DIR reads one)"
            )
    table = Table(title="shipped checkpoints (--checkpoint NAME)")
    for col in ("name", "policy", "config", "parameters", "data", "training", "board"):
        table.add_column(col, no_wrap=col != "board")
    for c in shipped.shipped_checkpoints().values():
        try:
            default = shipped.default_checkpoint(c.policy)
        except shipped.CheckpointNotFound:
            default = None
        data = c.meta.get("mixture", "")
        if len(c.datasets) > 1:
            data += f" ({len(c.datasets)} datasets)"
        minutes = round(c.meta.get("train_wall_s", 0) / 60)
        table.add_row(
            c.name,
            c.policy + (" (default)" if default and default.name == c.name else ""),
            c.config,
            f"{c.parameters() / 1e6:.2f}M",
            data,
            (f"{minutes // 60} h {minutes % 60} min" if minutes >= 60 else f"{minutes} min")
            + f", {c.meta.get('step', '?')} steps",
            "\n".join((scores or {}).get(c.name, [])) or ("none" if scores is not None else "-"),
        )
    console.print(table)
    console.print(note)


# The evaluate and generate commands' worker backend (crossformer_bench/parallel.py).
BackendOption = Annotated[
    str,
    typer.Option(
        help="Where the workers run: process (processes on this machine) or ray (Ray tasks on a "
        "local Ray, or on the cluster at --ray-address; see docs/RAY.md)."
    ),
]
RayAddressOption = Annotated[
    str | None,
    typer.Option(
        help="--backend ray: the cluster's HOST:PORT (e.g. HEAD:6379); default $RAY_ADDRESS, else "
        "a local Ray started for the run."
    ),
]


CHECKPOINT_HELP = (
    "Checkpoint the policy loads: a folder, or a shipped checkpoint's name (an existing path "
    "wins; see `crossformer-bench checkpoints`). Default: the policy's shipped one, if any."
)


def _valid(names) -> str:
    return "\n  " + "\n  ".join(names)


def _resolve_suite(values: list[str]) -> tuple[list[EnvSpec], list[str]]:
    """The built envs to run and the ids of the spec envs left out because they are not built."""
    for name in SUITES:
        if name in values:
            if len(values) > 1:
                raise typer.BadParameter(
                    f"{name!r} names a whole suite; give it alone", param_hint="--suite"
                )
            rows = suite_env_specs(name)
            return [s for s in rows if s.registered], [s.id for s in rows if not s.registered]
    specs: list[EnvSpec] = []
    for v in dict.fromkeys(values):
        if v == "extended":
            raise typer.BadParameter(
                "'extended' is a protocol: use --suite paper --protocol extended",
                param_hint="--suite",
            )
        if v not in ENVS:
            raise typer.BadParameter(
                f"unknown env id {v!r}; valid: a suite ({', '.join(SUITES)}) or an env id:"
                f"{_valid(ENVS)}",
                param_hint="--suite",
            )
        if not ENVS[v].registered:
            built = [s.id for s in ENVS.values() if s.registered]
            raise typer.BadParameter(
                f"{v} is not built yet; built envs:{_valid(built)}", param_hint="--suite"
            )
        specs.append(ENVS[v])
    return specs, []


def _server_metadata(policy: str, factory, url: str | None) -> dict | None:
    """For a policy that takes a url: check one is given and the server answers; its metadata."""
    takes = _parameters(factory).get("url")
    if takes is None:
        if url is not None:
            raise typer.BadParameter(f"policy {policy!r} takes no --url", param_hint="--url")
        return None
    if url is None:
        raise typer.BadParameter(
            f"policy {policy!r} needs --url ws://HOST:PORT (a `crossformer-bench serve`)",
            param_hint="--url",
        )
    from crossformer_bench.policies.remote import fetch_metadata

    try:
        return fetch_metadata(url)
    except (ValueError, PolicyUnavailable) as e:
        raise typer.BadParameter(str(e), param_hint="--url") from None


def _board_references(protocol: str):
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


@app.command("evaluate")
def evaluate_cmd(
    policy: Annotated[
        str,
        typer.Option(
            help=f"{', '.join(POLICIES)}, an installed plugin, or package.module:Factory."
        ),
    ],
    suite: Annotated[
        list[str] | None,
        typer.Option(
            help="'paper' (the paper's table: its 13 rows; the built ones run, the missing ones "
            "are listed), 'headroom' (the harder rows added beside it), 'all' (both) or env ids "
            "(see `crossformer-bench list`): --suite ID1 ID2, --suite ID1,ID2 or --suite ID1 "
            "--suite ID2.",
        ),
    ] = None,
    protocol: Annotated[
        str, typer.Option(help=f"Evaluation protocol: {', '.join(PROTOCOLS)}.")
    ] = "paper",
    trials: Annotated[
        int | None,
        typer.Option(min=1, help="Trials per env, overriding the protocol's count."),
    ] = None,
    checkpoint: Annotated[str | None, typer.Option(help=CHECKPOINT_HELP)] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Output folder; default results/<policy>-<protocol>. Reruns resume."),
    ] = None,
    workers: Annotated[
        int, typer.Option(min=1, help="Parallel workers (processes, or Ray tasks in flight).")
    ] = 1,
    envs_per_worker: Annotated[
        int,
        typer.Option(
            min=1,
            help="Episodes of one env each worker runs side by side, with one batched policy "
            "call a step (learned policies: one forward pass); the same episodes as 1.",
        ),
    ] = 1,
    image_size: Annotated[
        int | None,
        typer.Option(
            min=8,
            help="Camera image size (pixels); default 128, or the size a --checkpoint was "
            "trained at (another size is refused).",
        ),
    ] = None,
    name: Annotated[
        str | None, typer.Option(help="Submission name in submission.csv; default the --out name.")
    ] = None,
    record: Annotated[
        Path | None,
        typer.Option(help="Write a rerun recording (.rrd) of each episode into this folder."),
    ] = None,
    url: Annotated[
        str | None,
        typer.Option(help="--policy remote: the policy server, ws://HOST:PORT."),
    ] = None,
    execute: Annotated[
        list[str] | None,
        typer.Option(
            help="How a learned policy's chunks run, per head, instead of its config's: "
            "HEAD=N (the first N actions of each chunk), HEAD=all or HEAD=ensemble "
            "(repeatable or comma-separated, e.g. --execute nav=2). Recorded in run.json.",
        ),
    ] = None,
    localizer: Annotated[
        str,
        typer.Option(
            help="Navigation envs' localizer: truth (the robot's pose) or policy (the policy's "
            "own, e.g. the vint policy's distance head). The metric is ground truth either way.",
        ),
    ] = "truth",
    latency_ms: Annotated[
        str | None,
        typer.Option(
            help="Inference latency in the loop: the env keeps stepping (the rest of the last "
            "chunk) for this many ms of each query, at the row's control rate; 'measured' takes "
            "each forward pass's own time. Recorded in run.json.",
        ),
    ] = None,
    backend: BackendOption = "process",
    ray_address: RayAddressOption = None,
    env_ids: Annotated[
        list[str] | None,
        typer.Argument(
            help="More env ids, as --suite takes them, so `--suite ID1 ID2 ...` works too.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Evaluate a policy; writes episodes.jsonl, results.md, results.png and submission.csv."""
    _check_backend(backend, ray_address)
    try:
        factory, _ = resolve_policy(policy)
    except PolicyLoadError as e:
        raise typer.BadParameter(str(e), param_hint="--policy") from None
    if protocol not in PROTOCOLS:
        raise typer.BadParameter(
            f"unknown protocol {protocol!r}; valid protocols:{_valid(PROTOCOLS)}",
            param_hint="--protocol",
        )
    takes = _parameters(factory).get("checkpoint")
    if checkpoint is not None and takes is None:
        raise typer.BadParameter(
            f"policy {policy!r} takes no checkpoint", param_hint="--checkpoint"
        )
    checkpoint = _checkpoint(policy, factory, checkpoint)
    server_metadata = _server_metadata(policy, factory, url)
    served_at = (server_metadata or {}).get("image_size")
    if served_at is not None:  # a served checkpoint's training size: the envs must match it
        if image_size is not None and image_size != served_at:
            raise typer.BadParameter(
                f"the policy at {url} was trained at {served_at} px; {image_size} px is refused",
                param_hint="--image-size",
            )
        image_size = int(served_at)
    image_size = _image_size(factory, checkpoint, image_size)
    try:
        execution = execution_text(parse_execution(",".join(execute or []))) or None
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--execute") from None
    if localizer not in ("truth", "policy"):
        raise typer.BadParameter(
            f"unknown localizer {localizer!r}; valid: truth, policy", param_hint="--localizer"
        )
    try:
        latency = parse_latency(latency_ms)
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--latency-ms") from None
    if localizer == "policy" and not hasattr(factory, "localizer"):
        raise typer.BadParameter(
            f"policy {policy!r} has no localizer (the vint policy has one)",
            param_hint="--localizer",
        )
    proto = PROTOCOLS[protocol]
    wanted = [v for item in (suite or []) + (env_ids or []) for v in item.split(",") if v]
    specs, missing = _resolve_suite(wanted or ["paper"])
    try:
        plan(specs, proto, trials)
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--trials") from None
    if missing:
        err_console.print(f"[yellow]Not built yet, skipped:[/] {', '.join(missing)}")
    if not specs:
        err_console.print("[red]No built env in the suite: nothing to evaluate.[/]")
        raise typer.Exit(1)
    out = out or Path("results") / f"{policy}-{protocol}"
    config = RunConfig(
        policy=policy,
        protocol=protocol,
        trials=trials,
        checkpoint=str(checkpoint.resolve()) if checkpoint else None,
        image_size=image_size,
        url=url,
        execution=execution,
        localizer=None if localizer == "truth" else localizer,
        latency=latency,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=err_console) as bar:
        task = bar.add_task(f"{policy} / {protocol}", total=None)
        try:
            episodes = evaluate(
                specs,
                config,
                out,
                workers=workers,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
                record=record,
                backend=backend,
                address=ray_address,
                envs_per_worker=envs_per_worker,
            )
        except (RunConfigMismatch, EpisodeLogError, RunLocked, RayUnavailable) as e:
            err_console.print(f"[red]error:[/] {e}")
            raise typer.Exit(1) from None

    if server_metadata is not None:
        run_json = out / "run.json"
        stored = json.loads(run_json.read_text())
        stored["server_metadata"] = server_metadata
        atomic_write(run_json, json.dumps(stored, indent=2, default=str) + "\n")
    failed = [e for e in episodes if e.get("error")]
    if failed:
        err_console.print(
            f"[yellow]{len(failed)} episodes failed on the policy's side[/] (score 0), e.g. "
            f"{failed[0]['env_id']} seed {failed[0]['seed']}: {failed[0]['error']}"
        )
    results = summarize(episodes, specs, protocol)
    references, reference_note = _board_references(protocol)
    table = render_markdown(results, config, missing, references, reference_note)
    atomic_write(out / "results.md", table)
    plot_results(results, out / "results.png", f"{policy}: {protocol} protocol")
    unmet = [f"{r.spec.id} ({r.trials})" for r in results if not proto.accepts(r.spec, r.trials)]
    submit = proto.leaderboard and not unmet
    if not proto.leaderboard:
        err_console.print(
            f"[yellow]submission.csv not written:[/] {protocol!r} is a tuning protocol, "
            "never on the board"
        )
    elif unmet:
        err_console.print(
            f"[yellow]submission.csv not written:[/] trial counts do not meet protocol "
            f"{protocol!r}: {', '.join(unmet)}"
        )
    else:
        from crossformer_bench.evaluation.machine import run_isa

        prints = json.loads((out / "run.json").read_text()).get("fingerprints")
        leaderboard.write_submission(
            out / "submission.csv",
            results,
            config,
            name or out.name,
            ENVS,
            cpu=run_isa(out),
            fingerprints=prints,
        )
    console.print(Markdown(table))
    console.print(
        f"Wrote {out}/: episodes.jsonl, results.md, results.png"
        + (", submission.csv" if submit else "")
    )


def _check_backend(backend: str, ray_address: str | None) -> None:
    """A known --backend, --ray-address only with ray, and ray installed when it is asked for."""
    try:
        check_backend(backend)
    except ValueError:
        raise typer.BadParameter(
            f"unknown backend {backend!r}; valid backends:{_valid(BACKENDS)}",
            param_hint="--backend",
        ) from None
    if ray_address is not None and backend != "ray":
        raise typer.BadParameter("--ray-address is for --backend ray", param_hint="--ray-address")
    if backend == "ray":
        try:
            import_ray()
        except RayUnavailable as e:
            raise typer.BadParameter(str(e), param_hint="--backend") from None


def _parameters(factory) -> dict[str, inspect.Parameter]:
    try:
        return dict(inspect.signature(factory).parameters)
    except (TypeError, ValueError):  # a builtin or C factory: let it take what it takes
        return {}


def _checkpoint(policy: str, factory, value: str | None) -> Path | None:
    """--checkpoint as a folder: an existing path, else a shipped name; none given, a policy
    that needs one gets its shipped default (``crossformer_bench.checkpoints``)."""
    from crossformer_bench.checkpoints import CheckpointNotFound, resolve_checkpoint

    takes = _parameters(factory).get("checkpoint")
    needed = takes is not None and takes.default is inspect.Parameter.empty
    try:
        path = resolve_checkpoint(value, policy if needed else None)
    except CheckpointNotFound as e:
        raise typer.BadParameter(str(e), param_hint="--checkpoint") from None
    if value is None and path is not None:
        err_console.print(f"--checkpoint {path.name}: {policy}'s shipped checkpoint")
    if path is None and needed:
        raise typer.BadParameter(
            f"policy {policy!r} needs a --checkpoint (a folder from `crossformer-bench train`, "
            "or a shipped one's name: `crossformer-bench checkpoints`); it ships none",
            param_hint="--checkpoint",
        )
    return path


def _image_size(factory, checkpoint: Path | None, asked: int | None) -> int:
    """The evaluation's image size: a checkpoint's training size (a policy trained at one size
    never silently sees another), else ``asked`` or 128."""
    trained_at = getattr(factory, "checkpoint_image_size", None)
    if checkpoint is None or trained_at is None:
        return asked or 128
    from crossformer_bench.policies.checkpoint import CheckpointError

    try:
        size = trained_at(checkpoint)
    except CheckpointError as e:
        raise typer.BadParameter(str(e), param_hint="--checkpoint") from None
    if asked is not None and asked != size:
        raise typer.BadParameter(
            f"{checkpoint} was trained at {size} px; evaluating it at {asked} px is refused",
            param_hint="--image-size",
        )
    return size


@app.command("train-expert")
def train_expert_cmd(
    robot: Annotated[
        str,
        typer.Argument(help="Which RL expert: go1 (the flat row), go1-robust (its robust row)."),
    ],
    minutes: Annotated[float, typer.Option(min=0.1, help="Wall-clock training time.")] = 20.0,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Run folder (checkpoints, learning curve); default runs/<expert>_expert."
        ),
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue the run in --out.")] = False,
    n_envs: Annotated[int, typer.Option(min=1, help="Parallel (DummyVecEnv) envs.")] = 8,
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    ship: Annotated[
        bool,
        typer.Option(
            help="Afterwards copy the policy into its assets/ folder and record its reference "
            "rewards (reference.json) on the paper seed."
        ),
    ] = False,
) -> None:
    """Train an RL expert with stable-baselines3 PPO (the Go1 walking experts)."""
    from crossformer_bench.envs.go1 import train as go1_train

    if robot not in go1_train.RECIPES:
        raise typer.BadParameter(
            f"unknown expert {robot!r}; valid:{_valid(go1_train.RECIPES)}", param_hint="ROBOT"
        )
    run = go1_train.train(
        minutes=minutes, out=out, resume=resume, n_envs=n_envs, seed=seed, recipe=robot
    )
    console.print(f"Wrote {run}/: latest.zip, vecnormalize.json, learning_curve.csv/.png")
    if ship:
        dest = go1_train.ship(run, recipe=robot)
        console.print(f"Shipped the expert to {dest}/")


@app.command("train")
def train_cmd(
    data: Annotated[
        Path,
        typer.Option(
            exists=True,
            help="A mixture folder (from `generate`); LeRobot v3 datasets there (or the folder "
            "itself one) join it, converted once (docs/FORMATS.md).",
        ),
    ],
    out: Annotated[Path, typer.Option(help="Run folder (checkpoints, logs, learning curve).")],
    policy: Annotated[
        str,
        typer.Option(
            help="Trainable policy: crossformer, mlp, convbc, act, vint or aligned (`configs` "
            "lists)."
        ),
    ] = "crossformer",
    config: Annotated[
        str, typer.Option(help="Model config (see `crossformer-bench configs`).")
    ] = "cpu",
    mixture: Annotated[
        str, typer.Option(help="crossformer_paper, uniform, head:<head> or single:<dataset>.")
    ] = "crossformer_paper",
    steps: Annotated[int, typer.Option(min=1, help="Total optimizer steps.")] = 20000,
    batch_size: Annotated[int, typer.Option(min=1)] = 32,
    lr: Annotated[float, typer.Option(min=0.0, help="Peak learning rate.")] = 3e-4,
    warmup: Annotated[int, typer.Option(min=0, help="Linear warmup steps.")] = 1000,
    schedule: Annotated[
        str, typer.Option(help="After warmup: rsqrt (the paper's decay) or constant.")
    ] = "rsqrt",
    layout: Annotated[
        str, typer.Option(help="per_head (one head a batch) or padded (every group a sample).")
    ] = "per_head",
    val_every: Annotated[
        int, typer.Option(min=1, help="Validate (and keep the best) every N steps.")
    ] = 500,
    checkpoint_minutes: Annotated[
        float, typer.Option(min=0.1, help="Save the training state this often.")
    ] = 5.0,
    workers: Annotated[int, typer.Option(min=0, help="DataLoader worker processes.")] = 1,
    seed: Annotated[int, typer.Option(help="Training seed.")] = 0,
    device: Annotated[str, typer.Option(help="auto (CUDA if present), cpu or cuda.")] = "auto",
    resume: Annotated[bool, typer.Option(help="Continue the run in --out from last/.")] = False,
    max_minutes: Annotated[
        float | None,
        typer.Option(min=0.01, help="Stop (validated) after this much training wall time."),
    ] = None,
    init_from: Annotated[
        Path | None,
        typer.Option(help="Start from this checkpoint's weights (same config), new optimizer."),
    ] = None,
    continue_from: Annotated[
        Path | None,
        typer.Option(
            exists=True,
            help="Go on from a committed copy of a run's continue/ folder (another machine): "
            "same arguments, its step, schedule and curve; a new --out.",
        ),
    ] = None,
    augment: Annotated[
        str,
        typer.Option(
            help="Image augmentation: crop (random resized crop, colour jitter), shift (whole "
            "pixels, up to 4) or none."
        ),
    ] = "crop",
    task_conditioning: Annotated[
        str,
        typer.Option(
            help="hindsight (the paper's: a future frame as the goal, language masked in half "
            "the samples) or protocol (each episode as its row's evaluation conditions it)."
        ),
    ] = "hindsight",
    weight_decay: Annotated[
        float, typer.Option(min=0.0, help="AdamW weight decay (not on norms and biases).")
    ] = 0.1,
    select_trials: Annotated[
        int | None,
        typer.Option(
            min=2,
            help="Keep a checkpoint at every validation and ship as best/ the one of the highest "
            "success on this many dev-protocol episodes a row (not the lowest validation MSE).",
        ),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="Override a model config field, KEY=VALUE (repeatable; VALUE read as JSON, "
            "else as text), e.g. --set encoder.tokens=grid --set layers=3.",
        ),
    ] = None,
) -> None:
    """Train a learned policy on a data mixture (shared trainer; see docs/training/index.md)."""
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.training import TrainConfig, train

    try:
        overrides = tuple(_config_override(item) for item in set_ or ())
        cfg = TrainConfig(
            out=str(out),
            data=str(data),
            policy=policy,
            config=config,
            mixture=mixture,
            steps=steps,
            batch_size=batch_size,
            lr=lr,
            warmup=warmup,
            schedule=schedule,
            layout=layout,
            val_every=val_every,
            checkpoint_minutes=checkpoint_minutes,
            workers=workers,
            seed=seed,
            device=device,
            max_minutes=max_minutes,
            init_from=None if init_from is None else str(init_from),
            continue_from=None if continue_from is None else str(continue_from),
            model_overrides=overrides,
            select_trials=select_trials,
            augment=augment,
            task_conditioning=task_conditioning,
            weight_decay=weight_decay,
        )
        run = train(cfg, resume=resume)
    except (ValueError, FileExistsError, FileNotFoundError, DatasetError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(
        f"Wrote {run}/: best/ (the checkpoint), last/, metrics.csv, learning_curve.png, tb/"
    )


def _config_override(item: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of ``train --set``: VALUE as JSON where it parses, else as text."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ValueError(f"--set {item!r}: want KEY=VALUE, e.g. encoder.tokens=grid")
    try:
        return key, json.loads(text)
    except json.JSONDecodeError:
        return key, text


@app.command("select")
def select_cmd(
    run: Annotated[Path, typer.Argument(exists=True, help="A run folder with checkpoints/.")],
    trials: Annotated[int, typer.Option(min=2, help="Dev-protocol episodes a row.")] = 8,
    workers: Annotated[int, typer.Option(min=1, help="Parallel evaluation workers.")] = 1,
) -> None:
    """Score a run's kept checkpoints on the dev protocol; the best becomes RUN/best/."""
    from crossformer_bench.training.selection import select_checkpoint

    try:
        choice = select_checkpoint(run, trials, workers=workers, progress=console.print)
    except (ValueError, FileNotFoundError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(
        f"{run}/best/: step {choice['step']}, {choice['by']} {choice['score']} "
        f"({len(choice['rows'])} rows x {trials}; {run}/selection.csv)"
    )


@app.command("audit")
def audit_cmd(
    run: Annotated[Path, typer.Argument(exists=True, help="An evaluation run folder.")],
    episodes: Annotated[int, typer.Option(min=1, help="Recorded episodes to re-run.")] = 24,
    workers: Annotated[int, typer.Option(min=1, help="Parallel workers.")] = 1,
    envs_per_worker: Annotated[int, typer.Option(min=1, help="Episodes a worker batches.")] = 1,
    env: Annotated[
        list[str] | None, typer.Option(help="Sample only these rows (env ids; repeatable).")
    ] = None,
) -> None:
    """Re-run a sample of a recorded run's episodes here: exact matches and a paired test."""
    from crossformer_bench.evaluation.audit import audit_run
    from crossformer_bench.evaluation.runner import EpisodeLogError

    try:
        report = audit_run(
            run, episodes, workers=workers, envs_per_worker=envs_per_worker, envs=env
        )
    except (ValueError, EpisodeLogError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    table = Table(title=f"audit of {run}: {report['exact']} of {report['episodes']} exact")
    for col in ("env", "episodes", "exact", "recorded", "re-run", "paired p"):
        table.add_column(col, no_wrap=True)
    for r in report["rows"]:
        table.add_row(
            r["env_id"],
            str(r["episodes"]),
            str(r["exact"]),
            f"{r['recorded']:.2f}",
            f"{r['rerun']:.2f}",
            f"{r['p_value']:.3f}",
        )
    console.print(table)
    if report["fields_differ"]:
        counts = ", ".join(f"{k} in {n}" for k, n in sorted(report["fields_differ"].items()))
        console.print(f"Fields that differ from the record: {counts}")
    verdict = "consistent with" if report["consistent"] else "NOT consistent with"
    console.print(
        f"Scores here are {verdict} the record (paired test, alpha {report['alpha']}); "
        f"{run}/audit/audit.json"
    )


@app.command("compare")
def compare_cmd(
    runs: Annotated[
        list[str],
        typer.Argument(
            help="Two or more run folders or board entries; each is compared to the first."
        ),
    ],
    alpha: Annotated[float, typer.Option(min=0.0, max=1.0, help="Test level.")] = 0.05,
    markdown: Annotated[
        Path | None, typer.Option(help="Also write the tables as Markdown to this file.")
    ] = None,
) -> None:
    """Paired tests on the seeds the runs share: which is better per row, embodiment, overall."""
    from crossformer_bench.evaluation.compare import (
        HEADER,
        CompareError,
        compare_runs,
        comparison_rows,
        load_run,
        render_markdown,
    )

    if len(runs) < 2:
        err_console.print("[red]error:[/] compare needs at least two runs")
        raise typer.Exit(1)
    try:
        loaded = [load_run(r) for r in runs]
        results = [compare_runs(loaded[0], other, alpha=alpha) for other in loaded[1:]]
    except CompareError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    for c in results:
        table = Table(title=f"A = {c.a} vs B = {c.b} ({c.protocol}, paired, Holm over rows)")
        for col in HEADER:
            table.add_column(col, no_wrap=True)
        for row in comparison_rows(c):
            table.add_row(*row)
        console.print(table)
    if markdown is not None:
        atomic_write(markdown, "\n".join(render_markdown(c) for c in results))
        console.print(f"Wrote {markdown}")


@app.command("export")
def export_cmd(
    checkpoint: Annotated[Path, typer.Argument(help="A checkpoint folder (e.g. RUN/best).")],
    out: Annotated[Path, typer.Option(help="Where the copy goes (e.g. assets/NAME).")],
    dtype: Annotated[
        str, typer.Option(help="Weight dtype: float16 (half the size), bfloat16 or float32.")
    ] = "float16",
) -> None:
    """Copy a checkpoint with its weights stored as DTYPE, to ship it small; loading casts them
    back to the model's dtype."""
    from crossformer_bench.policies.checkpoint import CheckpointError, export_checkpoint

    try:
        path = export_checkpoint(checkpoint, out, dtype)
    except (CheckpointError, ValueError) as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
    console.print(f"Wrote {path}/ ({dtype} weights, {size:.1f} MB)")


@app.command("plan")
def plan_cmd(
    p0: Annotated[float, typer.Option("--p0", help="The baseline's success rate.")],
    delta: Annotated[float, typer.Option(help="The change in success rate to detect.")],
    paired: Annotated[
        bool, typer.Option(help="Both policies on the same seeds (McNemar's test).")
    ] = False,
    discordant: Annotated[
        float | None,
        typer.Option(
            help="Paired: the chance the two policies disagree on a seed (default |delta|, the "
            "least possible)."
        ),
    ] = None,
    power: Annotated[float, typer.Option(help="The chance of detecting delta.")] = 0.8,
    alpha: Annotated[float, typer.Option(help="Two-sided significance level.")] = 0.05,
    method: Annotated[
        str, typer.Option(help="normal (approximation) or simulation (exact test, fixed seed).")
    ] = "normal",
    simulations: Annotated[int, typer.Option(help="Simulated experiments a trial count.")] = 2000,
) -> None:
    """Trials a row needed to detect a success-rate change DELTA from P0, and the smallest change
    the extended protocol's trials detect."""
    from crossformer_bench.evaluation import planning

    extended = PROTOCOLS["extended"].min_trials
    try:
        needed = planning.trials_needed(
            p0, delta, alpha, power, paired, discordant, method, simulations
        )
        smallest = planning.detectable_delta(
            p0, extended, alpha, power, paired, discordant, method, simulations
        )
    except ValueError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    design = "paired (same seeds)" if paired else "unpaired (independent episodes)"
    if discordant is not None:
        design += f", discordant {discordant:g}"
    elif paired:
        design += f", discordant {abs(delta):g} (the least possible: |delta|)"
    console.print(f"design: {design}")
    achieved = f" (simulated power {needed.achieved_power:.3f})" if needed.achieved_power else ""
    console.print(f"method: {method}: {needed.test}")
    who = "both policies on the same seeds" if paired else "for each policy"
    console.print(
        f"needed: {needed.trials} trials a row, {who}, to detect {p0:g} -> {p0 + delta:g} with "
        f"power {power:g} at two-sided alpha {alpha:g}{achieved}"
    )
    rise = "none up to a success rate of 1" if smallest is None else f"+{smallest:.3f}"
    console.print(
        f"extended protocol ({extended} trials a row): smallest rise over {p0:g} detected with "
        f"power {power:g}: {rise}"
        + ("" if discordant is not None or not paired else " (discordant = the rise)")
    )


@app.command("configs")
def configs_cmd() -> None:
    """Each learned policy's named configs with their parameter counts."""
    import torch

    from crossformer_bench.policies import LEARNED

    table = Table(title="learned policy configs")
    for col in ("policy", "config", "parameters", "image px", "window", "layers", "width"):
        table.add_column(col, no_wrap=True)
    for learned in LEARNED.values():
        for name in learned.configs:
            cfg = learned.get_config(name)
            with torch.device("meta"):
                n = sum(p.numel() for p in learned.build_model(cfg).parameters())
            table.add_row(
                learned.name,
                name,
                f"{n / 1e6:.2f}M",
                str(cfg.image_size),
                str(cfg.window),
                _layers(cfg),
                str(
                    next(
                        getattr(cfg, f) for f in ("token_dim", "width", "hidden") if hasattr(cfg, f)
                    )
                ),
            )
    console.print(table)


def _layers(cfg) -> str:
    """A config's depth: its layers, an encoder-decoder's (ACT) as enc + dec, a conv net's as
    conv stages + MLP layers."""
    if hasattr(cfg, "layers"):
        return str(cfg.layers)
    if hasattr(cfg, "widths"):
        return f"{len(cfg.widths)} conv + {cfg.mlp_layers}"
    return f"{cfg.encoder_layers} + {cfg.decoder_layers}"


def _print_mixture(mixture, roots: dict[str, Path] | None = None) -> None:
    from crossformer_bench.data.mixture import describe

    rows, missing = describe(mixture)
    table = Table(title=f"mixture {mixture.name}: what stands in for what")
    for col in ("sim dataset", "embodiment", "stands in for", "paper weight %", "weight %"):
        table.add_column(col, no_wrap=True)
    for name, emb, paper, pw, w in rows:
        here = "" if roots is None or name in roots else " (not generated)"
        table.add_row(name + here, emb, paper, f"{pw:g}", f"{w:.2f}")
    console.print(table)
    zero_shot = [e.name for e in EMBODIMENTS.values() if e.zero_shot]
    console.print(
        f"No stand-in (weight renormalised away): {', '.join(missing)}.\n"
        f"Zero-shot, never in a mixture: {', '.join(zero_shot)}."
    )


@app.command("generate")
def generate_cmd(
    dataset: Annotated[
        str | None, typer.Argument(help="Dataset name (see `crossformer-bench data list`).")
    ] = None,
    mixture: Annotated[
        str | None,
        typer.Option(help="Generate every dataset of this mixture (e.g. crossformer_paper)."),
    ] = None,
    episodes: Annotated[
        int | None,
        typer.Option(min=1, help="Episodes per dataset; default the recipe's count for each."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="Dataset folder (a mixture: one subfolder per dataset). Reruns resume."),
    ] = None,
    workers: Annotated[
        int, typer.Option(min=1, help="Parallel workers (processes, or Ray tasks in flight).")
    ] = 1,
    noise: Annotated[float, typer.Option(min=0.0, help="Expert action-noise scale.")] = 0.1,
    image_size: Annotated[int, typer.Option(min=8, help="Stored image size (pixels).")] = 64,
    keep_failures: Annotated[
        bool, typer.Option(help="Keep failed episodes too (default: successes only).")
    ] = False,
    shard_episodes: Annotated[int, typer.Option(min=1, help="Episodes per shard file.")] = 10,
    backend: BackendOption = "process",
    ray_address: RayAddressOption = None,
) -> None:
    """Record datasets from the experts into HDF5 shards (resumable; see docs/DATASETS.md)."""
    _check_backend(backend, ray_address)
    from crossformer_bench.data.datasets import get_dataset
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.data.generate import GenerateConfig, generate
    from crossformer_bench.data.mixture import get_mixture

    if (dataset is None) == (mixture is None):
        raise typer.BadParameter("give a DATASET or --mixture, not both", param_hint="DATASET")
    try:
        if mixture is not None:
            mix = get_mixture(mixture)
            names = list(mix.weights)
            root = out or Path("data") / mixture
            targets = {n: root / n for n in names}
            _print_mixture(mix)
        else:
            names = [get_dataset(dataset).name]
            targets = {names[0]: out or Path("data") / names[0]}
    except ValueError as e:
        raise typer.BadParameter(str(e)) from None
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    summary = Table(title="generated")
    for col in ("dataset", "episodes", "frames", "success rate", "folder"):
        summary.add_column(col, no_wrap=True)
    with Progress(*columns, console=err_console) as bar:
        for name, folder in targets.items():
            n = episodes or get_dataset(name).episodes
            cfg = GenerateConfig(
                name,
                n,
                noise=noise,
                image_size=image_size,
                keep_failures=keep_failures,
                shard_episodes=shard_episodes,
            )
            task = bar.add_task(name, total=n)
            try:
                m = generate(
                    cfg,
                    folder,
                    workers=workers,
                    progress=lambda done, total, t=task: bar.update(t, completed=done, total=total),
                    backend=backend,
                    address=ray_address,
                )
            except (DatasetError, RayUnavailable) as e:
                err_console.print(f"[red]error:[/] {e}")
                raise typer.Exit(1) from None
            rate = m["success_rate"]
            summary.add_row(
                name,
                str(m["episodes"]),
                str(m["frames"]),
                f"{rate:.2f}" if rate else "-",
                str(folder),
            )
    console.print(summary)


@app.command("export-data")
def export_data_cmd(
    data: Annotated[
        Path, typer.Argument(help="A dataset folder or a mixture folder (generate's).")
    ],
    out: Annotated[
        Path,
        typer.Option(
            help="The new folder (missing or empty; a mixture: one "
            "subfolder per dataset and mixture.json)."
        ),
    ],
    format_: Annotated[
        str,
        typer.Option(
            "--format", help="lerobot (LeRobot dataset v3) or rlds (TFDS folders; the rlds extra)."
        ),
    ] = "lerobot",
    mixture: Annotated[
        str, typer.Option(help="A mixture folder: export this mixture's datasets and weights.")
    ] = "crossformer_paper",
    images: Annotated[
        str, typer.Option(help="lerobot: video (an MP4 per camera) or parquet (PNG frames).")
    ] = "video",
    codec: Annotated[
        str, typer.Option(help="libsvtav1 (AV1, LeRobot's default) or libx264 (H.264).")
    ] = "libsvtav1",
    crf: Annotated[int, typer.Option(min=0, max=63, help="Video quality: lower is better.")] = 30,
    encoder_threads: Annotated[
        int | None, typer.Option(min=1, help="Threads per video encoder (default: the codec's).")
    ] = None,
) -> None:
    """Export datasets to LeRobot v3 or RLDS, for other training stacks (docs/FORMATS.md)."""
    from crossformer_bench.data.format import DatasetError
    from crossformer_bench.data.lerobot import ExportConfig, export_data

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    try:
        config = ExportConfig(images=images, codec=codec, crf=crf, encoder_threads=encoder_threads)
        with Progress(*columns, TimeRemainingColumn(), console=err_console) as bar:
            tasks: dict[str, Any] = {}

            def progress(name: str, done: int, total: int) -> None:
                if name not in tasks:
                    tasks[name] = bar.add_task(name, total=total)
                bar.update(tasks[name], completed=done, total=total)

            written = export_data(data, out, format_, mixture, config, progress)
    except (ValueError, OSError, ImportError, DatasetError) as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    table = Table(title=f"exported ({format_})")
    for col in ("dataset", "episodes", "frames", "folder"):
        table.add_column(col, no_wrap=True)
    for name, summary in written.items():
        table.add_row(
            name, str(summary["episodes"]), str(summary["frames"]), str(summary["folder"])
        )
    console.print(table)


data_app = typer.Typer(help="Inspect generated datasets.", no_args_is_help=True)
app.add_typer(data_app, name="data")


@data_app.command("list")
def data_list_cmd() -> None:
    """The datasets that can be generated, and the crossformer_paper mixture's weights."""
    from crossformer_bench.data.datasets import DATASETS
    from crossformer_bench.data.mixture import get_mixture

    table = Table(title="datasets")
    for col in ("dataset", "embodiment", "head", "stands in for", "recipe episodes", "envs"):
        table.add_column(col)
    for ds in DATASETS.values():
        table.add_row(
            ds.name,
            ds.embodiment,
            ds.head,
            ds.paper_dataset,
            str(ds.episodes),
            ", ".join(ds.env_ids),
        )
    console.print(table)
    _print_mixture(get_mixture("crossformer_paper"))


@data_app.command("info")
def data_info_cmd(
    path: Annotated[
        Path, typer.Argument(exists=True, help="A dataset folder or a mixture folder.")
    ],
    mixture: Annotated[
        str, typer.Option(help="Mixture whose weights to show.")
    ] = "crossformer_paper",
) -> None:
    """Datasets, episodes, frames, size, mixture weights and action/proprio statistics."""
    from crossformer_bench.data.format import DatasetError, dataset_roots, read_manifest, read_stats
    from crossformer_bench.data.mixture import get_mixture

    try:
        roots = dataset_roots(path)
        if not roots:
            raise DatasetError(f"{path}: no dataset (no manifest.json here or one level down)")
        weights = get_mixture(mixture).weights
        table = Table(title=f"datasets in {path}")
        for col in (
            "dataset",
            "embodiment",
            "stands in for",
            "episodes",
            "frames",
            "shards",
            "MB",
            "success",
            f"{mixture} %",
        ):
            table.add_column(col, no_wrap=True)
        for name, root in roots.items():
            m = read_manifest(root)
            size = sum(f.stat().st_size for f in root.glob("shard_*.hdf5")) / 1e6
            rate = m.get("success_rate")
            table.add_row(
                name,
                m["embodiment"],
                m["paper_dataset"],
                str(m.get("episodes", 0)),
                str(m.get("frames", 0)),
                str(len(m["shards"])),
                f"{size:.1f}",
                f"{rate:.2f}" if rate else "-",
                f"{100 * weights.get(name, 0.0):.2f}",
            )
        console.print(table)
        for name, root in roots.items():
            _print_coverage(name, read_manifest(root))
        for name, root in roots.items():
            stats = read_stats(root)
            st = Table(title=f"{name} statistics")
            for col in ("key", "stat", "values"):
                st.add_column(col)
            for key, s in stats.items():
                for stat in ("mean", "std", "min", "max", "p01", "p99"):
                    st.add_row(key, stat, " ".join(f"{v:.3g}" for v in s[stat]))
            console.print(st)
    except DatasetError as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None


def _print_coverage(name: str, manifest: dict) -> None:
    """Episodes per (env, variant): the locations and layouts or object sets a dataset covers,
    and for navigation whether any evaluation location was recorded."""
    from crossformer_bench.data.generate import evaluation_locations

    variants = manifest.get("variants")
    if not variants:
        return
    table = Table(title=f"{name}: episodes per env and variant")
    for col in ("env", "variant", "episodes"):
        table.add_column(col)
    for env_id, per in variants.items():
        for variant, n in per.items():
            table.add_row(env_id, variant or "-", str(n))
    console.print(table)
    if manifest["head"] != "nav":
        return
    recorded = {v for per in variants.values() for v in per}
    leaked = sorted(recorded & evaluation_locations())
    if manifest.get("records_evaluation_locations"):
        leaked.append("(this dataset was made on the evaluation maps)")
    if leaked:
        console.print(f"[red]{name} records evaluation locations:[/] {', '.join(leaked)}")
    else:
        console.print(f"{name}: {len(recorded)} training layouts, no evaluation location.")


@app.command("view")
def view_cmd(
    path: Annotated[Path, typer.Argument(exists=True, help="A dataset folder.")],
    episode: Annotated[int, typer.Option(min=0, help="Episode number (demo_N).")] = 0,
    out: Annotated[
        Path | None, typer.Option(help="The .rrd file; default <dataset>_demo_N.rrd.")
    ] = None,
) -> None:
    """Write a rerun recording of one episode (open it with `rerun FILE.rrd`)."""
    from crossformer_bench.data.format import DatasetError, read_manifest
    from crossformer_bench.data.viewer import view_episode

    try:
        out = out or Path(f"{read_manifest(path)['dataset']}_demo_{episode}.rrd")
        view_episode(path, episode, out)
    except DatasetError as e:
        err_console.print(f"[red]error:[/] {e}")
        raise typer.Exit(1) from None
    console.print(f"Wrote {out} (open it with: rerun {out})")


@leaderboard_app.command("validate")
def validate_cmd(
    files: Annotated[list[Path], typer.Argument(help="Submission CSV files.")],
) -> None:
    """Check submission CSVs against leaderboard/SCHEMA.md; exit 1 if any is invalid."""
    failed = False
    for path in files:
        try:
            rows = leaderboard.validate(path, ENVS)
        except leaderboard.SubmissionError as e:
            err_console.print(f"[red]invalid:[/] {e}", highlight=False)
            failed = True
        else:
            console.print(f"ok: {path} ({len(rows)} rows)")
    if failed:
        raise typer.Exit(1)


@leaderboard_app.command("add")
def leaderboard_add_cmd(
    file: Annotated[Path, typer.Argument(help="A submission CSV (evaluate's submission.csv).")],
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
    replace: Annotated[
        bool,
        typer.Option(
            help="Replace the board's rows of the same policy, checkpoint, env and protocol."
        ),
    ] = False,
    stale: Annotated[
        bool,
        typer.Option(
            help="Keep rows whose protocol fingerprint is not today's (marked stale in show and "
            "report) instead of refusing them."
        ),
    ] = False,
) -> None:
    """Validate a submission and add its rows to the board (refused files leave it unchanged)."""
    n = _add_to_board(file, board, replace, stale)
    console.print(f"added {n} rows from {file} to {board / leaderboard.BOARD_FILE}")


def _add_to_board(file: Path, board: Path, replace: bool, stale: bool = False) -> int:
    """``leaderboard.add``; a refusal is printed and exits 1."""
    try:
        return leaderboard.add(file, board, ENVS, replace=replace, stale=stale)
    except leaderboard.SubmissionError as e:
        err_console.print(f"[red]refused:[/] {e}", highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None


@app.command("serve")
def serve_cmd(
    policy: Annotated[str, typer.Option(help=f"The policy to serve: {', '.join(POLICIES)}, ...")],
    checkpoint: Annotated[str | None, typer.Option(help=CHECKPOINT_HELP)] = None,
    port: Annotated[int, typer.Option(min=0, max=65535, help="TCP port (0: any free one).")] = 8000,
    host: Annotated[
        str, typer.Option(help="Interface to bind; 0.0.0.0 serves other machines too.")
    ] = "127.0.0.1",
) -> None:
    """Serve a policy over a websocket in openpi's protocol (see crossformer_bench/serve.py);
    evaluate it from anywhere with `evaluate --policy remote --url ws://HOST:PORT`."""
    from crossformer_bench.serve import PolicyServer

    try:
        factory, _ = resolve_policy(policy)
    except PolicyLoadError as e:
        raise typer.BadParameter(str(e), param_hint="--policy") from None
    if "url" in _parameters(factory):
        raise typer.BadParameter("a remote policy cannot be served again", param_hint="--policy")
    checkpoint = _checkpoint(policy, factory, checkpoint)
    kwargs = {"checkpoint": str(checkpoint.resolve())} if checkpoint else {}
    size = _image_size(factory, checkpoint, None) if checkpoint else None
    server = PolicyServer(policy, kwargs, host=host, port=port, image_size=size).start()
    console.print(f"serving {policy!r} on ws://{host}:{server.port} (Ctrl-C stops)")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        server.shutdown()


@app.command("references")
def references_cmd(
    protocol: Annotated[
        str, typer.Option(help=f"Evaluation protocol: {', '.join(PROTOCOLS)}.")
    ] = "paper",
    suite: Annotated[
        str, typer.Option(help="Suite: paper, headroom, all or one robot's (e.g. go1).")
    ] = "all",
    policies: Annotated[
        list[str] | None,
        typer.Option(
            "--policy",
            help=f"Only these (repeatable; default all: {', '.join(REFERENCE_POLICIES)}).",
        ),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, help="Parallel worker processes.")] = 1,
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
) -> None:
    """Run the reference policies (random, mean-action, replay, expert) on a suite and put their
    rows on the board, replacing older rows of theirs: the columns every results table shows."""
    if suite not in SUITES:
        raise typer.BadParameter(f"unknown suite {suite!r}; valid:{_valid(SUITES)}")
    unknown = [p for p in policies or () if p not in REFERENCE_POLICIES]
    if unknown:
        raise typer.BadParameter(
            f"not reference policies: {', '.join(unknown)}; valid:{_valid(REFERENCE_POLICIES)}",
            param_hint="--policy",
        )
    for policy in [p for p in REFERENCE_POLICIES if not policies or p in policies]:
        name = f"{policy}-{protocol}-{suite}"
        out = Path("results") / "references" / name
        evaluate_cmd(
            policy=policy, suite=[suite], protocol=protocol, out=out, workers=workers, name=name
        )
        n = _add_to_board(out / "submission.csv", board, replace=True)
        console.print(f"{policy}: {n} rows on {board / leaderboard.BOARD_FILE}")


@app.command("report")
def report_cmd(
    columns: Annotated[
        list[str],
        typer.Argument(
            help="Columns, in order: an `evaluate` output folder (labelled by its policy), or "
            "LABEL=RUN[,RUN...] gathering several runs, each holding its own rows (e.g. "
            "Single-Robot=results/sr-widowx,results/sr-aloha).",
            show_default=False,
        ),
    ],
    out: Annotated[Path, typer.Option(help="Folder for report.md, report.csv and the plots.")],
) -> None:
    """The paper's comparison from our runs: its detailed table (scores with intervals and trial
    counts, embodiment and overall averages, the Go1 out of the second average) beside the
    paper's three columns, a CSV, and bar plots after its figures 4 and 5."""
    from crossformer_bench.evaluation.report import ReportError, build_report, write_report

    parsed = []
    for arg in columns:
        label, sep, runs = arg.partition("=")
        if not sep:
            label, runs = "", arg
        paths = [r for r in runs.split(",") if r]
        if sep and (not label or not paths):
            raise typer.BadParameter(f"{arg!r}: a column is RUN or LABEL=RUN[,RUN...]")
        parsed.append([label, paths])
    for column in parsed:  # a bare folder: its policy's name, the folder's beside a repeat
        if not column[0]:
            cfg = Path(column[1][0]) / "run.json"
            try:
                column[0] = str(json.loads(cfg.read_text())["policy"])
            except (OSError, ValueError, KeyError, TypeError):
                column[0] = Path(column[1][0]).name
    labels = [c[0] for c in parsed]
    for column in parsed:
        if labels.count(column[0]) > 1 and "=" not in column[0]:
            column[0] = f"{column[0]} ({Path(column[1][0]).name})"
    try:
        report = build_report([(label, runs) for label, runs in parsed])
        written = write_report(report, out)
    except ReportError as e:
        err_console.print(f"[red]error:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    console.print(Markdown((out / "report.md").read_text()))
    console.print(f"Wrote {', '.join(str(p) for p in written)}")


@leaderboard_app.command("show")
def leaderboard_show_cmd(
    board: Annotated[Path, typer.Option(help="The board folder.")] = leaderboard.BOARD,
    format: Annotated[str, typer.Option("--format", help="md or csv.")] = "md",
) -> None:
    """The board sorted by overall average, with the per-embodiment averages the paper reports."""
    if format not in ("md", "csv"):
        raise typer.BadParameter(f"format must be md or csv, got {format!r}", param_hint="--format")
    try:
        rows = leaderboard.read_board(board, ENVS)
    except leaderboard.SubmissionError as e:
        err_console.print(f"[red]the board is broken:[/] {e}", highlight=False)
        raise typer.Exit(1) from None
    if not rows:
        console.print(f"{board / leaderboard.BOARD_FILE}: no submissions yet")
        return
    print(leaderboard.render_board(rows, format, ENVS), end="")
