"""Every registered env: Gymnasium's checker, determinism, bad actions, divergence, experts."""

import hashlib
import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from crossformer_bench import spec
from crossformer_bench.policies import make_policy

BUILT = spec.registered_env_ids()
# Envs whose episode is long (Go1: 25 simulated minutes) run a short one in these generic tests.
SHORT_EPISODE_STEPS = {"CrossFormer/Go1-Walk-v0": 400, "CrossFormer/Go1-WalkRobust-v0": 400}


@pytest.fixture(scope="module", params=BUILT)
def env(request):
    e = gym.make(
        request.param, image_size=48, max_episode_steps=SHORT_EPISODE_STEPS.get(request.param)
    )
    yield e
    e.close()


def test_check_env(env):
    check_env(env.unwrapped, skip_render_check=True)


def _rollout_digest(env_id: str, seed: int, steps: int = 4) -> str:
    env = gym.make(env_id, image_size=48)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    for _ in range(steps):
        for k in sorted(obs):
            h.update(np.ascontiguousarray(obs[k]).tobytes())
        for k in sorted(info["task"]) if "task" in info else []:
            v = info["task"][k]
            h.update(v.tobytes() if isinstance(v, np.ndarray) else str(v).encode())
        a = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        obs, _, _, _, info = env.step(a)
    env.close()
    return h.hexdigest()


