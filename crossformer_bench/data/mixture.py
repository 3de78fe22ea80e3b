"""Named mixtures of the sim datasets with sampling weights, after the paper's data mixture.

``PAPER_MIXTURE`` is the paper's table (appendix A) as data. The ``crossformer_paper`` mixture
gives each sim dataset the weight of the paper dataset it stands in for (split evenly when several
sim datasets stand in for one, e.g. the ground robots for GNM), renormalised over the paper
datasets that have a stand-in; ``describe`` says what stands in for what and what is missing.
Zero-shot embodiments never enter a mixture.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from types import MappingProxyType

from crossformer_bench.data.datasets import DATASETS

# The paper's training mixture (appendix A, table "CrossFormer Dataset Mixture"), in percent.
PAPER_MIXTURE = MappingProxyType(
    {
        "Fractal": 17.0,
        "Kuka": 2.2,
        "BC-Z": 2.2,
        "Stanford Hydra Dataset": 0.015,
        "Language Table": 1.5,
        "Taco Play": 1.2,
        "Furniture Bench Dataset": 0.83,
        "UTAustin Mutex": 0.76,
        "Austin Sailor Dataset": 0.74,
        "Roboturk": 0.79,
        "Toto": 0.68,
        "Austin Sirius Dataset": 0.59,
        "Berkeley Autolab UR5": 0.41,
        "IAMLab CMU Pickup Insert": 0.31,
        "Viola": 0.32,
        "Berkeley Fanuc Manipulation": 0.26,
        "NYU Franka Play Dataset": 0.28,
        "Jaco Play": 1.6,
        "Berkeley Cable Routing": 0.089,
        "Austin Buds Dataset": 0.072,
        "CMU Stretch": 0.053,
        "DLR EDAN Shared Control": 0.019,
        "DROID": 0.022,
        "Bridge": 17.0,
        "GNM": 17.0,
        "ALOHA-multi-task": 17.0,
        "Go1-walk": 8.5,
        "Franka-tabletop": 8.5,
    }
)


@dataclass(frozen=True)
class Mixture:
    """Sampling weights (summing to 1) over sim dataset names; ``env_ids``, when set, keeps only
    the episodes those envs recorded (a per-task policy, as ACT trains one)."""

    name: str
    weights: MappingProxyType
    env_ids: frozenset[str] | None = None

    def __post_init__(self):
        total = sum(self.weights.values())
        if not self.weights or abs(total - 1.0) > 1e-9:
            raise ValueError(f"mixture {self.name!r}: weights must sum to 1, got {total}")

    def restricted(self, names) -> Mixture:
        """The mixture over those of its datasets in ``names``, renormalised."""
        kept = {k: v for k, v in self.weights.items() if k in set(names)}
        if not kept:
            raise ValueError(f"mixture {self.name!r}: none of its datasets among {sorted(names)}")
        total = sum(kept.values())
        weights = MappingProxyType({k: v / total for k, v in kept.items()})
        return Mixture(self.name, weights, self.env_ids)


def paper_mixture(datasets=None) -> Mixture:
    """``crossformer_paper``: the paper's weights carried to the sim datasets that stand in."""
    datasets = DATASETS if datasets is None else datasets
    by_paper = defaultdict(list)
    for ds in datasets.values():
        if ds.paper_dataset not in PAPER_MIXTURE:
            raise ValueError(
                f"{ds.name}: stands in for {ds.paper_dataset!r}, not in the paper's mix"
            )
        by_paper[ds.paper_dataset].append(ds.name)
    raw = {
        name: PAPER_MIXTURE[paper] / len(names)
        for paper, names in by_paper.items()
        for name in names
    }
    total = sum(raw.values())
    return Mixture("crossformer_paper", MappingProxyType({k: v / total for k, v in raw.items()}))


def uniform_mixture(datasets=None) -> Mixture:
    datasets = DATASETS if datasets is None else datasets
    return Mixture("uniform", MappingProxyType({k: 1.0 / len(datasets) for k in datasets}))


