"""Training places for navigation: seeded procedural corridors that no evaluation visits.

The paper trains on GNM (many robots, many places) and evaluates where the data never went, as
ViNT and GNM do. The nav datasets are therefore recorded on layouts drawn here, never on an
env's evaluation locations (``layouts.py``): a ``LayoutFamily`` names a skill and the ranges of
its corridors, and ``training_layouts`` draws each family's layouts from a seed, redrawing any
that fails the geometric checks (walls that cross, a route that leaves the corridor or grazes an
obstacle, a layout wider than its slot in the arena). Their looks (wall colours, textures,
posters) come from ``TRAINING_PALETTE``, one look seed per layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crossformer_bench.envs.nav.arena import END_MARGIN, WALL_THICKNESS, extended
from crossformer_bench.envs.nav.layouts import (
    EVALUATION_LOCATIONS,
    SPACING,
    Location,
    Obstacle,
    rounded,
)

SKILLS = ("cornering", "sharp cornering", "obstacle avoidance")
ROUTE_END = 1.0  # m: a route stops this short of its corridor's end, as the evaluation's do
MAX_TRIES = 200  # redraws of one layout before the family's ranges are declared infeasible


@dataclass(frozen=True)
class LayoutFamily:
    """``count`` layouts of one ``skill`` (``SKILLS``), ``width`` (m) drawn in a range.

    ``turn_radius`` rounds the route's corners on arcs (car-like robots); ``robot_radius`` is the
    clearance the route keeps from walls and obstacles.
    """

    skill: str
    count: int = 24
    width: tuple[float, float] = (1.6, 2.2)
    wall_height: float = 1.2
    turn_radius: float | None = None
    robot_radius: float = 0.2

    def __post_init__(self):
        if self.skill not in SKILLS:
            raise ValueError(f"skill must be one of {SKILLS}, got {self.skill!r}")
        if self.count < 1 or not 0 < self.width[0] <= self.width[1]:
            raise ValueError(f"bad layout family {self!r}")


def _polyline(start_heading: float, runs: list[float], turns: list[float]) -> np.ndarray:
    """Points from the origin: ``runs[0]`` ahead, then turn ``turns[k]`` (rad, + left) and run
    ``runs[k + 1]``."""
    pts, heading = [np.zeros(2)], start_heading
    for k, run in enumerate(runs):
        if k:
            heading += turns[k - 1]
        pts.append(pts[-1] + run * np.array([math.cos(heading), math.sin(heading)]))
    return np.asarray(pts)


def _cornering(rng: np.random.Generator) -> tuple[np.ndarray, list]:
    n = int(rng.integers(1, 3))
    turns = [float(rng.choice([-1, 1]) * math.radians(rng.uniform(45, 95))) for _ in range(n)]
    runs = [rng.uniform(6, 12), *(rng.uniform(6, 10) for _ in range(n))]
    return _polyline(0.0, runs, turns), []


def _sharp_cornering(rng: np.random.Generator, width: float) -> tuple[np.ndarray, list]:
    kind = rng.choice(["hairpin", "zig-zag", "sharp turn"])
    s = float(rng.choice([-1, 1]))
    if kind == "hairpin":  # out, a short link across, back beside the way out behind a wall
        out = rng.uniform(8, 12)
        link = rng.uniform(max(2.2, width + 0.7), 3.0)
        runs, turns = [out, link, rng.uniform(6, out - 1)], [s * math.pi / 2] * 2
    elif kind == "zig-zag":
        a, b = (math.radians(rng.uniform(120, 140)) for _ in range(2))
        runs, turns = [rng.uniform(7, 10), rng.uniform(5, 7), rng.uniform(6, 10)], [s * a, -s * b]
    else:
        runs, turns = (
            [rng.uniform(7, 10), rng.uniform(6, 10)],
            [s * math.radians(rng.uniform(120, 140))],
        )
    return _polyline(0.0, runs, turns), []


def _obstacle_avoidance(rng: np.random.Generator, width: float) -> tuple[np.ndarray, list]:
    """A gently bending corridor with two to four obstacles, each on one side of the middle."""
    while True:
        corridor, obstacles = _obstacles_once(rng, width)
        if len(obstacles) >= 2:
            return corridor, obstacles


def _obstacles_once(rng: np.random.Generator, width: float) -> tuple[np.ndarray, list]:
    n_seg = int(rng.integers(1, 4))
    total = rng.uniform(18, 26)
    runs = list(total * rng.dirichlet(np.full(n_seg, 4.0)))
    turns = [float(rng.choice([-1, 1]) * math.radians(rng.uniform(10, 35))) for _ in runs[1:]]
    corridor = _polyline(0.0, runs, turns)
    bends = np.cumsum(runs)[:-1]
    obstacles, s = [], rng.uniform(3.0, 5.0)
    while s < total - 3.5 and len(obstacles) < 4:
        if np.all(np.abs(bends - s) > 3.5):
            side = float(rng.choice([-1, 1]))
            obstacles.append((s, side * rng.uniform(0.15, 0.25) * width, _obstacle_shape(rng)))
            s += rng.uniform(4.5, 6.5)
        else:
            s += 0.5
    return corridor, obstacles


def _obstacle_shape(rng: np.random.Generator) -> dict:
    rgba = (*(float(c) for c in rng.uniform(0.05, 0.95, 3)), 1.0)
    if rng.random() < 0.5:
        size = (rng.uniform(0.15, 0.32), rng.uniform(0.15, 0.32), rng.uniform(0.25, 0.5))
        return dict(
            kind="box",
            size=tuple(float(v) for v in size),
            yaw=float(rng.uniform(-1.5, 1.5)),
            rgba=rgba,
        )
    size = (rng.uniform(0.15, 0.3), rng.uniform(0.3, 0.5))
    return dict(kind="cylinder", size=tuple(float(v) for v in size), rgba=rgba)


def _footprint(ob: Obstacle) -> float:
    """The radius of the disc that covers the obstacle seen from above."""
    return math.hypot(ob.size[0], ob.size[1]) if ob.kind == "box" else ob.size[0]


def along(corridor: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc lengths ``s`` along ``corridor`` and the left normals of their segments."""
    seg = np.diff(corridor, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    ends = np.cumsum(lengths)
    k = np.minimum(np.searchsorted(ends, s, side="right"), len(seg) - 1)
    start = ends[k] - lengths[k]
    u = seg[k] / lengths[k, None]
    return corridor[k] + (s - start)[:, None] * u, np.stack([-u[:, 1], u[:, 0]], axis=1)


def _weaving_route(corridor: np.ndarray, placed: list, width: float) -> np.ndarray:
    """The route along the corridor that passes each obstacle on its far side."""
    length = float(np.linalg.norm(np.diff(corridor, axis=0), axis=1).sum())
    s = np.arange(0.0, length - ROUTE_END, 0.5)
    s = np.r_[s, length - ROUTE_END]
    offset = np.zeros_like(s)
    for s_k, lateral, _ in placed:
        target = -math.copysign(0.22 * width, lateral)
        ramp = np.clip(1.0 - (np.abs(s - s_k) - 1.0) / 2.0, 0.0, 1.0)  # 1 within +-1 m, 0 past 3 m
        offset += target * ramp
    points, normals = along(corridor, s)
    return points + offset[:, None] * normals


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points ``p`` (N, 2) to the segment a-b."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _polyline_distance(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    return np.min(
        [_segment_distance(p, a, b) for a, b in zip(line[:-1], line[1:], strict=True)], axis=0
    )


