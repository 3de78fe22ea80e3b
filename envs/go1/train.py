"""Train the Go1 RL expert with stable-baselines3 PPO (``crossformer-bench train-expert go1``).

Recipe (docs/DESIGN.md section 9, measured on this project's CPU): 8 ``DummyVecEnv`` copies of
``Go1WalkEnv`` behind ``VecNormalize``, PPO with n_steps 512, batch 1024, 5 epochs, a 256x256 ELU
MLP, actions ``standing pose + 0.35 a`` (see ``expert.to_joint_targets``), the policy observing
``proprio_quadruped`` without the world quaternion (heading error sin/cos instead of raw yaw).
Training episodes last 1000 steps (50 s).

Output under ``--out`` (default ``runs/go1_expert``, git-ignored): ``latest.zip`` and
``vecnormalize.json`` (both running statistics, for ``--resume``), ``checkpoints/``,
``learning_curve.csv`` (timesteps, wall time, mean training-episode reward and length, and a
deterministic 20 s evaluation: reward, speed, pitch, heading error, fall) and
``learning_curve.png``. ``ship()`` copies the result into ``assets/go1_expert`` and records the
expert's reference rewards (``reference.py``).
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crossformer_bench.envs.go1.expert import (
    EXPERT_DIR,
    POLICY_OBS_DIM,
    ExpertWeights,
    policy_input,
    read_policy_state,
    to_joint_targets,
)
from crossformer_bench.envs.go1.walk import Go1WalkEnv
from crossformer_bench.envs.go1.walk_robust import Go1WalkRobustEnv
from crossformer_bench.spec import PROPRIO_QUADRUPED

TRAIN_EPISODE_STEPS = 1000
EVAL_STEPS = 400
EVAL_SEED = 123_456
CSV_FIELDS = (
    "timesteps",
    "wall_s",
    "ep_rew_mean",
    "ep_len_mean",
    "fps",
    "eval_reward",
    "eval_speed",
    "eval_pitch_deg",
    "eval_heading_err_deg",
    "eval_fell",
)


@dataclass(frozen=True)
class ExpertRecipe:
    """What ``train-expert NAME`` trains: on which env, into which run folder, shipped where,
    starting from which shipped expert (``None``: from scratch)."""

    env_cls: type[Go1WalkEnv]
    run: str
    init_from: Path | None = None

    @property
    def dest(self) -> Path:
        return self.env_cls.expert_dir


RECIPES = {
    "go1": ExpertRecipe(Go1WalkEnv, "runs/go1_expert"),
    # The robust row's expert: the flat expert trained further under the perturbations.
    "go1-robust": ExpertRecipe(Go1WalkRobustEnv, "runs/go1_robust_expert", EXPERT_DIR),
}


class TrainingEnv(gym.Wrapper):
    """``Go1WalkEnv`` as PPO sees it: a flat 55-D observation and a [-1, 1]^12 action."""

    def __init__(self, env: Go1WalkEnv):
        super().__init__(env)
        self.observation_space = spaces.Box(-np.inf, np.inf, (POLICY_OBS_DIM,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (12,), np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return policy_input(obs[PROPRIO_QUADRUPED]), {}

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(to_joint_targets(action))
        return policy_input(obs[PROPRIO_QUADRUPED]), reward, terminated, truncated, {}


def make_training_env(seed: int, env_cls: type[Go1WalkEnv] = Go1WalkEnv) -> gym.Env:
    from stable_baselines3.common.monitor import Monitor

    env = TrainingEnv(env_cls(expert_reference=False))
    env = gym.wrappers.TimeLimit(env, TRAIN_EPISODE_STEPS)
    env = Monitor(env)
    env.reset(seed=seed)
    return env


def weights_from_model(model, venv) -> ExpertWeights:
    """The numpy expert of a live PPO model and its VecNormalize statistics."""
    sd = {
        k: v.detach().cpu().numpy().astype(np.float64) for k, v in model.policy.state_dict().items()
    }
    layers = []
    i = 0
    while f"mlp_extractor.policy_net.{i}.weight" in sd:
        layers.append(
            (sd[f"mlp_extractor.policy_net.{i}.weight"], sd[f"mlp_extractor.policy_net.{i}.bias"])
        )
        i += 2
    layers.append((sd["action_net.weight"], sd["action_net.bias"]))
    return ExpertWeights(
        layers=tuple(layers),
        obs_mean=venv.obs_rms.mean.astype(np.float64).copy(),
        obs_var=venv.obs_rms.var.astype(np.float64).copy(),
        clip_obs=float(venv.clip_obs),
        epsilon=float(venv.epsilon),
    )


def evaluate_gait(
    weights: ExpertWeights,
    steps: int = EVAL_STEPS,
    seed: int = EVAL_SEED,
    env_cls: type[Go1WalkEnv] = Go1WalkEnv,
) -> dict:
    """A deterministic rollout of the expert: reward, speed, mean |pitch|, heading error, fall."""
    env = env_cls(expert_reference=False)
    obs, _ = env.reset(seed=seed)
    reward, pitch, herr, fell = 0.0, [], [], False
    for _ in range(steps):
        a = to_joint_targets(weights.mean_action(policy_input(obs[PROPRIO_QUADRUPED])))
        obs, r, terminated, truncated, info = env.step(a)
        reward += r
        g = env.projected_gravity()
        pitch.append(math.degrees(math.asin(max(-1.0, min(1.0, g[0])))))
        herr.append(math.degrees(env.heading_error()))
        if terminated or truncated:
            fell = bool(info.get("fell", True))
            break
    m = env.episode_metrics()
    env.close()
    return {
        "eval_reward": reward,
        "eval_speed": m["forward_speed"],
        "eval_pitch_deg": float(np.mean(pitch)),
        "eval_heading_err_deg": float(np.mean(np.abs(herr))),
        "eval_fell": int(fell),
    }


def save_vecnormalize(venv, path: Path) -> None:
    """Both running statistics as JSON (never pickle)."""
    data = {
        "obs_mean": venv.obs_rms.mean.tolist(),
        "obs_var": venv.obs_rms.var.tolist(),
        "obs_count": float(venv.obs_rms.count),
        "ret_mean": float(np.asarray(venv.ret_rms.mean)),
        "ret_var": float(np.asarray(venv.ret_rms.var)),
        "ret_count": float(venv.ret_rms.count),
        "clip_obs": float(venv.clip_obs),
        "clip_reward": float(venv.clip_reward),
        "gamma": float(venv.gamma),
        "epsilon": float(venv.epsilon),
    }
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data))
    tmp.replace(path)


def load_vecnormalize(venv, path: Path) -> None:
    data = json.loads(path.read_text())
    venv.obs_rms.mean = np.asarray(data["obs_mean"], dtype=np.float64)
    venv.obs_rms.var = np.asarray(data["obs_var"], dtype=np.float64)
    venv.obs_rms.count = data["obs_count"]
    venv.ret_rms.mean = np.asarray(data["ret_mean"], dtype=np.float64)
    venv.ret_rms.var = np.asarray(data["ret_var"], dtype=np.float64)
    venv.ret_rms.count = data["ret_count"]


def plot_learning_curve(
    csv_path: Path, png_path: Path, marks: dict[str, int] | None = None
) -> None:
    """Training-episode reward and the periodic 20 s evaluation against steps; ``marks`` draws
    labelled vertical lines (e.g. where a resumed run changed the reward)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader(csv_path.open()))
    if not rows:
        return
    steps = np.array([float(r["timesteps"]) for r in rows]) / 1e6

    def col(name):
        return np.array([float(r[name]) if r[name] not in ("", "nan") else np.nan for r in rows])

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    axes[0].plot(steps, col("ep_rew_mean"), label="training episodes (1000 steps)")
    axes[0].set_xlabel("environment steps (millions)")
    axes[0].set_ylabel("episode reward")
    axes[0].legend(loc="upper left")
    axes[0].grid(alpha=0.3)
    ev = ~np.isnan(col("eval_speed"))
    axes[1].plot(steps[ev], col("eval_speed")[ev], "o-", label="forward speed (m/s)")
    axes[1].plot(steps[ev], col("eval_pitch_deg")[ev] / 10, "s-", label="pitch / 10 (deg)")
    herr = col("eval_heading_err_deg")[ev] / 10
    axes[1].plot(steps[ev], herr, "^-", label="|heading err| / 10 (deg)")
    axes[1].axhline(0.5, color="gray", ls="--", lw=0.8)
    axes[1].set_xlabel("environment steps (millions)")
    axes[1].set_title("deterministic 20 s evaluation")
    axes[1].legend(loc="best", fontsize=8)
    axes[1].grid(alpha=0.3)
    for label, at in (marks or {}).items():
        for ax in axes:
            ax.axvline(at / 1e6, color="k", ls=":", lw=0.8)
        axes[0].annotate(
            label,
            (at / 1e6, axes[0].get_ylim()[0]),
            fontsize=7,
            rotation=90,
            va="bottom",
            ha="right",
        )
    fig.suptitle("Go1 PPO expert: learning curve")
    fig.tight_layout()
    fig.savefig(png_path, dpi=80)
    plt.close(fig)


