"""A trained policy behind the ``Policy`` interface, from a ``crossformer-bench train`` checkpoint.

``CheckpointPolicy`` is what every learned policy's wrapper shares: per env it picks the head of
the env's embodiment, keeps the last ``window`` observations (the first repeated and masked, as
in training), normalises proprio and unnormalises actions with the statistics of the
embodiment's dataset (a zero-shot embodiment, the Tello, takes those of the mixture's heaviest
dataset of its head), and tells the runner how to execute its chunks (``chunk_execution``:
receding horizon or temporal ensembling, per head in the config). A subclass names its policy,
config class and model class, and says whether its model reads the cameras and which goals.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS, dataset_name, row_dataset
from crossformer_bench.data.windows import HEAD_NAMES
from crossformer_bench.policies.base import Policy
from crossformer_bench.policies.batch_invariance import make_batch_invariant
from crossformer_bench.policies.checkpoint import (
    Checkpoint,
    CheckpointError,
    load_checkpoint,
    load_weights,
    read_meta,
)
from crossformer_bench.policies.normalize import Normalizer
from crossformer_bench.policies.torch_utils import to_device

# One model per checkpoint and process: the envs of one evaluation worker share it.
_MODELS: dict[tuple[str, str], tuple[Checkpoint, torch.nn.Module]] = {}


def stats_dataset(ckpt: Checkpoint, row: spec.EnvSpec) -> str:
    """The dataset whose statistics normalise the env ``row``: its own, else its embodiment's,
    else the heaviest of the checkpoint's datasets with the same head (ties in ``DATASETS``
    order): a policy trained on the robust Go1 data alone walks the flat row on those."""
    for own in (row_dataset(row), dataset_name(row.embodiment)):
        if own in ckpt.stats:
            return own
    embodiment = row.embodiment
    head = spec.EMBODIMENTS[embodiment].head
    weights = ckpt.meta.get("mixture_weights", {})
    order = [name for name, ds in DATASETS.items() if ds.head == head]
    same = [d for d in order if d in ckpt.stats]
    if not same:
        raise CheckpointError(f"{ckpt.path}: no dataset of head {head!r} to normalise {embodiment}")
    return max(same, key=lambda d: (weights.get(d, 0.0), -order.index(d)))


class CheckpointPolicy(Policy):
    """A learned policy from its checkpoint folder; see the module docstring."""

    name: ClassVar[str]
    config_class: ClassVar[type]
    model_class: ClassVar[type[torch.nn.Module]]
    reads_cameras: ClassVar[bool] = True
    goal_cameras: ClassVar[frozenset[str]] = frozenset()  # views whose goal image the model reads

    @classmethod
    def load_model(cls, path: str | Path, device: str = "cpu") -> tuple[Checkpoint, Any]:
        """The checkpoint at ``path`` and its model in eval mode (cached per process)."""
        key = (str(Path(path).resolve()), device)
        if key not in _MODELS or _MODELS[key][0].meta.get("policy") != cls.name:
            ckpt = load_checkpoint(path, cls.name)
            try:
                config = cls.config_class.from_dict(ckpt.model_config)
            except (TypeError, ValueError) as e:
                raise CheckpointError(f"{ckpt.path}/config.json: bad model config ({e})") from None
            model = cls.model_class(config)
            load_weights(model, ckpt)
            _MODELS[key] = (ckpt, make_batch_invariant(model.to(device).eval()))
        return _MODELS[key]

    def __init__(self, env: gym.Env, checkpoint: str | Path, device: str = "cpu"):
        super().__init__(env)
        self.ckpt, self.model = self.load_model(checkpoint, device)
        self.config = self.model.config
        self.device = torch.device(device)
        u = env.unwrapped
        row = spec.env_spec(u.spec.id) if getattr(u, "spec", None) else u.task_spec
        self.embodiment = spec.EMBODIMENTS[row.embodiment]
        self.head = self.embodiment.head
        if self.head not in self.config.heads:
            raise ValueError(
                f"{checkpoint}: the {self.name} model has no {self.head!r} head for "
                f"{row.embodiment} (heads {tuple(self.config.heads)})"
            )
        self.cameras = self.embodiment.cameras if self.reads_cameras else ()
        size = self.config.image_size
        for cam in self.cameras:
            shape = env.observation_space[cam].shape
            if shape[:2] != (size, size):
                raise ValueError(
                    f"{row.id}: {cam} is {shape[0]}x{shape[1]} px but {checkpoint} was trained at "
                    f"{size} px; make the env with image_size={size}"
                )
        self.stats_from = stats_dataset(self.ckpt, row)
        self.normalizer = Normalizer(self.ckpt.stats[self.stats_from])
        self._history: deque[dict[str, np.ndarray]] = deque(maxlen=self.config.window)
        self._task: dict[str, Any] = {}

    @classmethod
    def checkpoint_image_size(cls, checkpoint: str | Path) -> int:
        """The image size ``checkpoint`` was trained at (evaluation renders at it)."""
        return int(read_meta(checkpoint, cls.name)["image_size"])

    def chunk_execution(self) -> dict[str, Any]:
        return dict(self.config.execution[self.head])

    def reset(self, task: dict[str, Any], seed: int | None = None) -> None:
        self._history.clear()
        text = str(task.get(spec.LANGUAGE_INSTRUCTION, "") or "")
        self._task = {
            "language_embedding": torch.from_numpy(self.ckpt.language.embed([text])),
            "pad_mask_dict": {spec.LANGUAGE_INSTRUCTION: torch.tensor([bool(text)])},
        }
        for cam in self.cameras:
            if cam in self.goal_cameras and cam not in spec.STEP_GOALS:
                self._set_goal(cam, task.get(cam))

    def _set_goal(self, cam: str, goal: np.ndarray | None) -> None:
        s = self.config.image_size
        present = goal is not None
        image = np.asarray(goal, dtype=np.uint8) if present else np.zeros((s, s, 3), np.uint8)
        self._task[cam] = torch.from_numpy(image.copy())[None]
        self._task["pad_mask_dict"][cam] = torch.tensor([present])

    def _frame(self, observation: dict[str, Any]) -> dict[str, np.ndarray]:
        frame = {cam: np.asarray(observation[cam], dtype=np.uint8) for cam in self.cameras}
        if self.embodiment.proprio:
            key = self.embodiment.proprio
            value = np.asarray(observation[key], dtype=np.float32)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{key} holds a non-finite value: {value}")
            frame[key] = self.normalizer.normalize(key, value)
        return frame

    def _batch(self) -> dict:
        frames = list(self._history)
        w = self.config.window
        pad = w - len(frames)
        frames = [frames[0]] * pad + frames  # the first frame repeated before the start
        obs: dict[str, Any] = {
            "timestep_pad_mask": torch.tensor([[i >= pad for i in range(w)]]),
            "pad_mask_dict": {},
        }
        for key in frames[0]:
            obs[key] = torch.from_numpy(np.stack([f[key] for f in frames]))[None]
            obs["pad_mask_dict"][key] = torch.ones(1, w, dtype=torch.bool)
        head_mask = torch.tensor([[h == self.head for h in HEAD_NAMES]])
        return {"observation": obs, "task": self._task, "head_mask": head_mask}

    def batch_key(self) -> tuple:
        """Policies of one model, head and inputs (one env id: cameras, proprio) stack their
        batches along the batch dim."""
        return (id(self.model), self.device, self.head, self.cameras, self.embodiment.proprio)

    def observe(self, observation: dict[str, Any]) -> None:
        """Take in this step's observation: its step goals, and a frame of the history (every
        step, queried or not, so the window's frames are consecutive steps as in training)."""
        for cam, key in spec.STEP_GOALS.items():
            if cam in self.cameras:
                self._set_goal(cam, observation.get(key))
        self._history.append(self._frame(observation))

    def _prepare(self, observation: dict[str, Any]) -> dict:
        """Take in this step's observation and return the model's batch of one; ``act`` and
        ``act_batch`` share it."""
        self.observe(observation)
        return self._batch()

    def _finish(self, chunks: torch.Tensor) -> np.ndarray:
        """This env's chunk, unnormalised, from its row ``(k, chunk, action_dim)`` of the model's
        output (the last readout step's)."""
        return self.normalizer.unnormalize("actions", chunks[-1].float().cpu().numpy())

    @torch.no_grad()
    def act(self, observation: dict[str, Any]) -> np.ndarray:
        batch = to_device(self._prepare(observation), self.device)
        return self._finish(self.model.predict(batch, heads=[self.head])[self.head][0])

    @classmethod
    @torch.no_grad()
    def act_batch(
        cls, policies: Sequence[Policy], observations: Sequence[dict[str, Any]]
    ) -> list[np.ndarray]:
        """``act`` of each policy (one ``batch_key``) in one forward pass: their batches of one,
        concatenated along the batch dim; each keeps its own history and task. The chunks are
        ``act``'s to the bit: the model's linear and conv layers are batch-invariant
        (``batch_invariance``)."""
        batches = [p._prepare(o) for p, o in zip(policies, observations, strict=True)]
        first = policies[0]
        batch = to_device(_concat(batches), first.device)
        chunks = first.model.predict(batch, heads=[first.head])[first.head]
        return [p._finish(chunks[i]) for i, p in enumerate(policies)]


def _concat(batches: list[Any]) -> Any:
    """Nested dicts of tensors with batch dim 1, concatenated along it (one dict of K rows)."""
    if isinstance(batches[0], dict):
        return {k: _concat([b[k] for b in batches]) for k in batches[0]}
    return torch.cat(batches)
