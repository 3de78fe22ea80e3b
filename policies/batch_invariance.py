"""Batch-invariant inference: an env's actions must not depend on how many envs share its call.

On a CPU a layer fed few rows may take another kernel, which sums in another order: an env alone
then gets actions about 1e-7 away from the same env among K, and in closed loop that grows into
another episode (on the extended protocol a third of the shipped CrossFormer's episodes differed
between one env a worker and eight). Where the kernels switch depends on the CPU: on AVX2 (AMD
EPYC) a matrix product of fewer than four rows, a 3x3 convolution of one image and a 1x1 one of
fewer than 16; on AVX-512 (Intel Xeon) a 4-row product still differs from a 64-row one.

So no threshold is written down here. ``row_floor`` finds, once per process and layer shape, the
smallest count (of rows, or of images for a convolution) from which this CPU's kernel gives every
row the bits it has among more, shifted or not (``_invariant_from``); calls with fewer are padded
with zeros up to it, which the real rows' results do not see. Where no count up to the largest
probed is enough, rows run one at a time through that padded path (the fixed-shape fallback,
slow but invariant by construction), with a warning. ``make_batch_invariant`` swaps a loaded
model's ``nn.Linear`` and ``nn.Conv2d`` layers for these, keeping the parameters, so ``act`` and
``act_batch`` give the same bits with one intra-op thread (with more, MKL splits a product
between threads by its row count; the floors are found per thread count). On CUDA, kernels are
chosen by shape and nothing is padded. ``tests/test_batching.py`` checks the property on the
machine that runs it and forces each path with kernels that switch where this CPU's do not.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn

# Counts probed for a floor: rows of a matrix product, images of a convolution. Above the largest
# floor probed a kernel is taken to be count-independent (checked up to ``*_PROBE``).
ROW_FLOORS = (1, 2, 4, 8, 16, 32, 64)
ROW_PROBE = 256
IMAGE_FLOORS = (1, 2, 4, 8)
IMAGE_PROBE = 16
# One floor per kernel, shape, dtype and thread count; ``None``: rows run one at a time.
_FLOORS: dict[tuple, int | None] = {}


def _counts(probe: int) -> list[int]:
    """Row counts to check: every count up to 33, then a spread up to ``probe``."""
    small = list(range(1, min(probe, 33) + 1))
    return sorted({*small, *(c for c in (48, 63, 64, 65, 96, 128, 200, probe) if c <= probe)})


def _invariant_from(kernel: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor, floor: int):
    """Whether ``kernel`` over ``x``'s leading dim gives each row the bits it has in one call of
    all of ``x``, when every call of fewer than ``floor`` rows is padded up to ``floor``: at every
    probed count, from the first row and shifted (so a row's place in the call does not matter)."""
    ref = kernel(x)
    n_all = x.shape[0]
    for n in _counts(n_all):
        for start in {0, 1, n_all - n} if n < n_all else {0}:
            if start + n > n_all or start < 0:
                continue
            part = x[start : start + n]
            if n < floor:
                part = torch.cat([part, part.new_zeros(floor - n, *part.shape[1:])])
            if not torch.equal(kernel(part)[:n], ref[start : start + n]):
                return False
    return True


def find_floor(
    kernel: Callable[[torch.Tensor], torch.Tensor],
    sample: torch.Tensor,
    floors: tuple[int, ...],
) -> int | None:
    """The smallest of ``floors`` from which ``kernel`` is count-independent over ``sample``'s
    rows (``_invariant_from``), or ``None`` when none is."""
    with torch.no_grad():
        for floor in floors:
            if _invariant_from(kernel, sample, floor):
                return floor
    return None


def _floor(key: tuple, make_probe: Callable[[torch.Generator], tuple], floors) -> int | None:
    """The cached floor of ``key``; ``make_probe(generator)`` gives a kernel of the key's shape
    with random parameters and a sample to probe it on. Not the calling layer's parameters: the
    floor is cached for every layer of the shape, and a layer's own values can hide the kernel
    switch (a zero-initialised FiLM projection gives the bias at any count)."""
    key = (*key, torch.get_num_threads())
    if key not in _FLOORS:
        kernel, sample = make_probe(torch.Generator().manual_seed(0))
        floor = _FLOORS[key] = find_floor(kernel, sample, floors)
        if floor is None:
            warnings.warn(
                f"this CPU's kernel for {key[:-1]} gives rows other bits at every probed count up "
                f"to {floors[-1]}: they run one at a time (batch-invariant, slower)",
                stacklevel=3,
            )
    return _FLOORS[key]


def probed_floors() -> dict[tuple, int | None]:
    """Every floor probed so far in this process, by (kernel, shape, dtype, threads) key."""
    return dict(_FLOORS)


def _padded(kernel, x: torch.Tensor, floor: int | None) -> torch.Tensor:
    """``kernel(x)`` with a call of fewer than ``floor`` rows padded up to it, or one call a row
    when there is no floor (each row then takes the same kernel, alone or among many)."""
    n = x.shape[0]
    if floor is None:
        return torch.cat([kernel(x[i : i + 1]) for i in range(n)])
    if 0 < n < floor:
        return kernel(torch.cat([x, x.new_zeros(floor - n, *x.shape[1:])]))[:n]
    return kernel(x)


class BatchInvariantLinear(nn.Linear):
    """``nn.Linear`` whose rows' results do not depend on how many rows share the call."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        flat = x.reshape(-1, x.shape[-1])
        return self.rows(flat, self.weight, self.bias).reshape(*x.shape[:-1], self.out_features)

    @staticmethod
    def rows(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        """``F.linear`` of the rows ``x`` (2-D), padded up to this CPU's floor for its shape."""

        def kernel(rows):
            return F.linear(rows, weight, bias)

        if x.device.type != "cpu":
            return kernel(x)
        key = ("linear", tuple(weight.shape), bias is not None, x.dtype)

        def probe(g):
            w = torch.randn(weight.shape, generator=g).to(weight.dtype) / weight.shape[1] ** 0.5
            b = (
                torch.randn(weight.shape[0], generator=g).to(weight.dtype)
                if bias is not None
                else None
            )
            rows = torch.randn(ROW_PROBE, x.shape[1], generator=g).to(x.dtype)
            return (lambda r: F.linear(r, w, b)), rows

        return _padded(kernel, x, _floor(key, probe, ROW_FLOORS))


class BatchInvariantConv2d(nn.Conv2d):
    """``nn.Conv2d`` whose result for an image does not depend on how many share the call: a
    1x1 convolution runs as a batch-invariant linear layer over the pixels, any other is padded
    with blank images up to this CPU's floor for its shape."""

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
        if x.device.type != "cpu":
            return super().forward(x)
        shape = tuple(x.shape[1:])
        key = ("conv2d", tuple(self.weight.shape), self.stride, self.padding, shape, x.dtype)

        def probe(g):
            w = torch.randn(self.weight.shape, generator=g).to(self.weight.dtype)
            b = None if self.bias is None else torch.randn(self.out_channels, generator=g)
            b = None if b is None else b.to(self.weight.dtype)
            images = torch.randn(IMAGE_PROBE, *shape, generator=g).to(x.dtype)
            return (lambda v: self._conv_forward(v, w, b)), images

        return _padded(super().forward, x, _floor(key, probe, IMAGE_FLOORS))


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
