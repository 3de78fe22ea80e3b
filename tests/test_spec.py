"""The spec tables are the one source of truth: registration and envs must agree with them."""

import gymnasium as gym
import pytest

from crossformer_bench import spec

BUILT = spec.registered_env_ids()


def test_every_embodiment_has_a_known_head():
    for e in spec.EMBODIMENTS.values():
        assert e.head in spec.HEADS
    for s in spec.ENVS.values():
        assert s.embodiment in spec.EMBODIMENTS


def test_registered_ids_are_exactly_the_built_spec_rows():
    ours = {i for i in gym.registry if i.startswith("CrossFormer/")}
    assert ours == set(BUILT)
    for env_id in BUILT:
        assert gym.spec(env_id).max_episode_steps == spec.ENVS[env_id].max_episode_steps


def test_widowx_suite_is_built():
    assert {i for i in BUILT if "WidowX" in i} == {
        "CrossFormer/WidowX-SpoonOnCloth-v0",
        "CrossFormer/WidowX-CarrotOnPlate-v0",
        "CrossFormer/WidowX-MushroomInPot-v0",
        "CrossFormer/WidowX-ClothOnSaucer-v0",
    }


@pytest.mark.parametrize("env_id", BUILT)
def test_env_matches_its_spec_row(env_id):
    row = spec.ENVS[env_id]
    env = gym.make(env_id, image_size=32)
    try:
        u = env.unwrapped
        assert env.action_space.shape == (spec.HEADS[row.head].action_dim,)
        assert set(env.observation_space.spaces) >= set(spec.EMBODIMENTS[row.embodiment].cameras)
        assert u.dt == pytest.approx(1.0 / row.control_hz)
        _, info = env.reset(seed=0)
        if row.modality == spec.LANGUAGE:
            assert info["task"][spec.LANGUAGE_INSTRUCTION] == row.task
        elif row.modality == spec.GOAL_IMAGE:
            assert info["task"][spec.IMAGE_PRIMARY].shape == (32, 32, 3)
    finally:
        env.close()


def test_unknown_env_id_lists_valid_ones():
    with pytest.raises(KeyError, match="WidowX-SpoonOnCloth"):
        spec.env_spec("CrossFormer/Nope-v0")


def test_env_families_cover_every_built_env_once():
    from crossformer_bench.spec import env_families, registered_env_ids

    families = env_families()
    assert sorted(i for ids in families.values() for i in ids) == sorted(registered_env_ids())
    assert {"widowx", "franka", "aloha", "go1", "locobot", "tello"} <= set(families)


def test_embodiment_suites_partition_the_evaluated_rows():
    from crossformer_bench import spec

    names = [n for n in spec.SUITES if n not in ("paper", "headroom", "all")]
    assert "go1" in names and "tello" in names and "husky" not in names
    rows = [s for n in names for s in spec.suite_env_specs(n)]
    assert sorted(s.id for s in rows) == sorted(s.id for s in spec.suite_env_specs("all"))
    assert [s.id for s in spec.suite_env_specs("go1")] == [
        "CrossFormer/Go1-Walk-v0",
        "CrossFormer/Go1-WalkRobust-v0",
    ]
