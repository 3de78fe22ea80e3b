"""Training windows: the samples the policies train on, drawn by mixture weight.

``TrainingWindows`` indexes every frame of every dataset of a mixture; ``mixture_sampler`` is a
``torch.utils.data.WeightedRandomSampler`` whose per-frame weights make each dataset come up in
proportion to its mixture weight. A sample for frame ``t`` (the CrossFormer/Octo repo's layout):

- ``observation``: every observation key of the mixture (the union over its embodiments),
  ``window`` steps ending at ``t``; the first frame repeated before the episode's start, with
  ``timestep_pad_mask`` False there; a key the embodiment lacks is zeros with its entry of
  ``pad_mask_dict`` False. Proprio is normalised by the dataset's statistics.
- ``task``: ``language_instruction`` and goal images keyed like the cameras, the goal being a
  uniformly drawn future frame of the same episode (hindsight relabelling). A view whose episode
  recorded its goal per step (navigation's ``goal_image_nav``: the topological map's next
  subgoal, which is what evaluation gives the policy) takes that step's recorded goal instead.
  When an episode has both language and a goal, one of them is masked at random
  (``task["pad_mask_dict"]``) so either can condition the policy. That is ``task_conditioning=
  "hindsight"``, the paper's; ``"protocol"`` conditions each episode as its row's evaluation
  does instead: language where the episode has an instruction (goals masked), else the goal image
  the episode recorded at reset (the row's solved scene, ``task/<key>``), hindsight only where
  it recorded none.
- ``action``: for each window step, the head's action chunk (past the episode's end the last
  action repeated), normalised by the dataset's statistics, padded to the largest chunk and action
  dimension of the mixture; ``action_pad_mask`` marks the real entries.
- ``head_mask``: one-hot over ``spec.HEADS``, and ``dataset`` the dataset's index.
- Where the mixture has the navigation view, ``task["future_image_nav"]`` and
  ``task["future_steps"]``: a frame of the same episode up to ``FUTURE_HORIZON`` steps ahead and
  its distance in steps (the target of a temporal-distance head, as ViNT trains its localizer);
  zeros and masked for the other embodiments. A share ``FUTURE_NEGATIVE_FRACTION`` of them is a
  negative instead (``task["future_negative"]``): a frame of another episode of the dataset, at
  the farthest distance, ``FUTURE_HORIZON``, as ViNT's negative mining labels it, so the head
  learns that a view from elsewhere is far, not only how far ahead a view of this path lies.

A mixture with ``env_ids`` (``task:<env id>``) keeps only the episodes those envs recorded, before
the split. ``split`` holds out a fixed share of each dataset's episodes (``"val"``) from the rest
(``"train"``), chosen by a permutation seeded by the dataset's name, so the split is the same in
every run and checkpoint selection never sees its own training episodes.
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset, WeightedRandomSampler

from crossformer_bench import spec
from crossformer_bench.data.datasets import get_dataset
from crossformer_bench.data.format import (
    DatasetError,
    open_shard,
    read_complete,
    read_manifest,
    read_stats,
)
from crossformer_bench.data.mixture import Mixture

HEAD_NAMES = tuple(spec.HEADS)
SPLITS = ("train", "val")
VAL_FRACTION = 0.05
# The view whose future frames are the temporal-distance targets, and how far ahead they lie at
# most (ViNT's distance head predicts up to 20 steps).
FUTURE_VIEW = spec.IMAGE_NAV
FUTURE_HORIZON = 20
# ViNT draws the goal offset from 0..20 and takes offset 0 as a negative: one draw in 21.
FUTURE_NEGATIVE_FRACTION = 1 / (FUTURE_HORIZON + 1)
TASK_CONDITIONING = ("hindsight", "protocol")


@dataclass
class _Source:
    """One dataset of the mixture: its episodes (shard file, demo name, length) and statistics."""

    name: str
    root: Path
    embodiment: spec.EmbodimentSpec
    episodes: list[tuple[str, str, int]]
    stats: dict
    frames: int


def split_episodes(name: str, n: int, split: str | None, val_fraction: float) -> list[int]:
    """The episode numbers of ``split`` among ``n``: ``val`` is ``round(val_fraction * n)``
    (at least 1 when n >= 2) of them, drawn by a permutation seeded by the dataset's name."""
    if split is None:
        return list(range(n))
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS} or None, got {split!r}")
    n_val = max(1, round(val_fraction * n)) if n >= 2 and val_fraction > 0 else 0
    order = np.random.default_rng(zlib.crc32(name.encode())).permutation(n)
    val = set(order[:n_val].tolist())
    return [i for i in range(n) if (i in val) == (split == "val")]


