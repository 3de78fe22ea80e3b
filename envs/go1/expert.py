"""The Go1 RL expert: the shipped PPO policy, run in numpy on the env's observation.

PPO learns in a normalised action space: its output ``a`` in [-1, 1]^12 becomes the absolute
joint targets ``standing pose + 0.35 a`` (clipped to the joint ranges), the env's public action.
Its input is ``proprio_quadruped`` without the world-frame quaternion (entries 4..58), normalised
with the observation statistics that ``VecNormalize`` gathered in training.

Weights ship in ``assets/go1_expert/``: ``policy.zip`` (the stable-baselines3 model; only its
``policy.pth`` tensors are read, with ``torch.load(weights_only=True)``, never unpickled code)
and ``obs_norm.json`` (mean, var, clip, epsilon). Evaluation never retrains.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crossformer_bench.assets import ASSETS_DIR
from crossformer_bench.envs.go1 import robot
from crossformer_bench.spec import PROPRIO_QUADRUPED

EXPERT_DIR = ASSETS_DIR / "go1_expert"
ACTION_SCALE = 0.35  # rad: joint targets = standing pose + ACTION_SCALE * a, a in [-1, 1]
POLICY_OBS = slice(4, 59)  # the policy sees proprio_quadruped without the world quaternion
POLICY_OBS_DIM = 55


class ExpertWeightsError(RuntimeError):
    """The expert's weights (or their normalisation statistics) could not be loaded."""


def policy_input(proprio: np.ndarray) -> np.ndarray:
    """The policy's (unnormalised) input from a ``proprio_quadruped`` vector."""
    return np.asarray(proprio, dtype=np.float32)[POLICY_OBS]


def to_joint_targets(a: np.ndarray) -> np.ndarray:
    """Map a normalised action in [-1, 1]^12 to absolute joint targets (the env's action)."""
    a = np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0)
    q = robot.STANDING_POSE + ACTION_SCALE * a
    return np.clip(q, robot.JOINT_LOW, robot.JOINT_HIGH).astype(np.float32)


@dataclass(frozen=True)
class ExpertWeights:
    """The actor MLP (ELU hidden layers) and the observation normalisation, as float64 arrays."""

    layers: tuple[tuple[np.ndarray, np.ndarray], ...]  # (W, b) per layer, last one linear
    obs_mean: np.ndarray
    obs_var: np.ndarray
    clip_obs: float
    epsilon: float

    def normalize(self, x: np.ndarray) -> np.ndarray:
        z = (np.asarray(x, dtype=np.float64) - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs)

    def mean_action(self, x: np.ndarray) -> np.ndarray:
        """The deterministic (mean) normalised action for an unnormalised policy input."""
        h = self.normalize(x)
        for i, (w, b) in enumerate(self.layers):
            h = h @ w.T + b
            if i < len(self.layers) - 1:
                h = np.where(h > 0, h, np.expm1(np.minimum(h, 0.0)))  # ELU
        return h


def read_policy_state(path: Path) -> dict:
    """The torch tensors of a stable-baselines3 PPO ``.zip``'s ``policy.pth`` (read with
    ``weights_only``: never unpickled code); ``ExpertWeightsError`` names a missing or bad file."""
    import torch

    try:
        with zipfile.ZipFile(path) as zf:
            raw = zf.read("policy.pth")
        return torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise ExpertWeightsError(f"Go1 expert weights not found: {path}") from None
    except Exception as e:  # zipfile.BadZipFile, KeyError, torch's unpickling errors
        raise ExpertWeightsError(
            f"could not read the Go1 expert weights from {path}: {type(e).__name__}: {e} "
            "(expected a stable-baselines3 PPO .zip holding policy.pth; retrain with "
            "`crossformer-bench train-expert go1` or restore the shipped file)"
        ) from e


def _read_policy_tensors(path: Path) -> dict[str, np.ndarray]:
    state = read_policy_state(path)
    return {k: v.detach().cpu().numpy().astype(np.float64) for k, v in state.items()}


