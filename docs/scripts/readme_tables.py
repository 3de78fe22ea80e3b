"""Write the generated tables of the README and the docs from the spec and the board.

    .venv/bin/python docs/scripts/readme_tables.py           # rewrite the regions
    .venv/bin/python docs/scripts/readme_tables.py --check   # exit 1 if one is out of date

A generated table sits between two marker comments, ``<!-- NAME:start -->`` and
``<!-- NAME:end -->``; everything between them is replaced, nothing outside is touched. The
tables come from ``crossformer_bench.spec`` (the env and embodiment tables), the shipped
checkpoints' ``assets/*/config.json`` and weights (the checkpoint table and the
``checkpoints`` listing), the wheel's contents (``bench/results/wheel_contents.json``), the
experts' sweep over
unused seeds (``bench/results/expert_seeds.json``) and
``leaderboard/board.csv`` (every results table, through ``crossformer_bench.leaderboard``), so
they cannot drift from the data: ``tests/test_docs.py`` fails when a file's regions differ from
what this writes now.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from safetensors import safe_open

from crossformer_bench.evaluation.protocol import PROTOCOLS
from crossformer_bench.leaderboard import read_board, render_board
from crossformer_bench.policies.checkpoint import training_time
from crossformer_bench.spec import (
    EMBODIMENTS,
    ENVS,
    HEADS,
    PROPRIO_DIMS,
    EnvSpec,
    suite_env_specs,
)

ROOT = Path(__file__).resolve().parents[2]

# The shipped CrossFormer checkpoint and the reference policies every results table shows.
CROSSFORMER = ("crossformer", "assets/crossformer_cpu")
REFERENCES = ("expert", "random", "mean-action", "replay")


def _md(head: Sequence[str], body: Sequence[Sequence[str]], right: int = 0) -> str:
    """A markdown table; its last ``right`` columns aligned right."""
    rule = [" --- |"] * (len(head) - right) + [" ---: |"] * right
    lines = ["| " + " | ".join(head) + " |", "|" + "".join(rule)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def _kind(spec: EnvSpec) -> str:
    if spec.data_only:
        return "data only"
    return "headroom" if spec.headroom else "paper"


def _trials(spec: EnvSpec) -> str:
    """The paper and extended protocols' trial counts, in the row's unit."""
    if spec.data_only:
        return "-"
    paper, extended = (PROTOCOLS[p].trials(spec) for p in ("paper", "extended"))
    return f"{paper} / {extended} {spec.trial_unit}"


def env_table() -> str:
    """Every built env: id, embodiment, metric and the protocols' trial counts."""
    head = ["env id", "embodiment", "task", "metric", "trials (paper / extended)", "suite"]
    body = [
        [f"`{s.id}`", s.embodiment, s.task, f"`{s.metric}`", _trials(s), _kind(s)]
        for s in ENVS.values()
        if s.registered
    ]
    return _md(head, body)


def embodiment_table() -> str:
    """Every embodiment: its head (action, dimension, chunk), control rate, sensors, and the
    paper dataset its data stands in for."""
    head = ["embodiment", "head", "action (dim)", "chunk", "control", "cameras", "proprio",
            "stands in for"]  # fmt: skip
    body = []
    for e in EMBODIMENTS.values():
        h = HEADS[e.head]
        cameras = ", ".join(f"`{c}`" for c in e.cameras) or "-"
        proprio = f"`{e.proprio}` ({PROPRIO_DIMS[e.proprio]})" if e.proprio else "-"
        data = "zero-shot: no data" if e.zero_shot else e.paper_dataset
        action = f"{h.action} ({h.action_dim})"
        rate = f"{e.control_hz:g} Hz"
        body.append([e.name, f"`{h.name}`", action, str(h.chunk), rate, cameras, proprio, data])
    return _md(head, body)


# A checkpoint's page under docs/training/ (by folder, else by policy), with its title.
CHECKPOINT_PAGES = {
    "crossformer_cpu": ("crossformer.md", "CrossFormer"),
    "convbc_aloha": ("../LEARNERS.md", "Conv BC"),
}
POLICY_PAGES = {
    "crossformer": ("single-robot.md", "Single-robot and Octo-like"),
    "act": ("act.md", "ACT"),
    "vint": ("vint.md", "ViNT-like"),
    "aligned": ("aligned.md", "Aligned actions"),
    "mlp": ("mlp.md", "Proprio MLP"),
}


