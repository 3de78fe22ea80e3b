"""CrossFormer/Go1-Walk-v0 and its shipped PPO expert."""

import json
import re

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import crossformer_bench  # noqa: F401  (registers the envs)
from crossformer_bench.envs.go1 import robot
from crossformer_bench.envs.go1.expert import (
    EXPERT_DIR,
    ExpertWeightsError,
    Go1Expert,
    load_weights,
    to_joint_targets,
)
from crossformer_bench.envs.go1.reference import ExpertReference
from crossformer_bench.envs.go1.walk import (
    PROPRIO_DIM,
    PROPRIO_LAYOUT,
    Go1WalkEnv,
    normalized_score,
)
from crossformer_bench.policies import make_policy
from crossformer_bench.spec import ENVS, PROPRIO_DIMS, PROPRIO_QUADRUPED

ENV_ID = "CrossFormer/Go1-Walk-v0"
KEY = PROPRIO_QUADRUPED


def _make(steps: int | None = None, **kwargs):
    return gym.make(ENV_ID, max_episode_steps=steps, **kwargs)


def _run(env, policy_name: str, seed: int, **policy_kwargs):
    obs, info = env.reset(seed=seed)
    policy = make_policy(policy_name, env, **policy_kwargs)
    policy.reset(info["task"], seed=seed)
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs)[0].astype(np.float32))
        steps += 1
        if terminated or truncated:
            return info, terminated, steps


def test_observation_is_59_float32_proprio_only():
    env = _make()
    obs, info = env.reset(seed=0)
    assert set(obs) == {KEY}
    assert obs[KEY].shape == (59,) == (PROPRIO_DIMS[KEY],) and obs[KEY].dtype == np.float32
    assert env.observation_space.contains(obs)
    assert sum(s.stop - s.start for s in PROPRIO_LAYOUT.values()) == PROPRIO_DIM == 59
    p = obs[KEY]
    assert p[PROPRIO_LAYOUT["projected_gravity"]][2] < -0.99  # starts level
    assert p[PROPRIO_LAYOUT["command_speed"]][0] == pytest.approx(0.5)
    np.testing.assert_allclose(p[PROPRIO_LAYOUT["prev_action"]], robot.STANDING_POSE)
    assert info["task"]["language_instruction"] == "walk forward"
    env.close()


def test_action_space_is_the_real_joint_ranges():
    env = _make()
    u = env.unwrapped
    low, high = env.action_space.low, env.action_space.high
    np.testing.assert_allclose(low[:3], [-0.863, -0.686, -2.818])
    np.testing.assert_allclose(high[:3], [0.863, 4.501, -0.888])
    for i, name in enumerate(robot.JOINT_NAMES):
        np.testing.assert_allclose(u.model.joint(name).range, [low[i], high[i]], rtol=1e-6)
        np.testing.assert_allclose(
            u.model.actuator(robot.ACTUATOR_NAMES[i]).ctrlrange, [low[i], high[i]], rtol=1e-6
        )
    assert env.action_space.shape == (12,) and ENVS[ENV_ID].head == "quadruped"
    env.close()


def test_mjcf_matches_the_go1_dimensions():
    m = mujoco.MjModel.from_xml_path(
        str(__import__("crossformer_bench.envs.go1.walk", fromlist=["x"]).XML_PATH)
    )
    assert float(m.body_mass.sum()) == pytest.approx(robot.TOTAL_MASS, abs=1e-3)
    np.testing.assert_allclose(2 * m.geom("trunk").size, robot.TRUNK_SIZE)
    np.testing.assert_allclose(m.body("FL_hip").pos, [robot.HIP_OFFSET[0], robot.HIP_OFFSET[1], 0])
    np.testing.assert_allclose(
        m.body("RR_hip").pos, [-robot.HIP_OFFSET[0], -robot.HIP_OFFSET[1], 0]
    )
    np.testing.assert_allclose(m.body("FL_thigh").pos, [0, robot.THIGH_OFFSET, 0])
    np.testing.assert_allclose(m.body("FL_calf").pos, [0, 0, -robot.THIGH_LENGTH])
    np.testing.assert_allclose(m.geom("FL_foot").pos, [0, 0, -robot.CALF_LENGTH])
    assert m.geom("FL_foot").size[0] == pytest.approx(robot.FOOT_RADIUS)
    assert m.opt.timestep == pytest.approx(0.005)
    assert m.actuator_gainprm[0, 0] == pytest.approx(robot.KP)
    env = Go1WalkEnv()
    assert env.n_substeps == 10 and env.dt == pytest.approx(0.05)
    env.close()


