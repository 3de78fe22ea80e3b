"""The RL expert's reference rewards behind the Go1 normalised score.

The score of a Go1 episode is its accumulated reward over the expert's from the same start state
(the same seed) over the same number of steps (after a fall, the expert's reward rate on those
steps extended to the whole run; see ``Go1WalkEnv``). ``assets/go1_expert/reference.json``
records, per checked seed, the digest of the start state and the expert's full 30000-step run
(total reward, speed, distance, whether it fell) and, for the paper seed 0, its cumulative reward
after every step (float64, base64, so the expert's own score is exactly 1.0). Entries are used
only when the start-state digest, the reward version and the policy file's sha256 all match;
otherwise, and for any other seed, a private env rolls the expert out from the same start,
alongside the episode (as far as the episode has got), and the curve is cached in memory.
"""

from __future__ import annotations

import base64
import functools
import hashlib
import json
import warnings
from collections import OrderedDict
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from crossformer_bench.envs.go1.expert import EXPERT_DIR
from crossformer_bench.spec import ENVS

ENV_ID = "CrossFormer/Go1-Walk-v0"
HORIZON = ENVS[ENV_ID].max_episode_steps
REFERENCE_FILE = "reference.json"
FORMAT = 1
_CACHE_SIZE = 16
SELF_CHECK_STEPS = 50  # a shipped curve is used only if this machine reproduces its first steps


def policy_sha256(directory: Path = EXPERT_DIR) -> str:
    return hashlib.sha256((Path(directory) / "policy.zip").read_bytes()).hexdigest()


def _env_class(env_cls):
    """``env_cls``, or the flat row's env by default (imported late: walk.py imports this)."""
    if env_cls is None:
        from crossformer_bench.envs.go1.walk import Go1WalkEnv

        return Go1WalkEnv
    return env_cls


class ExpertReference:
    """The expert's cumulative reward from one start state, after 1, 2, ... steps, on an env of
    class ``env_cls`` (the flat row's or the robust row's) with the expert of ``weights_dir``."""

    def __init__(
        self,
        seed: int | None,
        snapshot: dict,
        curve=(),
        total: float | None = None,
        env_cls=None,
        weights_dir: Path = EXPERT_DIR,
    ):
        self.env_cls = _env_class(env_cls)
        self.weights_dir = Path(weights_dir)
        self.seed = seed
        self.snapshot = snapshot
        self.curve: list[float] = list(curve)
        self.total = total  # after HORIZON steps, if known
        self._env = None
        self._expert = None
        self._obs = None
        self._done = False

    def cumulative(self, steps: int) -> float:
        """The expert's accumulated reward after ``steps`` steps (flat after a fall)."""
        if steps < 1:
            raise ValueError(f"steps must be >= 1, got {steps}")
        if steps <= len(self.curve):
            return self.curve[steps - 1]
        if steps == HORIZON and self.total is not None:
            return self.total
        self._extend(steps)
        return self.curve[min(steps, len(self.curve)) - 1]

    def _start(self) -> None:
        from crossformer_bench.envs.go1.expert import Go1Expert

        env = self.env_cls(expert_reference=False)
        obs, _ = env.reset(seed=0 if self.seed is None else self.seed)
        if self.seed is None:
            obs = env.restore_snapshot(self.snapshot)
        if env.state_digest() != self.snapshot["digest"]:
            raise RuntimeError("the expert's reference rollout did not reproduce the start state")
        self._env, self._obs = env, obs
        self._expert = Go1Expert(env, noise=0.0, weights_dir=self.weights_dir)
        self._cum = 0.0
        self.curve = []  # a shipped prefix is recomputed (identically) from the start

    def _step(self) -> None:
        if self._done:
            self.curve.append(self.curve[-1])
            return
        obs, r, terminated, truncated, _ = self._env.step(self._expert.act(self._obs))
        self._obs = obs
        self._cum += r
        self.curve.append(self._cum)
        self._done = terminated or truncated

    def _extend(self, steps: int) -> None:
        if self._env is None:
            self._start()
        while len(self.curve) < steps:
            self._step()

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None


_cache: OrderedDict[tuple[str, str], ExpertReference] = OrderedDict()
_shipped: dict[Path, dict] = {}


def shipped_curve(entry: dict) -> list[float]:
    """A shipped seed entry's cumulative reward curve, decoded."""
    return np.frombuffer(base64.b64decode(entry["cumulative_f64_b64"]), "<f8").tolist()


def reproduces_here(seed: int, entry: dict, directory: Path, env_cls) -> bool:
    """Whether this machine reproduces the shipped entry's first steps bit for bit: its curve
    holds only where it does (BLAS kernels and MuJoCo builds differ), else it is rolled out."""
    check = expert_rollout(seed, SELF_CHECK_STEPS, directory, env_cls)
    return check["start_digest"] == entry["start_digest"] and (
        check["curve"] == shipped_curve(entry)[:SELF_CHECK_STEPS]
    )