def scaled_mixture(name: str, datasets=None) -> Mixture:
    """``scaled:widowx_sim=3,franka_sim=3``: the paper's weights, the named datasets' multiplied."""
    datasets = DATASETS if datasets is None else datasets
    factors = {}
    for item in name.removeprefix("scaled:").split(","):
        ds, sep, factor = item.partition("=")
        if not sep or ds not in datasets:
            raise ValueError(
                f"mixture {name!r}: {item!r} is not <dataset>=<factor> with <dataset> one of "
                f"{', '.join(datasets)}"
            )
        try:
            factors[ds] = float(factor)
        except ValueError:
            factors[ds] = math.nan
        if not (math.isfinite(factors[ds]) and factors[ds] > 0):
            raise ValueError(f"mixture {name!r}: the factor of {ds} must be a positive number")
    raw = {k: v * factors.get(k, 1.0) for k, v in paper_mixture(datasets).weights.items()}
    total = sum(raw.values())
    return Mixture(name, MappingProxyType({k: v / total for k, v in raw.items()}))


def get_mixture(name: str, datasets=None) -> Mixture:
    """``crossformer_paper``, ``uniform``, ``single:<dataset>`` (one dataset, the paper's
    single-robot baseline), ``head:<head>[,<head>...]`` (the paper's weights over the datasets
    of those action heads: ``head:single_arm`` is the single-arm data an Octo-like policy trains
    on, ``head:nav`` the GNM stand-ins of the navigation single-robot baseline,
    ``head:single_arm,nav`` the aligned-action policy's), ``task:<env id>[,<env id>...]``
    (only the episodes those envs recorded, from the datasets that hold them, at the paper's
    weights: ``task:CrossFormer/ALOHA-Uncap-v0`` is the Uncap demos alone), or
    ``scaled:<dataset>=<factor>[,...]`` (the paper's weights with those datasets' multiplied by
    the factors, renormalised: a later stage of training that gives some embodiments more of the
    batches without dropping the others)."""
    datasets = DATASETS if datasets is None else datasets
    if name == "crossformer_paper":
        return paper_mixture(datasets)
    if name == "uniform":
        return uniform_mixture(datasets)
    if name.startswith("head:"):
        wanted = name.removeprefix("head:").split(",")
        heads = sorted({ds.head for ds in datasets.values()})
        for head in wanted:
            if head not in heads:
                raise ValueError(f"mixture {name!r}: no dataset of head {head!r}; heads: {heads}")
        names = [n for n, ds in datasets.items() if ds.head in wanted]
        restricted = paper_mixture(datasets).restricted(names)
        return Mixture(name, restricted.weights)
    if name.startswith("task:"):
        wanted = name.removeprefix("task:").split(",")
        owner = {e: n for n, ds in datasets.items() for e in ds.env_ids}
        unknown = [e for e in wanted if e not in owner]
        if unknown:
            raise ValueError(
                f"mixture {name!r}: no dataset records {', '.join(unknown)}; recorded env ids: "
                f"{', '.join(sorted(owner))}"
            )
        restricted = paper_mixture(datasets).restricted({owner[e] for e in wanted})
        return Mixture(name, restricted.weights, frozenset(wanted))
    if name.startswith("scaled:"):
        return scaled_mixture(name, datasets)
    if name.startswith("single:"):
        ds = name.removeprefix("single:")
        if ds not in datasets:
            raise ValueError(
                f"unknown dataset {ds!r} in mixture {name!r}; valid: {', '.join(datasets)}"
            )
        return Mixture(name, MappingProxyType({ds: 1.0}))
    raise ValueError(
        f"unknown mixture {name!r}; valid: crossformer_paper, uniform, head:<head>, "
        f"task:<env id>, scaled:<dataset>=<factor>, single:<dataset> with <dataset> one of "
        f"{', '.join(datasets)}"
    )


def describe(
    mixture: Mixture, datasets=None
) -> tuple[list[tuple[str, str, str, float, float]], list[str]]:
    """Rows (sim dataset, embodiment, paper dataset, paper weight %, sim weight %) and the paper
    datasets with no stand-in."""
    datasets = DATASETS if datasets is None else datasets
    rows = [
        (
            name,
            datasets[name].embodiment,
            datasets[name].paper_dataset,
            PAPER_MIXTURE.get(datasets[name].paper_dataset, 0.0),
            100.0 * w,
        )
        for name, w in mixture.weights.items()
    ]
    present = {datasets[n].paper_dataset for n in mixture.weights}
    missing = [p for p in PAPER_MIXTURE if p not in present]
    return rows, missing
