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