def _load_source(
    name: str,
    root: Path,
    verify: bool,
    split: str | None,
    val_fraction: float,
    env_ids: frozenset[str] | None = None,
) -> _Source:
    manifest = read_manifest(root)
    if manifest.get("dataset") != name:
        raise DatasetError(f"{root}: holds dataset {manifest.get('dataset')!r}, not {name!r}")
    read_complete(root, verify)
    episodes = []
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            for demo, g in f["data"].items():
                if env_ids is None or str(g.attrs["env_id"]) in env_ids:
                    episodes.append((shard["file"], demo, int(g.attrs["num_samples"])))
    if env_ids is not None and not episodes:
        raise DatasetError(f"{root}: no episode recorded by {', '.join(sorted(env_ids))}")
    keep = split_episodes(name, len(episodes), split, val_fraction)
    episodes = [episodes[i] for i in keep]
    if not episodes:
        raise DatasetError(f"{root}: no episode in split {split!r} ({len(keep)} of them)")
    emb = spec.EMBODIMENTS[get_dataset(name).embodiment]
    return _Source(name, root, emb, episodes, read_stats(root), sum(e[2] for e in episodes))


def norm_params(stats: dict) -> tuple[np.ndarray, np.ndarray]:
    """Mean and std of one key's statistics, a near-zero std replaced by 1 (a constant entry)."""
    mean = np.asarray(stats["mean"], dtype=np.float32)
    std = np.asarray(stats["std"], dtype=np.float32)
    return mean, np.where(std < 1e-6, 1.0, std).astype(np.float32)


