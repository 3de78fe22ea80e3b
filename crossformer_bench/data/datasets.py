"""The sim datasets, derived from the spec: one per trainable embodiment, over all its envs.

Every embodiment of ``spec.EMBODIMENTS`` that names the paper dataset it stands in for and is not
zero-shot gives a dataset recorded from every built env of that embodiment (evaluated or
data-only), with the experts' noise. A new env joins its embodiment's dataset, and a new
embodiment its own dataset, with no change here beyond the spec rows. A row that names its own
``dataset`` (the robust Go1 row) gets a dataset of its own, standing in for the same paper
dataset as its embodiment's.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from crossformer_bench import spec

# Episodes per dataset in the default recipe (``generate --mixture crossformer_paper``), and a
# per-dataset episode cap on steps where the env's own limit is far longer than a demonstration
# needs (Go1 runs 25 minutes in evaluation; a demonstration walks 20 s).
DEFAULT_EPISODES = MappingProxyType(
    {
        "widowx_sim": 400,
        "franka_sim": 160,
        "aloha_sim": 100,
        "locobot_sim": 144,
        "go1_sim": 100,
        "go1_robust_sim": 100,
    }
)
FALLBACK_EPISODES = 120
EPISODE_STEPS = MappingProxyType({"Go1": 400})
# Env arguments the generators pass, by env id: the stand-in arms draw their object (and so the
# instruction) per episode, for language diversity in the data; evaluation keeps the spec's task.
# (Navigation envs are also made with ``layouts="training"``: see ``generate.env_kwargs``.)
GENERATOR_ENV_KWARGS = MappingProxyType(
    {
        "CrossFormer/Kuka-PickPlace-v0": {"random_task": True},
        "CrossFormer/XArm-MoveNear-v0": {"random_task": True},
    }
)
DEFAULT_NOISE = 0.1
# Stored image resolution: enough to train on at CPU scale (docs/DESIGN.md section 9).
IMAGE_SIZE = 64


@dataclass(frozen=True)
class DatasetSpec:
    """A sim dataset: the embodiment, the env ids it records, the paper dataset it stands in for."""

    name: str
    embodiment: str
    env_ids: tuple[str, ...]
    paper_dataset: str
    episodes: int
    max_steps: int | None = None

    @property
    def head(self) -> str:
        return spec.EMBODIMENTS[self.embodiment].head

    @property
    def proprio(self) -> str | None:
        return spec.EMBODIMENTS[self.embodiment].proprio

    @property
    def control_hz(self) -> float:
        return spec.EMBODIMENTS[self.embodiment].control_hz


def dataset_name(embodiment: str) -> str:
    """The name of ``embodiment``'s own dataset."""
    return f"{embodiment.lower()}_sim"


def row_dataset(row: spec.EnvSpec) -> str:
    """The dataset a spec row's data goes to (and whose statistics a policy uses on it)."""
    return row.dataset or dataset_name(row.embodiment)


def _build() -> dict[str, DatasetSpec]:
    out = {}
    for emb in spec.EMBODIMENTS.values():
        if emb.zero_shot or not emb.paper_dataset:
            continue
        rows = [s for s in spec.ENVS.values() if s.embodiment == emb.name and s.registered]
        for name in dict.fromkeys(row_dataset(s) for s in rows):
            out[name] = DatasetSpec(
                name,
                emb.name,
                tuple(s.id for s in rows if row_dataset(s) == name),
                emb.paper_dataset,
                DEFAULT_EPISODES.get(name, FALLBACK_EPISODES),
                EPISODE_STEPS.get(emb.name),
            )
    return out


DATASETS: MappingProxyType[str, DatasetSpec] = MappingProxyType(_build())


def get_dataset(name: str) -> DatasetSpec:
    """The dataset ``name``; an unknown name lists the valid ones, and a zero-shot embodiment
    says why it has none."""
    if name in DATASETS:
        return DATASETS[name]
    zero_shot = [dataset_name(e.name) for e in spec.EMBODIMENTS.values() if e.zero_shot]
    if name in zero_shot:
        raise ValueError(
            f"{name!r}: this embodiment is zero-shot (as the Tello in the paper): no training data "
            "is generated for it"
        )
    raise ValueError(f"unknown dataset {name!r}; valid datasets: {', '.join(DATASETS)}")
