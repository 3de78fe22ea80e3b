"""The navigation loop: topological maps, localisation, the metric, and the nav envs' specifics."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from crossformer_bench import spec
from crossformer_bench.envs.base import angle_wrap
from crossformer_bench.envs.nav.arena import location_origin, offset_polyline
from crossformer_bench.envs.nav.nav_env import ROBOT, arc_command
from crossformer_bench.envs.nav.procedural import along, clearance
from crossformer_bench.envs.nav.topomap import (
    GroundTruthLocalizer,
    TopologicalMap,
    subgoal_fraction,
)
from crossformer_bench.policies import make_policy

NAV = [i for i in spec.registered_env_ids() if spec.ENVS[i].head == "nav"]


def _line_map(n: int, edges=()) -> TopologicalMap:
    poses = np.c_[np.arange(n) * 0.5, np.zeros(n), np.zeros(n)]
    return TopologicalMap(poses, np.zeros((n, 4, 4, 3), np.uint8), tuple(edges))


def test_every_nav_row_of_the_spec_is_built():
    rows = [r for r in spec.paper_env_specs() if r.head == "nav"]
    assert len(rows) == 4 and all(r.registered for r in rows)
    assert sum(r.paper_trials for r in rows if r.embodiment == "LoCoBot") == 6


def test_tello_is_zero_shot_and_locobot_is_not():
    assert spec.EMBODIMENTS["Tello"].zero_shot
    assert not spec.EMBODIMENTS["LoCoBot"].zero_shot


def test_shortest_path_hops_and_subgoal_on_a_chain():
    m = _line_map(6)
    assert m.shortest_path(2) == [2, 3, 4, 5]
    assert m.hops(0) == 5 and m.hops(5) == 0
    assert m.subgoal(2) == 3 and m.subgoal(5) == 5


def test_shortest_path_takes_a_shortcut_edge():
    m = _line_map(6, edges=[(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (1, 5)])
    assert m.shortest_path(0) == [0, 1, 5]


def test_a_map_needs_two_nodes_with_an_image_each():
    with pytest.raises(ValueError, match="needs >= 2 nodes"):
        TopologicalMap(np.zeros((1, 3)), np.zeros((1, 4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="one image each"):
        TopologicalMap(np.zeros((3, 3)), np.zeros((2, 4, 4, 3), np.uint8))


def test_subgoal_fraction_counts_nodes_from_the_final_closest_node():
    m = _line_map(11)
    assert subgoal_fraction(m, 0, 10) == 1.0
    assert subgoal_fraction(m, 0, 0) == 0.0
    assert subgoal_fraction(m, 0, 4) == pytest.approx(0.4)
    assert subgoal_fraction(m, 5, 8) == pytest.approx(0.6)
    assert subgoal_fraction(m, 5, 2) == 0.0  # went backward: no progress, never negative


def test_ground_truth_localizer_searches_a_window_around_its_last_answer():
    # A hairpin: nodes 0..4 go out along y=0, nodes 5..9 come back along y=1.
    out = np.c_[np.arange(5) * 0.5, np.zeros(5), np.zeros(5)]
    back = np.c_[np.arange(4, -1, -1) * 0.5, np.ones(5), np.full(5, math.pi)]
    m = TopologicalMap(np.r_[out, back], np.zeros((10, 4, 4, 3), np.uint8))
    loc = GroundTruthLocalizer(back=1, ahead=2)
    near_return_leg = np.array([0.5, 0.6, math.pi])  # nearer node 8 than node 1, facing back
    assert loc.localize(None, near_return_leg, m, None) == 8
    assert loc.localize(None, near_return_leg, m, 1) == 1


def test_arc_command_straight_turning_reverse_and_limits():
    v, w = arc_command(np.array([0.1, 0.0]), 0.25, 0.5, 1.5)
    assert v == pytest.approx(0.4) and w == pytest.approx(0.0)
    v, w = arc_command(np.array([0.05, 0.05]), 0.25, 10.0, 10.0)
    # The arc through (0.05, 0.05) tangent to the heading is a quarter circle of radius 0.05.
    assert w == pytest.approx(math.pi / 2 / 0.25) and v == pytest.approx(0.05 * math.pi / 2 / 0.25)
    v, w = arc_command(np.array([-0.1, 0.0]), 0.25, 0.5, 1.5)
    assert v == pytest.approx(-0.4)
    v, w = arc_command(np.array([0.1, 0.1]), 0.25, 0.5, 1.5)
    assert abs(v) <= 0.5 + 1e-9 and abs(w) <= 1.5 + 1e-9
    v2, w2 = arc_command(np.array([0.1, 0.1]), 0.25, 100.0, 100.0)
    assert w / v == pytest.approx(w2 / v2)  # scaled together: the same arc


def test_offset_polyline_keeps_the_corridor_width_at_a_corner():
    left = offset_polyline(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]]), 1.0)
    np.testing.assert_allclose(left, [[0.0, 1.0], [3.0, 1.0], [3.0, 4.0]], atol=1e-9)


@pytest.fixture(scope="module", params=NAV)
def nav_env(request):
    env = gym.make(request.param, image_size=32)
    yield env
    env.close()


def test_map_nodes_are_spaced_along_the_route_and_look_different(nav_env):
    env = nav_env.unwrapped
    env.reset(seed=0)
    m = env.topomap()
    gaps = np.linalg.norm(np.diff(m.poses[:, :2], axis=0), axis=1)
    assert len(m) >= 30
    assert np.all(gaps[:-1] > 0.4) and np.all(gaps < 0.7)
    np.testing.assert_allclose(m.poses[-1, :2], env.route()[-1], atol=0.2)
    diffs = np.abs(np.diff(m.images.astype(int), axis=0)).mean(axis=(1, 2, 3))
    assert diffs.min() > 1.0  # every node's view differs from the next one's


def test_seed_picks_the_location_and_options_override(nav_env):
    n = len(nav_env.unwrapped.locations)
    for seed in range(n + 1):
        _, info = nav_env.reset(seed=seed)
        assert info["location"] == seed % n
    _, info = nav_env.reset(seed=0, options={"location": n - 1})
    assert info["location"] == n - 1
    with pytest.raises(ValueError, match="location must be an int"):
        nav_env.reset(seed=0, options={"location": n})


def test_goal_image_is_the_subgoal_node_and_moves_on_with_the_expert(nav_env):
    obs, info = nav_env.reset(seed=0)
    env = nav_env.unwrapped
    m = env.topomap()
    np.testing.assert_array_equal(info["task"]["image_nav"], m.images[info["subgoal_node"]])
    np.testing.assert_array_equal(info["task"]["goal_image_nav"], m.images[-1])
    policy = make_policy("scripted", nav_env)
    policy.reset(info["task"], seed=0)
    subgoals = [info["subgoal_node"]]
    for _ in range(60):  # 15 s, turning toward the route first
        obs, _, _, _, info = nav_env.step(policy.act(obs)[0])
        np.testing.assert_array_equal(obs["goal_image_nav"], m.images[info["subgoal_node"]])
        assert info["subgoal_node"] == m.subgoal(info["closest_node"])
        subgoals.append(info["subgoal_node"])
    assert subgoals[-1] > subgoals[0] + 5


def test_rewards_add_up_to_the_score(nav_env):
    obs, info = nav_env.reset(seed=1)
    policy = make_policy("scripted", nav_env)
    policy.reset(info["task"], seed=1)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, info = nav_env.step(policy.act(obs)[0])
        total, done = total + r, term or trunc
    assert info["is_success"] and info["score"] == 1.0
    assert total == pytest.approx(info["score"])
    em = info["episode_metrics"]
    assert em["subgoals_reached"] == em["path_nodes"] == info["path_nodes"]


def _start_layouts():
    for env_id in NAV:
        yield env_id, "evaluation"
        if not spec.EMBODIMENTS[spec.ENVS[env_id].embodiment].zero_shot:
            yield env_id, "training"


@pytest.mark.parametrize(("env_id", "layouts"), list(_start_layouts()))
def test_starts_lie_clear_along_the_routes_first_part_within_the_documented_ranges(env_id, layouts):
    env = gym.make(env_id, image_size=16, layouts=layouts)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    offsets = []
    for k, loc in enumerate(u.locations):
        u.location = k
        route = np.asarray(loc.route, dtype=float)
        length = np.linalg.norm(np.diff(route, axis=0), axis=1).sum()
        points, normals = along(route, np.linspace(0, u.start_share * length, 400))
        for _ in range(8):
            x, y, yaw = u._draw_start(rng)
            xy = np.array([x, y]) - location_origin(k)
            assert clearance(loc, xy) >= u.start_clearance, (loc.name, xy)
            gaps = np.linalg.norm(points - xy, axis=1)
            assert gaps.min() <= u.start_lateral + 0.01, (loc.name, xy)
            n = normals[np.argmin(gaps)]
            offsets.append(angle_wrap(yaw - math.atan2(-n[0], n[1])))
    assert max(abs(a) for a in offsets) <= u.start_heading + 1e-9
    env.close()


def test_locobot_and_tello_start_anywhere_in_the_first_part_facing_any_way():
    for env_id in ("CrossFormer/LoCoBot-Cornering-v0", "CrossFormer/Tello-Cornering-v0"):
        env = gym.make(env_id, image_size=16)
        u = env.unwrapped
        assert (u.start_share, u.start_lateral, u.start_heading) == (0.35, 0.5, math.pi)
        route = np.asarray(u.locations[0].route, dtype=float)
        u.location, rng = 0, np.random.default_rng(1)
        poses = np.array([u._draw_start(rng) for _ in range(200)])
        ahead = poses[:, 0] - location_origin(0)[0] - route[0, 0]  # the first leg runs along +x
        assert ahead.min() < 1.0 and ahead.max() > 6.0
        assert np.abs(poses[:, 1]).max() > 0.3
        assert (np.cos(poses[:, 2]) < -0.5).mean() > 0.2  # many start facing back down the route
        env.close()


def test_seeds_draw_different_starts_and_a_seed_repeats_its_start(nav_env):
    n = len(nav_env.unwrapped.locations)
    starts = [nav_env.reset(seed=s)[1]["pose"] for s in (0, n, 2 * n)]  # one location
    assert np.linalg.norm(starts[0] - starts[1]) > 1e-3
    assert np.linalg.norm(starts[1] - starts[2]) > 1e-3
    _, info = nav_env.reset(seed=n)
    np.testing.assert_array_equal(info["pose"], starts[1])
    m = nav_env.unwrapped.topomap()
    assert info["closest_node"] == GroundTruthLocalizer().localize(None, info["pose"], m, None)


def test_the_expert_turns_round_from_a_start_facing_back_down_the_route():
    env = gym.make("CrossFormer/LoCoBot-Cornering-v0", image_size=16)
    u = env.unwrapped
    for seed in range(0, 40, 2):  # location 0, whose first leg runs along +x
        obs, info = env.reset(seed=seed)
        if math.cos(info["pose"][2]) < -0.9:
            break
    else:
        pytest.fail("no start faces back down the route")
    expert = u.make_expert()
    expert.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(expert.act(obs))
        done = terminated or truncated
    assert info["is_success"]
    env.close()


class _StuckLocalizer:
    """A localizer that always answers the first node (a plug-in, as a learned one would be)."""

    def __init__(self):
        self.images = []

    def localize(self, image, pose, topomap, previous):
        self.images.append(image)
        return 0


def test_the_localizer_is_pluggable_and_the_score_stays_ground_truth():
    loc = _StuckLocalizer()
    env = gym.make(NAV[0], image_size=32, localizer=loc)
    obs, info = env.reset(seed=0)
    m = env.unwrapped.topomap()
    policy = make_policy("scripted", env)
    policy.reset(info["task"], seed=0)
    for _ in range(50):
        obs, _, _, _, info = env.step(policy.act(obs)[0])
    np.testing.assert_array_equal(obs["goal_image_nav"], m.images[1])  # the stuck answer's next
    np.testing.assert_array_equal(loc.images[-1], obs["image_nav"])  # it saw the camera image
    assert info["closest_node"] > 5 and info["score"] > 0.1  # scored from the true pose
    env.close()


def test_walls_stop_the_locobot():
    env = gym.make("CrossFormer/LoCoBot-Cornering-v0", image_size=16)
    env.reset(seed=0)
    u = env.unwrapped
    half_width = u.locations[0].width / 2
    for _ in range(40):  # full speed to the left, into the corridor's wall
        _, _, _, _, info = env.step(np.array([0.0, 0.125], np.float32))
    assert abs(info["pose"][1]) < half_width
    env.close()


def test_locobot_camera_is_at_the_real_height():
    env = gym.make("CrossFormer/LoCoBot-Cornering-v0", image_size=16)
    env.reset(seed=0)
    u = env.unwrapped
    assert u.data.cam(ROBOT + "nav_cam").xpos[2] == pytest.approx(0.55, abs=0.01)
    env.close()


def test_the_tello_mixer_inverse_inverts_the_mixer():
    from crossformer_bench.envs.tello.cornering import MIXER, MIXER_INV

    np.testing.assert_allclose(MIXER_INV @ MIXER, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(MIXER_INV, np.linalg.inv(MIXER), rtol=1e-14)


def test_tello_holds_its_height_and_stays_level_on_the_expert_flight():
    env = gym.make("CrossFormer/Tello-Cornering-v0", image_size=16)
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    policy = make_policy("scripted", env)
    policy.reset(info["task"], seed=0)
    heights, tilts, mat = [], [], np.zeros(9)
    for _ in range(80):
        obs, _, _, _, info = env.step(policy.act(obs)[0])
        q = u.data.qpos[u._root_q : u._root_q + 7]
        mujoco.mju_quat2Mat(mat, q[3:7])
        heights.append(q[2])
        tilts.append(math.degrees(math.acos(mat[8])))
    assert max(abs(h - u.flight_height) for h in heights) < 0.05
    assert max(tilts) < 10.0
    assert np.linalg.norm(info["pose"][:2] - u.topomap().poses[0, :2]) > 4.0
    env.close()


def _reference_flight_controller(env) -> np.ndarray:
    """The Tello's controller in plain numpy, as first written: the env's float-by-float form
    must give these rotor thrusts bit for bit, or its episodes would have changed."""
    from crossformer_bench.envs.tello import cornering as tello

    inertia = np.array([tello.IX, tello.IY, tello.IZ])

    def cross(a, b):
        return np.array(
            [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        )

    d = env.data
    v_cmd, w_cmd = env._command
    yaw = env._yaw_ref + w_cmd * env.model.opt.timestep
    q = d.qpos[env._root_q : env._root_q + 7]
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q[3:7])
    R = mat.reshape(3, 3)
    vel = d.qvel[env._root_v : env._root_v + 3]
    omega = d.qvel[env._root_v + 3 : env._root_v + 6]
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    acc = env.k_vel * (v_cmd * heading - vel)
    acc[2] = env.k_z * (env.flight_height - q[2]) - env.d_z * vel[2]
    force = tello.MASS * (acc + [0.0, 0.0, tello.GRAVITY])
    z_d = force / np.linalg.norm(force)
    y_d = cross(z_d, heading)
    y_d /= math.sqrt(y_d @ y_d)
    R_d = np.column_stack([cross(y_d, z_d), y_d, z_d])
    e = R_d.T @ R - R.T @ R_d
    e_rot = 0.5 * np.array([e[2, 1], e[0, 2], e[1, 0]])
    w_ref = np.array([0.0, 0.0, w_cmd])
    torque = -inertia * (
        env.att_wn**2 * e_rot + 2 * env.att_zeta * env.att_wn * (omega - R.T @ R_d @ w_ref)
    ) + cross(omega, inertia * omega)
    thrust = float(force @ R[:, 2])
    return np.clip(tello.MIXER_INV @ np.r_[thrust, torque], 0.0, tello.MAX_THRUST)


def test_tello_flight_controller_matches_its_plain_numpy_form_to_rounding():
    env = gym.make("CrossFormer/Tello-Cornering-v0", image_size=8).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    r, v = env._root_q, env._root_v
    rotors = env._rotor_slice
    for i in range(2000):
        quat = rng.normal(size=4)
        env.data.qpos[r : r + 7] = [*rng.normal(0.0, [1.0, 1.0, 0.2]) + [0, 0, 1], *quat]
        env.data.qpos[r + 3 : r + 7] /= np.linalg.norm(quat)
        env.data.qvel[v : v + 6] = 0.0 if i % 7 == 0 else rng.normal(size=6)
        env._command = (rng.uniform(-0.5, 0.5) * (i % 5 > 0), rng.uniform(-1.5, 1.5) * (i % 4 > 0))
        env._yaw_ref = rng.uniform(-4, 4)
        expected, yaw = _reference_flight_controller(env), env._yaw_ref
        env._after_substep()
        # Bit-equal where numpy's BLAS fuses the same multiply-adds as the controller (the
        # machines this was measured on); within 1e-13 relative where its kernels differ (one
        # machine differed in the last bit at step 9).
        np.testing.assert_allclose(env.data.ctrl[rotors], expected, rtol=1e-13, atol=1e-15)
        assert env._yaw_ref == yaw + env._command[1] * env.model.opt.timestep
    env.close()
