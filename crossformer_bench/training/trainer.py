"""The one trainer every learned policy uses: loop, schedule, validation, checkpoints, logs.

``train(TrainConfig)`` trains a learned policy (``policies.LEARNED``) on a mixture's training
windows and writes a run folder::

    run.json            the whole configuration (a resumed run must match it, steps aside)
    last/               the training state: model and optimizer as safetensors, state.json
    continue/           what another machine needs to go on (``continue_from``): the last
                        weights in float16 as a checkpoint, the schedule's position, the run's
                        identity, the data recipe's hash and the curve so far (a few MB)
    best/               the checkpoint of the lowest validation action MSE (what ships), or
                        with ``select_trials`` the best on the dev protocol (``selection``)
    checkpoints/        with ``select_trials``: a checkpoint per validation, the candidates
    metrics.csv         step, wall time, split, metric, value: the learning curve as data
    learning_curve.png  training loss and validation MSE against steps
    tb/                 TensorBoard event files

AdamW, linear warmup then inverse-square-root decay (or a constant rate), weight decay, gradient
clipping, random resized crop and colour jitter (or whole-pixel shifts: ``augment``). CUDA when
present (bfloat16 autocast there), the CPU otherwise, with the same code. ``resume=True``
continues from ``last/``; on a new machine, ``continue_from`` a committed copy of ``continue/``
goes on at its step: the same batches and schedule position, the curve appended, the AdamW
moments started afresh (they are twice the weights; the log says so).
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import DataLoader
from tqdm import tqdm

from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.format import DatasetError, dataset_roots, read_manifest, read_stats
from crossformer_bench.data.mixture import get_mixture
from crossformer_bench.data.windows import TASK_CONDITIONING, TrainingWindows, collate_windows
from crossformer_bench.fileio import atomic_dir, atomic_write, config_diff
from crossformer_bench.policies.checkpoint import (
    load_checkpoint,
    load_weights,
    save_checkpoint,
    training_wall_s,
)
from crossformer_bench.policies.language import LanguageEncoder
from crossformer_bench.policies.losses import first_action_mse
from crossformer_bench.training.batching import (
    AUGMENTATIONS,
    LAYOUTS,
    MixtureBatchSampler,
    TrainingBatches,
    to_model_batch,
    validation_batches,
)
from crossformer_bench.training.selection import CHECKPOINTS

RUN_FILE = "run.json"
METRICS_FILE = "metrics.csv"
CONTINUE_DIR = "continue"
CONTINUE_FILE = "continue.json"
# What a continuation may differ in from the run it continues, beside NOT_IDENTITY: how it
# starts, and where this machine keeps the data (the data recipe's hash is checked instead).
CONTINUE_FREE = ("continue_from", "data")


NOT_IDENTITY = (
    "steps",
    "max_minutes",
    "checkpoint_minutes",
    "log_every",
    "workers",
    "device",
    "out",
    "select_trials",
    "select_skip",
    "continue_from",
)


@dataclass(frozen=True)
class TrainConfig:
    """A training run. ``model_overrides`` are fields of the policy's config (e.g. layers)."""

    out: str
    data: str
    policy: str = "crossformer"
    config: str = "cpu"
    mixture: str = "crossformer_paper"
    steps: int = 20000
    batch_size: int = 32
    lr: float = 3e-4
    warmup: int = 1000
    schedule: str = "rsqrt"  # ``SCHEDULES``
    weight_decay: float = 0.1
    grad_clip: float = 1.0
    layout: str = "per_head"
    val_every: int = 500
    val_batches: int = 4  # per head
    checkpoint_minutes: float = 5.0
    log_every: int = 50
    workers: int = 1
    seed: int = 0
    device: str = "auto"
    augment: str = "crop"  # ``batching.AUGMENTATIONS``
    # How samples carry their task (``windows.TASK_CONDITIONING``): the paper's hindsight goals
    # with language masked in half, or each episode as its row's evaluation conditions it.
    task_conditioning: str = "hindsight"
    model_overrides: tuple[tuple[str, Any], ...] = ()
    # Stop (validating first) once the run's training wall time passes this, whatever the step:
    # "20 CPU minutes" of training on a machine whose speed differs by head and by load.
    max_minutes: float | None = None
    # Start from a checkpoint's weights (same policy and model config) with a fresh optimizer
    # and schedule: continue a shipped checkpoint where its run folder, and so ``--resume``, is
    # not at hand (another machine), or fine-tune it on another mixture.
    init_from: str | None = None
    # Keep a checkpoint at every validation and, once the run ends, ship as ``best/`` the one of
    # the highest success on this many ``dev`` episodes a row (``training.selection``) instead
    # of the lowest validation MSE.
    select_trials: int | None = None
    # Rows (env ids) that choice leaves out, e.g. the Go1 ones (a dev episode that walks is
    # 25 minutes of simulation).
    select_skip: tuple[str, ...] = ()
    # Go on, in a new run folder, from a copy of another machine's ``continue/`` (same run).
    continue_from: str | None = None

    def __post_init__(self):
        if self.layout not in LAYOUTS:
            raise ValueError(f"TrainConfig.layout = {self.layout!r}: must be one of {LAYOUTS}")
        for name in ("steps", "batch_size", "val_every", "val_batches", "log_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"TrainConfig.{name} = {getattr(self, name)}: must be >= 1")
        if self.augment not in AUGMENTATIONS:
            raise ValueError(
                f"TrainConfig.augment = {self.augment!r}: must be one of {AUGMENTATIONS}"
            )
        if self.task_conditioning not in TASK_CONDITIONING:
            raise ValueError(
                f"TrainConfig.task_conditioning = {self.task_conditioning!r}: must be one of "
                f"{TASK_CONDITIONING}"
            )
        if self.weight_decay < 0:
            raise ValueError(f"TrainConfig.weight_decay = {self.weight_decay}: must be >= 0")
        if self.schedule not in SCHEDULES:
            raise ValueError(
                f"TrainConfig.schedule = {self.schedule!r}: must be one of {SCHEDULES}"
            )
        if self.schedule == "linear" and self.steps <= self.warmup:
            raise ValueError(
                f"TrainConfig.schedule = 'linear' decays to 0 at steps ({self.steps}): it must "
                f"be past the warmup ({self.warmup})"
            )
        if self.warmup < 0 or self.lr <= 0 or self.workers < 0:
            raise ValueError("TrainConfig: warmup and workers must be >= 0 and lr > 0")
        if self.select_trials is not None and self.select_trials < 2:
            raise ValueError(f"TrainConfig.select_trials = {self.select_trials}: must be >= 2")
        if self.max_minutes is not None and self.max_minutes <= 0:
            raise ValueError(f"TrainConfig.max_minutes = {self.max_minutes}: must be > 0")

    def identity(self) -> dict[str, Any]:
        """What a resumed run must share with the run it continues (all but ``NOT_IDENTITY``:
        how long it runs, the logging cadence, the workers, the device and the folder). Under
        the ``linear`` schedule ``steps`` is where the rate reaches 0, so it belongs."""
        d = asdict(self)
        for k in NOT_IDENTITY:
            if not (k == "steps" and self.schedule == "linear"):
                d.pop(k)
        d["model_overrides"] = [list(p) for p in self.model_overrides]
        return json.loads(json.dumps(d))  # as run.json holds it (tuples read back as lists)


def identity_diff(found: dict, wanted: dict) -> list[str]:
    """``config_diff`` of two run identities; a linear run recorded before ``steps`` was part
    of its identity is compared without it."""
    if "steps" not in found:
        wanted = {k: v for k, v in wanted.items() if k != "steps"}
    return config_diff(found, wanted)


def single_dataset_run(
    out: str | Path,
    data: str | Path,
    dataset: str,
    config: str,
    steps: int,
    policy: str = "crossformer",
    model_overrides: tuple[tuple[str, Any], ...] = (),
) -> TrainConfig:
    """A short seeded run on one dataset alone (``single:<dataset>``), as the bench scripts that
    measure what a small policy learns in a few CPU minutes train it."""
    return TrainConfig(
        out=str(out),
        data=str(data),
        policy=policy,
        mixture=f"single:{dataset}",
        config=config,
        steps=steps,
        warmup=min(500, steps // 10),
        val_every=max(1, steps // 6),
        seed=0,
        model_overrides=model_overrides,
    )


SCHEDULES = ("rsqrt", "constant", "linear")


def lr_lambda(warmup: int, schedule: str = "rsqrt", steps: int | None = None):
    """Linear warmup to 1, then ``sqrt(warmup / step)`` (``rsqrt``: the paper's reciprocal square
    root), 1 (``constant``: a run cut by ``max_minutes`` has no known end to anneal to) or a
    straight line to 0 at ``steps`` (``linear``: the decay phase of a warmup-stable-decay run, a
    cooldown started ``--init-from`` a constant-rate run's weights)."""

    def f(step: int) -> float:
        s = step + 1
        if warmup and s < warmup:
            return s / warmup
        if schedule == "constant":
            return 1.0
        if schedule == "linear":
            return min(1.0, max(0.0, (steps - step) / (steps - warmup + 1)))
        return math.sqrt(max(warmup, 1) / s)

    return f


def pick_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def mixture_roots(data: str, mixture_name: str):
    """The datasets under `data` that `mixture_name` names, and the mixture (renormalised over
    those present, with a note, when some are missing)."""
    roots = dataset_roots(Path(data))
    if not roots:
        raise DatasetError(
            f"{data}: no dataset (no manifest.json here or one level down); make one with "
            "`crossformer-bench generate --mixture crossformer_paper`"
        )
    mixture = get_mixture(mixture_name)
    missing = [n for n in mixture.weights if n not in roots]
    if missing:
        mixture = mixture.restricted(roots)  # raises when none is there
        print(f"note: {data} lacks {missing}; training on {list(mixture.weights)}, renormalised")
    return {n: roots[n] for n in mixture.weights}, mixture


def dataset_instructions(roots: dict[str, Path]) -> list[str]:
    """Every instruction of the datasets' episodes (each dataset's manifest lists them)."""
    import h5py

    texts = set()
    for root in roots.values():
        for shard in read_manifest(root)["shards"]:
            with h5py.File(root / shard["file"], "r") as f:
                for g in f["data"].values():
                    texts.add(str(g.attrs.get("language_instruction", "")))
    return sorted(t for t in texts if t)


# -- training state (our own run folder; safetensors and JSON, no pickle) -------------------------
def _save_state(path: Path, model, optimizer, scheduler, state: dict) -> None:
    from safetensors.torch import save_file

    opt = optimizer.state_dict()
    tensors = {}
    for pid, st in opt["state"].items():
        for k, v in st.items():
            tensors[f"{pid}.{k}"] = v if torch.is_tensor(v) else torch.tensor(v)
    meta = {**state, "param_groups": opt["param_groups"], "scheduler": scheduler.state_dict()}
    with atomic_dir(path) as tmp:
        save_file(
            {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()},
            str(tmp / "model.safetensors"),
        )
        save_file(
            {k: v.cpu().contiguous() for k, v in tensors.items()},
            str(tmp / "optimizer.safetensors"),
        )
        (tmp / "state.json").write_text(json.dumps(meta, indent=1))


def _load_state(path: Path, model, optimizer, scheduler) -> dict:
    from safetensors.torch import load_file

    meta = json.loads((path / "state.json").read_text())
    model.load_state_dict(load_file(str(path / "model.safetensors")))
    flat = load_file(str(path / "optimizer.safetensors"))
    state: dict[int, dict] = {}
    for key, v in flat.items():
        pid, name = key.split(".", 1)
        state.setdefault(int(pid), {})[name] = v
    optimizer.load_state_dict({"state": state, "param_groups": meta.pop("param_groups")})
    scheduler.load_state_dict(meta.pop("scheduler"))
    return meta


# -- logging ------------------------------------------------------------------------------------
class _Log:
    """metrics.csv (long format) and TensorBoard, both appended as the run goes.

    A run resumed at ``step`` first drops what the stopped run logged after its last checkpoint
    (it is logged again, and would otherwise appear twice in the curves): metrics.csv's rows
    past ``step`` (``truncate_metrics``) and TensorBoard's events (``purge_step``)."""

    def __init__(self, out: Path, step: int = 0):
        from torch.utils.tensorboard import SummaryWriter

        self.path = out / METRICS_FILE
        new = not self.path.exists()
        if not new and step:
            truncate_metrics(self.path, step)
        self.file = self.path.open("a", newline="")
        self.csv = csv.writer(self.file, lineterminator="\n")
        if new:
            self.csv.writerow(["step", "wall_s", "split", "metric", "value"])
        self.tb = SummaryWriter(str(out / "tb"), purge_step=step + 1 if step else None)

    def write(self, step: int, wall: float, split: str, metrics: dict[str, float]) -> None:
        for k, v in metrics.items():
            self.csv.writerow([step, f"{wall:.1f}", split, k, f"{v:.6g}"])
            self.tb.add_scalar(f"{split}/{k}", v, step)
        self.file.flush()

    def close(self) -> None:
        self.file.close()
        self.tb.close()


def truncate_metrics(path: Path, step: int) -> None:
    """Drop the rows of metrics.csv at ``path`` logged past ``step``, in place (atomically)."""
    lines = path.read_text().splitlines(keepends=True)
    keep = lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= step]
    if len(keep) < len(lines):
        atomic_write(path, "".join(keep))


LEGEND_MAX_LINES = 16


def plot_learning_curve(out: Path) -> Path:
    """``learning_curve.png`` from ``metrics.csv``: train loss, validation MSE and the first
    action's validation MSE per dimension, per step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series: dict[tuple[str, str], list[tuple[int, float]]] = {}
    with (out / METRICS_FILE).open() as f:
        for row in csv.DictReader(f):
            series.setdefault((row["split"], row["metric"]), []).append(
                (int(row["step"]), float(row["value"]))
            )
    fig, axes = plt.subplots(1, 3, figsize=(16, 4))
    for (split, metric), pts in sorted(series.items()):
        if split == "train" and metric.startswith(("loss", "l1/")):
            ax = axes[0]
        elif split == "val" and metric.startswith("mse"):
            ax = axes[1]
        elif split == "val" and metric.startswith("dim/"):
            ax = axes[2]
        else:
            continue
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], label=metric, lw=1)
    axes[0].set(title="training L1 (normalised actions)", xlabel="step", yscale="log")
    axes[1].set(title="validation action MSE (normalised)", xlabel="step", yscale="log")
    axes[2].set(title="validation MSE of the first action, per dimension", xlabel="step")
    for ax in axes:
        if 0 < len(ax.lines) <= LEGEND_MAX_LINES:
            ax.legend(fontsize=7)
        elif ax.lines:  # a legend of every dimension of four heads would hide the plot
            ax.set_title(f"{ax.get_title()} ({len(ax.lines)} lines: metrics.csv)", fontsize=9)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = out / "learning_curve.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# -- the loop -----------------------------------------------------------------------------------
@torch.no_grad()
def validate(model, batches: list[dict], all_groups: bool) -> dict[str, float]:
    """Action MSE (normalised) per head, and their mean over heads, on fixed validation batches
    (``validation_batches``: the same number of each head's); beside them each head's first
    action's MSE per dimension (``losses.first_action_mse``)."""
    model.eval()
    sums: dict[str, list[float]] = {}
    dims: dict[str, list[float]] = {}
    for batch in batches:
        _, metrics = model(batch, all_groups=all_groups)
        for k, v in metrics.items():
            if k.startswith("mse/"):
                sums.setdefault(k, []).append(v)
        for k, v in first_action_mse(model.predict(batch, all_groups=all_groups), batch).items():
            dims.setdefault(k, []).append(v)
    model.train()
    out = {k: float(np.mean(v)) for k, v in sums.items()}
    out["mse"] = float(np.mean([np.mean(v) for v in sums.values()])) if sums else float("nan")
    return out | {k: float(np.mean(v)) for k, v in dims.items()}


def _stop_on_sigterm() -> threading.Event:
    """SIGTERM (a job scheduler, ``kill``, a background job, which ignores Ctrl-C) ends the run
    as Ctrl-C does: the training state is saved to ``last/`` first, so ``--resume`` loses
    nothing. The handler only sets the returned event; the loop stops at the end of its step
    (an exception raised from inside a torch or I/O call could leave a lock held)."""
    stop = threading.Event()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda signum, frame: stop.set())
    return stop


@contextlib.contextmanager
def _sigterm_interrupts():
    """Inside, SIGTERM raises ``KeyboardInterrupt`` at once (the default action would kill the
    process without ending its evaluation workers): for the end-of-run checkpoint selection,
    which holds no training state to save and would otherwise ignore the flag the loop's
    handler sets."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt("SIGTERM")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _loader_worker_ignores_sigterm(_worker_id: int) -> None:
    """A loader worker leaves SIGTERM to the training process: a scheduler that signals the whole
    process group would otherwise kill the worker under the step that saves ``last/``, and the
    run would end in a DataLoader traceback instead of its clean stop."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def data_recipe(roots: dict[str, Path]) -> str:
    """A hash of what made each dataset (its generator's version and arguments, env kwargs):
    two machines that ran the same ``generate`` commands get the same one."""
    import hashlib

    recipe = {}
    for name, root in sorted(roots.items()):
        m = read_manifest(root)
        recipe[name] = {"generator": m.get("generator"), "env_kwargs": m.get("env_kwargs")}
    text = json.dumps(recipe, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def continuation_record(path: Path) -> dict:
    """``path/continue.json`` read: an object whose ``state`` holds the step and wall time."""
    file = path / CONTINUE_FILE
    try:
        record = json.loads(file.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{file}: not JSON ({e})") from None
    state = record.get("state") if isinstance(record, dict) else None
    if not isinstance(state, dict) or not {"step", "wall_s"} <= state.keys():
        raise ValueError(f"{file}: not a continuation record (no state with step and wall_s)")
    return record


def read_continuation(path: str | Path, cfg: TrainConfig, roots: dict[str, Path]) -> dict:
    """A committed ``continue/`` folder's record, checked against this run: the same identity
    (the run's configuration but its length and folder), the same data recipe, the checkpoint
    of the step it names."""
    path = Path(path)
    try:
        record = continuation_record(path)
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path}: no {CONTINUE_FILE}; --continue-from takes a copy of a run's {CONTINUE_DIR}/"
        ) from None
    wanted = {k: v for k, v in cfg.identity().items() if k not in CONTINUE_FREE}
    diff = identity_diff(record.get("identity", {}), wanted)
    if diff:
        raise ValueError(f"{path}: --continue-from a different run ({'; '.join(diff)})")
    recipe = data_recipe(roots)
    if record.get("data_recipe") != recipe:
        raise ValueError(
            f"{path}: its data was made by another recipe ({record.get('data_recipe')} there, "
            f"{recipe} here): regenerate the data with the run's generate commands"
        )
    meta = json.loads((path / "config.json").read_text())
    if meta.get("step") != record["state"]["step"]:
        raise ValueError(f"{path}: checkpoint of step {meta.get('step')}, record of another")
    return record


def init_weights(model, path: str, policy: str, model_config: dict) -> dict[str, Any]:
    """Load checkpoint ``path``'s weights into ``model``, whose config must be the checkpoint's;
    returns what ``run.json`` records of it (path, step, validation MSE, weights' sha256, and
    the training wall time behind it, its own ``--init-from``'s included)."""
    ckpt = load_checkpoint(path, policy)
    diff = config_diff(ckpt.model_config, json.loads(json.dumps(model_config)))
    if diff:
        raise ValueError(
            f"{path}: --init-from a checkpoint of another model config ({'; '.join(diff)})"
        )
    load_weights(model, ckpt)
    record = {k: ckpt.meta.get(k) for k in ("step", "val_mse", "model_sha256")}
    meta = dict(ckpt.meta)
    if "train_wall_s" not in meta and (Path(path) / CONTINUE_FILE).exists():
        # A continue/ bundle written before its config kept the time: its state has it.
        meta["train_wall_s"] = continuation_record(Path(path))["state"]["wall_s"]
    return record | {"train_wall_s": round(training_wall_s(meta), 1), "path": path}


def train(cfg: TrainConfig, resume: bool = False) -> Path:
    """Run (or continue) training; returns the run folder. See the module docstring."""
    from crossformer_bench.policies import get_learned

    learned = get_learned(cfg.policy)
    # Adam's first moments of weights that see no gradient (a view's zero goal channels, the
    # unscored steps of a head) decay into denormal floats, which x86 computes ~100x slower: a
    # conv BC run fell from 4 to 0.4 steps/s by step 1900 with 580k of them in its optimizer.
    torch.set_flush_denormal(True)
    out = Path(cfg.out)
    run_file = out / RUN_FILE
    if resume and cfg.continue_from:
        raise ValueError("--resume continues this machine's run; --continue-from another's")
    if resume:
        if not (out / "last").exists():
            raise FileNotFoundError(f"{out}: nothing to resume (no last/ checkpoint)")
        run_meta = json.loads(run_file.read_text())
        diff = identity_diff(run_meta.get("identity", {}), cfg.identity())
        if diff:
            raise ValueError(f"{run_file}: --resume with a different run ({'; '.join(diff)})")
    elif run_file.exists():
        raise FileExistsError(f"{out} holds a run already: pass --resume, or another --out")
    torch.manual_seed(cfg.seed)
    device = pick_device(cfg.device)
    model_cfg = learned.get_config(cfg.config, **dict(cfg.model_overrides))
    model = learned.build_model(model_cfg).to(device)
    roots, mixture = mixture_roots(cfg.data, cfg.mixture)
    headless = [n for n in roots if DATASETS[n].head not in model_cfg.heads]
    if headless:
        raise ValueError(
            f"the {cfg.policy} model ({cfg.config}) has no head for {', '.join(headless)} "
            f"(its heads: {', '.join(model_cfg.heads)}); train it on a mixture of those heads"
        )
    env_ids = sorted(mixture.env_ids) if mixture.env_ids else None
    if cfg.select_skip:
        from crossformer_bench.training.selection import rows_to_score

        rows_to_score(f"--mixture {cfg.mixture}", list(roots), env_ids, cfg.select_skip)
    conditioning = {"task_conditioning": cfg.task_conditioning}
    train_windows = TrainingWindows(
        roots, mixture, window=model_cfg.data_window, seed=cfg.seed, split="train", **conditioning
    )
    val_windows = TrainingWindows(
        roots,
        mixture,
        window=model_cfg.data_window,
        seed=cfg.seed + 1,
        split="val",
        verify=False,
        **conditioning,
    )
    stats = {n: read_stats(r) for n, r in roots.items()}
    image_size = {read_manifest(r)["generator"]["args"]["image_size"] for r in roots.values()}
    if image_size != {model_cfg.image_size}:
        raise ValueError(
            f"the data's images are {sorted(image_size)} px, config "
            f"{cfg.config!r} takes {model_cfg.image_size} px"
        )
    language = LanguageEncoder()
    lang_cache = out / "language.safetensors"
    if lang_cache.exists():
        language = LanguageEncoder.load(lang_cache)
    language.embed(dataset_instructions(roots))
    out.mkdir(parents=True, exist_ok=True)
    language.save(lang_cache)

    decay = [p for n, p in model.named_parameters() if p.ndim >= 2 and "position" not in n]
    no_decay = [p for n, p in model.named_parameters() if p.ndim < 2 or "position" in n]
    optimizer = torch.optim.AdamW(
        [
            {"params": decay, "weight_decay": cfg.weight_decay},
            {"params": no_decay, "weight_decay": 0.0},
        ],
        lr=cfg.lr,
    )
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lr_lambda(cfg.warmup, cfg.schedule, cfg.steps)
    )
    state = {"step": 0, "best_val_mse": None, "best_step": None, "wall_s": 0.0}
    init = None  # where the weights started: run.json's record, kept in every checkpoint
    continued = None
    if resume:
        state = _load_state(out / "last", model, optimizer, scheduler)
        init = run_meta.get("init_from")
        print(
            f"resuming {out} at step {state['step']} from last/ after "
            f"{state.get('wall_s', 0.0) / 60:.1f} minutes of training: weights, AdamW moments, "
            "schedule"
        )
    else:
        if cfg.continue_from:
            record = read_continuation(cfg.continue_from, cfg, roots)
            load_weights(model, load_checkpoint(cfg.continue_from, cfg.policy))
            scheduler.load_state_dict(record["scheduler"])
            state = dict(record["state"])
            init = record.get("init_from")
            continued = {"path": cfg.continue_from, "step": state["step"]}
            curve = Path(cfg.continue_from) / METRICS_FILE
            if curve.exists():
                atomic_write(out / METRICS_FILE, curve.read_text())
            print(
                f"continuing the run of {cfg.continue_from} at step {state['step']} on this "
                "machine: its weights (float16), schedule position and curve; AdamW moments "
                f"start afresh; data recipe {record['data_recipe']} matches"
            )
        elif cfg.init_from:
            init = init_weights(model, cfg.init_from, cfg.policy, model_cfg.to_dict())
        atomic_write(
            run_file,
            json.dumps(
                {
                    "identity": cfg.identity(),
                    "config": asdict(cfg),
                    "model_config": model_cfg.to_dict(),
                    "datasets": {n: str(r) for n, r in roots.items()},
                    "mixture": dict(mixture.weights),
                    "init_from": init,
                    "continued_from": continued,
                    "device": str(device),
                },
                indent=2,
            )
            + "\n",
        )
    all_groups = cfg.layout == "padded"
    amp = device.type == "cuda"

    def loader(windows, seed, start, stop, workers):
        sampler = MixtureBatchSampler(windows, cfg.batch_size, cfg.layout, seed, start, stop)
        batches = TrainingBatches(windows, sampler, seed * 7919, cfg.augment)
        return DataLoader(
            batches,
            batch_size=None,
            num_workers=workers,
            persistent_workers=False,
            worker_init_fn=_loader_worker_ignores_sigterm,
        )

    # The same number of fixed batches of every head (by weight a few batches would miss a
    # head, and the best checkpoint would be picked without it).
    val_loader = DataLoader(
        val_windows,
        batch_sampler=validation_batches(
            val_windows, cfg.batch_size, cfg.val_batches, cfg.seed + 10_000
        ),
        collate_fn=collate_windows,
    )
    val_batches = [to_model_batch(b, language, device) for b in val_loader]
    start_step, wall0, t0 = state["step"], state["wall_s"], time.perf_counter()
    log = _Log(out, start_step)
    last_save = time.perf_counter()
    meta_extra = {
        "policy_config": cfg.config,
        "mixture": cfg.mixture,
        "layout": cfg.layout,
        "mixture_weights": dict(mixture.weights),
        "env_ids": env_ids,
        "init_from": init,
    }

    def write_checkpoint(path: Path, step: int, val_mse: float, wall: float) -> None:
        save_checkpoint(
            path,
            policy=cfg.policy,
            model_config=model_cfg.to_dict(),
            state_dict=model.state_dict(),
            stats=stats,
            language=language,
            extra={**meta_extra, "step": step, "val_mse": val_mse, "train_wall_s": round(wall, 1)},
        )

    recipe = data_recipe(roots)

    def save_last(step):
        state.update(step=step, wall_s=wall0 + time.perf_counter() - t0)
        _save_state(out / "last", model, optimizer, scheduler, state)
        save_continuation(step)

    def save_continuation(step):
        """``continue/``: what another machine needs to go on from here (see the docstring)."""
        half = {
            k: v.detach().cpu().half() if v.is_floating_point() else v.detach().cpu()
            for k, v in model.state_dict().items()
        }
        path = out / CONTINUE_DIR
        save_checkpoint(
            path,
            policy=cfg.policy,
            model_config=model_cfg.to_dict(),
            state_dict=half,
            stats=stats,
            language=language,
            extra={
                **meta_extra,
                "step": step,
                "train_wall_s": round(state["wall_s"], 1),
                "weights_dtype": "float16",
            },
        )
        if log.path.exists():
            atomic_write(path / METRICS_FILE, log.path.read_text())
        record = {
            "identity": {k: v for k, v in cfg.identity().items() if k not in CONTINUE_FREE},
            "state": dict(state),
            "scheduler": scheduler.state_dict(),
            "data_recipe": recipe,
            "init_from": init,
        }
        atomic_write(path / CONTINUE_FILE, json.dumps(record, indent=1) + "\n")

    stopping = _stop_on_sigterm()
    bar = tqdm(
        total=cfg.steps,
        initial=start_step,
        desc=f"train {cfg.policy}/{cfg.config}",
        dynamic_ncols=True,
    )
    model.train()
    step = start_step
    window: dict[str, list[float]] = {}
    try:
        for batch in loader(train_windows, cfg.seed, start_step, cfg.steps, cfg.workers):
            batch = to_model_batch(batch, language, device)
            with torch.autocast(device.type, dtype=torch.bfloat16, enabled=amp):
                loss, metrics = model(batch, all_groups=all_groups)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            grad_norm = torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            optimizer.step()
            scheduler.step()
            step += 1
            bar.update(1)
            wall = wall0 + time.perf_counter() - t0
            metrics["grad_norm"] = float(grad_norm)
            for k, v in metrics.items():
                window.setdefault(k, []).append(v)
            if step % cfg.log_every == 0:  # the means since the last log line, not one batch's
                means = {k: float(np.mean(v)) for k, v in window.items()}
                log.write(step, wall, "train", means | {"lr": scheduler.get_last_lr()[0]})
                bar.set_postfix(loss=f"{means['loss']:.3f}")
                window.clear()
            out_of_time = cfg.max_minutes is not None and wall > 60 * cfg.max_minutes
            if step % cfg.val_every == 0 or step == cfg.steps or out_of_time:
                val = validate(model, val_batches, all_groups)
                log.write(step, wall, "val", val)
                best = state["best_val_mse"]
                if best is None or val["mse"] < best:
                    state.update(best_val_mse=val["mse"], best_step=step)
                    write_checkpoint(out / "best", step, val["mse"], wall)
                if cfg.select_trials:
                    write_checkpoint(out / CHECKPOINTS / f"step_{step:06d}", step, val["mse"], wall)
                plot_learning_curve(out)
                bar.write(
                    f"step {step}: val mse {val['mse']:.4f} (best {state['best_val_mse']:.4f} "
                    f"at {state['best_step']})"
                )
            if time.perf_counter() - last_save > 60 * cfg.checkpoint_minutes:
                save_last(step)
                last_save = time.perf_counter()
            if stopping.is_set():
                raise KeyboardInterrupt("SIGTERM")
            if out_of_time:
                bar.write(f"step {step}: {cfg.max_minutes} minutes of training, stopping")
                break
    finally:
        bar.close()
        if step > start_step:
            save_last(step)
        log.close()
    if cfg.select_trials:
        from crossformer_bench.training.selection import select_checkpoint

        try:
            with _sigterm_interrupts():
                choice = select_checkpoint(
                    out,
                    cfg.select_trials,
                    workers=min(2, os.cpu_count() or 1),
                    skip=tuple(cfg.select_skip),
                )
        except KeyboardInterrupt:
            print(
                f"checkpoint selection stopped: best/ is the best by validation MSE; "
                f"`crossformer-bench select {out}` scores the kept checkpoints",
                file=sys.stderr,
            )
            raise
        print(f"best/: step {choice['step']}, {choice['by']} {choice['score']}")
    return out
