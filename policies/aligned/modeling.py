"""The aligned-action model: the CrossFormer architecture as Yang et al. 2024 align it.

One camera view at a time in one input slot: a navigation row's egocentric view and its goal go
where a manipulation row's workspace view goes (the workspace encoder, FiLM and goal stacking
for both). One action space: every row reads out through the single-arm head (7-D, chunk 4),
and a navigation row's 2-D waypoint is its first two dimensions (the end effector's x and y),
the rest unused. No embodiment-specific head: ``predict`` gives each asked head its slice of
the one output, every row read as the shared head reads its window (the slot's stacked frames,
the single-arm head's timesteps). The loss is the shared masked L1 over each row's own
dimensions.
"""

from __future__ import annotations

import torch

from crossformer_bench import spec
from crossformer_bench.policies.aligned.configuration import SHARED_HEAD
from crossformer_bench.policies.crossformer.configuration import (
    VIEWS,
    readout_group,
)
from crossformer_bench.policies.crossformer.modeling import CrossFormerModel
from crossformer_bench.policies.losses import HEAD_NAMES, batch_heads, masked_l1

SLOT = spec.IMAGE_PRIMARY  # the one camera slot
NAV_VIEW = spec.IMAGE_NAV


def merge_views(batch: dict) -> dict:
    """``batch`` with each navigation row's view, its mask and its goal moved into the shared
    slot (``image_primary``), and the navigation view gone."""
    obs, task = dict(batch["observation"]), dict(batch["task"])
    if NAV_VIEW not in obs:
        return batch
    nav_rows = batch["head_mask"][:, HEAD_NAMES.index("nav")].bool()
    obs_masks, task_masks = dict(obs["pad_mask_dict"]), dict(task["pad_mask_dict"])
    nav, nav_mask = obs.pop(NAV_VIEW), obs_masks.pop(NAV_VIEW)
    goal, goal_mask = task.pop(NAV_VIEW), task_masks.pop(NAV_VIEW)
    if SLOT not in obs:
        obs[SLOT], obs_masks[SLOT] = nav, nav_mask
        task[SLOT], task_masks[SLOT] = goal, goal_mask
    else:
        rows = nav_rows.view(-1, *([1] * (nav.dim() - 1)))
        obs[SLOT] = torch.where(rows, nav, obs[SLOT])
        obs_masks[SLOT] = torch.where(nav_rows[:, None], nav_mask, obs_masks[SLOT])
        task[SLOT] = torch.where(rows[:, 0], goal, task[SLOT])
        task_masks[SLOT] = torch.where(nav_rows, goal_mask, task_masks[SLOT])
    obs["pad_mask_dict"], task["pad_mask_dict"] = obs_masks, task_masks
    return {**batch, "observation": obs, "task": task}


class AlignedModel(CrossFormerModel):
    """See the module docstring."""

    def __init__(self, config):
        super().__init__(config)
        # Navigation rows see through the shared slot's encoder and read out through the shared
        # head: the navigation view's encoder, position embeddings, readouts and head go unused.
        nav = VIEWS[NAV_VIEW]
        del self.image_encoders[nav.encoder], self.position[nav.group]
        for head in config.heads:
            if head != SHARED_HEAD:
                del self.position[readout_group(head)], self.action_heads[head]

    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Each asked head's (B, k, chunk, its action_dim) slice of the shared head's chunks."""
        heads = batch_heads(batch, tuple(self.config.heads), heads)
        if not heads:
            return {}
        merged = merge_views(batch)
        obs = merged["observation"]
        keys = [k for k in (SLOT, *self.proprio_keys) if k in obs]
        if not all_groups:
            keys = [k for k in keys if bool(obs["pad_mask_dict"][k].any())]
        merged = self.frames(merged, keys, [SHARED_HEAD])
        out = self.transformer(*self.tokenize(merged, keys, [SHARED_HEAD]))
        chunks = self.action_heads[SHARED_HEAD](out[readout_group(SHARED_HEAD)])
        return {h: chunks[..., : spec.HEADS[h].action_dim] for h in heads}

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        return masked_l1(self.predict(batch, all_groups=all_groups), batch)
