"""The data-only stand-ins for more of the paper's training embodiments: Kuka iiwa, xArm 6,
Husky and the MIT racecar (the generic env tests in test_envs.py cover them too)."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from crossformer_bench import spec

STANDINS = {
    "CrossFormer/Kuka-PickPlace-v0": ("Kuka", "Kuka", 10.0, spec.SUCCESS),
    "CrossFormer/XArm-MoveNear-v0": ("xArm6", "Fractal", 3.0, spec.SUCCESS),
    "CrossFormer/Husky-Navigation-v0": ("Husky", "GNM", 4.0, spec.SUBGOAL_FRACTION),
    "CrossFormer/Racecar-Navigation-v0": ("Racecar", "GNM", 4.0, spec.SUBGOAL_FRACTION),
}
ENVS_DIR = Path(__file__).resolve().parents[1] / "envs"


@pytest.mark.parametrize("env_id", STANDINS)
def test_spec_rows_are_data_only_and_name_their_paper_dataset(env_id):
    embodiment, dataset, hz, metric = STANDINS[env_id]
    row = spec.ENVS[env_id]
    assert row.registered and row.data_only
    assert row.embodiment == embodiment and row.metric == metric and row.paper_trials == 10
    emb = spec.EMBODIMENTS[embodiment]
    assert emb.paper_dataset == dataset and emb.control_hz == hz and not emb.zero_shot
    assert row not in spec.paper_env_specs()
    assert env_id in gym.registry


def test_training_mixture_has_at_least_eight_embodiments():
    trained = {
        s.embodiment
        for s in spec.ENVS.values()
        if s.registered and not spec.EMBODIMENTS[s.embodiment].zero_shot
    }
    assert len(trained) >= 8, sorted(trained)


def test_shipped_scenes_need_no_pybullet_and_render_fast():
    for family in ("kuka", "xarm", "husky", "racecar"):
        for xml in (ENVS_DIR / family / "xmls").glob("*.xml"):
            assert 'file="package://' not in xml.read_text()
    for env_id in STANDINS:
        env = gym.make(env_id, image_size=16).unwrapped
        assert env.model.vis.quality.shadowsize == 0 and env.model.vis.quality.offsamples == 0
        env.close()


def _camera_height(env_id: str) -> float:
    env = gym.make(env_id, image_size=16).unwrapped
    env.reset(seed=0)
    z = float(env.data.cam_xpos[env.model.camera("robot_nav_cam").id][2])
    env.close()
    return z


def test_husky_is_husky_sized_with_its_camera_at_0_7_m():
    assert _camera_height("CrossFormer/Husky-Navigation-v0") == pytest.approx(0.7, abs=0.02)
    env = gym.make("CrossFormer/Husky-Navigation-v0", image_size=16).unwrapped
    base = env.model.body("robot_base").id
    assert env.model.body_subtreemass[base] == pytest.approx(50.0, rel=0.1)
    chassis = env.model.geom("robot_chassis").size
    assert 2 * chassis[0] == pytest.approx(0.99)
    env.close()


def test_racecar_camera_is_low():
    assert _camera_height("CrossFormer/Racecar-Navigation-v0") == pytest.approx(0.2, abs=0.02)


def test_racecar_steering_respects_the_minimum_turning_radius():
    from crossformer_bench.envs.racecar.navigation import MAX_STEER, MIN_TURN_RADIUS, ackermann

    # Any yaw rate asked for: the inner wheel never passes the servo's travel.
    for v, w in ((0.5, 5.0), (0.5, -5.0), (-0.4, 3.0), (1.0, 0.3)):
        _, _, left, right = ackermann(v, w)
        assert max(abs(left), abs(right)) <= MAX_STEER + 1e-9
    env = gym.make("CrossFormer/Racecar-Navigation-v0", image_size=16).unwrapped
    env.reset(seed=0)
    env._drive(0.6, 6.0)  # ten times the yaw rate a 1 m radius allows at 0.6 m/s
    for _ in range(int(2.0 / env.model.opt.timestep)):
        mujoco.mj_step(env.model, env.data)
    speed = float(np.linalg.norm(env.data.qvel[env._root_v : env._root_v + 2]))
    yaw_rate = abs(float(env.data.qvel[env._root_v + 5]))
    assert speed > 0.3 and speed / yaw_rate >= 0.9 * MIN_TURN_RADIUS
    env.close()


def test_racecar_routes_turn_wider_than_the_car_can():
    from crossformer_bench.envs.nav.layouts import RACECAR_LOCATIONS
    from crossformer_bench.envs.racecar.navigation import MIN_TURN_RADIUS

    for loc in RACECAR_LOCATIONS:
        p = np.asarray(loc.route)
        for a, b, c in zip(p[:-2], p[1:-1], p[2:], strict=True):
            cross = (b - a)[0] * (c - b)[1] - (b - a)[1] * (c - b)[0]
            if abs(cross) < 1e-9:
                continue
            sides = np.linalg.norm(b - a) * np.linalg.norm(c - b) * np.linalg.norm(c - a)
            assert sides / (2 * abs(cross)) >= 1.5 * MIN_TURN_RADIUS  # circumradius


@pytest.mark.parametrize(
    "env_id", ["CrossFormer/Kuka-PickPlace-v0", "CrossFormer/XArm-MoveNear-v0"]
)
def test_arm_instructions_follow_the_spec_or_the_seeded_objects(env_id):
    env = gym.make(env_id, image_size=16)
    texts = {env.reset(seed=s)[1]["task"][spec.LANGUAGE_INSTRUCTION] for s in range(4)}
    assert texts == {spec.ENVS[env_id].task}
    env.close()
    env = gym.make(env_id, image_size=16, random_task=True)
    seen = set()
    for s in range(8):
        _, info = env.reset(seed=s)
        words = info["task"][spec.LANGUAGE_INSTRUCTION]
        assert info["object"].split("_")[-1] in words  # the named object is the one to move
        seen.add(words)
    assert len(seen) >= 3
    assert info["gripper_opening"] == pytest.approx(1.0, abs=0.05)
    env.close()


def test_xarm_linkage_closes_symmetrically():
    env = gym.make("CrossFormer/XArm-MoveNear-v0", image_size=16)
    env.reset(seed=0)
    action = np.zeros(7, dtype=np.float32)  # hold still, close the gripper
    for _ in range(3):
        _, _, _, _, info = env.step(action)
    u = env.unwrapped
    left = u.data.geom_xpos[u.model.geom("xarm_left_pad").id]
    right = u.data.geom_xpos[u.model.geom("xarm_right_pad").id]
    tcp = u.data.site_xpos[u.model.site("xarm_tcp").id]
    assert info["gripper_opening"] < 0.1
    assert np.linalg.norm((left + right) / 2 - tcp) < 0.02
    assert math.isclose(np.linalg.norm(left - tcp), np.linalg.norm(right - tcp), abs_tol=0.003)
    env.close()