_DIGEST_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from test_envs import _rollout_digest
print(_rollout_digest({env_id!r}, 7))
"""


@pytest.mark.parametrize("env_id", BUILT)
def test_same_seed_same_episode_across_processes(env_id):
    here = _rollout_digest(env_id, 7)
    assert _rollout_digest(env_id, 7) == here
    tests = str(__import__("pathlib").Path(__file__).parent)
    out = subprocess.run(
        [sys.executable, "-c", _DIGEST_SCRIPT.format(tests=tests, env_id=env_id)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip().splitlines()[-1] == here
    assert _rollout_digest(env_id, 8) != here


def test_seeds_randomise_the_scene(env):
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    key = next((k for k in a if k.startswith("image_")), next(iter(a)))  # proprio-only: Go1
    assert not np.array_equal(a[key], b[key])


@pytest.mark.parametrize(
    ("make_bad", "message"),
    [
        (lambda s: np.full(s.shape, np.nan, dtype=np.float32), "non-finite"),
        (lambda s: np.r_[np.zeros(s.shape[0] - 1), np.inf].astype(np.float32), "non-finite"),
        (lambda s: np.zeros(s.shape[0] + 1, dtype=np.float32), "shape"),
        (lambda s: np.zeros((1, *s.shape), dtype=np.float32), "shape"),
        (lambda s: np.zeros(s.shape, dtype=np.int64), "dtype"),
        (lambda s: (s.high + 1.0).astype(np.float32), "out of bounds"),
        (lambda s: ["a"] * s.shape[0], "dtype"),
    ],
)
def test_bad_actions_raise_value_error(env, make_bad, message):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(make_bad(env.action_space))


def test_divergence_truncates_with_reason(env):
    env.reset(seed=0)
    env.unwrapped.data.qvel[:] = 1e12
    space = env.action_space  # zeros, or the nearest valid action (Go1's knees never reach 0)
    action = np.clip(np.zeros(space.shape), space.low, space.high).astype(np.float32)
    _, _, terminated, truncated, info = env.step(action)
    assert truncated and not terminated
    assert "diverged" in info and info["is_success"] is False


def _run(env, policy_name: str, seed: int) -> dict:
    obs, info = env.reset(seed=seed)
    policy = make_policy(policy_name, env)
    policy.reset(info["task"], seed=seed)
    while True:
        for a in policy.act(obs):
            obs, _, terminated, truncated, info = env.step(a.astype(np.float32))
            if terminated or truncated:
                return info


def test_expert_solves_a_few_seeds(env):
    for seed in (0, 1, 2):
        info = _run(env, "scripted", seed)
        assert info["is_success"] and info["score"] == 1.0
        assert info["partial_success"] is True  # a plain bool: episode records are JSON


def test_the_flip_pot_expert_lets_go_and_goes_on_where_its_arc_stalls():
    """Seeds 2,000,000 and 5,000,002: the pot turns in the pinch and the next arc pose is one it
    blocks; the expert used to wait there until the time limit."""
    env = gym.make("CrossFormer/Franka-FlipPot-v0", image_size=16)
    for seed in (2_000_000, 5_000_002):
        obs, info = env.reset(seed=seed)
        expert = env.unwrapped.make_expert(noise=0.0)
        expert.reset(seed=seed)
        phases = set()
        for _ in range(300):
            obs, _, terminated, truncated, info = env.step(expert.act(obs))
            phases.add(expert.phase)
            if terminated or truncated:
                break
        assert info["is_success"] and "release" in phases, (seed, phases)
    env.close()


# The most a random policy may score on each metric in these tests (a success task: never).
RANDOM_CEILING = {spec.SUCCESS: 0.0, spec.SUBGOAL_FRACTION: 0.1, spec.NORMALIZED_REWARD: 0.5}


def test_random_policy_fails(env):
    ceiling = RANDOM_CEILING[spec.env_spec(env.spec.id).metric]
    for seed in (0, 1):
        info = _run(env, "random", seed)
        assert not info["is_success"] and info["score"] <= ceiling


def test_goal_image_shows_the_solved_scene():
    env = gym.make("CrossFormer/WidowX-MushroomInPot-v0", image_size=64)
    obs, info = env.reset(seed=3)
    goal = info["task"]["image_primary"]
    assert goal.shape == obs["image_primary"].shape and goal.dtype == np.uint8
    assert not np.array_equal(goal, obs["image_primary"])
    again, _ = env.reset(seed=3)
    assert np.array_equal(again["image_primary"], obs["image_primary"])
    env.close()


def test_prefix_form_works_without_import():
    code = (
        "import gymnasium as gym; "
        "e = gym.make('crossformer_bench:CrossFormer/WidowX-CarrotOnPlate-v0', image_size=32); "
        "e.reset(seed=0); print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().endswith("ok")


# Per-step info entries that trace the robot: the arms' TCPs, a mobile robot's pose.
TRACE_SUFFIXES = ("tcp_pos", "pose")


def _tcp_path(env, noise: float, seed: int) -> tuple[np.ndarray, bool]:
    from crossformer_bench.policies.scripted import ScriptedPolicy

    obs, info = env.reset(seed=seed)
    policy = ScriptedPolicy(env, noise=noise)
    policy.reset(info["task"], seed=seed)
    path = []
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs)[0])
        path.append(
            np.concatenate([v for k, v in sorted(info.items()) if k.endswith(TRACE_SUFFIXES)])
        )
        if terminated or truncated:
            return np.asarray(path), bool(info["is_success"])


def test_noisy_expert_varies_the_trajectory_and_still_solves(env):
    clean, _ = _tcp_path(env, 0.0, 4)
    noisy = [_tcp_path(env, 0.2, seed) for seed in (4, 5, 6)]
    n = min(len(clean), len(noisy[0][0]))
    assert not np.allclose(clean[:n], noisy[0][0][:n], atol=1e-3)
    assert sum(ok for _, ok in noisy) >= 2


def test_docstrings_state_the_spec_time_limit():
    for env_id in BUILT:
        cls = gym.spec(env_id).entry_point
        module, name = cls.split(":")
        env_cls = getattr(__import__(module, fromlist=[name]), name)
        docs = "".join(c.__doc__ or "" for c in env_cls.__mro__)
        assert f"{spec.ENVS[env_id].max_episode_steps} steps" in docs


def test_render_mode_rgb_array_uses_render_size():
    env = gym.make(BUILT[0], image_size=32, render_mode="rgb_array", render_size=(72, 96))
    obs, _ = env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (72, 96, 3) and frame.dtype == np.uint8
    assert obs["image_primary"].shape == (32, 32, 3)
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", BUILT)
def test_paper_protocol_floors(env_id):
    """The benchmark's requirement on the paper-protocol seeds: the expert scores >= 0.95 on the
    task metric, random <= 0.05 (success rate for success tasks, subgoal fraction for nav)."""
    from crossformer_bench.evaluation.protocol import get_protocol

    row = spec.ENVS[env_id]
    seeds = get_protocol("paper").seeds(row)
    env = gym.make(env_id, image_size=32)
    expert = np.mean([_run(env, "scripted", s)["score"] for s in seeds])
    random = np.mean([_run(env, "random", s)["score"] for s in seeds])
    env.close()
    assert expert >= 0.95 and random <= 0.05, (expert, random)


def test_docstring_action_tables_match_the_action_space():
    """The Gymnasium-style action tables are written by hand: check their bounds."""
    for env_id in BUILT:
        if spec.ENVS[env_id].head != "single_arm":
            continue
        env = gym.make(env_id, image_size=16)
        docs = "".join(c.__doc__ or "" for c in type(env.unwrapped).__mro__)
        low, high = env.action_space.low, env.action_space.high
        for i, (lo, hi) in ((0, (low[0], high[0])), (3, (low[3], high[3]))):
            assert f"| {lo:g} | {hi:g} |" in docs, (env_id, i)
        env.close()


@pytest.mark.parametrize("env_id", BUILT)
@pytest.mark.parametrize("policy_name", ["scripted", "random"])
def test_policy_built_before_the_first_reset(env_id, policy_name):
    """The runner builds the policy right after ``gym.make``, before any reset."""
    env = gym.make(env_id, image_size=16)
    policy = make_policy(policy_name, env)
    obs, info = env.reset(seed=0)
    policy.reset(info["task"], seed=0)
    env.step(policy.act(obs)[0].astype(np.float32))
    env.close()


def test_cut_needs_the_blade_through_the_middle_of_the_roll():
    """A blade brought down to the board across the roll's middle cuts; beside it, it does not."""
    from scipy.spatial.transform import Rotation

    from crossformer_bench.envs.aloha.cut_sushi import BLADE_HALF, BLADE_POS, BOARD_TOP

    env = gym.make("CrossFormer/ALOHA-CutSushi-v0", image_size=16)
    u = env.unwrapped
    env.reset(seed=0)
    a, b = u.body_pos("sushi_a"), u.body_pos("sushi_b")
    middle, yaw = (a + b) / 2, float(np.arctan2(*(b - a)[1::-1]))
    across = Rotation.from_euler("z", yaw + np.pi / 2)
    z = BOARD_TOP + BLADE_HALF[2] - BLADE_POS[2] + 0.001
    axis = (b - a) / np.linalg.norm(b - a)
    for offset, rot, cuts in [
        (0.0, across, True),
        (0.02, across, False),  # a near miss: 2 cm to the side of the middle plane
        (0.0, Rotation.from_euler("z", yaw), False),  # blade along the roll, not across it
    ]:
        u.set_body_pose("knife", np.r_[(middle + offset * axis)[:2], z], rot=rot)
        mujoco.mj_forward(u.model, u.data)
        assert u.blade_cuts() is cuts, (offset, cuts)
    env.close()


