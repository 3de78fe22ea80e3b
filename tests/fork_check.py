"""Run by tests/test_fork.py in a fresh interpreter: vectorise an env after the parent rendered.

``python tests/fork_check.py ENV_ID`` makes the env, resets it (it renders), then builds
gymnasium's ``AsyncVectorEnv`` (default context: fork on Linux) and SB3's ``SubprocVecEnv``
(fork, and its default) over two copies, resets them and checks the first copy's observation
equals the parent's for the same seed. Prints ``ok``; a hang is caught by the caller's timeout.
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import SubprocVecEnv

import crossformer_bench  # noqa: F401 - registers the envs


def main(env_id: str) -> None:
    def make():
        return gym.make(env_id, image_size=16)

    env = make()
    expected, _ = env.reset(seed=0)
    vec = gym.vector.AsyncVectorEnv([make, make])
    obs, _ = vec.reset(seed=[0, 1])
    vec.close()
    for key, value in expected.items():
        assert np.array_equal(obs[key][0], value), (
            f"AsyncVectorEnv: {key} differs from the parent's"
        )
    for method in ("fork", None):
        sub = SubprocVecEnv([make, make], start_method=method)
        sub.seed(0)
        sub_obs = sub.reset()
        sub.close()
        for key, value in expected.items():
            assert np.array_equal(sub_obs[key][0], value), f"SubprocVecEnv({method}): {key} differs"
    again, _ = env.reset(seed=0)  # the parent renders again after the forks
    for key, value in expected.items():
        assert np.array_equal(again[key], value), f"parent: {key} differs after the fork"
    env.close()
    print("ok")


if __name__ == "__main__":
    main(sys.argv[1])