class TrainingWindows(Dataset):
    """Every frame of the mixture's datasets, as training windows (see the module docstring).

    ``roots`` maps each dataset of ``mixture`` to its folder. ``seed`` fixes the relabelling and
    masking draws of each index, so a sample is the same in any worker. ``verify`` checks the
    shards' checksums first. ``split`` (``"train"``, ``"val"`` or None for all) picks episodes as
    ``split_episodes`` says.
    """

    def __init__(
        self,
        roots: dict[str, str | Path],
        mixture: Mixture,
        window: int = 5,
        seed: int = 0,
        verify: bool = True,
        split: str | None = None,
        val_fraction: float = VAL_FRACTION,
        task_conditioning: str = "hindsight",
    ):
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        if task_conditioning not in TASK_CONDITIONING:
            raise ValueError(
                f"task_conditioning must be one of {TASK_CONDITIONING}, got {task_conditioning!r}"
            )
        self.task_conditioning = task_conditioning
        missing = [n for n in mixture.weights if n not in roots]
        if missing:
            raise ValueError(f"mixture {mixture.name!r} needs datasets with no folder: {missing}")
        self.mixture, self.window, self.seed = mixture, window, seed
        self.split = split
        self.sources = [
            _load_source(n, Path(roots[n]), verify, split, val_fraction, mixture.env_ids)
            for n in mixture.weights
        ]
        self.weights = [mixture.weights[s.name] for s in self.sources]
        heads = [spec.HEADS[s.embodiment.head] for s in self.sources]
        self.chunk = max(h.chunk for h in heads)
        self.action_dim = max(h.action_dim for h in heads)
        self.image_keys = sorted({k for s in self.sources for k in s.embodiment.cameras})
        self.proprio_keys = sorted({s.embodiment.proprio for s in self.sources} - {None})
        self._index: list[tuple[int, int, int]] = []  # (source, episode, frame) of every frame
        for si, s in enumerate(self.sources):
            for ei, (_, _, n) in enumerate(s.episodes):
                self._index.extend((si, ei, t) for t in range(n))
        self._files: dict[str, object] = {}
        self._groups: dict[tuple[int, int], object] = {}
        self._cache: dict[tuple[int, int], tuple[np.ndarray, np.ndarray | None]] = {}
        self._pid = os.getpid()
        self._image_shape: tuple[int, ...] | None = None

    def __len__(self) -> int:
        return len(self._index)

    def frame_weights(self) -> torch.Tensor:
        """Per-frame sampling weights: each dataset's mixture weight spread over its frames."""
        per_source = [w / s.frames for w, s in zip(self.weights, self.sources, strict=True)]
        return torch.tensor([per_source[si] for si, _, _ in self._index], dtype=torch.double)

    def locate(self, index: int) -> tuple[int, int, int]:
        """Frame ``index`` as (source, episode, frame): its dataset's place in ``sources``, the
        episode within that dataset's split, the frame within the episode."""
        return self._index[index]

    def head_of(self, index: int) -> str:
        """The action head of frame ``index``'s embodiment."""
        return self.sources[self._index[index][0]].embodiment.head

    def episode_of(self, index: int) -> int:
        """Which episode (of its dataset's split) frame ``index`` belongs to."""
        return self._index[index][1]

    def env_id_of(self, index: int) -> str:
        """The env id that recorded frame ``index``'s episode."""
        si, ei, _ = self._index[index]
        return str(self.episode_group(si, ei).attrs["env_id"])

    def episode_group(self, si: int, ei: int):
        """The episode's HDF5 group, its file opened (and the group looked up) once a process."""
        if os.getpid() != self._pid:  # a DataLoader worker: h5py handles do not survive a fork
            self._files, self._groups, self._pid = {}, {}, os.getpid()
        group = self._groups.get((si, ei))
        if group is None:
            s = self.sources[si]
            file, demo, _ = s.episodes[ei]
            path = str(s.root / file)
            if path not in self._files:
                self._files[path] = open_shard(path)
            group = self._groups[(si, ei)] = self._files[path]["data"][demo]
        return group

    def _image_zeros(self, n: int) -> np.ndarray:
        if self._image_shape is None:
            for si, s in enumerate(self.sources):
                if s.embodiment.cameras:
                    self._image_shape = self.episode_group(si, 0)["obs"][
                        s.embodiment.cameras[0]
                    ].shape[1:]
                    break
        return np.zeros((n, *(self._image_shape or (1, 1, 3))), dtype=np.uint8)

    def __getitem__(self, index: int) -> dict:
        si, ei, t = self._index[index]
        s = self.sources[si]
        rng = np.random.default_rng((self.seed, index))
        try:
            g = self.episode_group(si, ei)
            return self._sample(s, si, ei, g, t, rng)
        except (OSError, KeyError) as e:
            file, demo, _ = s.episodes[ei]
            raise DatasetError(f"{s.root / file}: cannot read {demo} ({e})") from None

    def _vectors(self, s: _Source, si: int, ei: int, g) -> tuple[np.ndarray, np.ndarray | None]:
        """The episode's normalised actions and proprio, read once and kept (they are small)."""
        key = (si, ei)
        if key not in self._cache:
            mean, std = norm_params(s.stats["actions"])
            actions = ((g["actions"][()] - mean) / std).astype(np.float32)
            proprio = None
            if s.embodiment.proprio:
                pm, ps = norm_params(s.stats[s.embodiment.proprio])
                proprio = ((g["obs"][s.embodiment.proprio][()] - pm) / ps).astype(np.float32)
            self._cache[key] = (actions, proprio)
        return self._cache[key]

    def _sample(self, s: _Source, si: int, ei: int, g, t: int, rng: np.random.Generator) -> dict:
        n = s.episodes[ei][2]
        w = self.window
        steps = np.arange(t - w + 1, t + 1)
        pad = steps >= 0
        frames = np.clip(steps, 0, None)
        emb = s.embodiment
        head = spec.HEADS[emb.head]

        actions, proprio = self._vectors(s, si, ei, g)
        obs, obs_mask = {}, {}
        for k in self.image_keys:
            if k in emb.cameras:
                lo = int(frames[0])
                block = g["obs"][k][lo : t + 1]
                obs[k] = block[frames - lo]
            else:
                obs[k] = self._image_zeros(w)
            obs_mask[k] = np.full(w, k in emb.cameras)
        for k in self.proprio_keys:
            dim = spec.PROPRIO_DIMS[k]
            if k == emb.proprio:
                obs[k] = proprio[frames]
            else:
                obs[k] = np.zeros((w, dim), dtype=np.float32)
            obs_mask[k] = np.full(w, k == emb.proprio)
        obs["timestep_pad_mask"] = pad
        obs["pad_mask_dict"] = obs_mask

        goal_t = int(rng.integers(t, n))
        protocol = self.task_conditioning == "protocol"
        recorded = g["task"] if protocol and "task" in g else {}
        task, task_mask = {}, {}
        for k in self.image_keys:
            if k not in emb.cameras:
                task[k] = self._image_zeros(1)[0]
            elif k in spec.STEP_GOALS and spec.STEP_GOALS[k] in g["obs"]:
                task[k] = g["obs"][spec.STEP_GOALS[k]][t]
            elif k in recorded:
                task[k] = recorded[k][()]
            else:
                task[k] = g["obs"][k][goal_t]
            task_mask[k] = k in emb.cameras
        language = str(g.attrs.get("language_instruction", ""))
        task["language_instruction"] = language
        task_mask["language_instruction"] = bool(language)
        has_goal = any(task_mask[k] for k in self.image_keys)
        if language and has_goal:
            drop_language = False if protocol else bool(rng.integers(2))
            task_mask["language_instruction"] = not drop_language
            for k in emb.cameras:
                task_mask[k] = drop_language
        task["pad_mask_dict"] = task_mask

        a = np.zeros((w, self.chunk, self.action_dim), dtype=np.float32)
        mask = np.zeros((w, self.chunk, self.action_dim), dtype=bool)
        for i, f in enumerate(frames):
            idx = np.arange(f, f + head.chunk)
            real = idx < n
            a[i, : head.chunk, : head.action_dim] = actions[np.minimum(idx, n - 1)]
            mask[i, : head.chunk, : head.action_dim] = (real & pad[i])[:, None]
        if FUTURE_VIEW in self.image_keys:
            # Navigation's temporal-distance target (ViNT's distance head): a frame of the same
            # episode at most FUTURE_HORIZON steps ahead, and how many steps ahead it is, or a
            # negative. Drawn last, so every draw above is what it is without it.
            future = f"future_{FUTURE_VIEW}"
            negative = False
            if FUTURE_VIEW in emb.cameras:
                future_t = int(rng.integers(t, min(n, t + FUTURE_HORIZON + 1)))
                m = len(s.episodes)
                negative = m > 1 and rng.random() < FUTURE_NEGATIVE_FRACTION
                if negative:
                    other = (ei + 1 + int(rng.integers(m - 1))) % m
                    frame = int(rng.integers(s.episodes[other][2]))
                    task[future] = self.episode_group(si, other)["obs"][FUTURE_VIEW][frame]
                    task["future_steps"] = np.int64(FUTURE_HORIZON)
                else:
                    task[future] = g["obs"][FUTURE_VIEW][future_t]
                    task["future_steps"] = np.int64(future_t - t)
            else:
                task[future] = self._image_zeros(1)[0]
                task["future_steps"] = np.int64(0)
            task["future_negative"] = np.bool_(negative)
            task_mask[future] = FUTURE_VIEW in emb.cameras
        head_mask = np.array([h == emb.head for h in HEAD_NAMES])
        return {
            "observation": obs,
            "task": task,
            "action": a,
            "action_pad_mask": mask,
            "head_mask": head_mask,
            "dataset": si,
        }


def mixture_sampler(
    windows: TrainingWindows, num_samples: int, seed: int = 0
) -> WeightedRandomSampler:
    """Draws ``num_samples`` frame indices with replacement, datasets in mixture proportion."""
    generator = torch.Generator().manual_seed(seed)
    return WeightedRandomSampler(windows.frame_weights(), num_samples, True, generator=generator)


def collate_windows(samples: list[dict]) -> dict:
    """Batch samples: arrays stacked with numpy then wrapped as tensors, strings kept as lists.

    ``default_collate`` stacks each uint8 image window with ``torch.stack``, which on this CPU
    was 50 to 150 times slower than ``np.stack`` (measured in ``bench/loader_speed.py``).
    """
    first = samples[0]
    if isinstance(first, dict):
        return {k: collate_windows([s[k] for s in samples]) for k in first}
    if isinstance(first, str):
        return list(samples)
    return torch.from_numpy(np.stack([np.asarray(s) for s in samples]))