def _proprio_path(seed: int, steps: int = 30) -> np.ndarray:
    env = _make()
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = [obs[KEY]]
    for _ in range(steps):
        a = to_joint_targets(rng.uniform(-0.3, 0.3, 12))
        obs, *_ = env.step(a)
        out.append(obs[KEY])
    env.close()
    return np.asarray(out)


def test_same_seed_same_proprio_trajectory_and_seeds_differ():
    a, b = _proprio_path(3), _proprio_path(3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a[0], _proprio_path(4, steps=0)[0])


def test_fall_terminates_and_the_reward_stands():
    env = _make(400)
    u = env.unwrapped
    env.reset(seed=0)
    # Tip the trunk over: it ends on its back, a fall.
    u.data.qpos[3:7] = [np.cos(1.2), np.sin(1.2), 0.0, 0.0]
    _, reward, terminated, truncated, info = env.step(robot.STANDING_POSE.astype(np.float32))
    assert terminated and not truncated
    assert info["fell"] is True and info["is_success"] is False
    assert info["reward_fall"] == -5.0
    assert info["episode_metrics"]["fell"] is True
    assert info["episode_metrics"]["reward"] == pytest.approx(reward)
    env.close()


def test_trunk_touching_the_floor_is_a_fall():
    env = Go1WalkEnv(expert_reference=False)
    env.reset(seed=0)
    env.data.qpos[2] = 0.06  # trunk on the floor, upright
    mujoco.mj_forward(env.model, env.data)
    assert env.fallen()
    env.close()


def test_expert_walks_straight_and_scores_exactly_one():
    env = _make(600)  # 30 s
    info, terminated, steps = _run(env, "expert", seed=0)
    m = info["episode_metrics"]
    assert steps == 600 and not terminated and m["fell"] is False and info["is_success"]
    assert m["forward_speed"] > 0.35 and m["distance_m"] > 10
    assert abs(env.unwrapped.heading_error()) < 0.3
    assert info["score"] == 1.0 and m["reward"] == m["expert_reward"]
    assert info["partial_success"] is True
    assert set(m) == {
        "reward",
        "expert_reward",
        "forward_speed",
        "distance_m",
        "fell",
        "sim_seconds",
    }
    assert m["sim_seconds"] == pytest.approx(30.0)
    json.dumps(m)  # plain values: episode records are JSON
    env.close()


def test_expert_reference_for_other_seeds_is_rolled_out_alongside():
    env = _make(40)
    info, _, _ = _run(env, "scripted", seed=12345)  # no shipped reference for this seed
    assert info["score"] == 1.0
    obs, _ = env.reset()  # no seed: the reference starts from a copy of the state
    expert = env.unwrapped.make_expert()
    for _ in range(20):
        obs, _, _, _, info = env.step(expert.act(obs))
    assert info["score"] == 1.0
    env.close()


def test_random_policy_falls_and_scores_far_below_one():
    env = _make(400)
    for seed in (0, 1):
        info, terminated, _ = _run(env, "random", seed=seed)
        assert terminated and info["episode_metrics"]["fell"] is True
        assert info["score"] < 0.3 and info["partial_success"] is False
    env.close()


def test_normalized_score_on_a_hand_made_reference():
    assert normalized_score(25.0, 100.0) == 0.25
    with pytest.raises(ValueError, match="positive"):
        normalized_score(1.0, 0.0)
    env = _make(400)
    u = env.unwrapped
    env.reset(seed=0)
    u._reference = ExpertReference(0, u.start_snapshot, curve=[2.0, 4.0, 6.0])
    _, r1, *_, info = env.step(robot.STANDING_POSE.astype(np.float32))
    assert info["score"] == pytest.approx(r1 / 2.0)
    _, r2, *_, info = env.step(robot.STANDING_POSE.astype(np.float32))
    assert info["score"] == pytest.approx((r1 + r2) / 4.0)
    assert info["episode_metrics"]["expert_reward"] == 4.0
    u.data.qpos[2] = 0.05  # a fall: per step of the whole run (30000) over the expert's rate
    _, r3, terminated, _, info = env.step(robot.STANDING_POSE.astype(np.float32))
    assert terminated and info["score"] == pytest.approx(((r1 + r2 + r3) / 30000) / (6.0 / 3))
    assert info["episode_metrics"]["expert_reward"] == pytest.approx(6.0 * 30000 / 3)
    env.close()