def test_cut_test_on_mujocos_matrix_agrees_with_the_rotation_form():
    """``blade_cuts`` decides on MuJoCo's rotation matrix away from its thresholds; over knife
    poses around the cut (a share of them cutting) it answers as the test on scipy's
    orthonormalised rotation, as first written, does."""
    from scipy.spatial.transform import Rotation

    from crossformer_bench.envs.aloha import cut_sushi as cs

    def rotation_form(u) -> bool:
        knife = u.body_rot("knife").as_matrix()
        blade_centre = u.body_pos("knife") + knife @ cs.BLADE_POS
        edge_z = blade_centre[2] - np.abs(knife[2]) @ cs.BLADE_HALF
        a, b = u.body_pos("sushi_a"), u.body_pos("sushi_b")
        middle, axis = (a + b) / 2, (b - a) / np.linalg.norm(b - a)
        rel = blade_centre - middle
        across = np.linalg.norm(rel[:2] - axis[:2] * (rel[:2] @ axis[:2]))
        return bool(
            abs(rel @ axis) < cs.CUT_PLANE_TOL
            and abs(knife[:, 1] @ axis) > cs.CUT_ANGLE_COS
            and across < cs.BLADE_HALF[0] - 0.01
            and edge_z < cs.BOARD_TOP + cs.CUT_DEPTH
        )

    env = gym.make("CrossFormer/ALOHA-CutSushi-v0", image_size=16)
    u = env.unwrapped
    env.reset(seed=0)
    a, b = u.body_pos("sushi_a"), u.body_pos("sushi_b")
    middle, yaw = (a + b) / 2, float(np.arctan2(*(b - a)[1::-1]))
    rng = np.random.default_rng(0)
    answers = []
    for _ in range(400):
        pos = middle + rng.normal(0.0, [0.012, 0.012, 0.03])
        pos[2] = max(pos[2], 0.02)
        rot = Rotation.from_euler("zyx", [yaw + np.pi / 2, 0.0, 0.0] + rng.normal(0, 0.3, 3))
        u.set_body_pose("knife", pos, rot=rot)
        mujoco.mj_forward(u.model, u.data)
        answers.append(u.blade_cuts())
        assert answers[-1] is rotation_form(u)
        # The Python-float screen is the numpy test on MuJoCo's matrix, to rounding.
        cuts, margin = u._cut_test(u.data.xmat[u._knife].reshape(3, 3))
        screen_cuts, screen_margin = u._cut_screen()
        assert abs(screen_margin - margin) < 1e-12
        assert screen_cuts is cuts or margin < cs.CUT_TEST_MARGIN
    assert 0.05 < np.mean(answers) < 0.95
    env.close()


