"""Checkpoint folders of the learned policies: safetensors weights and JSON, never a pickle.

A checkpoint is a folder::

    config.json           format tag and version, policy, model config, image size, window,
                          heads, datasets, training step and validation MSE, benchmark version,
                          and the sha256 of the weights
    model.safetensors     the weights
    stats.json            per-dataset normalisation statistics (the training data's stats.json)
    language.safetensors  embeddings of the training instructions (so evaluation needs no encoder)

``load_checkpoint`` validates every file and raises ``CheckpointError`` naming the file and the
problem (missing, truncated, corrupt, another policy's, not ours at all). ``save_checkpoint``
writes the folder beside its destination and renames it into place, so an existing checkpoint is
replaced only by a complete one.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import torch

from crossformer_bench import __version__
from crossformer_bench.data.format import sha256
from crossformer_bench.fileio import atomic_dir
from crossformer_bench.policies.language import LanguageEncoder

FORMAT = "crossformer-bench-checkpoint"
FORMAT_VERSION = 1
CONFIG_FILE = "config.json"
MODEL_FILE = "model.safetensors"
STATS_FILE = "stats.json"
LANGUAGE_FILE = "language.safetensors"


class CheckpointError(ValueError):
    """A checkpoint folder is missing, corrupt, truncated, foreign or another policy's."""


@dataclass
class Checkpoint:
    path: Path
    meta: dict[str, Any]
    state_dict: dict[str, torch.Tensor]
    stats: dict[str, dict]
    language: LanguageEncoder

    @property
    def model_config(self) -> dict[str, Any]:
        return self.meta["model_config"]


def training_wall_s(meta: dict[str, Any]) -> float:
    """A checkpoint's training wall time with that of the checkpoint it was ``--init-from`` (a
    cooldown's own minutes are a small part of what made it); 0 where neither is recorded."""
    init = meta.get("init_from") or {}
    return float(meta.get("train_wall_s") or 0) + float(init.get("train_wall_s") or 0)


def training_time(meta: dict[str, Any]) -> str:
    """``training_wall_s`` as people read it ("14 h 15 min", "42 min"), the same in every table."""
    minutes = round(training_wall_s(meta) / 60)
    return f"{minutes // 60} h {minutes % 60} min" if minutes >= 60 else f"{minutes} min"


def _read_json(path: Path, what: str) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CheckpointError(f"{path}: missing; {what}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{path}: corrupt or not JSON ({e})") from None


def save_checkpoint(
    path: str | os.PathLike,
    *,
    policy: str,
    model_config: dict[str, Any],
    state_dict: dict[str, torch.Tensor],
    stats: dict[str, dict],
    language: LanguageEncoder,
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write a checkpoint folder at ``path`` (replacing one there only once this one is whole)."""
    from safetensors.torch import save_file

    path = Path(path)
    with atomic_dir(path) as tmp:
        tensors = {k: v.detach().to("cpu").contiguous() for k, v in state_dict.items()}
        save_file(tensors, str(tmp / MODEL_FILE))
        (tmp / STATS_FILE).write_text(json.dumps(stats, indent=1) + "\n")
        language.save(tmp / LANGUAGE_FILE)
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "policy": policy,
            "benchmark_version": __version__,
            "model_config": model_config,
            "image_size": model_config.get("image_size"),
            "window": model_config.get("window"),
            "heads": model_config.get("heads"),
            "datasets": sorted(stats),
            **(extra or {}),
            "model_sha256": sha256(tmp / MODEL_FILE),
        }
        (tmp / CONFIG_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return path


# Dtypes a checkpoint's weights may be stored in (``export_checkpoint``); loading casts them to
# the model's own dtype. float16 halves a shipped checkpoint (its 11-bit mantissa rounds a weight
# by at most 2**-11 of its size); bfloat16 keeps the range but rounds 8x coarser.
WEIGHT_DTYPES = {"float32": torch.float32, "float16": torch.float16, "bfloat16": torch.bfloat16}


def export_checkpoint(
    src: str | os.PathLike, dst: str | os.PathLike, dtype: str = "float16"
) -> Path:
    """Write a copy of checkpoint ``src`` at ``dst`` with its floating-point weights stored as
    ``dtype`` (to ship it small); the config records the dtype and where it came from."""
    if dtype not in WEIGHT_DTYPES:
        raise ValueError(f"unknown weight dtype {dtype!r}; valid: {', '.join(WEIGHT_DTYPES)}")
    ckpt = load_checkpoint(src)
    target = WEIGHT_DTYPES[dtype]
    model_config, weights, dropped = trained_part(ckpt)
    state = {k: v.to(target) if v.is_floating_point() else v for k, v in weights.items()}
    drop = {
        "format",
        "format_version",
        "policy",
        "benchmark_version",
        "model_config",
        "image_size",
        "window",
        "heads",
        "datasets",
        "model_sha256",
    }
    extra = {k: v for k, v in ckpt.meta.items() if k not in drop}
    extra |= {
        "weights_dtype": dtype,
        # A re-exported checkpoint keeps the run it first came from.
        "exported_from": ckpt.meta.get("exported_from")
        or {"path": str(src), "sha256": ckpt.meta["model_sha256"]},
    }
    if dropped:  # recorded by module (e.g. image_encoders.nav), with their size
        extra["dropped_untrained"] = {
            "modules": sorted({".".join(k.split(".")[:2]) for k in dropped}),
            "parameters": sum(ckpt.state_dict[k].numel() for k in dropped),
        }
    return save_checkpoint(
        dst,
        policy=ckpt.meta["policy"],
        model_config=model_config,
        state_dict=state,
        stats=ckpt.stats,
        language=ckpt.language,
        extra=extra,
    )


def trained_part(ckpt: Checkpoint) -> tuple[dict[str, Any], dict[str, torch.Tensor], list[str]]:
    """The checkpoint's model config and weights without what its training never reached, and the
    dropped tensors' names: the heads none of its datasets is controlled through (with their
    readouts, execution and the tokenizers only their embodiments read), and any tensor the
    policy's model no longer builds for the heads left. Nothing the kept heads compute changes:
    no head attends to another's readouts, and padded inputs are never attended to."""
    from crossformer_bench.data.datasets import DATASETS
    from crossformer_bench.policies import POLICIES

    config = dict(ckpt.model_config)
    trained = {DATASETS[d].head for d in ckpt.meta.get("datasets", ()) if d in DATASETS}
    heads = config.get("heads")
    if isinstance(heads, list) and trained and trained < set(heads):
        config["heads"] = [h for h in heads if h in trained]
        for key in ("readout_steps", "execution"):
            if isinstance(config.get(key), dict):
                config[key] = {h: v for h, v in config[key].items() if h in trained}
    factory = POLICIES.get(ckpt.meta["policy"])
    if not hasattr(factory, "model_class"):
        return ckpt.model_config, ckpt.state_dict, []
    try:
        model = factory.model_class(factory.config_class.from_dict(config))
    except (TypeError, ValueError) as e:
        raise CheckpointError(f"{ckpt.path}/{CONFIG_FILE}: bad model config ({e})") from None
    own = model.state_dict()
    kept = {k: v for k, v in ckpt.state_dict.items() if k in own}
    load_weights(model, replace(ckpt, state_dict=kept))  # a missing or reshaped tensor: an error
    return config, kept, sorted(set(ckpt.state_dict) - set(kept))


