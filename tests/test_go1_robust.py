"""The robust Go1 row: perturbations drawn from the seed within the documented ranges, terrain that
follows the robot without moving under it, pushes on schedule, and the row's place in the spec."""

import math

import mujoco
import numpy as np
import pytest

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.mixture import paper_mixture
from crossformer_bench.envs.go1 import robot
from crossformer_bench.envs.go1 import walk_robust as wr
from crossformer_bench.envs.go1.walk_robust import Go1WalkRobustEnv, terrain_height

ROW = "CrossFormer/Go1-WalkRobust-v0"


@pytest.fixture(scope="module")
def env():
    e = Go1WalkRobustEnv(expert_reference=False)
    yield e
    e.close()


def _stand(env, steps):
    """Hold the standing pose for ``steps`` control steps; the trunk's path."""
    path = []
    for _ in range(steps):
        env.step(robot.STANDING_POSE.astype(np.float32))
        path.append(env.data.qpos[:3].copy())
    return np.array(path)


def test_the_row_stands_beside_the_papers_and_has_its_own_dataset():
    row = spec.ENVS[ROW]
    assert row.headroom and not row.data_only and row.metric == spec.NORMALIZED_REWARD
    assert row not in spec.paper_env_specs() and len(spec.paper_env_specs()) == 13
    assert spec.suite_env_specs("headroom") == [row]
    assert row in spec.suite_env_specs("all")
    ds = DATASETS["go1_robust_sim"]
    assert ds.env_ids == (ROW,) and ds.paper_dataset == "Go1-walk"
    assert ROW not in DATASETS["go1_sim"].env_ids
    w = paper_mixture().weights
    assert w["go1_robust_sim"] == pytest.approx(w["go1_sim"])


def test_perturbations_are_drawn_from_the_seed_within_the_documented_ranges(env):
    seen = []
    for seed in range(12):
        env.reset(seed=seed)
        p = env.params
        assert wr.FRICTION[0] <= p["friction"] <= wr.FRICTION[1]
        assert wr.PAYLOAD_KG[0] <= p["payload_kg"] <= wr.PAYLOAD_KG[1]
        assert np.all(np.abs(p["payload_com_m"]) <= wr.PAYLOAD_COM_M)
        foot = env.model.geom(robot.FOOT_GEOMS[0]).id
        assert env.model.geom_friction[foot, 0] == p["friction"]
        nominal = env._nominal_mass
        assert env.model.body_mass[env._trunk] == pytest.approx(nominal + p["payload_kg"])
        seen.append(p["friction"])
    assert len(set(seen)) == len(seen)
    env.reset(seed=3)
    first = dict(env.params)
    env.reset(seed=3)
    assert env.params == first


def test_same_seed_same_episode_pushes_included(env):
    env.reset(seed=5)
    a = _stand(env, 120)
    env.reset(seed=5)
    b = _stand(env, 120)
    np.testing.assert_array_equal(a, b)


