"""The checkpoints the package ships, by name: every folder under ``crossformer_bench.assets``
holding a checkpoint ``config.json`` (``crossformer_cpu``, ``act_cpu``, ...), wherever the package
is installed. Nothing here imports torch.

``resolve_checkpoint`` turns what a user typed after ``--checkpoint`` into a folder: a path that
exists wins, else a shipped name; with nothing typed, a learned policy gets its default shipped
checkpoint (``<policy>_cpu``, or the only one it ships).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Any

from crossformer_bench.assets import ASSETS_DIR

# policies/checkpoint.py's FORMAT (that module imports torch); tests/test_shipped_names.py checks.
FORMAT = "crossformer-bench-checkpoint"


class CheckpointNotFound(ValueError):
    """A checkpoint that is neither an existing path nor a shipped name, or a policy whose
    default cannot be chosen; the message lists the shipped names."""


@dataclass(frozen=True)
class ShippedCheckpoint:
    """One shipped checkpoint folder and its ``config.json``."""

    name: str
    path: Path
    meta: dict[str, Any]

    @property
    def policy(self) -> str:
        return self.meta["policy"]

    @property
    def config(self) -> str:
        return self.meta.get("policy_config") or self.meta.get("model_config", {}).get("name", "")

    @property
    def datasets(self) -> list[str]:
        return list(self.meta.get("datasets", []))

    def parameters(self) -> int:
        """The number of weights stored in ``model.safetensors`` (read from its header)."""
        from safetensors import safe_open

        with safe_open(str(self.path / "model.safetensors"), "np") as f:
            return sum(math.prod(f.get_slice(k).get_shape()) for k in f.keys())


def shipped_checkpoints(assets: Path = ASSETS_DIR) -> dict[str, ShippedCheckpoint]:
    """Every shipped checkpoint, by folder name, in name order."""
    found = {}
    for config in sorted(Path(assets).glob("*/config.json")):
        try:
            meta = json.loads(config.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(meta, dict) and meta.get("format") == FORMAT and "policy" in meta:
            found[config.parent.name] = ShippedCheckpoint(config.parent.name, config.parent, meta)
    return found


def default_checkpoint(policy: str, assets: Path = ASSETS_DIR) -> ShippedCheckpoint | None:
    """``policy``'s default shipped checkpoint: ``<policy>_cpu`` if shipped, else the only one
    it ships; None when it ships none. Several and no ``<policy>_cpu``: ``CheckpointNotFound``."""
    own = [c for c in shipped_checkpoints(assets).values() if c.policy == policy]
    preferred = [c for c in own if c.name == f"{policy}_cpu"]
    if preferred or len(own) == 1:
        return (preferred or own)[0]
    if own:
        raise CheckpointNotFound(
            f"policy {policy!r} ships several checkpoints ({', '.join(c.name for c in own)}); "
            "name one"
        )
    return None


def resolve_checkpoint(
    value: str | Path | None, policy: str | None = None, assets: Path = ASSETS_DIR
) -> Path | None:
    """The checkpoint folder ``value`` names: an existing path, else a shipped name; None for
    ``value`` None: ``policy``'s default (``default_checkpoint``), None if it has none."""
    if value is None:
        found = default_checkpoint(policy, assets) if policy else None
        return found.path if found else None
    path = Path(value).expanduser()
    if path.exists():
        return path
    shipped = shipped_checkpoints(assets)
    if str(value) in shipped:
        return shipped[str(value)].path
    raise CheckpointNotFound(
        f"{str(value)!r} is neither an existing path nor a shipped checkpoint; shipped: "
        f"{', '.join(shipped) or 'none'}"
    )


def board_scores(
    board: Path | None = None, assets: Path = ASSETS_DIR
) -> dict[str, list[str]] | None:
    """Per shipped checkpoint, a line per protocol (and localizer, latency) it has board rows
    under: the overall average of those rows (the mean of their embodiments' scores, as the board
    ranks), their count and embodiments. None when there is no board file (a wheel install); a
    board that does not read raises ``leaderboard.SubmissionError``."""
    from crossformer_bench import leaderboard

    board = Path(board) if board is not None else leaderboard.BOARD
    if not (board / leaderboard.BOARD_FILE).is_file():
        return None
    shipped = shipped_checkpoints(assets)
    groups: dict[str, dict[tuple, list[dict]]] = {}
    for row in leaderboard.read_board(board):
        parts = PurePath(row.get("checkpoint") or "").parts
        name = parts[-1] if len(parts) >= 2 and parts[-2] == "assets" else None
        if name in shipped and row["policy"] == shipped[name].policy:
            how = (row["protocol"], row.get("localizer") or "", row.get("latency") or "")
            groups.setdefault(name, {}).setdefault(how, []).append({**row, "submission": "_"})
    out = {}
    for name, by_how in groups.items():
        lines = []
        for (protocol, localizer, latency), rows in sorted(by_how.items()):
            (s,) = leaderboard.standings(rows)
            label = protocol + (", own localizer" if localizer else "")
            if latency:
                label += f", {latency}{'' if latency == 'measured' else ' ms'} latency"
            embodiments = list(s["embodiments"])
            where = (
                ", ".join(embodiments) if len(embodiments) <= 3 else f"{len(embodiments)} robots"
            )
            n = s["tasks"]
            lines.append(
                f"{label}: {round(s['overall'], 3) + 0.0:.3f} ({n} row{'s' * (n != 1)}, {where})"
            )
        out[name] = lines
    return out
