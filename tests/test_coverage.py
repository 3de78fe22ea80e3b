"""What the data covers: every discrete choice a seed makes is planned evenly, and navigation is
recorded on procedural training layouts, never on the locations the evaluation scores."""

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS
from crossformer_bench.data.format import open_shard, shard_name
from crossformer_bench.data.generate import (
    GenerateConfig,
    env_kwargs,
    episode_plan,
    evaluation_locations,
    generate,
)
from crossformer_bench.envs.nav.arena import location_origin
from crossformer_bench.envs.nav.layouts import Location, Obstacle
from crossformer_bench.envs.nav.procedural import (
    SKILLS,
    LayoutFamily,
    check_layout,
    same_place,
    training_layouts,
)

_VARIANTS: dict[tuple[str, str], tuple[str, ...]] = {}


def _variants(ds, env_id: str, config: GenerateConfig) -> tuple[str, ...]:
    key = (env_id, config.nav_layouts)
    if key not in _VARIANTS:
        env = gym.make(env_id, image_size=8, **env_kwargs(env_id, ds, config))
        _VARIANTS[key] = env.unwrapped.variants()
        env.close()
    return _VARIANTS[key]


@pytest.mark.parametrize("name", list(DATASETS))
def test_the_recipe_plan_covers_every_variant_of_every_env_evenly(name):
    ds = DATASETS[name]
    cfg = GenerateConfig(name, ds.episodes)
    variants = {e: _variants(ds, e, cfg) for e in ds.env_ids}
    plan = episode_plan(ds, range(ds.episodes), variants)
    per_env = Counter(env_id for _, env_id, _ in plan)
    assert max(per_env.values()) - min(per_env.values()) <= 1
    for env_id in ds.env_ids:
        counts = Counter(v for _, e, v in plan if e == env_id)
        if not variants[env_id]:
            assert counts == {None: per_env[env_id]}
            continue
        assert set(counts) == set(variants[env_id]), f"{env_id}: a variant is never recorded"
        assert max(counts.values()) - min(counts.values()) <= 1, f"{env_id}: {counts}"
    if ds.head == "nav":
        recorded = {v for _, _, v in plan}
        assert not recorded & evaluation_locations()
        assert all(len(variants[e]) >= 20 for e in ds.env_ids)


def test_the_plan_depends_on_the_episode_index_alone():
    ds = DATASETS["widowx_sim"]
    variants = {e: ("a", "b", "c") for e in ds.env_ids}
    whole = episode_plan(ds, range(40), variants)
    parts = episode_plan(ds, range(0, 17), variants) + episode_plan(ds, range(17, 40), variants)
    assert whole == parts


# Which variants a seed can draw: every one the plan may force, and nothing else.
_MANIPULATION = {
    "CrossFormer/WidowX-CarrotOnPlate-v0": {},
    "CrossFormer/Franka-SweepPinecones-v0": {},
    "CrossFormer/Franka-FlipPot-v0": {},
    "CrossFormer/Kuka-PickPlace-v0": {"random_task": True},
    "CrossFormer/XArm-MoveNear-v0": {"random_task": True},
}


@pytest.mark.parametrize("env_id", list(_MANIPULATION))
def test_seeds_draw_only_declared_variants_and_a_forced_one_is_kept(env_id):
    env = gym.make(env_id, image_size=8, **_MANIPULATION[env_id])
    u = env.unwrapped
    declared = u.variants()
    drawn = {env.reset(seed=s)[1]["variant"] for s in range(8)}
    assert drawn <= set(declared) and len(drawn) > 1
    for name in (declared[0], declared[-1]):
        _, info = env.reset(seed=3, options={"variant": name})
        assert info["variant"] == name == u.variant
    with pytest.raises(ValueError, match="unknown variant 'nope'"):
        env.reset(seed=0, options={"variant": "nope"})
    env.close()


def test_a_forced_distractor_set_places_exactly_those_distractors():
    env = gym.make("CrossFormer/WidowX-CarrotOnPlate-v0", image_size=8)
    u = env.unwrapped
    env.reset(seed=5, options={"variant": "distractor_can+distractor_ball"})
    on_table = {
        n
        for n in ("can", "block", "sponge", "ball")
        if u.data.body(f"distractor_{n}").xpos[2] > -0.1
    }
    assert on_table == {"can", "ball"}
    env.close()


def test_an_env_without_variants_refuses_one():
    env = gym.make("CrossFormer/ALOHA-Uncap-v0", image_size=8)
    with pytest.raises(ValueError, match="has no variants"):
        env.reset(seed=0, options={"variant": "x"})
    env.close()


# ----- procedural navigation layouts --------------------------------------------------------------
_NAV_DATA_ENVS = [e for ds in DATASETS.values() if ds.head == "nav" for e in ds.env_ids]


def _eval_routes() -> list[tuple[str, np.ndarray]]:
    out = []
    for env_spec in spec.ENVS.values():
        if env_spec.registered and env_spec.head == "nav":
            cls = gym.spec(env_spec.id).entry_point
            cls = _load(cls)
            out += [(loc.name, np.asarray(loc.route, dtype=float)) for loc in cls.locations]
    return out


def _load(entry):
    import importlib

    if not isinstance(entry, str):
        return entry
    module, _, attr = entry.partition(":")
    return getattr(importlib.import_module(module), attr)