def read_meta(path: str | os.PathLike, policy: str | None = None) -> dict[str, Any]:
    """The checkpoint's ``config.json``, checked to be ours (and ``policy``'s when given)."""
    path = Path(path)
    if not path.is_dir():
        raise CheckpointError(
            f"{path}: not a checkpoint folder (expected {CONFIG_FILE}, "
            f"{MODEL_FILE}, {STATS_FILE}, {LANGUAGE_FILE} inside)"
        )
    cfg = path / CONFIG_FILE
    meta = _read_json(cfg, f"{path} is not a checkpoint folder")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{cfg}: not a crossformer-bench checkpoint (a foreign file)")
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(
            f"{cfg}: checkpoint format version {meta.get('format_version')!r}, this "
            f"crossformer-bench reads {FORMAT_VERSION}"
        )
    if policy is not None and meta.get("policy") != policy:
        raise CheckpointError(
            f"{path}: a checkpoint of policy {meta.get('policy')!r}, not {policy!r}"
        )
    for key in ("model_config", "model_sha256"):
        if key not in meta:
            raise CheckpointError(f"{cfg}: no {key!r} entry")
    return meta


def load_checkpoint(path: str | os.PathLike, policy: str | None = None) -> Checkpoint:
    """Read and validate a checkpoint folder (see the module docstring); never unpickles."""
    from safetensors.torch import load_file

    path = Path(path)
    meta = read_meta(path, policy)
    weights = path / MODEL_FILE
    if not weights.is_file():
        raise CheckpointError(f"{weights}: missing")
    if sha256(weights) != meta["model_sha256"]:
        raise CheckpointError(
            f"{weights}: corrupt or truncated (sha256 differs from {CONFIG_FILE})"
        )
    try:
        state = load_file(str(weights))
    except Exception as e:  # safetensors raises several types for a bad file
        raise CheckpointError(f"{weights}: not a readable safetensors file ({e})") from None
    stats_file = path / STATS_FILE
    stats = _read_json(stats_file, "the checkpoint has no normalisation statistics")
    if not isinstance(stats, dict) or not all(
        isinstance(v, dict) and "actions" in v for v in stats.values()
    ):
        raise CheckpointError(f"{stats_file}: expected {{dataset: {{'actions': ...}}}}")
    lang_file = path / LANGUAGE_FILE
    if not lang_file.is_file():
        raise CheckpointError(f"{lang_file}: missing")
    try:
        language = LanguageEncoder.load(lang_file)
    except ValueError as e:
        raise CheckpointError(str(e)) from None
    return Checkpoint(path, meta, state, stats, language)


def load_weights(model: torch.nn.Module, ckpt: Checkpoint) -> None:
    """Load ``ckpt``'s weights into ``model``; any missing, extra or reshaped tensor is an error."""
    own = model.state_dict()
    missing = sorted(set(own) - set(ckpt.state_dict))
    extra = sorted(set(ckpt.state_dict) - set(own))
    shapes = [
        f"{k} {tuple(ckpt.state_dict[k].shape)} != {tuple(v.shape)}"
        for k, v in own.items()
        if k in ckpt.state_dict and ckpt.state_dict[k].shape != v.shape
    ]
    if missing or extra or shapes:
        raise CheckpointError(
            f"{ckpt.path / MODEL_FILE}: weights do not fit the model of {CONFIG_FILE} "
            f"(missing {missing[:5]}, unexpected {extra[:5]}, shapes {shapes[:5]})"
        )
    model.load_state_dict(ckpt.state_dict)
