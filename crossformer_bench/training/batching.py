"""From training windows to model batches: the batch samplers of the two layouts, image
augmentation, the batches a DataLoader's workers build, and the step that embeds instructions and
moves a batch to the device.

Layouts (``bench/train_speed.py`` measures both):

- ``per_head``: each batch is drawn from one head's datasets, the head picked by its share of the
  mixture weight, and the model builds only that head's token groups;
- ``padded``: each batch mixes every dataset by weight and every sample carries every token group
  (the paper's layout: missing groups are zeros with their masks off).

Batch ``k`` of a run is drawn, and augmented, from ``(seed, k)`` alone, so a resumed run draws the
same batches as an uninterrupted one, whatever the number of loader workers.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch.nn import functional as F
from torch.utils.data import Dataset, Sampler

from crossformer_bench import spec
from crossformer_bench.data.windows import TrainingWindows, collate_windows
from crossformer_bench.policies.language import LanguageEncoder
from crossformer_bench.policies.torch_utils import to_device

LAYOUTS = ("per_head", "padded")
# Image augmentations (``augment_images``): ``crop``, a random resized crop with colour jitter
# (Octo's); ``shift``, a random translation by whole pixels, edges replicated (DrQ's, which the
# reference conv BC policies train with); ``none``.
AUGMENTATIONS = ("crop", "shift", "none")
SHIFT_PIXELS = 4
_GRAY = torch.tensor([0.299, 0.587, 0.114])  # ITU-R 601 luma weights


class MixtureBatchSampler(Sampler[list[int]]):
    """Yields batches ``start .. stop - 1`` of frame indices (see the module docstring)."""

    def __init__(
        self,
        windows: TrainingWindows,
        batch_size: int,
        layout: str,
        seed: int,
        start: int,
        stop: int,
    ):
        if layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
        self.batch_size, self.layout, self.seed = batch_size, layout, seed
        self.start, self.stop = start, stop
        weights = windows.frame_weights().numpy()
        heads = np.array([windows.head_of(i) for i in range(len(windows))])
        self.groups = []  # (share of the mixture, frame indices, their probabilities)
        pools = (
            [np.arange(len(weights))]
            if layout == "padded"
            else [np.flatnonzero(heads == h) for h in spec.HEADS if (heads == h).any()]
        )
        for idx in pools:
            w = weights[idx]
            self.groups.append((w.sum(), idx, w / w.sum()))
        self.shares = np.array([g[0] for g in self.groups]) / sum(g[0] for g in self.groups)

    def __len__(self) -> int:
        return max(0, self.stop - self.start)

    def batch(self, k: int) -> list[int]:
        rng = np.random.default_rng((self.seed, k))
        _, idx, p = self.groups[rng.choice(len(self.groups), p=self.shares)]
        return rng.choice(idx, size=self.batch_size, p=p).tolist()

    def __iter__(self):
        for k in range(self.start, self.stop):
            yield self.batch(k)


class TrainingBatches(Dataset):
    """Item ``i`` is batch ``sampler.start + i``: its windows collated and, with an
    ``augment_seed``, cropped and jittered (``augment_images``) from ``(augment_seed, k)``.

    Read through a ``DataLoader(batch_size=None, num_workers=N)`` the augmentation runs in the
    workers, beside the model's step rather than after it: on the 2-core CPU it was a quarter
    of the training process's time when the main process did it (py-spy on the CrossFormer
    ``cpu`` run).
    """

    def __init__(
        self,
        windows: TrainingWindows,
        sampler: MixtureBatchSampler,
        augment_seed: int | None,
        augment: str = "crop",
    ):
        if augment not in AUGMENTATIONS:
            raise ValueError(f"augment must be one of {AUGMENTATIONS}, got {augment!r}")
        self.windows, self.sampler = windows, sampler
        self.augment_seed = None if augment == "none" else augment_seed
        self.augment = augment

    def __len__(self) -> int:
        return len(self.sampler)

    def __getitem__(self, i: int) -> dict:
        k = self.sampler.start + i
        batch = collate_windows([self.windows[j] for j in self.sampler.batch(k)])
        if self.augment_seed is not None:
            seed = int(np.random.SeedSequence((self.augment_seed, k)).generate_state(1)[0])
            augment_images(batch, torch.Generator().manual_seed(seed), mode=self.augment)
        return batch


def validation_batches(
    windows: TrainingWindows, batch_size: int, per_head: int, seed: int
) -> list[list[int]]:
    """``per_head`` fixed batches of each head's frames (by mixture weight within the head), so
    every head is validated every time, however small its share of the mixture."""
    sampler = MixtureBatchSampler(windows, batch_size, "per_head", seed, 0, 0)
    out = []
    for g, (_, idx, p) in enumerate(sampler.groups):
        rng = np.random.default_rng((seed, g))
        out.extend(rng.choice(idx, size=batch_size, p=p).tolist() for _ in range(per_head))
    return out


def augment_images(
    batch: dict, generator: torch.Generator, scale=(0.8, 1.0), jitter=0.2, mode: str = "crop"
) -> None:
    """Random resized crop and colour jitter (brightness, contrast, saturation), in place; with
    ``mode="shift"`` a random translation by up to ``SHIFT_PIXELS`` whole pixels instead (the
    image neither rescaled nor recoloured: pixel values are copied, to float rounding, edges
    replicated).

    Images become floats in [0, 1]. Each sample draws one crop and one jitter, applied alike to
    every timestep of a view, its goal image and its future frame (``future_<view>``, a distance
    target), so motion and the goals stay consistent. A sample's frames travel as the channels of
    one image, so one sampling grid serves them all, and the three jitters, each affine in the
    pixel and the original grey level, are applied as one ``a * x + offset``.
    """
    obs, task = batch["observation"], batch["task"]
    for key in spec.IMAGE_KEYS:
        if key not in obs:
            continue
        w = obs[key].shape[1]
        goals = [k for k in (key, f"future_{key}") if k in task]  # its goal, a distance target
        frames = torch.cat([obs[key], *(task[k][:, None] for k in goals)], 1)  # (B, n, H, W, 3)
        b, n, h, wd, _ = frames.shape
        imgs = frames.permute(0, 1, 4, 2, 3).reshape(b, n * 3, h, wd).float().div_(255.0)
        if mode == "shift":
            sx = sy = torch.ones(b)
            k = torch.randint(-SHIFT_PIXELS, SHIFT_PIXELS + 1, (2, b), generator=generator)
            tx, ty = k[0] * (2.0 / wd), k[1] * (2.0 / h)
        else:
            s = torch.empty(b).uniform_(*scale, generator=generator).sqrt()
            ratio = torch.empty(b).uniform_(math.log(0.9), math.log(1.1), generator=generator)
            ratio = ratio.exp()
            sx, sy = (s * ratio.sqrt()).clamp(max=1.0), (s / ratio.sqrt()).clamp(max=1.0)
            tx = (torch.rand(b, generator=generator) * 2 - 1) * (1 - sx)
            ty = (torch.rand(b, generator=generator) * 2 - 1) * (1 - sy)
        theta = torch.zeros(b, 2, 3)
        theta[:, 0, 0], theta[:, 0, 2], theta[:, 1, 1], theta[:, 1, 2] = sx, tx, sy, ty
        grid = F.affine_grid(theta, [b, n * 3, h, wd], align_corners=False)
        imgs = F.grid_sample(
            imgs, grid, mode="bilinear", padding_mode="border", align_corners=False
        ).view(b, n, 3, h, wd)
        if mode == "shift":
            imgs = imgs.permute(0, 1, 3, 4, 2)
            obs[key] = imgs[:, :w]
            for i, k in enumerate(goals):
                task[k] = imgs[:, w + i]
            continue
        bright, contrast, sat = (1 + (torch.rand(3, b, generator=generator) * 2 - 1) * jitter)[
            :, :, None, None, None, None
        ]
        gray = (imgs * _GRAY[:, None, None]).sum(2, True)  # (B, n, 1, H, W)
        # sat * (contrast * (bright * x - m) + m - g) + g, m the grey level's mean over the image
        offset = torch.addcmul(sat * (1 - contrast) * gray.mean((3, 4), True), 1 - sat, gray)
        imgs = torch.addcmul(offset, sat * contrast * bright, imgs).clamp_(0, 1)
        imgs = imgs.permute(0, 1, 3, 4, 2)  # (B, n, H, W, 3), a view of the channels-first data
        obs[key] = imgs[:, :w]
        for i, k in enumerate(goals):
            task[k] = imgs[:, w + i]


def to_model_batch(batch: dict, language: LanguageEncoder, device: torch.device) -> dict:
    """A collated windows batch -> the model's input: instructions embedded, tensors on
    ``device``."""
    task = dict(batch["task"])
    task["language_embedding"] = torch.from_numpy(
        language.embed(task.pop(spec.LANGUAGE_INSTRUCTION))
    )
    return to_device({**batch, "task": task}, device)