def _parameters(weights: Path) -> str:
    with safe_open(str(weights), "np") as f:
        n = sum(math.prod(f.get_slice(k).get_shape()) for k in f.keys())
    return f"{n / 1e6:.2f}M"


def checkpoint_table(assets: Path = ROOT / "assets") -> str:
    """Every shipped checkpoint of a learned policy, from its ``config.json`` and weights."""
    head = ["checkpoint", "policy, config", "parameters", "data (`--mixture`)", "step",
            "validation MSE", "training wall time to it", "page"]  # fmt: skip
    body = []
    for config_file in sorted(assets.glob("*/config.json")):
        folder = config_file.parent
        c = json.loads(config_file.read_text(encoding="utf-8"))
        page = CHECKPOINT_PAGES.get(folder.name, POLICY_PAGES.get(c["policy"]))
        body.append([
            f"`assets/{folder.name}`",
            f"`{c['policy']}`, `{c['policy_config']}`",
            _parameters(folder / "model.safetensors"),
            f"`{c['mixture']}`",
            str(c["step"]) + (f" (from {init['step']})" if (init := c.get("init_from")) else ""),
            f"{c['val_mse']:.3f}",
            training_time(c),
            f"[{page[1]}]({page[0]})" if page else "",
        ])  # fmt: skip
    return _md(head, body)


def checkpoint_listing() -> str:
    """What ``crossformer-bench checkpoints`` prints in the source tree, as a text block."""
    from io import StringIO

    from rich.console import Console

    from crossformer_bench.cli.info import checkpoints_table

    table, _ = checkpoints_table()
    table.title, table.box = None, None
    out = Console(file=StringIO(), width=200, color_system=None, legacy_windows=False)
    out.print(table)
    lines = [line.rstrip() for line in out.file.getvalue().splitlines()]
    return "```text\n" + "\n".join(line for line in lines if line) + "\n```"


WHEEL_PARTS = {
    "modules": "Python modules (`crossformer_bench`, `.envs`, `.policies`)",
    "scenes": "scene XMLs (`envs/*/xmls`)",
    "robots": "robot meshes and licences (`assets/franka_panda`, `kuka_iiwa`, `xarm6`)",
    "go1_experts": "Go1 RL experts (`assets/go1_expert`, `go1_robust_expert`: `policy.zip`, stats)",
    "checkpoints": "{n} learned checkpoints (`assets/<name>`: weights, config, stats, language, "
    "curve)",
    "other": "`assets/README.md` and the `dist-info` files",
}


def wheel_table(path: Path = ROOT / "bench/results/wheel_contents.json") -> str:
    """What the wheel holds, by part, from ``bench/wheel_contents.py``'s last run."""
    w = json.loads(path.read_text(encoding="utf-8"))
    parts = w["parts"]
    files = sum(p["files"] for p in parts.values())
    unpacked = sum(p["unpacked"] for p in parts.values())
    size = w["wheel_bytes"]
    lead = (
        f"The wheel is {size / 1e6:.1f} MB ({size / 2**20:.1f} MiB) and holds {files} files, "
        f"{unpacked / 1e6:.1f} MB once unpacked (`bench/wheel_contents.py`)."
    )
    body = [
        [WHEEL_PARTS[name].format(n=len(w["checkpoints"])), str(p["files"]),
         f"{p['unpacked'] / 1e6:.2f} MB", f"{p['compressed'] / 1e6:.2f} MB"]
        for name, p in parts.items()
    ]  # fmt: skip
    return lead + "\n\n" + _md(["part", "files", "unpacked", "in the wheel"], body, right=3)


def standings(protocol: str | None = None) -> str:
    """The board's standings (``leaderboard show``), of one protocol's rows or of all."""
    rows = [r for r in read_board() if protocol is None or r["protocol"] == protocol]
    return render_board(rows, "md").rstrip("\n")


def _cell(row: Mapping | None) -> str:
    """A board row's score, with its interval where the protocol has one, and its trial count."""
    if row is None:
        return ""
    score = f"{round(row['score'], 2) + 0.0:.2f}"
    if row["ci_low"] is not None:
        score += f" [{round(row['ci_low'], 2) + 0.0:.2f}, {round(row['ci_high'], 2) + 0.0:.2f}]"
    return f"{score} ({row['trials']})"