def clearance(loc: Location, point: np.ndarray) -> float:
    """How far ``point`` (location coordinates) stays from ``loc``'s walls and obstacles: the
    corridor's half width less its distance to the centre line (a lower bound at the corners),
    and its distance to each obstacle's footprint."""
    p = np.asarray([point], dtype=float)
    wall = loc.width / 2 - _polyline_distance(p, np.asarray(loc.corridor))[0]
    obstacles = [np.linalg.norm(p[0] - ob.pos) - _footprint(ob) for ob in loc.obstacles]
    return float(min([wall, *obstacles]))


def _dense(a: np.ndarray, b: np.ndarray, step: float = 0.1) -> np.ndarray:
    n = max(2, int(np.linalg.norm(b - a) / step) + 1)
    return a + np.linspace(0, 1, n)[:, None] * (b - a)


def _resampled(path: np.ndarray, n: int = 200) -> tuple[np.ndarray, float]:
    path = np.asarray(path, dtype=float)
    path = path - path[0]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    t = np.linspace(0.0, s[-1], n)
    return np.c_[np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])], float(s[-1])


def same_place(a: np.ndarray, b: np.ndarray) -> bool:
    """Two routes (or a recorded map's node positions) trace the same place: from the same start,
    the same length within 1.5 m and within 1 m of each other on average."""
    (pa, la), (pb, lb) = _resampled(a), _resampled(b)
    return abs(la - lb) < 1.5 and float(np.linalg.norm(pa - pb, axis=1).mean()) < 1.0


