"""The MLP model: each head's proprio window, flattened, through an MLP to one action chunk.

Same batch layout and interface as the CrossFormer model (``forward`` -> loss and metrics,
``predict`` -> normalised chunks), so the shared trainer and the inference wrapper drive both.
Padded timesteps (before an episode's start) enter as zeros beside their mask bit.
"""

from __future__ import annotations

import torch
from torch import nn

from crossformer_bench import spec
from crossformer_bench.policies.losses import batch_heads, masked_l1
from crossformer_bench.policies.mlp.configuration import MLPConfig, proprio_key
from crossformer_bench.policies.torch_utils import layer_norm_mlp


def _mlp(n_in: int, n_out: int, c: MLPConfig) -> nn.Sequential:
    return layer_norm_mlp(n_in, n_out, c.width, c.layers, c.dropout, nn.GELU)


class MLPModel(nn.Module):
    """One MLP per head of ``config.heads``; see the module docstring."""

    def __init__(self, config: MLPConfig):
        super().__init__()
        self.config = c = config
        self.proprio = {h: proprio_key(h) for h in c.heads}
        self.action_heads = nn.ModuleDict(
            {
                h: _mlp(
                    c.window * (spec.PROPRIO_DIMS[self.proprio[h]] + 1),
                    spec.HEADS[h].chunk * spec.HEADS[h].action_dim,
                    c,
                )
                for h in c.heads
            }
        )

    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Normalised action chunks (B, 1, chunk, action_dim) for each head of ``heads``
        (default: the heads in the batch's ``head_mask``)."""
        obs = batch["observation"]
        out = {}
        for h in batch_heads(batch, tuple(self.config.heads), heads):
            key = self.proprio[h]
            x = obs[key].float()
            b = x.shape[0]
            mask = (obs["pad_mask_dict"][key].bool() & obs["timestep_pad_mask"].bool()).float()
            x = torch.cat([x * mask[..., None], mask[..., None]], dim=-1)
            chunk = self.action_heads[h](x.reshape(b, -1))
            out[h] = chunk.view(b, 1, spec.HEADS[h].chunk, spec.HEADS[h].action_dim)
        return out

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        """The masked L1 loss of every head in the batch (``policies.losses``) and metrics."""
        return masked_l1(self.predict(batch), batch)