def test_contact_queries_match_a_walk_over_the_contacts():
    """``contacting`` reads the contact list's arrays; it answers as a walk over its items."""
    env = gym.make("CrossFormer/ALOHA-Uncap-v0", image_size=16)
    u = env.unwrapped
    obs, info = env.reset(seed=0)
    expert = make_policy("scripted", env)
    expert.reset(info["task"], seed=0)
    bodies = [u.model.body(i).name for i in set(u.model.geom_bodyid.tolist())]
    seen = set()
    for step in range(40):
        for action in expert.act(obs):
            obs, *_ = env.step(action.astype(np.float32))
        if step % 4:
            continue
        pairs = {(int(c.geom1), int(c.geom2)) for c in u.data.contact[: u.data.ncon]}
        for x in bodies:
            for y in bodies:
                ga, gb = u.geoms_of(x), u.geoms_of(y)
                walk = any((g1 in ga and g2 in gb) or (g2 in ga and g1 in gb) for g1, g2 in pairs)
                assert u.contacting(ga, gb) is walk
                seen.add(walk)
    assert seen == {True, False}
    env.close()


def test_rotation_kernels_are_scipys_public_arithmetic_to_the_bit():
    """The arms' IK error and controller composition (``envs/rotations.py``) call scipy's
    kernels directly: every result must be the public API's, bit for bit, or episodes change."""
    from scipy.spatial.transform import Rotation

    from crossformer_bench.envs import rotations as rt

    rng = np.random.default_rng(0)
    same = lambda a, b: np.asarray(a).tobytes() == np.asarray(b).tobytes()  # noqa: E731
    mats = [np.eye(3), Rotation.from_rotvec([np.pi, 0, 0]).as_matrix()]
    for i in range(300):
        a, b = Rotation.random(random_state=i), Rotation.random(random_state=i + 1000)
        small = Rotation.from_rotvec(rng.normal(size=3) * 10.0 ** rng.uniform(-9, 0))
        mats += [a.as_matrix() @ b.as_matrix().T, (small * a).as_matrix() @ a.as_matrix().T]
    for m in mats:
        assert same(rt.rotvec_of_matrix(m), Rotation.from_matrix(m).as_rotvec())
    skewed = Rotation.random(random_state=7).as_matrix() * [[1.0], [1.001], [1.0]]
    assert same(rt.rotvec_of_matrix(skewed), Rotation.from_matrix(skewed).as_rotvec())
    with pytest.raises(ValueError, match="determinant"):
        rt.rotvec_of_matrix(-np.eye(3))
    assert not rt._orthogonal_and_right_handed(np.full((1, 3, 3), np.nan))

    old, quat = Rotation.random(random_state=3), Rotation.random(random_state=3).as_quat()
    for _ in range(500):  # a controller's episode of steps, each composing onto the last
        angles = rng.uniform(-0.12, 0.12, 3) * rng.choice([0.0, 1.0], 3)
        old = Rotation.from_euler("xyz", angles) * old
        quat = rt.compose_euler(angles, quat)
        assert same(quat, old.as_quat())
        assert same(rt.quat_matrix(quat), old.as_matrix())
    assert same(rt.rotation(quat).as_quat(), quat)


def test_rotation_kernels_fall_back_to_the_public_api(monkeypatch):
    from scipy.spatial.transform import Rotation

    from crossformer_bench.envs import rotations as rt

    monkeypatch.setattr(rt, "_KERNELS", False)
    r = Rotation.random(random_state=1)
    m = r.as_matrix() @ Rotation.random(random_state=2).as_matrix().T
    np.testing.assert_array_equal(rt.rotvec_of_matrix(m), Rotation.from_matrix(m).as_rotvec())
    angles = np.array([0.1, -0.05, 0.02])
    composed = (Rotation.from_euler("xyz", angles) * r).as_quat()
    np.testing.assert_array_equal(rt.compose_euler(angles, r.as_quat()), composed)
    np.testing.assert_array_equal(rt.quat_matrix(r.as_quat()), r.as_matrix())