def test_terrain_is_periodic_gentle_and_matches_the_height_field():
    xs = np.linspace(-3, 3, 41)
    xx, yy = np.meshgrid(xs, xs)
    h = terrain_height(xx, yy)
    np.testing.assert_allclose(h, terrain_height(xx + wr.TERRAIN_PERIOD, yy), atol=1e-12)
    np.testing.assert_allclose(h, terrain_height(xx, yy - wr.TERRAIN_PERIOD), atol=1e-12)
    assert np.abs(h).max() <= wr.TERRAIN_AMPLITUDE + 1e-9 and np.ptp(h) > wr.TERRAIN_AMPLITUDE
    env = Go1WalkRobustEnv(expert_reference=False)
    env.reset(seed=0)
    m, d = env.model, env.data
    c = d.mocap_pos[env._terrain_mocap].copy()
    # A ray cast straight down on the MuJoCo field meets the analytic height.
    geomid = np.array([-1], dtype=np.int32)
    for x, y in ((1.3, -0.7), (-2.2, 0.4), (0.05, 3.1)):
        dist = mujoco.mj_ray(
            m, d, np.array([x, y, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geomid
        )
        assert geomid[0] == m.geom("terrain").id
        assert 1.0 - dist == pytest.approx(terrain_height(x - c[0], y - c[1]), abs=2e-3)
    env.close()


def test_the_field_follows_the_robot_by_whole_periods():
    env = Go1WalkRobustEnv(expert_reference=False)
    env.reset(seed=1)
    before = env.ground_height(1.0, 2.0)
    c0 = env.data.mocap_pos[env._terrain_mocap].copy()
    env.data.qpos[:2] += (5.0, -9.0)  # carry the robot far away
    env._follow_robot()
    c1 = env.data.mocap_pos[env._terrain_mocap]
    shift = (c1 - c0)[:2] / wr.TERRAIN_PERIOD
    np.testing.assert_allclose(shift, np.round(shift))
    assert np.any(shift != 0)
    assert np.all(np.abs(env.data.qpos[:2] - c1[:2]) <= wr.TERRAIN_PERIOD / 2)
    assert env.ground_height(1.0, 2.0) == pytest.approx(before, abs=1e-9)
    env.close()


def test_pushes_change_the_trunk_velocity_on_schedule(env):
    env.reset(seed=2)
    i, step, dv = env._next_push
    assert i == 0 and abs(step - wr.PUSH_EVERY) <= wr.PUSH_JITTER
    assert 0 < np.linalg.norm(dv) <= wr.PUSH_SPEED
    _stand(env, step)
    v_before = env.data.qvel[:2].copy()
    assert env._next_push[0] == 0
    env.step(robot.STANDING_POSE.astype(np.float32))
    assert env._next_push[0] == 1
    # The kick shows in the velocity right after the push step (damped by a step of contact).
    assert np.dot(env.data.qvel[:2] - v_before, dv) > 0.3 * np.dot(dv, dv)


def test_the_robot_starts_standing_on_the_ground_under_it(env):
    for seed in range(4):
        env.reset(seed=seed)
        assert 0.2 < env.base_height() < 0.32
        assert env.foot_contacts().sum() >= 3
        assert not env.fallen()


def test_snapshot_restores_the_perturbations(env):
    env.reset(seed=7)
    snap = env.snapshot()
    a = _stand(env, 30)
    env.reset(seed=8)
    env.restore_snapshot(snap)
    assert env.params == snap["params"]
    b = _stand(env, 30)
    np.testing.assert_allclose(a, b, atol=1e-12)
    assert math.isclose(
        env.model.body_mass[env._trunk], env._nominal_mass + snap["params"]["payload_kg"]
    )


def test_the_digest_covers_the_pushes_and_the_shipped_reference_applies(env, monkeypatch):
    """A reference recorded under other pushes never matches (the start state alone would), and
    the shipped one matches the row as it is: seed 0's curve is used, not rolled out again, on a
    machine that reproduces the expert's first steps bit for bit; on one that does not (another
    CPU or MuJoCo build), the curve is never used and the reference is rolled out instead."""
    import json

    from crossformer_bench.envs.go1.reference import (
        REFERENCE_FILE,
        _load_shipped,
        reproduces_here,
    )

    env.reset(seed=0)
    digest = env.state_digest()
    monkeypatch.setattr(wr, "PUSH_SPEED", wr.PUSH_SPEED + 0.01)
    assert env.state_digest() != digest
    monkeypatch.undo()
    env.reset(seed=0)
    expert_dir = Go1WalkRobustEnv.expert_dir
    entry = json.loads((expert_dir / REFERENCE_FILE).read_text())["seeds"]["0"]
    reproduced = reproduces_here(0, entry, expert_dir, Go1WalkRobustEnv)
    shipped = _load_shipped(expert_dir, Go1WalkRobustEnv)
    used = shipped.get(env.state_digest(), {}).get("curve", ())
    assert len(used) == (30000 if reproduced else 0)
