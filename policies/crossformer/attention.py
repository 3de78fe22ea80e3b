"""Token groups and the block-wise causal attention rules, stated once, by group kind.

The sequence is ``[task groups] [obs groups, readout groups] x window`` (paper section 3). Every
group is ``task_*``, ``obs_*`` or ``readout_*``; who may attend to whom is this table:

============  ==================================================================================
query         may attend to
============  ==================================================================================
``task_*``    every task token
``obs_*``     every task token, and observation tokens at the same or an earlier timestep
``readout_h`` every task token, observation tokens at the same or an earlier timestep, and its
              own group ``readout_h`` at the same or an earlier timestep; never another head's
              readouts
============  ==================================================================================

Nothing but a readout group itself attends to readouts, so adding a head never changes what the
other heads or the observations compute. A padded token (a camera the embodiment lacks, a
timestep before the episode's start, a masked instruction) is never attended to; every token
attends to itself, so no attention row is empty.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

TASK, OBS, READOUT = "task", "obs", "readout"

# (query kind, key kind) -> rule: "all" (any timestep), "causal" (key timestep <= query's),
# "own_causal" (the same group only, key timestep <= query's). Pairs not listed: never.
ATTENTION_RULES: dict[tuple[str, str], str] = {
    (TASK, TASK): "all",
    (OBS, TASK): "all",
    (OBS, OBS): "causal",
    (READOUT, TASK): "all",
    (READOUT, OBS): "causal",
    (READOUT, READOUT): "own_causal",
}


def group_kind(name: str) -> str:
    kind = name.split("_", 1)[0]
    if kind not in (TASK, OBS, READOUT):
        raise ValueError(f"token group {name!r} must be named task_*, obs_* or readout_*")
    return kind


@dataclass
class TokenGroup:
    """A named block of tokens with its padding mask.

    Task groups: ``tokens`` (B, n, d), ``mask`` (B,). Observation and readout groups are per
    timestep: ``tokens`` (B, W, n, d), ``mask`` (B, W); a group with fewer timesteps than the
    window covers its last ones. ``mask`` is True where the tokens are real.
    """

    name: str
    tokens: torch.Tensor
    mask: torch.Tensor

    @property
    def kind(self) -> str:
        return group_kind(self.name)

    @property
    def per_timestep(self) -> bool:
        return self.kind != TASK


@dataclass
class Layout:
    """Where each group's tokens sit in the flat sequence, and the (B, L, L) attention mask."""

    slices: dict[str, list[slice]]  # group -> one slice per timestep (one slice for task groups)
    mask: torch.Tensor  # (B, L, L) bool, True = the query (row) may attend to the key (column)


def assemble(task: list[TokenGroup], timestep: list[TokenGroup]) -> tuple[torch.Tensor, Layout]:
    """Flatten the groups into ``[task] [obs..., readouts...] x W`` and build the attention mask."""
    pieces, valid, slices = [], [], {}
    meta: list[tuple[str, str, int]] = []  # (group, kind, timestep) per token
    pos = 0

    def add(name, kind, t, tokens, mask):
        nonlocal pos
        n = tokens.shape[1]
        pieces.append(tokens)
        valid.append(mask[:, None].expand(-1, n))
        slices.setdefault(name, []).append(slice(pos, pos + n))
        meta.extend([(name, kind, t)] * n)
        pos += n

    for g in task:
        if g.per_timestep:
            raise ValueError(f"{g.name}: a task group has no timestep axis")
        add(g.name, g.kind, -1, g.tokens, g.mask)
    ordered = sorted(timestep, key=lambda g: g.kind == READOUT)  # observations before readouts
    window = max((g.tokens.shape[1] for g in ordered), default=0)
    for t in range(window):
        for g in ordered:
            first = window - g.tokens.shape[1]  # a group may cover only the last timesteps
            if t >= first:
                add(g.name, g.kind, t, g.tokens[:, t - first], g.mask[:, t - first])
    x = torch.cat(pieces, dim=1)
    rules = rule_mask(meta, x.device)
    keys = torch.cat(valid, dim=1)  # (B, L)
    eye = torch.eye(len(meta), dtype=torch.bool, device=x.device)
    mask = (rules[None] & keys[:, None, :]) | eye[None]
    return x, Layout(slices, mask)


def rule_mask(meta: list[tuple[str, str, int]], device=None) -> torch.Tensor:
    """The (L, L) mask of ``ATTENTION_RULES`` over tokens described by (group, kind, timestep)."""
    ids = {name: i for i, name in enumerate(dict.fromkeys(m[0] for m in meta))}
    group = torch.tensor([ids[m[0]] for m in meta], device=device)
    steps = torch.tensor([m[2] for m in meta], device=device)
    causal = steps[None, :] <= steps[:, None]
    same = group[None, :] == group[:, None]
    out = torch.zeros(len(meta), len(meta), dtype=torch.bool, device=device)
    of_kind = {
        k: torch.tensor([m[1] == k for m in meta], device=device) for k in (TASK, OBS, READOUT)
    }
    for (query, key), rule in ATTENTION_RULES.items():
        block = of_kind[query][:, None] & of_kind[key][None, :]
        if rule == "causal":
            block = block & causal
        elif rule == "own_causal":
            block = block & causal & same
        out |= block
    return out
