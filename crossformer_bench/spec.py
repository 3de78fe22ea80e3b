"""The benchmark's spec tables (docs/DESIGN.md sections 3 and 4) as data.

Registration, the evaluation protocol, the results table and the CLI all read these tables; nothing
else lists heads, observation keys or env ids by hand.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from types import MappingProxyType

# Observation keys (CrossFormer repo naming).
IMAGE_PRIMARY = "image_primary"
IMAGE_HIGH = "image_high"
IMAGE_NAV = "image_nav"
IMAGE_LEFT_WRIST = "image_left_wrist"
IMAGE_RIGHT_WRIST = "image_right_wrist"
PROPRIO_BIMANUAL = "proprio_bimanual"
PROPRIO_QUADRUPED = "proprio_quadruped"
IMAGE_KEYS = (IMAGE_PRIMARY, IMAGE_HIGH, IMAGE_NAV, IMAGE_LEFT_WRIST, IMAGE_RIGHT_WRIST)
# Navigation: the current subgoal's image from the topological map, refreshed every step, so it
# travels in the observation (the reset ``info["task"]`` holds the first one).
GOAL_IMAGE_NAV = "goal_image_nav"
# Views whose goal image travels in the observation, one per step (view -> observation key).
STEP_GOALS = MappingProxyType({IMAGE_NAV: GOAL_IMAGE_NAV})
PROPRIO_DIMS = MappingProxyType({PROPRIO_BIMANUAL: 14, PROPRIO_QUADRUPED: 59})

# Task keys: they travel in the reset ``info["task"]`` dict, not in the observation (see
# docs/environments/index.md, "Where the task travels").
LANGUAGE_INSTRUCTION = "language_instruction"


@dataclass(frozen=True)
class HeadSpec:
    """One action head: its action type, dimension, chunk size (number of readout tokens) and
    the name of each action dimension (datasets' exports, per-dimension validation metrics)."""

    name: str
    action: str
    action_dim: int
    chunk: int
    action_names: tuple[str, ...] = ()

    def __post_init__(self):
        if len(self.action_names) != self.action_dim:
            raise ValueError(
                f"head {self.name}: {len(self.action_names)} action names, {self.action_dim} dims"
            )


_ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate")


HEADS: MappingProxyType[str, HeadSpec] = MappingProxyType(
    {
        h.name: h
        for h in (
            HeadSpec(
                "single_arm",
                "delta end-effector xyz, delta rpy, gripper",
                7,
                4,
                ("x", "y", "z", "roll", "pitch", "yaw", "gripper"),
            ),
            HeadSpec("nav", "2-D waypoint relative to the robot", 2, 4, ("x", "y")),
            HeadSpec(
                "bimanual",
                "absolute joint positions, 2 x (6 + gripper)",
                14,
                100,
                tuple(f"{s}_{j}" for s in ("left", "right") for j in (*_ARM_JOINTS, "gripper")),
            ),
            HeadSpec(
                "quadruped",
                "joint position targets",
                12,
                1,
                tuple(
                    f"{leg}_{j}"
                    for leg in ("FR", "FL", "RR", "RL")
                    for j in ("hip", "thigh", "calf")
                ),
            ),
        )
    }
)


@dataclass(frozen=True)
class EmbodimentSpec:
    """A simulated robot: the head it is controlled through, its control rate and its sensors.

    ``zero_shot`` embodiments are evaluated without any of their data in the training mixture, as
    the paper does with the Tello; data generators and mixtures must leave them out.
    """

    name: str
    head: str
    control_hz: float
    cameras: tuple[str, ...]
    proprio: str | None = None
    paper_dataset: str = ""
    zero_shot: bool = False


EMBODIMENTS: MappingProxyType[str, EmbodimentSpec] = MappingProxyType(
    {
        e.name: e
        for e in (
            EmbodimentSpec("WidowX", "single_arm", 5.0, (IMAGE_PRIMARY,), None, "Bridge"),
            EmbodimentSpec("Franka", "single_arm", 15.0, (IMAGE_PRIMARY,), None, "Franka-tabletop"),
            EmbodimentSpec(
                "ALOHA",
                "bimanual",
                20.0,
                (IMAGE_HIGH, IMAGE_LEFT_WRIST, IMAGE_RIGHT_WRIST),
                PROPRIO_BIMANUAL,
                "ALOHA-multi-task",
            ),
            EmbodimentSpec("LoCoBot", "nav", 4.0, (IMAGE_NAV,), None, "GNM"),
            EmbodimentSpec("Go1", "quadruped", 20.0, (), PROPRIO_QUADRUPED, "Go1-walk"),
            EmbodimentSpec("Tello", "nav", 4.0, (IMAGE_NAV,), None, "", zero_shot=True),
            # Data-only stand-ins for more of the paper's training embodiments.
            EmbodimentSpec("Husky", "nav", 4.0, (IMAGE_NAV,), None, "GNM"),
            EmbodimentSpec("Racecar", "nav", 4.0, (IMAGE_NAV,), None, "GNM"),
            EmbodimentSpec("Kuka", "single_arm", 10.0, (IMAGE_PRIMARY,), None, "Kuka"),
            EmbodimentSpec("xArm6", "single_arm", 3.0, (IMAGE_PRIMARY,), None, "Fractal"),
        )
    }
)


def head_inputs(heads: Collection[str]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The camera keys and the proprio keys (in ``IMAGE_KEYS`` / ``PROPRIO_DIMS`` order) that some
    embodiment controlled through one of ``heads`` reads: what a model of those heads needs."""
    used = [e for e in EMBODIMENTS.values() if e.head in heads]
    cameras = {c for e in used for c in e.cameras}
    proprio = {e.proprio for e in used if e.proprio}
    return tuple(k for k in IMAGE_KEYS if k in cameras), tuple(
        k for k in PROPRIO_DIMS if k in proprio
    )


# Task modalities and metrics.
LANGUAGE = "language"
GOAL_IMAGE = "goal_image"
TOPOLOGICAL_MAP = "topological_map"
PROPRIO_ONLY = "proprio"
SUCCESS = "success"
SUBGOAL_FRACTION = "subgoal_fraction"
NORMALIZED_REWARD = "normalized_reward"


# Go1's 25-minute runs on the extended protocol (``EnvSpec.max_trials``).
GO1_MAX_TRIALS = 10


@dataclass(frozen=True)
class EnvSpec:
    """One row of the benchmark's env table.

    ``entry_point`` is ``None`` while the env is not built yet: it is then listed but not
    registered, and ``--suite paper`` reports it as missing. ``paper_trials`` counts trials (or
    locations, see ``trial_unit``) as in the paper's detailed results table. ``data_only`` is
    True for the data-only rows: sim stand-ins for more of the paper's training embodiments,
    registered (and tested) like any env and recorded by the data generators, but not part of the
    paper's evaluation table (``--suite paper``). ``headroom`` rows are evaluated rows the
    benchmark adds beside the paper's (``--suite headroom``): harder versions of a paper row.
    ``dataset`` names the sim dataset the row's data goes to when it is not its embodiment's
    (``data.datasets``). ``max_trials`` caps a protocol's minimum where one episode is too long
    for it (Go1's 25-minute runs, about a minute each on a CPU: 10 on the extended protocol
    rather than 75); results tables state every row's trial count.
    """

    id: str
    embodiment: str
    task: str
    modality: str
    paper_trials: int
    metric: str
    max_episode_steps: int
    entry_point: str | None = None
    trial_unit: str = "trials"
    paper_score: float | None = None
    paper_single_robot: float | None = None
    paper_best_prior: float | None = None
    data_only: bool = False
    headroom: bool = False
    dataset: str | None = None
    max_trials: int | None = None

    @property
    def head(self) -> str:
        return EMBODIMENTS[self.embodiment].head

    @property
    def control_hz(self) -> float:
        return EMBODIMENTS[self.embodiment].control_hz

    @property
    def registered(self) -> bool:
        return self.entry_point is not None


_WIDOWX = "crossformer_bench.envs.widowx"
_FRANKA = "crossformer_bench.envs.franka"
_ALOHA = "crossformer_bench.envs.aloha"
_LOCOBOT = "crossformer_bench.envs.locobot"
_TELLO = "crossformer_bench.envs.tello"
_HUSKY = "crossformer_bench.envs.husky"
_RACECAR = "crossformer_bench.envs.racecar"
_KUKA = "crossformer_bench.envs.kuka"
_XARM = "crossformer_bench.envs.xarm"

# ``paper_score`` is CrossFormer's score in the paper's detailed results table, for reference;
# ``paper_single_robot`` and ``paper_best_prior`` are that table's other two columns (the same
# architecture on the target dataset alone; the best prior method of the setting: Octo for the
# WidowX, OpenVLA for the Franka, ACT for ALOHA, ViNT for LoCoBot and Tello, none for the Go1).
ENVS: MappingProxyType[str, EnvSpec] = MappingProxyType(
    {
        s.id: s
        for s in (
            EnvSpec(
                id="CrossFormer/WidowX-SpoonOnCloth-v0",
                embodiment="WidowX",
                task="put the spoon on the cloth",
                modality=LANGUAGE,
                paper_trials=12,
                metric=SUCCESS,
                max_episode_steps=60,
                entry_point=f"{_WIDOWX}.spoon_on_cloth:WidowXSpoonOnClothEnv",
                paper_score=0.25,
                paper_single_robot=0.25,
                paper_best_prior=0.25,
            ),
            EnvSpec(
                id="CrossFormer/WidowX-CarrotOnPlate-v0",
                embodiment="WidowX",
                task="put the carrot on the plate",
                modality=LANGUAGE,
                paper_trials=12,
                metric=SUCCESS,
                max_episode_steps=60,
                entry_point=f"{_WIDOWX}.carrot_on_plate:WidowXCarrotOnPlateEnv",
                paper_score=0.33,
                paper_single_robot=0.67,
                paper_best_prior=0.25,
            ),
            EnvSpec(
                id="CrossFormer/WidowX-MushroomInPot-v0",
                embodiment="WidowX",
                task="put the mushroom in the pot",
                modality=GOAL_IMAGE,
                paper_trials=12,
                metric=SUCCESS,
                max_episode_steps=60,
                entry_point=f"{_WIDOWX}.mushroom_in_pot:WidowXMushroomInPotEnv",
                paper_score=0.25,
                paper_single_robot=0.0,
                paper_best_prior=0.17,
            ),
            EnvSpec(
                id="CrossFormer/WidowX-ClothOnSaucer-v0",
                embodiment="WidowX",
                task="put the cloth on the saucer",
                modality=GOAL_IMAGE,
                paper_trials=12,
                metric=SUCCESS,
                max_episode_steps=60,
                entry_point=f"{_WIDOWX}.cloth_on_saucer:WidowXClothOnSaucerEnv",
                paper_score=0.75,
                paper_single_robot=0.75,
                paper_best_prior=0.67,
            ),
            EnvSpec(
                id="CrossFormer/Franka-SweepPinecones-v0",
                embodiment="Franka",
                task="sweep the pinecones into the dustpan",
                modality=LANGUAGE,
                paper_trials=27,
                metric=SUCCESS,
                max_episode_steps=450,
                entry_point=f"{_FRANKA}.sweep_pinecones:FrankaSweepPineconesEnv",
                paper_score=0.41,
                paper_single_robot=0.41,
                paper_best_prior=0.52,
            ),
            EnvSpec(
                id="CrossFormer/Franka-FlipPot-v0",
                embodiment="Franka",
                task="flip the pot upright",
                modality=LANGUAGE,
                paper_trials=12,
                metric=SUCCESS,
                max_episode_steps=300,
                entry_point=f"{_FRANKA}.flip_pot:FrankaFlipPotEnv",
                paper_score=0.83,
                paper_single_robot=0.83,
                paper_best_prior=0.67,
            ),
            EnvSpec(
                id="CrossFormer/ALOHA-Uncap-v0",
                embodiment="ALOHA",
                task="uncap the pen",
                modality=LANGUAGE,
                paper_trials=10,
                metric=SUCCESS,
                max_episode_steps=400,
                entry_point=f"{_ALOHA}.uncap:AlohaUncapEnv",
                paper_score=0.80,
                paper_single_robot=0.6,
                paper_best_prior=0.7,
            ),
            EnvSpec(
                id="CrossFormer/ALOHA-CutSushi-v0",
                embodiment="ALOHA",
                task="use the knife to cut the sushi",
                modality=LANGUAGE,
                paper_trials=10,
                metric=SUCCESS,
                max_episode_steps=400,
                entry_point=f"{_ALOHA}.cut_sushi:AlohaCutSushiEnv",
                paper_score=0.60,
                paper_single_robot=0.4,
                paper_best_prior=0.3,
            ),
            EnvSpec(
                id="CrossFormer/LoCoBot-ObstacleAvoidance-v0",
                embodiment="LoCoBot",
                task="obstacle avoidance",
                modality=TOPOLOGICAL_MAP,
                paper_trials=2,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=400,
                entry_point=f"{_LOCOBOT}.obstacle_avoidance:LoCoBotObstacleAvoidanceEnv",
                trial_unit="locations",
                paper_score=0.95,
                paper_single_robot=0.95,
                paper_best_prior=0.3,
            ),
            EnvSpec(
                id="CrossFormer/LoCoBot-Cornering-v0",
                embodiment="LoCoBot",
                task="cornering",
                modality=TOPOLOGICAL_MAP,
                paper_trials=2,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=400,
                entry_point=f"{_LOCOBOT}.cornering:LoCoBotCorneringEnv",
                trial_unit="locations",
                paper_score=0.95,
                paper_single_robot=0.95,
                paper_best_prior=0.85,
            ),
            EnvSpec(
                id="CrossFormer/LoCoBot-SharpCornering-v0",
                embodiment="LoCoBot",
                task="sharp cornering",
                modality=TOPOLOGICAL_MAP,
                paper_trials=2,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=400,
                entry_point=f"{_LOCOBOT}.sharp_cornering:LoCoBotSharpCorneringEnv",
                trial_unit="locations",
                paper_score=0.88,
                paper_single_robot=0.85,
                paper_best_prior=0.3,
            ),
            EnvSpec(
                id="CrossFormer/Go1-Walk-v0",
                embodiment="Go1",
                task="walk forward",
                modality=PROPRIO_ONLY,
                paper_trials=1,
                metric=NORMALIZED_REWARD,
                max_episode_steps=30000,
                entry_point="crossformer_bench.envs.go1.walk:Go1WalkEnv",
                trial_unit="25-minute run(s)",
                paper_score=1.0,
                paper_single_robot=1.0,
                max_trials=GO1_MAX_TRIALS,
            ),
            EnvSpec(
                id="CrossFormer/Tello-Cornering-v0",
                embodiment="Tello",
                task="cornering",
                modality=TOPOLOGICAL_MAP,
                paper_trials=3,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=400,
                entry_point=f"{_TELLO}.cornering:TelloCorneringEnv",
                trial_unit="locations",
                paper_score=0.82,
                paper_single_robot=0.68,
                paper_best_prior=0.68,
            ),
            # Rows the benchmark adds beside the paper's (``--suite headroom``).
            EnvSpec(
                id="CrossFormer/Go1-WalkRobust-v0",
                embodiment="Go1",
                task="walk forward",
                modality=PROPRIO_ONLY,
                paper_trials=1,
                metric=NORMALIZED_REWARD,
                max_episode_steps=30000,
                entry_point="crossformer_bench.envs.go1.walk_robust:Go1WalkRobustEnv",
                trial_unit="25-minute run(s)",
                headroom=True,
                dataset="go1_robust_sim",
                max_trials=GO1_MAX_TRIALS,
            ),
            # Data-only rows (data_only=True): sim stand-ins for more training embodiments.
            EnvSpec(
                id="CrossFormer/Husky-Navigation-v0",
                embodiment="Husky",
                task="navigation",
                modality=TOPOLOGICAL_MAP,
                paper_trials=10,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=220,
                entry_point=f"{_HUSKY}.navigation:HuskyNavigationEnv",
                data_only=True,
            ),
            EnvSpec(
                id="CrossFormer/Racecar-Navigation-v0",
                embodiment="Racecar",
                task="navigation",
                modality=TOPOLOGICAL_MAP,
                paper_trials=10,
                metric=SUBGOAL_FRACTION,
                max_episode_steps=170,
                entry_point=f"{_RACECAR}.navigation:RacecarNavigationEnv",
                data_only=True,
            ),
            EnvSpec(
                id="CrossFormer/Kuka-PickPlace-v0",
                embodiment="Kuka",
                task="put the red block in the bin",
                modality=LANGUAGE,
                paper_trials=10,
                metric=SUCCESS,
                max_episode_steps=80,
                entry_point=f"{_KUKA}.pick_place:KukaPickPlaceEnv",
                data_only=True,
            ),
            EnvSpec(
                id="CrossFormer/XArm-MoveNear-v0",
                embodiment="xArm6",
                task="move the coke can near the green apple",
                modality=LANGUAGE,
                paper_trials=10,
                metric=SUCCESS,
                max_episode_steps=50,
                entry_point=f"{_XARM}.move_near:XArmMoveNearEnv",
                data_only=True,
            ),
        )
    }
)

# Headroom targets on the extended protocol (docs/DESIGN.md section 8): every evaluated row's
# expert scores at least EXPERT_FLOOR and random at most RANDOM_CEILING; the blind policies
# (``replay``, ``mean-action``) stay under BLIND_CEILING by metric (navigation's metric gives
# partial credit for driving part of the way). Go1's normalised reward has no targets: standing
# still earns about 0.3 there, and the blind scores are reported.
EXPERT_FLOOR = 0.95
RANDOM_CEILING = 0.05
BLIND_CEILING = MappingProxyType({SUCCESS: 0.15, SUBGOAL_FRACTION: 0.25})

# Embodiments left out of the paper's best-prior-method average (no prior imitation method).
EXCLUDED_FROM_BEST_PRIOR_AVERAGE = ("Go1",)


def env_spec(env_id: str) -> EnvSpec:
    """The spec row for ``env_id`` (with or without the ``crossformer_bench:`` prefix)."""
    env_id = env_id.removeprefix("crossformer_bench:")
    try:
        return ENVS[env_id]
    except KeyError:
        valid = "\n  ".join(ENVS)
        raise KeyError(f"unknown env id {env_id!r}; valid ids:\n  {valid}") from None


def registered_env_ids() -> list[str]:
    """Ids of the envs that are built (have an entry point), in table order."""
    return [s.id for s in ENVS.values() if s.registered]


def env_families() -> dict[str, list[str]]:
    """The built env ids by family (the envs package their entry point lives in), table order."""
    families: dict[str, list[str]] = {}
    for s in ENVS.values():
        if s.registered:
            family = s.entry_point.split(":")[0].rsplit(".", 1)[0].rsplit(".", 1)[-1]
            families.setdefault(family, []).append(s.id)
    return families


def paper_env_specs() -> list[EnvSpec]:
    """The rows of the paper's evaluation table (built or not), in table order."""
    return [s for s in ENVS.values() if not s.data_only and not s.headroom]


def paper_coverage(env_ids: Collection[str], exclude: Collection[str] = ()) -> tuple[int, int]:
    """How many of the paper's rows (outside embodiments ``exclude``) ``env_ids`` holds, and how
    many there are: an average over part of the table does not compare with a full one."""
    rows = [s for s in paper_env_specs() if s.embodiment not in exclude]
    return sum(s.id in env_ids for s in rows), len(rows)


# Named suites of evaluated rows: the paper's table, the rows added beside it, both, and each
# evaluated embodiment's rows (lower case: ``go1`` is the paper's Go1 row and the robust one).
_BASE_SUITES = {
    "paper": "the paper's evaluation table",
    "headroom": "the harder rows the benchmark adds beside the paper's",
    "all": "every evaluated row: the paper's and the added ones",
}
SUITES = MappingProxyType(
    {
        **_BASE_SUITES,
        **{
            e.lower(): f"every evaluated {e} row"
            for e in dict.fromkeys(s.embodiment for s in ENVS.values() if not s.data_only)
        },
    }
)


def suite_env_specs(name: str) -> list[EnvSpec]:
    """The rows (built or not) of the suite ``name``, in table order."""
    if name not in SUITES:
        raise KeyError(f"unknown suite {name!r}; suites: {', '.join(SUITES)}")
    if name not in _BASE_SUITES:
        return [s for s in ENVS.values() if not s.data_only and s.embodiment.lower() == name]
    return [
        s
        for s in ENVS.values()
        if not s.data_only and (name == "all" or s.headroom == (name == "headroom"))
    ]