def check_layout(loc: Location, robot_radius: float) -> str | None:
    """Why ``loc`` cannot be built, driven or trained on, or None: walls of two non-adjacent
    stretches of the corridor closer than a wall's thickness, a route that leaves the corridor's
    clear middle, an obstacle the route grazes or that pokes through a wall, a layout outside its
    slot, or a route that traces an evaluation location's."""
    for other in EVALUATION_LOCATIONS:
        if same_place(loc.route, other.route):
            return f"its route traces the evaluation location {other.name!r}"
    centre = extended(np.asarray(loc.corridor, dtype=float), END_MARGIN)
    clear = loc.width + 2 * WALL_THICKNESS + 0.2
    segs = list(zip(centre[:-1], centre[1:], strict=True))
    for i in range(len(segs)):
        for j in range(i + 2, len(segs)):
            if _segment_distance(_dense(*segs[i]), *segs[j]).min() < clear:
                return f"corridor stretches {i} and {j} closer than {clear:.2f} m"
    pts = np.vstack([np.asarray(loc.corridor), np.asarray(loc.route)])
    if np.abs(pts[:, 0]).max() > SPACING / 2 - loc.width - END_MARGIN:
        return "wider than its slot in the arena"
    way = np.asarray(loc.route, dtype=float)
    route = np.vstack([_dense(a, b, 0.05) for a, b in zip(way[:-1], way[1:], strict=True)])
    if _polyline_distance(route, np.asarray(loc.corridor)).max() > loc.width / 2 - robot_radius:
        return "the route leaves the corridor's clear middle"
    for k, ob in enumerate(loc.obstacles):
        r = _footprint(ob)
        if np.linalg.norm(route - ob.pos, axis=1).min() < r + robot_radius + 0.1:
            return f"the route grazes obstacle {k}"
        if (
            _polyline_distance(np.asarray([ob.pos]), np.asarray(loc.corridor))[0] + r
            > loc.width / 2 - 0.05
        ):
            return f"obstacle {k} pokes through a wall"
    return None


def _draw(family: LayoutFamily, rng: np.random.Generator, name: str) -> Location:
    width = float(rng.uniform(*family.width))
    if family.skill == "cornering":
        corridor, placed = _cornering(rng)
    elif family.skill == "sharp cornering":
        corridor, placed = _sharp_cornering(rng, width)
    else:
        corridor, placed = _obstacle_avoidance(rng, width)
    if placed:
        route = _weaving_route(corridor, placed, width)
    else:  # the centre line, stopping short of the end wall
        route = corridor.copy()
        last = route[-1] - route[-2]
        route[-1] -= ROUTE_END * last / np.linalg.norm(last)
    route_t = tuple((round(float(x), 4), round(float(y), 4)) for x, y in route)
    if family.turn_radius:
        route_t = rounded(route_t, family.turn_radius)
    obstacles = []
    for s_k, lateral, shape in placed:
        (p,), (n,) = along(corridor, np.array([s_k]))
        pos = p + lateral * n
        obstacles.append(Obstacle((round(float(pos[0]), 4), round(float(pos[1]), 4)), **shape))
    return Location(
        name,
        tuple((round(float(x), 4), round(float(y), 4)) for x, y in corridor),
        round(width, 3),
        route=route_t,
        obstacles=tuple(obstacles),
        wall_height=family.wall_height,
        look=int(rng.integers(2**31)),
        palette="training",
    )


def training_layouts(families: tuple[LayoutFamily, ...], seed: int) -> tuple[Location, ...]:
    """Every family's layouts, named ``"training <skill> NN"``, drawn from ``seed``."""
    out = []
    for f, family in enumerate(families):
        rng = np.random.default_rng([seed, f])
        for j in range(family.count):
            name = f"training {family.skill} {j:02d}"
            for _ in range(MAX_TRIES):
                loc = _draw(family, rng, name)
                if check_layout(loc, family.robot_radius) is None:
                    out.append(loc)
                    break
            else:
                raise RuntimeError(f"{family!r}: no valid layout in {MAX_TRIES} draws")
    return tuple(out)