@pytest.mark.parametrize("env_id", _NAV_DATA_ENVS)
def test_training_layouts_cover_every_skill_and_never_an_evaluation_location(env_id):
    cls = _load(gym.spec(env_id).entry_point)
    seed = 12345
    layouts = training_layouts(cls.training_families, seed)
    assert layouts == training_layouts(cls.training_families, seed)  # seeded
    for family in cls.training_families:
        assert family.count >= 20
    skills = Counter(loc.name.rsplit(" ", 1)[0] for loc in layouts)
    assert all(n >= 20 for n in skills.values())
    assert len({loc.name for loc in layouts}) == len(layouts)
    evaluation = _eval_routes()
    for loc in layouts:
        assert check_layout(loc, 0.2) is None
        assert loc.palette == "training" and loc.name not in evaluation_locations()
        for name, route in evaluation:
            assert not same_place(np.asarray(loc.route, dtype=float), route), (loc.name, name)


def test_every_nav_envs_own_locations_are_in_the_evaluation_table():
    # the generator's rejection and data info read EVALUATION_LOCATIONS; the envs must agree
    assert {name for name, _ in _eval_routes()} == evaluation_locations()


def test_the_same_place_check_finds_an_evaluation_location():
    name, route = _eval_routes()[0]
    assert same_place(route + 0.1, route)


def test_layout_families_draw_their_skill():
    turns = training_layouts((LayoutFamily("sharp cornering", 20, (1.4, 1.8)),), 1)
    for loc in turns:
        seg = np.diff(np.asarray(loc.corridor), axis=0)
        heading = np.arctan2(seg[:, 1], seg[:, 0])
        sharpest = np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi).max()
        assert sharpest >= np.radians(89)
    obstacles = training_layouts((LayoutFamily("obstacle avoidance", 20, (2.2, 3.0)),), 1)
    assert all(2 <= len(loc.obstacles) <= 4 for loc in obstacles)
    assert {round(np.sign(ob.pos[1])) for loc in obstacles for ob in loc.obstacles} >= {-1, 1}
    assert set(SKILLS) == {"cornering", "sharp cornering", "obstacle avoidance"}
    with pytest.raises(ValueError, match="skill must be one of"):
        LayoutFamily("flying")


def test_check_layout_refuses_crossing_walls_and_blocked_routes():
    crossing = Location(
        "x", ((0, 0), (10, 0), (10, 2.0), (0, 2.0)), 1.8, route=((0, 0), (10, 0), (10, 2), (1, 2))
    )
    assert "closer than" in check_layout(crossing, 0.2)
    blocked = Location(
        "b",
        ((0.0, 0.0), (20.0, 0.0)),
        2.4,
        route=((0.0, 0.0), (19.0, 0.0)),
        obstacles=(Obstacle((8.0, 0.0), (0.3, 0.3, 0.4)),),
    )
    assert "grazes obstacle 0" in check_layout(blocked, 0.2)
    outside = Location("o", ((0.0, 0.0), (20.0, 0.0)), 2.4, route=((0.0, 1.1), (19.0, 1.1)))
    assert "clear middle" in check_layout(outside, 0.2)


def test_tello_has_no_training_layouts():
    with pytest.raises(ValueError, match="zero-shot"):
        gym.make("CrossFormer/Tello-Cornering-v0", image_size=8, layouts="training")
    with pytest.raises(ValueError, match="layouts must be one of"):
        gym.make("CrossFormer/LoCoBot-Cornering-v0", image_size=8, layouts="test")


def test_recorded_nav_maps_are_training_layouts_never_evaluation_maps(tmp_path):
    cfg = GenerateConfig("locobot_sim", 3, image_size=16, shard_episodes=3)
    m = generate(cfg, tmp_path / "l")
    assert not m["records_evaluation_locations"]
    assert all(v["layouts"] == "training" for v in m["env_kwargs"].values())
    names = {v for per in m["variants"].values() for v in per}
    assert len(names) == 3 and not names & evaluation_locations()
    evaluation = _eval_routes()
    with open_shard(tmp_path / "l" / shard_name(0)) as f:
        for g in f["data"].values():
            assert g.attrs["variant"] in names
            poses = g["task/map_poses"][:, :2]
            k = round(float(poses[0, 0]) / 80.0)
            local = poses - location_origin(k)
            for name, route in evaluation:
                assert not same_place(local, route), name
    # the check above does see an evaluation map when one is recorded
    leak = generate(
        GenerateConfig("locobot_sim", 1, image_size=16, nav_layouts="evaluation"), tmp_path / "e"
    )
    assert leak["records_evaluation_locations"]
    with open_shard(tmp_path / "e" / shard_name(0)) as f:
        (g,) = f["data"].values()
        poses = g["task/map_poses"][:, :2]
    assert any(same_place(poses - location_origin(0), route) for _, route in evaluation)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", _NAV_DATA_ENVS)
def test_the_expert_drives_every_training_layout(env_id):
    env = gym.make(env_id, image_size=16, layouts="training")
    u = env.unwrapped
    for k, name in enumerate(u.variants()):
        obs, _ = env.reset(seed=k, options={"variant": name})
        expert = u.make_expert(noise=0.1)
        expert.reset(seed=k)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(expert.act(obs))
            done = terminated or truncated
        assert info["is_success"], name
    env.close()
