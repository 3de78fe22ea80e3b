"""The ViNT-like policy behind the ``Policy`` interface, and its distance head as a localizer.

``ViNTPolicy`` is a ``CheckpointPolicy`` of the nav head (its context: the last ``window``
navigation frames; its goal: the env's subgoal image each step). ``localizer()`` returns a
``ViNTLocalizer``: the navigation loop's localizer (``NavEnv(localizer=...)``, or
``evaluate --localizer policy``) that names the node of the topological map the model predicts
nearest in steps, searched in a window around its last answer, as ViNT localises; it keeps its
own frame history, so it needs neither the pose nor the policy's state.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import torch

from crossformer_bench.envs.nav.topomap import TopologicalMap
from crossformer_bench.policies.learned import CheckpointPolicy
from crossformer_bench.policies.torch_utils import to_device
from crossformer_bench.policies.vint.configuration import ViNTConfig
from crossformer_bench.policies.vint.modeling import VIEW, ViNTModel


class ViNTPolicy(CheckpointPolicy):
    """The ViNT-like policy from ``crossformer-bench train --policy vint`` checkpoints."""

    name = "vint"
    config_class = ViNTConfig
    model_class = ViNTModel
    goal_cameras = frozenset({VIEW})

    def localizer(self, back: int = 3, ahead: int = 6) -> ViNTLocalizer:
        return ViNTLocalizer(self.model, back, ahead)


class ViNTLocalizer:
    """Names the node whose image the model predicts fewest steps away (see the module
    docstring); the first answer of an episode searches the whole map."""

    def __init__(self, model: ViNTModel, back: int = 3, ahead: int = 6):
        self.model, self.back, self.ahead = model, back, ahead
        self._frames: deque[np.ndarray] = deque(maxlen=model.config.window)

    @torch.no_grad()
    def distances(self, nodes: np.ndarray) -> np.ndarray:
        """Predicted steps from the frames seen so far to each node image (N, H, W, 3); the
        context is encoded once for all N."""
        frames = list(self._frames)
        w = self.model.config.window
        pad = w - len(frames)
        context = np.stack([frames[0]] * pad + frames)
        batch = {
            "observation": {
                VIEW: torch.from_numpy(context)[None],
                "timestep_pad_mask": torch.tensor([[i >= pad for i in range(w)]]),
                "pad_mask_dict": {VIEW: torch.ones(1, w, dtype=torch.bool)},
            }
        }
        device = next(self.model.parameters()).device
        batch = to_device(batch, device)
        goals = torch.from_numpy(np.ascontiguousarray(nodes)).to(device)
        return self.model.distance(batch, goals).float().cpu().numpy()

    def localize(
        self, image: np.ndarray, pose: np.ndarray, topomap: TopologicalMap, previous: int | None
    ) -> int:
        if previous is None:
            self._frames.clear()
        self._frames.append(np.asarray(image, dtype=np.uint8))
        lo, hi = 0, len(topomap)
        if previous is not None:
            lo, hi = max(0, previous - self.back), min(len(topomap), previous + self.ahead + 1)
        return lo + int(np.argmin(self.distances(topomap.images[lo:hi])))
