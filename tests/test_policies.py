"""The chunk executor: receding horizon, temporal ensembling, explicit clipping."""

import gymnasium as gym
import numpy as np
import pytest

from crossformer_bench.policies import ChunkExecutor, Policy, make_policy


class _Env:
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


class _Counting(Policy):
    """Returns chunk [[t, t], [t+1, t+1], ...] where t counts calls, scaled by 0.1."""

    name = "counting"

    def __init__(self, env, horizon=3):
        super().__init__(env)
        self.horizon, self.calls = horizon, 0

    def reset(self, task, seed=None):
        self.calls = 0

    def act(self, observation):
        base = self.calls
        self.calls += 1
        return 0.1 * np.repeat(np.arange(base, base + self.horizon)[:, None], 2, axis=1)


def test_receding_horizon_executes_chunk_prefix():
    ex = ChunkExecutor(_Counting(_Env()), execute=2)
    ex.reset({})
    got = [ex({})[0] for _ in range(4)]
    np.testing.assert_allclose(got, [0.0, 0.1, 0.1, 0.2], atol=1e-6)
    assert ex.policy.calls == 2


def test_temporal_ensemble_weights_oldest_most():
    k = 0.5
    ex = ChunkExecutor(_Counting(_Env()), mode="ensemble", ensemble_k=k)
    ex.reset({})
    ex({})
    second = ex({})[0]
    # step 1 sees chunk0[1] = 0.1 (oldest, weight 1) and chunk1[0] = 0.1 (weight e^-k)
    np.testing.assert_allclose(second, 0.1, atol=1e-6)
    third = ex({})[0]
    w = np.exp(-k * np.arange(3))
    np.testing.assert_allclose(third, (w @ np.array([0.2, 0.2, 0.2])) / w.sum(), atol=1e-6)


def test_clipping_is_counted():
    class Big(_Counting):
        def act(self, observation):
            return np.full((1, 2), 5.0)

    ex = ChunkExecutor(Big(_Env()))
    ex.reset({})
    np.testing.assert_allclose(ex({}), [1.0, 1.0])
    assert ex.clipped == 1


def test_bad_chunk_shape_names_the_policy():
    class Wrong(_Counting):
        def act(self, observation):
            return np.zeros(3)

    ex = ChunkExecutor(Wrong(_Env()))
    ex.reset({})
    with pytest.raises(ValueError, match="counting"):
        ex({})


def test_unknown_policy_lists_valid_ones():
    with pytest.raises(ValueError, match="scripted"):
        make_policy("nope", _Env())


def test_random_policy_repeats_under_seed():
    p = make_policy("random", _Env())
    p.reset({}, seed=3)
    a = p.act({})
    p.reset({}, seed=3)
    np.testing.assert_array_equal(a, p.act({}))
    assert np.all((a >= -1) & (a <= 1))


def _blind_rollout(env, policy, seed):
    obs, info = env.reset(seed=seed)
    policy.reset(info["task"], seed=seed)
    return np.concatenate(
        [policy.act({k: np.zeros_like(v) for k, v in obs.items()}) for _ in range(5)]
    )


def test_replay_plays_the_expert_demo_of_another_seed_blind():
    from crossformer_bench.policies.blind import BLIND_SEED_BASE, expert_demo

    env = gym.make("CrossFormer/WidowX-CarrotOnPlate-v0", image_size=8)
    replay = make_policy("replay", env)
    a = _blind_rollout(env, replay, 3)
    assert np.array_equal(a, _blind_rollout(env, replay, 3))  # seeded, and blind to the images
    assert not np.array_equal(a, _blind_rollout(env, replay, 4))
    env.reset(seed=3)
    demo = expert_demo(env, BLIND_SEED_BASE + 3, env.unwrapped.variant)
    assert np.array_equal(a, demo[:5])
    env.close()


def test_replay_keeps_the_episode_variant_and_mean_action_drives_straight_on_nav():
    from crossformer_bench.policies import blind

    env = gym.make("CrossFormer/LoCoBot-Cornering-v0", image_size=8)
    replay = make_policy("replay", env)
    env.reset(seed=1)
    replay.reset({}, seed=1)
    demo_env = blind._private_env(env)
    assert demo_env.unwrapped.location == env.unwrapped.location == 1
    mean = make_policy("mean-action", env).act({})
    u = env.unwrapped
    assert np.allclose(mean, [[u.expert_speed / 4.0, 0.0]])
    env.close()


def test_mean_action_is_the_expert_mean_on_manipulation():
    env = gym.make("CrossFormer/WidowX-CarrotOnPlate-v0", image_size=8)
    mean = make_policy("mean-action", env)
    a = mean.act({})
    assert a.shape == (1, 7) and np.all(np.abs(a) <= 1.0)
    assert np.array_equal(a, make_policy("mean-action", env).act({}))
    env.close()
