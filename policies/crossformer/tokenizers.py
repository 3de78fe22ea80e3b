"""Modality tokenizers: a conv image encoder (ResNet-style or plain; FiLM on language where the
view takes it), proprio scalars as tokens, and the language embedding as a task token."""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from crossformer_bench.policies.crossformer.configuration import EncoderConfig


class FiLM(nn.Module):
    """Feature-wise modulation ``x * (1 + gamma(e)) + beta(e)``; zero-initialised (identity)."""

    def __init__(self, cond_dim: int, channels: int):
        super().__init__()
        self.proj = nn.Linear(cond_dim, 2 * channels)
        nn.init.zeros_(self.proj.weight)
        nn.init.zeros_(self.proj.bias)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        gamma, beta = self.proj(cond)[:, :, None, None].chunk(2, dim=1)
        return x * (1 + gamma) + beta


class ResidualBlock(nn.Module):
    """A basic (two 3x3) or bottleneck (1x1, 3x3, 1x1 at 4x width) block with GroupNorm, then
    FiLM on the block's output when ``cond_dim`` is given."""

    def __init__(
        self,
        c_in: int,
        width: int,
        stride: int,
        bottleneck: bool,
        groups: int,
        cond_dim: int | None,
    ):
        super().__init__()
        c_out = width * 4 if bottleneck else width
        if bottleneck:
            convs = [(c_in, width, 1, 1), (width, width, 3, stride), (width, c_out, 1, 1)]
        else:
            convs = [(c_in, width, 3, stride), (width, c_out, 3, 1)]
        self.convs = nn.ModuleList(
            nn.Conv2d(a, b, k, s, padding=k // 2, bias=False) for a, b, k, s in convs
        )
        self.norms = nn.ModuleList(nn.GroupNorm(groups, b) for _, b, _, _ in convs)
        self.shortcut = None
        if stride != 1 or c_in != c_out:
            self.shortcut = nn.Sequential(
                nn.Conv2d(c_in, c_out, 1, stride, bias=False), nn.GroupNorm(groups, c_out)
            )
        self.film = FiLM(cond_dim, c_out) if cond_dim else None
        self.out_channels = c_out

    def forward(self, x: torch.Tensor, cond: torch.Tensor | None) -> torch.Tensor:
        h = x
        for i, (conv, norm) in enumerate(zip(self.convs, self.norms, strict=True)):
            h = norm(conv(h))
            if i < len(self.convs) - 1:
                h = F.relu(h)
        h = F.relu(h + (x if self.shortcut is None else self.shortcut(x)))
        return self.film(h, cond) if self.film is not None else h


class PlainStage(nn.Module):
    """A stride-2 3x3 convolution, GroupNorm, FiLM (when ``cond_dim`` is given), ReLU: a stage of
    the ``plain`` encoder."""

    def __init__(self, c_in: int, c_out: int, groups: int, cond_dim: int | None):
        super().__init__()
        self.conv = nn.Conv2d(c_in, c_out, 3, 2, 1)
        self.norm = nn.GroupNorm(groups, c_out)
        self.film = FiLM(cond_dim, c_out) if cond_dim else None
        self.out_channels = c_out

    def forward(self, x: torch.Tensor, cond: torch.Tensor | None) -> torch.Tensor:
        h = self.norm(self.conv(x))
        return F.relu(self.film(h, cond) if self.film is not None else h)


class ImageTokenizer(nn.Module):
    """Images (N, C, H, W) in [0, 1] -> tokens (N, (H/s)*(W/s), token_dim).

    ``in_channels`` is 6 where the goal image is stacked on the observation, 3 otherwise;
    ``cond_dim`` turns FiLM on (conditioned on the language embedding). ``cfg.tokens`` says how
    the feature map becomes tokens: a token per cell (``grid``) or a linear projection of the
    whole (reduced) map to as many tokens (``projected``, which needs ``cells``, the map's
    (H/s)*(W/s)).
    """

    def __init__(
        self,
        cfg: EncoderConfig,
        in_channels: int,
        token_dim: int,
        cond_dim: int | None,
        cells: int | None = None,
    ):
        super().__init__()
        if cfg.kind == "plain":
            self.stem = nn.Identity()
            widths = (in_channels, *cfg.widths)
            blocks = [
                PlainStage(widths[i], widths[i + 1], cfg.groups, cond_dim)
                for i in range(len(cfg.widths))
            ]
            c = cfg.widths[-1]
        else:
            self.stem = nn.Sequential(
                nn.Conv2d(
                    in_channels,
                    cfg.stem_width,
                    cfg.stem_kernel,
                    2,
                    cfg.stem_kernel // 2,
                    bias=False,
                ),
                nn.GroupNorm(cfg.groups, cfg.stem_width),
                nn.ReLU(),
                *([nn.MaxPool2d(3, 2, 1)] if cfg.stem_pool else []),
            )
            blocks, c = [], cfg.stem_width
            for stage, (width, n) in enumerate(zip(cfg.widths, cfg.blocks, strict=True)):
                for i in range(n):
                    stride = 2 if stage > 0 and i == 0 else 1
                    block = ResidualBlock(c, width, stride, cfg.bottleneck, cfg.groups, cond_dim)
                    blocks.append(block)
                    c = block.out_channels
        self.blocks = nn.ModuleList(blocks)
        self.projected = cfg.tokens == "projected"
        if self.projected:
            if not cells:
                raise ValueError("ImageTokenizer: projected tokens need the map's cell count")
            self.cells, self.token_dim = cells, token_dim
            self.reduce = nn.Conv2d(c, cfg.projected_channels, 1)
            self.proj = nn.Linear(cfg.projected_channels * cells, cells * token_dim)
        else:
            self.proj = nn.Linear(c, token_dim)

    def forward(self, images: torch.Tensor, cond: torch.Tensor | None = None) -> torch.Tensor:
        x = self.stem((images - 0.5) / 0.25)
        for block in self.blocks:
            x = block(x, cond)
        if self.projected:
            return self.proj(self.reduce(x).flatten(1)).view(len(x), self.cells, self.token_dim)
        return self.proj(x.flatten(2).transpose(1, 2))


class ProprioTokenizer(nn.Module):
    """Each proprio scalar becomes a token through its own small MLP: (..., D) -> (..., D, d).

    A linear map shared by the scalars (``x * w + b``) puts every token on one line, so the
    transformer has to read a joint's value back from a magnitude along ``w``; weights of its own
    per scalar and a hidden layer give each value its own embedding (``hidden`` 0: one linear
    map per scalar). docs/training/crossformer.md, "Go1 and the proprio tokens", has the
    measurement.
    """

    def __init__(self, dims: int, token_dim: int, hidden: int):
        super().__init__()
        self.hidden = hidden
        if hidden:
            self.w1 = nn.Parameter(torch.randn(dims, hidden))
            self.b1 = nn.Parameter(torch.randn(dims, hidden))
            self.w2 = nn.Parameter(torch.randn(dims, hidden, token_dim) / hidden**0.5)
        else:
            self.w2 = nn.Parameter(torch.randn(dims, 1, token_dim))
        self.b2 = nn.Parameter(torch.zeros(dims, token_dim))

    def forward(self, proprio: torch.Tensor) -> torch.Tensor:
        h = proprio[..., None]
        if self.hidden:
            h = F.gelu(h * self.w1 + self.b1)
        return torch.einsum("...dh,dhk->...dk", h, self.w2) + self.b2
