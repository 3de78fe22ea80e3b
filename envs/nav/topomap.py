"""The topological map of the navigation loop (ViNT): nodes, graph search, localisation, scoring.

A map is recorded by an expert traversal: a node every ``spacing`` metres of travel, holding the
egocentric image seen there and the pose it was taken from; consecutive nodes are joined by edges
weighted by the distance between them. At every step a ``Localizer`` names the closest node, the
shortest path to the goal node is searched on the graph, and the next node on it is the subgoal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from crossformer_bench.envs.base import angle_wrap


@dataclass
class TopologicalMap:
    """Nodes (``poses`` (N, 3) of x, y, yaw and ``images`` (N, H, W, 3)) and their graph."""

    poses: np.ndarray
    images: np.ndarray
    edges: tuple[tuple[int, int], ...] = ()

    def __post_init__(self):
        if len(self.poses) < 2 or len(self.poses) != len(self.images):
            raise ValueError(
                f"a topological map needs >= 2 nodes with one image each, got {len(self.poses)} "
                f"poses and {len(self.images)} images"
            )
        if not self.edges:
            self.edges = tuple((i, i + 1) for i in range(len(self.poses) - 1))
        n = len(self.poses)
        i, j = np.array(self.edges).T
        w = np.linalg.norm(self.poses[i, :2] - self.poses[j, :2], axis=1) + 1e-6
        self._graph = csr_matrix((np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n, n))
        self._paths: dict[int, np.ndarray] = {}
        self._walks: dict[tuple[int, int], tuple[int, ...]] = {}

    @property
    def goal(self) -> int:
        """The goal node: the end of the recorded traversal."""
        return len(self.poses) - 1

    def __len__(self) -> int:
        return len(self.poses)

    def shortest_path(self, start: int, goal: int | None = None) -> list[int]:
        """Node indices of the shortest path on the graph from ``start`` to ``goal`` (inclusive).
        Each path is walked once and kept: the nav loop asks for a few every step."""
        return list(self._path(start, goal))

    def _path(self, start: int, goal: int | None) -> tuple[int, ...]:
        key = (int(start), self.goal if goal is None else goal)
        if key not in self._walks:
            self._walks[key] = tuple(self._walk(*key))
        return self._walks[key]

    def _walk(self, start: int, goal: int) -> list[int]:
        if goal not in self._paths:
            _, pred = dijkstra(self._graph, indices=goal, return_predecessors=True)
            self._paths[goal] = pred
        pred = self._paths[goal]
        path = [int(start)]
        while path[-1] != goal:
            nxt = int(pred[path[-1]])
            if nxt < 0:
                raise ValueError(f"node {start} is not connected to the goal node {goal}")
            path.append(nxt)
        return path

    def hops(self, start: int, goal: int | None = None) -> int:
        """How many subgoals lie between ``start`` and ``goal`` on the shortest path."""
        return len(self._path(start, goal)) - 1

    def subgoal(self, closest: int) -> int:
        """The most immediate subgoal on the path from ``closest`` to the goal."""
        path = self._path(closest, None)
        return path[1] if len(path) > 1 else path[0]


class Localizer(Protocol):
    """Names the node of ``topomap`` closest to the robot.

    ``image`` is the current ``image_nav`` observation and ``pose`` the robot's true (x, y, yaw):
    a learned localizer (a temporal-distance network, as in ViNT) uses only the image, the ground
    truth only the pose. ``previous`` is the last answer (None at the start of an episode).
    """

    def localize(
        self, image: np.ndarray, pose: np.ndarray, topomap: TopologicalMap, previous: int | None
    ) -> int: ...


class GroundTruthLocalizer:
    """The nearest node by position (plus ``yaw_weight`` metres per radian of heading difference),
    searched within ``back`` nodes behind and ``ahead`` nodes ahead of the previous answer, as ViNT
    searches a window around its last node; the first answer searches the whole map."""

    def __init__(self, back: int = 3, ahead: int = 6, yaw_weight: float = 0.15):
        self.back, self.ahead, self.yaw_weight = back, ahead, yaw_weight

    def localize(
        self, image: np.ndarray, pose: np.ndarray, topomap: TopologicalMap, previous: int | None
    ) -> int:
        lo, hi = 0, len(topomap)
        if previous is not None:
            lo, hi = max(0, previous - self.back), min(len(topomap), previous + self.ahead + 1)
        nodes = topomap.poses[lo:hi]
        dist = np.linalg.norm(nodes[:, :2] - pose[:2], axis=1)
        dyaw = np.abs([angle_wrap(float(y - pose[2])) for y in nodes[:, 2]])
        return lo + int(np.argmin(dist + self.yaw_weight * dyaw))


def subgoal_fraction(topomap: TopologicalMap, start: int, final: int) -> float:
    """The paper's navigation metric: the share of the subgoals between the start node and the
    goal that were reached, counted from the final closest node (0 when no progress was made)."""
    total = topomap.hops(start)
    if total == 0:
        return 1.0
    return float(np.clip(1.0 - topomap.hops(final) / total, 0.0, 1.0))
