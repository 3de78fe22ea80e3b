"""Normalisation as its own step: actions and proprio in and out of a dataset's statistics.

The training windows normalise with the same ``norm_params`` (mean, std with a floor), so a
policy's outputs are unnormalised exactly as its targets were normalised.
"""

from __future__ import annotations

import numpy as np

from crossformer_bench.data.windows import norm_params


class Normalizer:
    """One dataset's statistics (``stats.json``): ``{"actions": {...}, "<proprio key>": {...}}``."""

    def __init__(self, stats: dict):
        self.params = {k: norm_params(v) for k, v in stats.items()}

    def normalize(self, key: str, x: np.ndarray) -> np.ndarray:
        mean, std = self.params[key]
        return ((np.asarray(x, dtype=np.float32) - mean) / std).astype(np.float32)

    def unnormalize(self, key: str, x: np.ndarray) -> np.ndarray:
        mean, std = self.params[key]
        return np.asarray(x, dtype=np.float32) * std + mean