def train(
    minutes: float = 20.0,
    out: Path | str | None = None,
    resume: bool = False,
    n_envs: int = 8,
    seed: int = 0,
    checkpoint_minutes: float = 2.0,
    progress: bool = True,
    recipe: str = "go1",
) -> Path:
    """Train ``RECIPES[recipe]`` for ``minutes`` of wall time (on top of a resumed run's) into
    ``out`` (default: the recipe's run folder); return ``out``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    rec = RECIPES[recipe]
    out = Path(out or rec.run)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    venv = DummyVecEnv(
        [lambda i=i: make_training_env(seed * 1000 + i, rec.env_cls) for i in range(n_envs)]
    )
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=0.99)
    latest = out / "latest.zip"
    if resume and latest.exists():
        model = PPO.load(latest, env=venv, device="cpu")
        load_vecnormalize(venv, out / "vecnormalize.json")
        wall0 = _last_wall(out / "learning_curve.csv")
    else:
        if resume:
            print(f"--resume: no {latest}, starting a new run")
        model = PPO(
            "MlpPolicy",
            venv,
            n_steps=512,
            batch_size=1024,
            n_epochs=5,
            learning_rate=3e-4,
            gamma=0.99,
            gae_lambda=0.95,
            clip_range=0.2,
            ent_coef=0.0,
            max_grad_norm=1.0,
            policy_kwargs={
                "net_arch": {"pi": [256, 256], "vf": [256, 256]},
                "activation_fn": torch.nn.ELU,
                "log_std_init": -1.0,
            },
            seed=seed,
            device="cpu",
            verbose=0,
        )
        if rec.init_from is not None:
            init_from_expert(model, venv, rec.init_from)
        wall0 = 0.0
        with (out / "learning_curve.csv").open("w", newline="") as f:
            csv.writer(f).writerow(CSV_FIELDS)
    budget = minutes * 60.0

    class Callback(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0 = time.monotonic()
            self.last_ckpt = self.t0
            self.bar = None
            if progress:
                from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

                self.bar = Progress(
                    TextColumn("Go1 PPO"),
                    BarColumn(),
                    TextColumn("{task.fields[info]}"),
                    TimeRemainingColumn(),
                )
                self.bar.start()
                self.task = self.bar.add_task("train", total=budget, info="")

        def _on_step(self) -> bool:
            return time.monotonic() - self.t0 < budget

        def _on_rollout_end(self) -> None:
            now = time.monotonic()
            elapsed = now - self.t0
            row: dict[str, Any] = {
                "timesteps": self.num_timesteps,
                "wall_s": round(wall0 + elapsed, 1),
                "ep_rew_mean": _mean_info(self.model.ep_info_buffer, "r"),
                "ep_len_mean": _mean_info(self.model.ep_info_buffer, "l"),
                "fps": round(self.num_timesteps / max(elapsed, 1e-9)) if not resume else "",
            }
            if now - self.last_ckpt >= checkpoint_minutes * 60 or elapsed >= budget:
                self.last_ckpt = now
                row.update(self.checkpoint())
            with (out / "learning_curve.csv").open("a", newline="") as f:
                csv.DictWriter(f, CSV_FIELDS).writerow(row)
            if self.bar is not None:
                self.bar.update(
                    self.task,
                    completed=min(elapsed, budget),
                    info=f"{self.num_timesteps:,} steps, ep reward {row['ep_rew_mean']:.0f}",
                )

        def checkpoint(self) -> dict:
            self.model.save(out / "checkpoints" / f"step_{self.num_timesteps}.zip")
            self.model.save(latest)
            save_vecnormalize(venv, out / "vecnormalize.json")
            ev = evaluate_gait(weights_from_model(self.model, venv), env_cls=rec.env_cls)
            plot_learning_curve(out / "learning_curve.csv", out / "learning_curve.png")
            return ev

        def _on_training_end(self) -> None:
            if self.bar is not None:
                self.bar.stop()

    model.learn(total_timesteps=10**10, callback=Callback(), reset_num_timesteps=not resume)
    model.save(latest)
    save_vecnormalize(venv, out / "vecnormalize.json")
    plot_learning_curve(out / "learning_curve.csv", out / "learning_curve.png")
    venv.close()
    return out


def _mean_info(buffer, key: str) -> float:
    vals = [ep[key] for ep in buffer]
    return float(np.mean(vals)) if vals else float("nan")


def _last_wall(csv_path: Path) -> float:
    try:
        rows = list(csv.DictReader(csv_path.open()))
        return float(rows[-1]["wall_s"]) if rows else 0.0
    except (FileNotFoundError, KeyError, ValueError):
        return 0.0


def init_from_expert(model, venv, directory: Path) -> None:
    """Start ``model`` from the shipped expert in ``directory``: its policy tensors (read with
    ``weights_only``, never unpickled) and its observation statistics."""
    model.policy.load_state_dict(read_policy_state(Path(directory) / "policy.zip"))
    norm = json.loads((Path(directory) / "obs_norm.json").read_text())
    venv.obs_rms.mean = np.asarray(norm["mean"], dtype=np.float64)
    venv.obs_rms.var = np.asarray(norm["var"], dtype=np.float64)
    venv.obs_rms.count = 1e6  # the expert's statistics move slowly under the new data


def ship(
    run: Path | str | None = None,
    dest: Path | str | None = None,
    seeds=(0,),
    workers=1,
    recipe: str = "go1",
) -> Path:
    """Copy a run's policy, its observation statistics and learning curve into ``dest`` (default:
    the recipe's expert folder) and record the expert's reference rewards on ``seeds``."""
    from crossformer_bench.envs.go1.reference import write_reference

    rec = RECIPES[recipe]
    run, dest = Path(run or rec.run), Path(dest or rec.dest)
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run / "latest.zip", dest / "policy.zip")
    vn = json.loads((run / "vecnormalize.json").read_text())
    norm = {
        "mean": vn["obs_mean"],
        "var": vn["obs_var"],
        "clip_obs": vn["clip_obs"],
        "epsilon": vn["epsilon"],
        "note": "VecNormalize observation statistics of the policy input (proprio[4:59])",
    }
    (dest / "obs_norm.json").write_text(json.dumps(norm, indent=1))
    for name in ("learning_curve.csv", "learning_curve.png"):
        if (run / name).exists():
            shutil.copyfile(run / name, dest / name)
    write_reference(dest, seeds, workers=workers, env_cls=rec.env_cls)
    return dest
