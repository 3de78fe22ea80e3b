"""Env step and render rates against raw MuJoCo on the same model, as ratios from one run.

    python bench/env_speed.py [--steps 60] [--size 128] [--rounds 5] [ENV_ID ...]

For each env: raw ``mujoco.mj_step`` steps/s on the env's own model; the env's physics steps/s
inside ``env.step`` (control steps/s x substeps; IK, action checks, success tests and the camera
renders included); the raw control step, timed as one loop of what MuJoCo alone would do for it
(``n_substeps`` raw mj_steps, then one raw render of each camera, in turn); raw
``mujoco.Renderer`` fps at the observation size against the env's own render of its first camera;
and the ratios: env control steps/s over raw control steps/s (``ratio``), the same against the
raw parts timed apart and summed (``parts``: each camera rendered again and again on an unchanged
scene, which caches flatter), and env render fps over raw render fps. Rates are the best of
``--rounds`` timings; ``ratio`` and the render ratio are medians over rounds of an env timing and
a raw one taken back to back, so a slow spell of a shared machine cancels out. Ratios close to 1
mean the env's plumbing (IK, action checks, success tests, a flight controller) costs little on
top of MuJoCo.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: it picks the backend then

import gymnasium as gym
import mujoco

import crossformer_bench
from crossformer_bench import spec


def _time(fn, n: int, setup) -> float:
    setup()
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return time.perf_counter() - t


def _rate(fn, n: int, rounds: int, setup=lambda: None) -> float:
    """Calls of ``fn`` a second: the best of ``rounds`` timings of ``n`` calls, each after an
    untimed ``setup`` and one untimed call."""
    return max(n / _time(fn, n, setup) for _ in range(rounds))


def _paired(a, b, n: int, rounds: int, setup_a, setup_b) -> tuple[float, float, float]:
    """Rates of ``a`` and ``b`` (best of ``rounds``) and the median over rounds of rate a over
    rate b, the two timed back to back in each round, in alternating order: a slow spell of the
    machine then slows both sides of a ratio, not one."""
    rates_a, rates_b, ratios = [], [], []
    for r in range(rounds):
        pair = [(a, setup_a), (b, setup_b)][:: 1 if r % 2 == 0 else -1]
        t = {id(fn): _time(fn, n, setup) for fn, setup in pair}
        rates_a.append(n / t[id(a)])
        rates_b.append(n / t[id(b)])
        ratios.append(t[id(b)] / t[id(a)])
    return max(rates_a), max(rates_b), statistics.median(ratios)


def bench(env_id: str, steps: int, size: int, rounds: int) -> dict[str, float]:
    env = gym.make(env_id, image_size=size)
    space = env.action_space
    hold = ((space.low + space.high) / 2).astype(space.dtype)  # valid on every env (Go1's calves)
    env.reset(seed=0)
    env.step(hold)  # so the raw copy starts with the env's controls set
    u = env.unwrapped
    start = mujoco.MjData(u.model)
    mujoco.mj_copyData(start, u.model, u.data)
    raw_data = mujoco.MjData(u.model)

    def from_start():
        mujoco.mj_copyData(raw_data, u.model, start)

    cameras = list(u.cameras.values())
    renderer = mujoco.Renderer(u.model, size, size) if cameras else None

    def raw_render(camera):
        renderer.update_scene(raw_data, camera=camera)
        renderer.render()

    def raw_control_step():
        for _ in range(u.n_substeps):
            mujoco.mj_step(u.model, raw_data)
        for camera in cameras:
            raw_render(camera)

    def env_step():
        env.step(hold)

    env_ctrl, raw_ctrl, step_ratio = _paired(
        env_step, raw_control_step, steps, rounds, lambda: env.reset(seed=0), from_start
    )
    raw_step = _rate(
        lambda: mujoco.mj_step(u.model, raw_data), steps * u.n_substeps, rounds, from_start
    )
    raw_fps = env_fps = render_ratio = float("nan")  # proprio-only envs (Go1) render nothing
    render_s = 0.0  # each camera rendered on its own, again and again
    for i, camera in enumerate(cameras):
        if i == 0:
            env_fps, raw_fps, render_ratio = _paired(
                lambda c=camera: u.render_camera(c),
                lambda c=camera: raw_render(c),
                steps,
                rounds,
                from_start,
                from_start,
            )
            render_s += 1.0 / raw_fps
        else:
            render_s += 1.0 / _rate(lambda c=camera: raw_render(c), steps, rounds, from_start)
    if renderer is not None:
        renderer.close()
    env.close()
    return {
        "raw_mj_step_per_s": raw_step,
        "env_physics_steps_per_s": env_ctrl * u.n_substeps,
        "env_control_steps_per_s": env_ctrl,
        "raw_control_steps_per_s": raw_ctrl,
        "step_ratio": step_ratio,
        "step_ratio_parts": env_ctrl * (u.n_substeps / raw_step + render_s),
        "raw_render_fps": raw_fps,
        "env_render_fps": env_fps,
        "render_ratio": render_ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=spec.registered_env_ids())
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--rounds", type=int, default=5, help="timings of each rate; best kept")
    args = parser.parse_args()
    print(
        f"crossformer_bench {crossformer_bench.__version__}, mujoco {mujoco.__version__}, "
        f"MUJOCO_GL={os.environ['MUJOCO_GL']}, {args.size}x{args.size} images"
    )
    header = (
        f"{'env':38s} {'raw mj_step/s':>13s} {'env phys/s':>10s} {'raw ctrl/s':>10s}"
        f" {'env ctrl/s':>10s} {'ratio':>6s} {'parts':>6s}"
        f" {'raw fps':>8s} {'env fps':>8s} {'ratio':>6s}"
    )
    print(header)
    for env_id in args.env_ids:
        r = bench(env_id, args.steps, args.size, args.rounds)
        print(
            f"{env_id.removeprefix('CrossFormer/'):38s} {r['raw_mj_step_per_s']:13.0f}"
            f" {r['env_physics_steps_per_s']:10.0f} {r['raw_control_steps_per_s']:10.1f}"
            f" {r['env_control_steps_per_s']:10.1f}"
            f" {r['step_ratio']:6.2f} {r['step_ratio_parts']:6.2f}"
            f" {r['raw_render_fps']:8.0f} {r['env_render_fps']:8.0f} {r['render_ratio']:6.2f}"
        )


if __name__ == "__main__":
    main()
