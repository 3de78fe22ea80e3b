"""The navigation locations as data: corridors, obstacles and the route an expert traverses.

A location is a corridor (a centre polyline and a width; walls are built on both sides and across
both ends), obstacles in it, and the ``route``: the polyline the expert follows from the start to
the goal, which records the topological map. Every env's locations are laid out in one MuJoCo
model, ``SPACING`` metres apart, so an episode only moves the robot (no recompile per seed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SPACING = 80.0  # m between the origins of two locations in one model


@dataclass(frozen=True)
class Obstacle:
    """A box (``kind="box"``, half sizes ``size``) or an upright cylinder (``size=(r, half h)``)
    standing on the floor at ``pos`` (x, y) with ``yaw``; ``rgba`` its colour."""

    pos: tuple[float, float]
    size: tuple[float, ...]
    kind: str = "box"
    yaw: float = 0.0
    rgba: tuple[float, float, float, float] = (0.6, 0.3, 0.2, 1.0)


@dataclass(frozen=True)
class Location:
    """One location: ``corridor`` centre polyline (m), ``width``, ``obstacles``, ``route``; the
    evaluation's are written out here, the training layouts drawn by ``procedural.py``."""

    name: str
    corridor: tuple[tuple[float, float], ...]
    width: float
    route: tuple[tuple[float, float], ...]
    obstacles: tuple[Obstacle, ...] = ()
    wall_height: float = 1.2
    look: int | None = None  # seeds the walls' colours and posters; None: by arena index
    palette: str = "evaluation"  # the arena's palette they are drawn from

    def points(self, origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corridor and route polylines in world coordinates, for a location at ``origin``."""
        return np.asarray(self.corridor) + origin, np.asarray(self.route) + origin


def _straight(length: float) -> tuple[tuple[float, float], ...]:
    return ((0.0, 0.0), (length, 0.0))


_CHAIR = (0.25, 0.25, 0.45)
_BIN = (0.22, 0.4)

LOCOBOT_LOCATIONS: dict[str, tuple[Location, ...]] = {
    "obstacle avoidance": (
        Location(
            "hallway with boxes",
            _straight(24.0),
            2.4,
            route=(
                (0.0, 0.0),
                (3.0, 0.0),
                (5.0, 0.6),
                (7.0, 0.6),
                (9.0, -0.6),
                (11.0, -0.6),
                (13.0, 0.0),
                (16.0, 0.0),
                (18.0, 0.65),
                (20.0, 0.65),
                (22.0, 0.0),
                (23.0, 0.0),
            ),
            obstacles=(
                Obstacle((6.0, -0.55), _CHAIR, rgba=(0.7, 0.2, 0.2, 1)),
                Obstacle((10.0, 0.55), _BIN, kind="cylinder", rgba=(0.2, 0.5, 0.8, 1)),
                Obstacle((19.0, -0.5), (0.35, 0.3, 0.5), yaw=0.4, rgba=(0.9, 0.7, 0.1, 1)),
            ),
        ),
        Location(
            "lobby with a bench and bins",
            ((0.0, 0.0), (12.0, 0.0), (22.0, 3.0)),
            2.8,
            route=(
                (0.0, 0.0),
                (2.5, 0.0),
                (4.5, -0.75),
                (6.5, -0.75),
                (8.5, 0.0),
                (12.0, 0.2),
                (14.5, 1.5),
                (17.0, 1.7),
                (19.0, 2.0),
                (21.0, 2.7),
            ),
            obstacles=(
                Obstacle((5.5, 0.55), (0.6, 0.45, 0.3), rgba=(0.4, 0.25, 0.15, 1)),
                Obstacle((15.3, 0.25), _BIN, kind="cylinder", rgba=(0.1, 0.6, 0.3, 1)),
                Obstacle((18.0, 2.6), _CHAIR, yaw=0.3, rgba=(0.6, 0.1, 0.5, 1)),
            ),
        ),
    ),
    "cornering": (
        Location(
            "office corridor, left turn",
            ((0.0, 0.0), (12.0, 0.0), (12.0, 12.0)),
            1.8,
            route=((0.0, 0.0), (12.0, 0.0), (12.0, 11.0)),
        ),
        Location(
            "lab corridor, right turn then left",
            ((0.0, 0.0), (9.0, 0.0), (9.0, -8.0), (16.0, -8.0)),
            1.8,
            route=((0.0, 0.0), (9.0, 0.0), (9.0, -8.0), (15.0, -8.0)),
        ),
    ),
    "sharp cornering": (
        Location(
            "hairpin corridor",
            ((0.0, 0.0), (11.0, 0.0), (11.0, 2.4), (0.0, 2.4)),
            1.5,
            route=((0.0, 0.0), (11.0, 0.0), (11.0, 2.4), (1.0, 2.4)),
        ),
        Location(
            "zig-zag corridor",
            ((0.0, 0.0), (9.0, 0.0), (3.0, 4.5), (12.0, 4.5)),
            1.5,
            route=((0.0, 0.0), (9.0, 0.0), (3.0, 4.5), (11.0, 4.5)),
        ),
    ),
}

TELLO_LOCATIONS: tuple[Location, ...] = (
    Location(
        "atrium, left turn",
        ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0)),
        2.6,
        route=((0.0, 0.0), (10.0, 0.0), (10.0, 9.0)),
        wall_height=2.6,
    ),
    Location(
        "hall, right turn",
        ((0.0, 0.0), (12.0, 0.0), (12.0, -9.0)),
        2.6,
        route=((0.0, 0.0), (12.0, 0.0), (12.0, -8.0)),
        wall_height=2.6,
    ),
    Location(
        "corridor, two turns",
        ((0.0, 0.0), (7.0, 0.0), (7.0, 7.0), (14.0, 7.0)),
        2.4,
        route=((0.0, 0.0), (7.0, 0.0), (7.0, 7.0), (13.0, 7.0)),
        wall_height=2.6,
    ),
)


def rounded(points: tuple[tuple[float, float], ...], radius: float, step: float = 0.25):
    """The polyline ``points`` with every corner replaced by a circular arc of ``radius`` (m)
    tangent to both segments, sampled about every ``step`` m: a route a car-like robot with a
    minimum turning radius below ``radius`` can follow."""
    p = np.asarray(points, dtype=float)
    out = [p[0]]
    for i in range(1, len(p) - 1):
        a, b = p[i - 1] - p[i], p[i + 1] - p[i]
        ua, ub = a / np.linalg.norm(a), b / np.linalg.norm(b)
        half = np.arccos(np.clip(ua @ ub, -1.0, 1.0)) / 2  # half the angle between the segments
        t = radius / np.tan(half)  # the arc's tangent points lie this far from the corner
        start, end = p[i] + t * ua, p[i] + t * ub
        bis = (ua + ub) / np.linalg.norm(ua + ub)
        centre = p[i] + bis * radius / np.sin(half)
        a0 = np.arctan2(*(start - centre)[::-1])
        a1 = np.arctan2(*(end - centre)[::-1])
        sweep = (a1 - a0 + np.pi) % (2 * np.pi) - np.pi
        n = max(2, int(np.ceil(abs(sweep) * radius / step)) + 1)
        for s in np.linspace(0.0, 1.0, n):
            ang = a0 + s * sweep
            out.append(centre + radius * np.array([np.cos(ang), np.sin(ang)]))
    out.append(p[-1])
    return tuple((round(float(x), 4), round(float(y), 4)) for x, y in out)


_ROCK = (0.35, 0.3)

# Husky (a GNM stand-in): outdoor-ish paths, 3.2 to 3.6 m wide between low hedges, with rocks
# and crates beside the track.
HUSKY_LOCATIONS: tuple[Location, ...] = (
    Location(
        "park path with rocks",
        ((0.0, 0.0), (14.0, 0.0), (24.0, 5.0)),
        3.6,
        route=(
            (0.0, 0.0),
            (3.5, 0.0),
            (5.5, 0.8),
            (8.0, 0.8),
            (10.0, 0.0),
            (14.0, 0.0),
            (18.0, 2.0),
            (23.0, 4.5),
        ),
        obstacles=(
            Obstacle((6.8, -0.75), _ROCK, kind="cylinder", rgba=(0.45, 0.43, 0.4, 1)),
            Obstacle((16.0, -0.3), (0.3, 0.3, 0.3), yaw=0.4, rgba=(0.55, 0.4, 0.2, 1)),
        ),
        wall_height=0.9,
    ),
    Location(
        "farm track, two bends",
        ((0.0, 0.0), (10.0, 0.0), (10.0, -9.0), (18.0, -9.0)),
        3.2,
        route=((0.0, 0.0), (10.0, 0.0), (10.0, -9.0), (17.0, -9.0)),
        obstacles=(
            Obstacle((5.0, 1.1), _ROCK, kind="cylinder", rgba=(0.4, 0.38, 0.36, 1)),
            Obstacle((14.0, -10.1), (0.3, 0.3, 0.3), yaw=0.7, rgba=(0.5, 0.35, 0.2, 1)),
        ),
        wall_height=0.9,
    ),
)

# MIT racecar (a GNM stand-in): 3 m wide track and corridor whose routes turn on 2 m arcs, more
# than twice the car's 0.92 m minimum turning radius.
RACECAR_TURN_RADIUS = 2.0
RACECAR_LOCATIONS: tuple[Location, ...] = (
    Location(
        "indoor track, left turn",
        ((0.0, 0.0), (14.0, 0.0), (14.0, 13.0)),
        3.0,
        route=rounded(((0.0, 0.0), (14.0, 0.0), (14.0, 12.0)), RACECAR_TURN_RADIUS),
        wall_height=0.6,
    ),
    Location(
        "basement corridor, S-bend",
        ((0.0, 0.0), (9.0, 0.0), (9.0, 9.0), (18.0, 9.0)),
        3.0,
        route=rounded(((0.0, 0.0), (9.0, 0.0), (9.0, 9.0), (17.0, 9.0)), RACECAR_TURN_RADIUS),
        wall_height=0.6,
    ),
)


# Every env's own locations: the places evaluation visits, which no dataset records.
EVALUATION_LOCATIONS: tuple[Location, ...] = (
    *(loc for locs in LOCOBOT_LOCATIONS.values() for loc in locs),
    *TELLO_LOCATIONS,
    *HUSKY_LOCATIONS,
    *RACECAR_LOCATIONS,
)