def _shipped_crossformer(row: Mapping) -> bool:
    return (row["policy"], row["checkpoint"]) == CROSSFORMER


def _reference(name: str) -> Callable[[Mapping], bool]:
    return lambda row: row["policy"] == name and not row["checkpoint"]


def row_table(protocol: str) -> str:
    """Per evaluated row: the shipped CrossFormer and the reference policies on ``protocol``
    (from the board), beside the paper's real-robot CrossFormer."""
    board = [r for r in read_board() if r["protocol"] == protocol and not r["localizer"]]
    columns: list[tuple[str, Callable[[Mapping], bool]]] = [
        ("CrossFormer (`assets/crossformer_cpu`)", _shipped_crossformer),
        *((name, _reference(name)) for name in REFERENCES),
    ]
    head = ["row", "metric", *(label for label, _ in columns), "paper: CrossFormer"]
    body = []
    for spec in suite_env_specs("all"):
        cells = []
        for _, match in columns:
            found = [r for r in board if r["env_id"] == spec.id and match(r)]
            cells.append(_cell(found[0] if found else None))
        paper = "" if spec.paper_score is None else f"{spec.paper_score:.2f}"
        name = spec.id.split("/", 1)[1].rsplit("-v", 1)[0].replace("-", " ")
        body.append([name, f"`{spec.metric}`", *cells, paper])
    return _md(head, body)


# file (relative to the root) -> region name -> what fills it
def expert_table(path: Path = ROOT / "bench/results/expert_seeds.json") -> str:
    """Each evaluated row's expert on seeds no protocol uses (``bench/expert_seeds.py``'s
    record): successes, share and the failing seeds; a row not yet swept says so."""
    done = json.loads(path.read_text()) if path.exists() else {}
    body = []
    for row in suite_env_specs("all"):
        if not row.registered:
            continue
        r = done.get(row.id)
        if r is None:
            body.append([f"`{row.id}`", "not yet swept", "", ""])
            continue
        n, ok = r["episodes"], r["successes"]
        failed = ", ".join(f"{s:,}" for s in r["failed_seeds"]) or "-"
        body.append([f"`{row.id}`", f"{ok} / {n}", f"{ok / n:.1%}", failed])
    return _md(["env id", "expert successes", "share", "failing seeds"], body)


REGIONS: dict[str, dict[str, Callable[[], str]]] = {
    "README.md": {"envs": env_table, "results": lambda: standings("extended")},
    "docs/environments/index.md": {
        "envs": env_table,
        "embodiments": embodiment_table,
        "experts": expert_table,
    },
    "docs/leaderboard.md": {"board": standings},
    "docs/training/index.md": {"checkpoints": checkpoint_table},
    "docs/PACKAGING.md": {"checkpoint-listing": checkpoint_listing, "wheel": wheel_table},
    "docs/results/index.md": {
        "rows-extended": lambda: row_table("extended"),
        "rows-paper": lambda: row_table("paper"),
    },
}


def fill(text: str, name: str, body: str, source: str = "") -> str:
    """``text`` with the region ``name`` holding ``body`` (a blank line either side)."""
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i or text.count(start) != 1 or text.count(end) != 1:
        raise ValueError(f"{source}: needs one {start} and, after it, one {end}")
    return text[: i + len(start)] + "\n\n" + body + "\n\n" + text[j:]


def expected(root: Path = ROOT) -> dict[Path, str]:
    """Each file with generated regions, as this script writes it now."""
    out = {}
    for rel, regions in REGIONS.items():
        path = root / rel
        text = path.read_text(encoding="utf-8")
        for name, make in regions.items():
            text = fill(text, name, make(), rel)
        out[path] = text
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report out-of-date files")
    args = parser.parse_args(argv)
    stale = []
    for path, text in expected().items():
        if path.read_text(encoding="utf-8") != text:
            stale.append(path.relative_to(ROOT))
            if not args.check:
                path.write_text(text, encoding="utf-8")
    verb = "out of date" if args.check else "rewritten"
    for path in stale:
        print(f"{path}: {verb}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
