"""The ACT model: a CVAE whose encoder reads the action chunk and the joints, and whose decoder
(the policy) is a transformer encoder-decoder over the cameras' feature tokens, the joints and
the latent, with one learned query per action of the chunk.

Training samples the latent from the CVAE encoder's posterior and adds ``kl_weight`` times its KL
divergence from the standard normal prior to the masked L1 loss; evaluation (``model.eval()``,
so validation too) uses the prior's mean, zero, as ACT does. Same batch layout and interface as
the other learned policies (``forward`` -> loss and metrics, ``predict`` -> normalised chunks).
"""

from __future__ import annotations

import torch
from torch import nn

from crossformer_bench import spec
from crossformer_bench.policies.act.configuration import ACTConfig
from crossformer_bench.policies.crossformer.tokenizers import ImageTokenizer
from crossformer_bench.policies.losses import batch_heads, masked_l1

HEAD = "bimanual"
CAMERAS = spec.EMBODIMENTS["ALOHA"].cameras
PROPRIO = spec.EMBODIMENTS["ALOHA"].proprio


def _encoder(c: ACTConfig, layers: int) -> nn.TransformerEncoder:
    layer = nn.TransformerEncoderLayer(
        c.hidden, c.attention_heads, c.mlp_dim, c.dropout, batch_first=True, norm_first=True
    )
    return nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)


def kl_to_standard_normal(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, exp(logvar)) || N(0, I)), summed over the latent dims, averaged over the batch."""
    return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(-1).mean()


class ACTModel(nn.Module):
    """See the module docstring."""

    def __init__(self, config: ACTConfig):
        super().__init__()
        self.config = c = config
        h = spec.HEADS[HEAD]
        self.chunk, self.action_dim = c.chunk, h.action_dim
        joints = spec.PROPRIO_DIMS[PROPRIO]
        # CVAE encoder: [CLS, joints, a_1..a_chunk] -> the posterior's mean and log-variance.
        self.cls = nn.Parameter(torch.zeros(1, 1, c.hidden))
        self.cvae_joints = nn.Linear(joints, c.hidden)
        self.cvae_actions = nn.Linear(self.action_dim, c.hidden)
        self.cvae_pos = nn.Parameter(torch.randn(1, 2 + self.chunk, c.hidden) * 0.02)
        self.cvae = _encoder(c, c.cvae_layers)
        self.posterior = nn.Linear(c.hidden, 2 * c.latent_dim)
        # Policy: image tokens of every camera (one shared backbone), joints and latent tokens.
        n_img = c.tokens_per_image
        self.backbone = ImageTokenizer(c.encoder, 3, c.hidden, None, n_img)
        self.image_pos = nn.Parameter(torch.randn(1, len(CAMERAS), n_img, c.hidden) * 0.02)
        self.joints = nn.Linear(joints, c.hidden)
        self.latent = nn.Linear(c.latent_dim, c.hidden)
        self.extra_pos = nn.Parameter(torch.randn(1, 2, c.hidden) * 0.02)
        self.encoder = _encoder(c, c.encoder_layers)
        layer = nn.TransformerDecoderLayer(
            c.hidden, c.attention_heads, c.mlp_dim, c.dropout, batch_first=True, norm_first=True
        )
        self.decoder = nn.TransformerDecoder(layer, c.decoder_layers)
        self.queries = nn.Parameter(torch.randn(1, self.chunk, c.hidden) * 0.02)
        self.norm = nn.LayerNorm(c.hidden)
        self.action_head = nn.Linear(c.hidden, self.action_dim)

    def _joints(self, batch: dict) -> torch.Tensor:
        obs = batch["observation"]
        x = obs[PROPRIO][:, -1].float()
        ok = obs["pad_mask_dict"][PROPRIO][:, -1].bool() & obs["timestep_pad_mask"][:, -1].bool()
        return x * ok[:, None].float()

    def _posterior(self, batch: dict, joints: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        b = joints.shape[0]
        actions = batch["action"][:, -1, : self.chunk, : self.action_dim].float()
        real = batch["action_pad_mask"][:, -1, : self.chunk, : self.action_dim].bool().any(-1)
        tokens = torch.cat(
            [
                self.cls.expand(b, -1, -1),
                self.cvae_joints(joints)[:, None],
                self.cvae_actions(actions),
            ],
            dim=1,
        )
        pad = torch.cat([torch.zeros(b, 2, dtype=torch.bool, device=real.device), ~real], dim=1)
        out = self.cvae(tokens + self.cvae_pos, src_key_padding_mask=pad)
        mu, logvar = self.posterior(out[:, 0]).chunk(2, dim=-1)
        return mu, logvar

    def _decode(self, batch: dict, joints: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        obs = batch["observation"]
        b = joints.shape[0]
        views = []
        for i, cam in enumerate(CAMERAS):
            img = obs[cam][:, -1]
            img = img.float() / 255.0 if img.dtype == torch.uint8 else img.float()
            tokens = self.backbone(img.permute(0, 3, 1, 2)) + self.image_pos[:, i]
            present = obs["pad_mask_dict"][cam][:, -1].bool()
            views.append(tokens * present[:, None, None].float())
        extra = torch.stack([self.joints(joints), self.latent(z)], dim=1) + self.extra_pos
        memory = self.encoder(torch.cat([extra, *views], dim=1))
        out = self.decoder(self.queries.expand(b, -1, -1), memory)
        return self.action_head(self.norm(out))

    def _heads(self, batch: dict, heads: list[str] | None) -> list[str]:
        return batch_heads(batch, self.config.heads, heads)

    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Normalised chunks (B, 1, chunk, 14) from the prior's mean latent (zero)."""
        if not self._heads(batch, heads):
            return {}
        joints = self._joints(batch)
        z = joints.new_zeros(joints.shape[0], self.config.latent_dim)
        return {HEAD: self._decode(batch, joints, z)[:, None]}

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        """Masked L1 plus ``kl_weight`` x KL when training (a posterior sample); in eval mode the
        prior's mean and no KL, so validation measures what evaluation runs."""
        if not self.training or not self._heads(batch, None):
            return masked_l1(self.predict(batch), batch)
        joints = self._joints(batch)
        mu, logvar = self._posterior(batch, joints)
        z = mu + torch.randn_like(mu) * (0.5 * logvar).exp()
        loss, metrics = masked_l1({HEAD: self._decode(batch, joints, z)[:, None]}, batch)
        kl = kl_to_standard_normal(mu, logvar)
        loss = loss + self.config.kl_weight * kl
        metrics["kl"] = float(kl.detach())
        metrics["loss"] = float(loss.detach())
        return loss, metrics