def _read_obs_norm(path: Path) -> dict:
    try:
        norm = json.loads(path.read_text())
        mean = np.asarray(norm["mean"], dtype=np.float64)
        var = np.asarray(norm["var"], dtype=np.float64)
        if mean.shape != (POLICY_OBS_DIM,) or var.shape != (POLICY_OBS_DIM,):
            raise ValueError(f"mean/var must have {POLICY_OBS_DIM} entries")
        return {
            "obs_mean": mean,
            "obs_var": var,
            "clip_obs": float(norm["clip_obs"]),
            "epsilon": float(norm["epsilon"]),
        }
    except FileNotFoundError:
        raise ExpertWeightsError(f"Go1 expert observation statistics not found: {path}") from None
    except Exception as e:
        raise ExpertWeightsError(
            f"could not read the Go1 expert observation statistics from {path}: "
            f"{type(e).__name__}: {e}"
        ) from e


def load_weights(directory: Path | str = EXPERT_DIR) -> ExpertWeights:
    """Load ``policy.zip`` and ``obs_norm.json`` from ``directory``; ``ExpertWeightsError``
    names the file that is missing or corrupt."""
    directory = Path(directory)
    policy_path = directory / "policy.zip"
    t = _read_policy_tensors(policy_path)
    try:
        layers = []
        i = 0
        while f"mlp_extractor.policy_net.{i}.weight" in t:
            layers.append(
                (t[f"mlp_extractor.policy_net.{i}.weight"], t[f"mlp_extractor.policy_net.{i}.bias"])
            )
            i += 2  # Linear, activation, Linear, ...
        layers.append((t["action_net.weight"], t["action_net.bias"]))
    except KeyError as e:
        raise ExpertWeightsError(f"{policy_path} is not a PPO MlpPolicy: missing {e}") from None
    if layers[0][0].shape[1] != POLICY_OBS_DIM or layers[-1][0].shape[0] != 12:
        raise ExpertWeightsError(
            f"{policy_path}: policy maps {layers[0][0].shape[1]} inputs to "
            f"{layers[-1][0].shape[0]} actions, expected {POLICY_OBS_DIM} -> 12"
        )
    return ExpertWeights(layers=tuple(layers), **_read_obs_norm(directory / "obs_norm.json"))


_CACHE: dict[tuple[Path, int], ExpertWeights] = {}


def cached_weights(directory: Path | str = EXPERT_DIR) -> ExpertWeights:
    """``load_weights(directory)``, read once a process per version of its ``policy.zip`` (so
    weights shipped over the old ones by ``train-expert --ship`` are not served stale)."""
    directory = Path(directory).resolve()
    policy = directory / "policy.zip"
    key = (directory, policy.stat().st_mtime_ns if policy.exists() else 0)
    if key not in _CACHE:
        _CACHE[key] = load_weights(directory)
    return _CACHE[key]


class Go1Expert:
    """The RL expert behind ``Go1WalkEnv.make_expert``: ``act(obs)`` -> (12,) joint targets.

    ``noise`` > 0 adds Gaussian noise of that standard deviation to the normalised action
    (so the joint targets move by ``0.35 * noise`` rad per unit), drawn from a generator seeded by
    ``reset(seed)``: noisy experts repeat for a seed.
    """

    def __init__(self, env=None, noise: float = 0.0, weights_dir: Path | str = EXPERT_DIR):
        if noise < 0:
            raise ValueError(f"noise must be >= 0, got {noise}")
        self.env = env
        self.noise = float(noise)
        self.weights = cached_weights(weights_dir)
        self.reset(seed=None)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def normalized_action(self, obs) -> np.ndarray:
        proprio = obs[PROPRIO_QUADRUPED] if isinstance(obs, dict) else obs
        a = self.weights.mean_action(policy_input(proprio))
        if self.noise > 0:
            a = a + self.noise * self.rng.standard_normal(a.shape)
        return a

    def act(self, obs) -> np.ndarray:
        return to_joint_targets(self.normalized_action(obs))
