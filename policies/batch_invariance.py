"""Batch-invariant inference: an env's actions must not depend on how many envs share its call.

On a CPU some layers take another kernel, which sums in another order, when fed few rows: a
matrix product of fewer than ``MIN_ROWS`` rows (a matrix-vector kernel: the language projection
and the heads' MLPs see one vector per env), a 3x3 convolution of one image (a goal image, ACT's
and ViNT's single frame) and a 1x1 convolution of fewer than 16. An env alone then gets actions
about 1e-7 away from the same env among K, and in closed loop that grows into another episode: on
the extended protocol a third of the shipped CrossFormer's episodes differed between one env a
worker and eight. ``make_batch_invariant`` swaps a loaded model's layers for ones that avoid those
kernels (padding with zeros, which the rows' results do not see), so ``act`` and ``act_batch``
give the same bits with one intra-op thread (with more, MKL splits a small product between
threads by its row count; on CUDA, kernels are chosen by shape); ``tests/test_batching.py``
checks the layers on the machine that runs them.
Layers fed every token (batch x tokens rows) are untouched; the padding costs a few rows.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

MIN_ROWS = 4


class BatchInvariantLinear(nn.Linear):
    """``nn.Linear`` whose calls with fewer than ``MIN_ROWS`` rows run as ``MIN_ROWS`` rows."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        flat = x.reshape(-1, x.shape[-1])
        return self.rows(flat, self.weight, self.bias).reshape(*x.shape[:-1], self.out_features)

    @staticmethod
    def rows(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        """``F.linear`` of the rows ``x`` (2-D), padded with zero rows up to ``MIN_ROWS``."""
        n = x.shape[0]
        if 0 < n < MIN_ROWS:
            padded = torch.cat([x, x.new_zeros(MIN_ROWS - n, x.shape[1])])
            return F.linear(padded, weight, bias)[:n]
        return F.linear(x, weight, bias)


class BatchInvariantConv2d(nn.Conv2d):
    """``nn.Conv2d`` whose result for an image does not depend on how many share the call: a
    1x1 convolution runs as a batch-invariant linear layer over the pixels (oneDNN's 1x1 kernel
    sums another way below 16 images), any other is fed at least two images (its kernel for one
    image sums another way than for two or more)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.pointwise = (
            self.kernel_size == (1, 1)
            and self.stride == (1, 1)
            and self.padding == (0, 0)
            and self.dilation == (1, 1)
            and self.groups == 1
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.pointwise:
            n, c, h, w = x.shape
            rows = x.permute(0, 2, 3, 1).reshape(n * h * w, c)
            weight = self.weight.reshape(self.out_channels, c)
            out = BatchInvariantLinear.rows(rows, weight, self.bias)
            return out.reshape(n, h, w, self.out_channels).permute(0, 3, 1, 2)
        if x.shape[0] == 1:
            return super().forward(torch.cat([x, torch.zeros_like(x)]))[:1]
        return super().forward(x)


def make_batch_invariant(model: nn.Module) -> nn.Module:
    """``model`` with each plain ``nn.Linear`` and ``nn.Conv2d`` replaced, in place, by its
    batch-invariant twin holding the same parameters (the state dict is unchanged)."""
    for parent in list(model.modules()):
        for name, child in list(parent.named_children()):
            if type(child) in (nn.Linear, nn.Conv2d):
                setattr(parent, name, _swapped(child))
    return model


def _swapped(child: nn.Linear | nn.Conv2d) -> nn.Module:
    bias = child.bias is not None
    if isinstance(child, nn.Linear):
        new = BatchInvariantLinear(child.in_features, child.out_features, bias, device="meta")
    else:
        new = BatchInvariantConv2d(
            child.in_channels,
            child.out_channels,
            child.kernel_size,
            child.stride,
            child.padding,
            child.dilation,
            child.groups,
            bias,
            child.padding_mode,
            device="meta",
        )
    new.weight, new.bias = child.weight, child.bias
    return new.train(child.training)