def _load_shipped(directory: Path = EXPERT_DIR, env_cls=None) -> dict:
    """Shipped entries of ``directory`` by start digest; empty (with a warning) when they do not
    apply to ``env_cls`` (default: the flat row's env)."""
    env_cls = _env_class(env_cls)
    directory = Path(directory).resolve()
    if directory in _shipped:
        return _shipped[directory]
    entries = _shipped[directory] = {}
    path = directory / REFERENCE_FILE
    if not path.exists():
        return entries
    from crossformer_bench.envs.go1.walk import REWARD_VERSION

    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        warnings.warn(f"ignoring {path}: {e}", stacklevel=2)
        return entries
    if (
        data.get("reward_version") != REWARD_VERSION
        or data.get("env_id", ENV_ID) != env_cls.env_id
        or data.get("policy_sha256") != policy_sha256(directory)
    ):
        warnings.warn(
            f"ignoring {path}: made for another env, reward version or policy file; the "
            "expert's reference is recomputed per seed",
            stacklevel=2,
        )
        return entries
    for seed, entry in data["seeds"].items():
        curve = ()
        if "cumulative_f64_b64" in entry:
            curve = shipped_curve(entry)
            if not reproduces_here(int(seed), entry, directory, env_cls):
                warnings.warn(
                    f"ignoring the curve of seed {seed} in {path}: this machine does not reproduce "
                    "it bit for bit; the expert's reference is rolled out here instead",
                    stacklevel=2,
                )
                continue
        entries[entry["start_digest"]] = {"curve": curve, "total": entry.get("total")}
    return entries


def reference_for(env) -> ExpertReference:
    """The expert reference of ``env``'s current episode (shipped, cached or rolled out)."""
    snap = env.start_snapshot
    key = (env.env_id, snap["digest"])
    ref = _cache.get(key)
    if ref is None:
        env_cls = type(env)
        shipped = _load_shipped(env.expert_dir, env_cls).get(snap["digest"], {})
        ref = ExpertReference(
            env.episode_seed,
            snap,
            shipped.get("curve", ()),
            shipped.get("total"),
            env_cls,
            env.expert_dir,
        )
        _cache[key] = ref
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)[1].close()
    _cache.move_to_end(key)
    return ref


def expert_rollout(
    seed: int, steps: int = HORIZON, weights_dir: Path | str = EXPERT_DIR, env_cls=None
) -> dict:
    """Roll the expert whose weights are in ``weights_dir`` out on ``seed`` for ``steps`` steps
    of an ``env_cls`` env (default: the flat row's): digest, cumulative curve, metrics."""
    from crossformer_bench.envs.go1.expert import Go1Expert

    env = _env_class(env_cls)(expert_reference=False)
    expert = Go1Expert(env, noise=0.0, weights_dir=weights_dir)
    obs, _ = env.reset(seed=seed)
    digest = env.state_digest()
    cum, curve, fell = 0.0, [], False
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(expert.act(obs))
        cum += r
        curve.append(cum)
        if terminated or truncated:
            fell = bool(info.get("fell", False))
            break
    curve += [cum] * (steps - len(curve))
    m = env.episode_metrics()
    env.close()
    return {"start_digest": digest, "curve": curve, "fell": fell, **m}


def write_reference(
    directory: Path | str = EXPERT_DIR,
    seeds: Iterable[int] = (0,),
    curves_for=(0,),
    workers: int = 1,
    env_cls=None,
) -> Path:
    """Roll the expert of ``directory`` out on ``seeds`` of ``env_cls`` (default: the flat row's
    env; full runs, in ``workers`` processes) and write ``reference.json`` there; the cumulative
    curve is kept for the seeds in ``curves_for``."""
    from crossformer_bench.envs.go1.walk import REWARD_VERSION

    env_cls = _env_class(env_cls)
    directory = Path(directory)
    out = {
        "format": FORMAT,
        "env_id": env_cls.env_id,
        "reward_version": REWARD_VERSION,
        "policy_sha256": policy_sha256(directory),
        "horizon": HORIZON,
        "seeds": {},
    }
    seeds = list(seeds)
    if workers > 1:
        import multiprocessing

        rollout = functools.partial(expert_rollout, weights_dir=directory, env_cls=env_cls)
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            rollouts = pool.map(rollout, seeds)
    else:
        rollouts = [expert_rollout(seed, weights_dir=directory, env_cls=env_cls) for seed in seeds]
    for seed, r in zip(seeds, rollouts, strict=True):
        entry = {
            "start_digest": r["start_digest"],
            "total": r["curve"][-1],
            "fell": r["fell"],
            "forward_speed": r["forward_speed"],
            "distance_m": r["distance_m"],
            "sim_seconds": r["sim_seconds"],
        }
        if seed in curves_for:
            raw = np.asarray(r["curve"], dtype="<f8").tobytes()
            entry["cumulative_f64_b64"] = base64.b64encode(raw).decode()
        out["seeds"][str(seed)] = entry
        print(
            f"seed {seed}: reward {entry['total']:.1f}, speed {entry['forward_speed']:.3f} m/s, "
            f"fell {entry['fell']}",
            flush=True,
        )
    path = directory / REFERENCE_FILE
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(out))
    tmp.replace(path)
    _shipped.clear()
    _cache.clear()
    return path
