"""Env step and render rates against raw MuJoCo on the same model, as ratios from one run.

    python bench/env_speed.py [--steps 60] [--size 128] [ENV_ID ...]

For each env: raw ``mujoco.mj_step`` steps/s on the env's own model, the env's physics steps/s
inside ``env.step`` (control steps/s x substeps; IK, action checks and the camera renders
included), raw ``mujoco.Renderer`` fps at the observation size against the env's own camera
render, and two ratios: env control steps/s over the raw cost of one control step
(``n_substeps`` raw mj_steps plus one raw render per camera), and env render fps over raw render
fps. Ratios close to 1 mean the env's plumbing (IK, action checks, success tests) costs little on
top of MuJoCo.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

import gymnasium as gym
import mujoco

import crossformer_bench
from crossformer_bench import spec


def _rate(fn, n: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - t)


def bench(env_id: str, steps: int, size: int) -> dict[str, float]:
    env = gym.make(env_id, image_size=size)
    env.reset(seed=0)
    u = env.unwrapped
    raw_data = mujoco.MjData(u.model)
    mujoco.mj_copyData(raw_data, u.model, u.data)
    raw_step = _rate(lambda: mujoco.mj_step(u.model, raw_data), steps * u.n_substeps)
    space = env.action_space
    hold = ((space.low + space.high) / 2).astype(space.dtype)  # valid on every env (Go1's calves)
    env_ctrl = _rate(lambda: env.step(hold), steps)
    raw_fps = env_fps = float("nan")  # proprio-only envs (Go1) render nothing
    if u.cameras:
        camera = next(iter(u.cameras.values()))
        renderer = mujoco.Renderer(u.model, size, size)

        def raw_render():
            renderer.update_scene(raw_data, camera=camera)
            renderer.render()

        raw_fps = _rate(raw_render, steps)
        env_fps = _rate(lambda: u.render_camera(camera), steps)
        renderer.close()
    env.close()
    render_s = len(u.cameras) / raw_fps if u.cameras else 0.0
    raw_ctrl = 1.0 / (u.n_substeps / raw_step + render_s)
    return {
        "raw_mj_step_per_s": raw_step,
        "env_physics_steps_per_s": env_ctrl * u.n_substeps,
        "env_control_steps_per_s": env_ctrl,
        "raw_control_steps_per_s": raw_ctrl,
        "step_ratio": env_ctrl / raw_ctrl,
        "raw_render_fps": raw_fps,
        "env_render_fps": env_fps,
        "render_ratio": env_fps / raw_fps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=spec.registered_env_ids())
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--size", type=int, default=128)
    args = parser.parse_args()
    print(
        f"crossformer_bench {crossformer_bench.__version__}, mujoco {mujoco.__version__}, "
        f"MUJOCO_GL={os.environ['MUJOCO_GL']}, {args.size}x{args.size} images"
    )
    header = (
        f"{'env':38s} {'raw mj_step/s':>13s} {'env phys/s':>10s} {'raw ctrl/s':>10s}"
        f" {'env ctrl/s':>10s} {'ratio':>6s}"
        f" {'raw fps':>8s} {'env fps':>8s} {'ratio':>6s}"
    )
    print(header)
    for env_id in args.env_ids:
        r = bench(env_id, args.steps, args.size)
        print(
            f"{env_id.removeprefix('CrossFormer/'):38s} {r['raw_mj_step_per_s']:13.0f}"
            f" {r['env_physics_steps_per_s']:10.0f} {r['raw_control_steps_per_s']:10.1f}"
            f" {r['env_control_steps_per_s']:10.1f}"
            f" {r['step_ratio']:6.2f} {r['raw_render_fps']:8.0f} {r['env_render_fps']:8.0f}"
            f" {r['render_ratio']:6.2f}"
        )


if __name__ == "__main__":
    main()