def test_corrupt_weights_give_a_clear_error_naming_the_file(tmp_path):
    (tmp_path / "policy.zip").write_bytes(b"not a zip file")
    (tmp_path / "obs_norm.json").write_text((EXPERT_DIR / "obs_norm.json").read_text())
    with pytest.raises(ExpertWeightsError, match=re.escape(str(tmp_path / "policy.zip"))):
        load_weights(tmp_path)
    (tmp_path / "policy.zip").write_bytes((EXPERT_DIR / "policy.zip").read_bytes())
    (tmp_path / "obs_norm.json").write_text("{ truncated")
    with pytest.raises(ExpertWeightsError, match=re.escape(str(tmp_path / "obs_norm.json"))):
        load_weights(tmp_path)
    with pytest.raises(ExpertWeightsError, match="not found"):
        load_weights(tmp_path / "missing")
    assert load_weights(EXPERT_DIR).layers[0][0].shape == (256, 55)


def test_noisy_expert_varies_and_repeats_for_a_seed():
    env = Go1WalkEnv(expert_reference=False)
    obs, _ = env.reset(seed=0)
    clean = Go1Expert(env).act(obs)
    noisy = Go1Expert(env, noise=0.2)
    noisy.reset(seed=1)
    a = noisy.act(obs)
    noisy.reset(seed=1)
    assert not np.allclose(a, clean) and np.array_equal(a, noisy.act(obs))
    assert env.action_space.contains(a)
    with pytest.raises(ValueError, match="noise"):
        Go1Expert(env, noise=-1)
    env.close()


def test_docstring_documents_each_proprio_entry_and_the_time_limit():
    doc = Go1WalkEnv.__doc__
    obs_section = doc.split("## Observation Space")[1].split("## Rewards")[0]
    rows = re.findall(r"^\s*\| (\d+) \|", obs_section, flags=re.M)
    assert [int(r) for r in rows] == list(range(59))
    act_section = doc.split("## Action Space")[1].split("## Observation Space")[0]
    assert [int(r) for r in re.findall(r"^\s*\| (\d+) \|", act_section, flags=re.M)] == list(
        range(12)
    )
    assert "30000 steps" in doc


def test_render_uses_the_tracking_camera():
    env = _make(render_mode="rgb_array", render_size=(48, 64))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 1
    env.close()


@pytest.mark.slow
def test_expert_walks_25_simulated_minutes_without_falling():
    env = _make()
    info, terminated, steps = _run(env, "expert", seed=0)
    m = info["episode_metrics"]
    assert steps == 30000 and not terminated and m["fell"] is False
    assert info["score"] == 1.0 and m["forward_speed"] > 0.35
    env.close()


@pytest.mark.slow
def test_training_runs_checkpoints_and_resumes(tmp_path):
    from crossformer_bench.envs.go1.train import train

    out = train(minutes=0.1, out=tmp_path, n_envs=2, checkpoint_minutes=0.05, progress=False)
    rows = (out / "learning_curve.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps") and len(rows) > 1
    assert (out / "latest.zip").exists() and (out / "learning_curve.png").exists()
    train(minutes=0.05, out=tmp_path, n_envs=2, resume=True, progress=False)
    assert len((out / "learning_curve.csv").read_text().splitlines()) > len(rows)


def test_train_expert_command_names_the_valid_experts():
    from typer.testing import CliRunner

    from crossformer_bench.cli import app

    result = CliRunner().invoke(app, ["train-expert", "dog", "--minutes", "1"])
    assert result.exit_code != 0 and "go1" in result.output
    result = CliRunner().invoke(app, ["train-expert", "--help"])
    assert result.exit_code == 0 and "--resume" in result.output


def test_expert_policy_alias_is_the_scripted_policy():
    from crossformer_bench.policies import POLICIES

    assert POLICIES["expert"] is POLICIES["scripted"]


def test_shipped_reference_records_full_runs_without_falls():
    data = json.loads((EXPERT_DIR / "reference.json").read_text())
    assert data["horizon"] == 30000 and "cumulative_f64_b64" in data["seeds"]["0"]
    assert {"0", "1000000"} <= set(data["seeds"])
    for entry in data["seeds"].values():
        assert entry["fell"] is False and entry["forward_speed"] > 0.4
        assert entry["sim_seconds"] == pytest.approx(1500.0)
