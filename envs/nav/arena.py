"""Builds the navigation locations into one MuJoCo spec: textured floor, walls, posters, obstacles.

Images must be informative for goal-image navigation, so every wall segment gets its own colour and
texture and carries coloured posters at irregular spacing; a location's look is fixed by its index
(never by the episode seed), since its topological map is recorded once.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from crossformer_bench.envs.nav.layouts import SPACING, Location

WALL_THICKNESS = 0.1
END_MARGIN = 1.0  # the corridor's end walls stand this far beyond its polyline's ends (m)


@dataclass(frozen=True)
class Palette:
    """The ranges a location's look is drawn from: wall colours, builtin textures and their
    repeat, poster sizes and spacing (m)."""

    wall_colour: tuple[float, float] = (0.15, 0.95)
    textures: tuple[str, ...] = ("checker", "flat", "gradient")
    texrepeat: tuple[float, float] = (2.0, 1.0)
    poster_width: tuple[float, float] = (0.15, 0.45)
    poster_height: tuple[float, float] = (0.15, 0.4)
    poster_gap: tuple[float, float] = (0.8, 2.5)


# The evaluation locations' look (fixed by their index); the training layouts draw theirs from a
# wider palette, so a policy meets walls and posters at test time that it never trained on.
PALETTES = {
    "evaluation": Palette(),
    "training": Palette(
        wall_colour=(0.05, 1.0),
        textures=("checker", "flat", "gradient", "checker", "flat"),
        texrepeat=(1.0, 1.0),
        poster_width=(0.1, 0.6),
        poster_height=(0.1, 0.5),
        poster_gap=(0.6, 3.0),
    ),
}


def offset_polyline(points: np.ndarray, d: float) -> np.ndarray:
    """The polyline ``points`` offset by ``d`` to its left, with mitred joins."""
    p = np.asarray(points, dtype=float)
    seg = np.diff(p, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    normals = np.stack([-seg[:, 1], seg[:, 0]], axis=1)
    out = [p[0] + d * normals[0]]
    for i in range(1, len(p) - 1):
        n = normals[i - 1] + normals[i]
        n /= np.linalg.norm(n)
        out.append(p[i] + d * n / max(float(n @ normals[i]), 0.2))
    out.append(p[-1] + d * normals[-1])
    return np.asarray(out)


def extended(points: np.ndarray, margin: float) -> np.ndarray:
    """The polyline with its first and last segments extended by ``margin``."""
    p = np.array(points, dtype=float)
    for end, nxt in ((0, 1), (-1, -2)):
        u = p[end] - p[nxt]
        p[end] = p[end] + margin * u / np.linalg.norm(u)
    return p


def location_origin(index: int) -> np.ndarray:
    return np.array([SPACING * index, 0.0])


def add_materials(
    spec: mujoco.MjSpec, rng: np.random.Generator, n: int, prefix: str, palette: Palette
) -> list[str]:
    """``n`` wall materials, each with its own colours and builtin texture."""
    names = []
    textures = palette.textures
    for i in range(n):
        c1, c2 = rng.uniform(*palette.wall_colour, 3), rng.uniform(*palette.wall_colour, 3)
        builtin = textures[i % len(textures)].upper()
        tex = spec.add_texture(
            name=f"{prefix}tex{i}",
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            builtin=getattr(mujoco.mjtBuiltin, f"mjBUILTIN_{builtin}"),
            rgb1=c1,
            rgb2=c2,
            width=64,
            height=64,
            mark=mujoco.mjtMark.mjMARK_RANDOM,
            random=0.03,
            markrgb=rng.uniform(0, 1, 3),
        )
        mat = spec.add_material(
            name=f"{prefix}mat{i}", texrepeat=list(palette.texrepeat), texuniform=True
        )
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
        names.append(mat.name)
    return names


def _wall(body, name: str, a: np.ndarray, b: np.ndarray, height: float, material: str) -> None:
    mid, v = (a + b) / 2, b - a
    length = float(np.linalg.norm(v))
    if length < 1e-6:
        return
    yaw = float(np.arctan2(v[1], v[0]))
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[length / 2 + WALL_THICKNESS / 2, WALL_THICKNESS / 2, height / 2],
        pos=[mid[0], mid[1], height / 2],
        quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)],
        material=material,
    )


def _posters(body, name: str, a, b, side: float, rng, height: float, palette: Palette):
    """Coloured panels along the wall a->b, on its ``side`` (+1 left of a->b, -1 right)."""
    v = b - a
    length = float(np.linalg.norm(v))
    u = v / length
    n = side * np.array([-u[1], u[0]])
    yaw = float(np.arctan2(u[1], u[0]))
    s = rng.uniform(0.3, 1.5)
    k = 0
    while s < length - 0.3:
        w, h = rng.uniform(*palette.poster_width), rng.uniform(*palette.poster_height)
        z = rng.uniform(0.25, min(height, 1.6) - 0.2)
        p = a + s * u + n * (WALL_THICKNESS / 2 + 0.006)
        body.add_geom(
            name=f"{name}_poster{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[w / 2, 0.005, h / 2],
            pos=[p[0], p[1], z],
            quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)],
            rgba=[*rng.uniform(0.0, 1.0, 3), 1.0],
            contype=0,
            conaffinity=0,
        )
        s += rng.uniform(*palette.poster_gap)
        k += 1


def add_location(spec: mujoco.MjSpec, loc: Location, index: int) -> None:
    """Walls (both sides, both ends), posters and obstacles of ``loc`` at location ``index``;
    their look is drawn from ``loc.look`` (by default the index) and ``loc.palette``."""
    rng = np.random.default_rng(1000 + index if loc.look is None else loc.look)
    palette = PALETTES[loc.palette]
    origin = location_origin(index)
    prefix = f"loc{index}_"
    mats = add_materials(spec, rng, 6, prefix, palette)
    body = spec.worldbody.add_body(name=f"{prefix}walls", pos=[origin[0], origin[1], 0])
    centre = extended(np.asarray(loc.corridor), END_MARGIN)
    half = loc.width / 2 + WALL_THICKNESS / 2
    k = 0
    for side in (1.0, -1.0):
        line = offset_polyline(centre, side * half)
        for a, b in zip(line[:-1], line[1:], strict=True):
            name = f"{prefix}wall{k}"
            _wall(body, name, a, b, loc.wall_height, mats[k % len(mats)])
            _posters(body, name, a, b, -side, rng, loc.wall_height, palette)
            k += 1
    for end in (0, -1):
        left, right = offset_polyline(centre, half)[end], offset_polyline(centre, -half)[end]
        _wall(body, f"{prefix}end{k}", left, right, loc.wall_height, mats[k % len(mats)])
        k += 1
    for j, ob in enumerate(loc.obstacles):
        quat = [np.cos(ob.yaw / 2), 0, 0, np.sin(ob.yaw / 2)]
        if ob.kind == "box":
            geom = dict(
                type=mujoco.mjtGeom.mjGEOM_BOX, size=list(ob.size), pos=[*ob.pos, ob.size[2]]
            )
        elif ob.kind == "cylinder":
            geom = dict(
                type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[*ob.size, 0], pos=[*ob.pos, ob.size[1]]
            )
        else:
            raise ValueError(f"obstacle kind must be 'box' or 'cylinder', got {ob.kind!r}")
        body.add_geom(name=f"{prefix}obstacle{j}", quat=quat, rgba=list(ob.rgba), **geom)


def build_arena(locations: tuple[Location, ...], ceiling: bool = False) -> mujoco.MjSpec:
    """A spec with a textured floor, lights and every location laid out ``SPACING`` m apart."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.005
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # Stiff friction (elliptic cones, impratio): wheels and rotor-free contacts slip little.
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    # The near/far clip planes scale with the model extent, which spans every location.
    spec.stat.extent = 10.0
    spec.visual.map.znear = 0.002
    spec.visual.map.zfar = 6.0
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.85, 0.88, 0.92],
        rgb2=[0.45, 0.5, 0.6],
        width=64,
        height=64,
    )
    floor_tex = spec.add_texture(
        name="floor_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.55, 0.5, 0.45],
        rgb2=[0.35, 0.32, 0.3],
        width=128,
        height=128,
        mark=mujoco.mjtMark.mjMARK_RANDOM,
        random=0.02,
        markrgb=[0.8, 0.8, 0.8],
    )
    floor_mat = spec.add_material(name="floor_mat", texrepeat=[2, 2], texuniform=True)
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = floor_tex.name
    extent = SPACING * len(locations)
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[extent, extent, 0.1],
        pos=[extent / 2 - SPACING / 2, 0, 0],
        material="floor_mat",
    )
    spec.worldbody.add_light(
        name="sun",
        dir=[0.3, 0.2, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.55, 0.55, 0.55],
        castshadow=False,
    )
    for i, loc in enumerate(locations):
        add_location(spec, loc, i)
    return spec
