"""The ViNT-like model: context frames and a goal, one token each, through a transformer to the
waypoint chunk and the temporal distance to the goal.

``predict`` gives the normalised waypoints toward the batch's goal (``task["image_nav"]``: at
evaluation the topological map's next subgoal); ``distance`` the steps from the context's last
frame to any goal images. ``forward`` trains both: the masked L1 action loss, plus
``distance_weight`` times the L1 between the predicted and the true distance (over
``max_distance``) to the windows' future frame (``task["future_image_nav"]``, ``future_steps``).
Padded timesteps (before an episode's start) are masked out of the attention.
"""

from __future__ import annotations

import torch
from torch import nn

from crossformer_bench import spec
from crossformer_bench.policies.crossformer.modeling import image_floats
from crossformer_bench.policies.crossformer.tokenizers import ImageTokenizer
from crossformer_bench.policies.losses import HEAD_NAMES, batch_heads, masked_l1
from crossformer_bench.policies.vint.configuration import ViNTConfig

HEAD = "nav"
VIEW = spec.IMAGE_NAV
FUTURE = f"future_{VIEW}"


class ViNTModel(nn.Module):
    """See the module docstring."""

    def __init__(self, config: ViNTConfig):
        super().__init__()
        self.config = c = config
        self.chunk, self.action_dim = spec.HEADS[HEAD].chunk, spec.HEADS[HEAD].action_dim
        cells = c.encoder.cells(c.image_size)
        self.obs_encoder = ImageTokenizer(c.encoder, 3, c.token_dim, None, cells)
        self.goal_encoder = ImageTokenizer(c.encoder, 6, c.token_dim, None, cells)
        self.pos = nn.Parameter(torch.randn(1, c.window + 1, c.token_dim) * 0.02)
        layer = nn.TransformerEncoderLayer(
            c.token_dim, c.attention_heads, c.mlp_dim, c.dropout, batch_first=True, norm_first=True
        )
        self.transformer = nn.TransformerEncoder(layer, c.layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(c.token_dim)
        self.action_head = nn.Sequential(
            nn.Linear(c.token_dim, c.mlp_dim), nn.GELU(), nn.Linear(c.mlp_dim, self.chunk * 2)
        )
        self.distance_head = nn.Sequential(
            nn.Linear(c.token_dim, c.mlp_dim), nn.GELU(), nn.Linear(c.mlp_dim, 1)
        )

    def context(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The context frames' tokens (B, W, d), their padding (B, W: True = padded) and the last
        frame (B, 3, H, W)."""
        obs = batch["observation"]
        frames = image_floats(obs[VIEW])  # (B, W, 3, H, W)
        b, w = frames.shape[:2]
        tokens = self.obs_encoder(frames.flatten(0, 1)).mean(1).view(b, w, -1)
        padded = ~(obs["timestep_pad_mask"].bool() & obs["pad_mask_dict"][VIEW].bool())
        return tokens, padded, frames[:, -1]

    def _readout(
        self, ctx: tuple[torch.Tensor, torch.Tensor, torch.Tensor], goal: torch.Tensor
    ) -> torch.Tensor:
        """The pooled output (B, d) for goal images ``goal`` (B, 3, H, W) after the context."""
        tokens, padded, last = ctx
        goal_token = self.goal_encoder(torch.cat([last, goal], dim=1)).mean(1)
        x = torch.cat([tokens, goal_token[:, None]], dim=1) + self.pos
        pad = torch.cat([padded, padded.new_zeros(padded.shape[0], 1)], dim=1)
        out = self.transformer(x, src_key_padding_mask=pad)
        keep = (~pad).float()[..., None]
        return self.norm((out * keep).sum(1) / keep.sum(1))

    def _heads(self, batch: dict, heads: list[str] | None) -> list[str]:
        return batch_heads(batch, self.config.heads, heads)

    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Normalised waypoint chunks (B, 1, chunk, 2) toward ``task["image_nav"]``."""
        if not self._heads(batch, heads):
            return {}
        out = self._readout(self.context(batch), image_floats(batch["task"][VIEW]))
        return {HEAD: self.action_head(out).view(-1, 1, self.chunk, self.action_dim)}

    def distance(self, batch: dict, goals: torch.Tensor) -> torch.Tensor:
        """Predicted steps (N,) from the context's last frame to the goal images (N, H, W, 3).

        A context of batch 1 is encoded once and scored against all N goals (the localizer's
        case: one robot's frames against the map's nodes); otherwise the batch is N."""
        ctx = self.context(batch)
        n = goals.shape[0]
        if ctx[0].shape[0] == 1 and n != 1:
            ctx = tuple(t.expand(n, *t.shape[1:]) for t in ctx)
        out = self._readout(ctx, image_floats(goals))
        return self.distance_head(out)[:, 0] * self.config.max_distance

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        """The masked L1 action loss plus the weighted distance loss; metrics include the
        distance's mean absolute error in steps (``distance/nav``)."""
        ctx = self.context(batch)
        task = batch["task"]
        preds = {}
        if self._heads(batch, None):
            out = self._readout(ctx, image_floats(task[VIEW]))
            preds[HEAD] = self.action_head(out).view(-1, 1, self.chunk, self.action_dim)
        loss, metrics = masked_l1(preds, batch)
        rows = (
            task["pad_mask_dict"][FUTURE].bool()
            & batch["head_mask"][:, HEAD_NAMES.index(HEAD)].bool()
        )
        if rows.any():
            h = self.config.max_distance
            pred = self.distance_head(self._readout(ctx, image_floats(task[FUTURE])))[:, 0]
            err = (pred - task["future_steps"].float() / h).abs()[rows]
            loss = loss + self.config.distance_weight * err.mean() * rows.float().mean()
            metrics["distance/nav"] = float(err.mean().detach()) * h
            metrics["loss"] = float(loss.detach())
        return loss, metrics
