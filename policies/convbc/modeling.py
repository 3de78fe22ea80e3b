"""The conv BC model: per view a FiLM conv encoder over the frame history (and the goal image),
per head an MLP from the views, the instruction and the proprio to one action chunk.

Same batch layout and interface as the other learned policies (``forward`` -> loss and metrics,
``predict`` -> normalised chunks), so the shared trainer and the inference wrapper drive it.
A goal image enters times its task mask (zeros where the instruction carries the task). The
instruction does too on heads with a goal view; a head without one (ALOHA) always reads it, as
evaluation always gives it there (the windows' mask drop only chooses between the two).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from crossformer_bench import spec
from crossformer_bench.policies.convbc.configuration import GOAL_VIEWS, ConvBCConfig
from crossformer_bench.policies.crossformer.configuration import LANGUAGE_DIM, VIEWS
from crossformer_bench.policies.losses import batch_heads, masked_l1
from crossformer_bench.policies.torch_utils import layer_norm_mlp


def head_views(head: str) -> tuple[str, ...]:
    """The camera views of the embodiments controlled through ``head``."""
    return spec.head_inputs((head,))[0]


def head_proprio(head: str) -> str | None:
    """The proprio observation of ``head``'s embodiments, if they have one."""
    keys = spec.head_inputs((head,))[1]
    return keys[0] if keys else None


class FiLMConv(nn.Module):
    """A stride-2 3x3 convolution, GroupNorm, FiLM (identity at initialisation), ReLU."""

    def __init__(self, cin: int, cout: int, groups: int, film_dim: int | None):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 3, stride=2, padding=1)
        self.norm = nn.GroupNorm(groups, cout)
        self.film = None
        if film_dim:
            self.film = nn.Linear(film_dim, 2 * cout)
            nn.init.zeros_(self.film.weight)
            nn.init.zeros_(self.film.bias)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        x = self.norm(self.conv(x))
        if self.film is not None:
            scale, shift = self.film(cond)[:, :, None, None].chunk(2, dim=1)
            x = x * (1 + scale) + shift
        return F.relu(x)


class ViewEncoder(nn.Module):
    """One view's frames (and goal) stacked on the channels -> a ``view_dim`` feature."""

    def __init__(self, channels: int, c: ConvBCConfig, film: bool):
        super().__init__()
        widths = (channels, *c.widths)
        film_dim = c.film_dim if film else None
        self.blocks = nn.ModuleList(
            FiLMConv(widths[i], widths[i + 1], c.groups, film_dim) for i in range(len(c.widths))
        )
        self.proj = nn.Linear(c.widths[-1] * c.cells, c.view_dim)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        x = x - 0.5
        for block in self.blocks:
            x = block(x, cond)
        return F.relu(self.proj(x.flatten(1)))


def _mlp(n_in: int, n_out: int, c: ConvBCConfig) -> nn.Sequential:
    return layer_norm_mlp(n_in, n_out, c.hidden, c.mlp_layers, c.dropout, nn.ReLU)


def _images(x: torch.Tensor) -> torch.Tensor:
    """uint8 images (0..255) or augmented floats (0..1) as floats in [0, 1]."""
    return x.float() / 255.0 if x.dtype == torch.uint8 else x.float()


class ConvBCModel(nn.Module):
    """See the module docstring."""

    def __init__(self, config: ConvBCConfig):
        super().__init__()
        self.config = c = config
        views, proprio = spec.head_inputs(c.heads)
        self.language = nn.Linear(LANGUAGE_DIM, c.film_dim)
        self.encoders = nn.ModuleDict(
            {v: ViewEncoder(3 * (c.window + (v in GOAL_VIEWS)), c, VIEWS[v].film) for v in views}
        )
        self.proprio = nn.ModuleDict(
            {k: nn.Linear(c.window * (spec.PROPRIO_DIMS[k] + 1), c.proprio_dim) for k in proprio}
        )
        self.action_heads = nn.ModuleDict()
        for h in c.heads:
            n_in = len(head_views(h)) * c.view_dim + c.film_dim
            n_in += c.proprio_dim if head_proprio(h) else 0
            self.action_heads[h] = _mlp(n_in, c.chunk(h) * spec.HEADS[h].action_dim, c)

    def _view(self, batch: dict, view: str, cond: torch.Tensor) -> torch.Tensor:
        obs, task = batch["observation"], batch["task"]
        frames = _images(obs[view])  # (B, window, H, W, 3)
        b, w, hgt, wid, _ = frames.shape
        x = frames.permute(0, 1, 4, 2, 3).reshape(b, 3 * w, hgt, wid)
        if view in GOAL_VIEWS:
            goal = task.get(view)
            if goal is None:
                goal = x.new_zeros(b, 3, hgt, wid)
            else:
                present = task["pad_mask_dict"][view].to(x.device).float()
                goal = _images(goal).permute(0, 3, 1, 2) * present[:, None, None, None]
            x = torch.cat([x, goal], dim=1)
        present = obs["pad_mask_dict"][view][:, -1].to(x.device).float()
        return self.encoders[view](x, cond) * present[:, None]

    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Normalised action chunks (B, 1, ``config.chunk(head)``, action_dim) for each head of
        ``heads`` (default: the heads in the batch's ``head_mask``)."""
        obs, task = batch["observation"], batch["task"]
        lang = task["language_embedding"].float()
        said = task["pad_mask_dict"][spec.LANGUAGE_INSTRUCTION].to(lang.device).float()
        out = {}
        for h in batch_heads(batch, tuple(self.config.heads), heads):
            goal_view = any(v in GOAL_VIEWS for v in head_views(h))
            cond = self.language(lang * said[:, None] if goal_view else lang)
            parts = [self._view(batch, v, cond) for v in head_views(h)] + [cond]
            key = head_proprio(h)
            if key:
                x = obs[key].float()
                mask = obs["pad_mask_dict"][key].bool() & obs["timestep_pad_mask"].bool()
                x = torch.cat([x * mask[..., None], mask[..., None].float()], dim=-1)
                parts.append(F.relu(self.proprio[key](x.flatten(1))))
            chunk = self.action_heads[h](torch.cat(parts, dim=-1))
            out[h] = chunk.view(-1, 1, self.config.chunk(h), spec.HEADS[h].action_dim)
        return out

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        """The masked L1 loss of every head in the batch (``policies.losses``) and metrics."""
        return masked_l1(self.predict(batch), batch)
