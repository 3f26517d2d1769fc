"""Vision by ray casting in the closed room, and the photoreceptors that sample it (paper §3.1, §3.2.1).

A ray leaves the eye at a constant height, with a world-frame azimuth (CCW from +x)
and an elevation (up from horizontal), and scores the brightness of the first surface
it meets: the room's wall (plain, or striped in equal sectors), its floor or its
ceiling. Because every wall is vertical, the horizontal distance ``s`` from the eye to
a wall depends on the azimuth only; the ray meets that wall if its height there,
``eye + s·tan(elevation)``, lies between floor and ceiling, and otherwise it meets the
floor or the ceiling first. A scene with objects (cylinders, boxes, walls standing on
the floor; marks painted on it) is cast by ``sim.raycast`` through the uniform grid of
``sim.world``, so the cost per ray barely grows with the number of objects; moving
objects are placed at the scene ``time`` (s). A scene without objects keeps the plain
vectorised path below.

A receptor's value is the mean of a ``grid`` × ``grid`` square of rays spaced
(i + ½)/g·α − α/2 in azimuth and elevation round its horizontal axis (docs/design.md),
plus Gaussian noise, clipped to [0, 1] and quantised to a few brightness levels.
Everything is batched over robots and rays; no Python loop runs per robot or per ray.
"""

from __future__ import annotations

import math

import numpy as np

from rig.interface import ray_offsets, tilt
from rig.scene import Arena, Scene
from sim.raycast import cast_columns
from sim.world import World, world_for

TWO_PI = 2.0 * math.pi


def cast_rays(scene: Scene, x, y, eye_height: float, azimuth, elevation, *, time: float = 0.0) -> np.ndarray:
    """Brightness of the surface each ray first meets; all array arguments broadcast.

    ``x``, ``y``: eye positions (m, world frame); ``azimuth``: radians CCW from +x;
    ``elevation``: radians up from horizontal, |elevation| < π/2. The eye must be
    inside the room, below its ceiling and outside every solid object; ``time`` places
    the scene's moving objects.
    """
    x, y, az, el = np.broadcast_arrays(
        np.asarray(x, dtype=float), np.asarray(y, dtype=float),
        np.asarray(azimuth, dtype=float), np.asarray(elevation, dtype=float),
    )
    if scene.objects or scene.shapes:
        ux, uy = np.cos(az), np.sin(az)
        s, wall = wall_hits(scene, x, y, ux, uy)
        out = cast_world(world_for(scene), time, eye_height, x, y, ux, uy, s, wall, np.tan(el).reshape(-1, 1))
        return out.reshape(x.shape)
    s, wall = wall_hits(scene, x, y, np.cos(az), np.sin(az))
    z = eye_height + s * np.tan(el)
    return _shade(scene, z, wall)


def cast_world(world: World, time: float, eye_height: float, x, y, ux, uy, s_wall, wall, tan_el) -> np.ndarray:
    """Columns of rays through ``world`` at ``time``: one column per element of the
    (broadcast) eye points ``x``, ``y``, unit directions ``ux``, ``uy``, wall distances
    ``s_wall`` and wall brightness ``wall``; ``tan_el`` (columns, rows) the rows' tan
    elevation. Returns the (columns, rows) brightness."""
    scene = world.scene
    x, y, ux, uy, s_wall, wall = (np.ascontiguousarray(np.broadcast_to(a, np.shape(x)), dtype=float).ravel()
                                  for a in (x, y, ux, uy, s_wall, wall))
    tan_el = np.ascontiguousarray(tan_el, dtype=float)
    out = np.empty(tan_el.shape)
    movers, mmarks = world.at(time)
    g = world.grid
    cast_columns(x, y, ux, uy, s_wall, wall, tan_el, float(eye_height), scene.wall_height,
                 scene.floor_brightness, scene.ceiling_brightness, world.solids, g.params(), g.solid_start,
                 g.solid_items, movers, world.marks, g.mark_start, g.mark_items, mmarks, out, world.decals)
    return out


def wall_hits(scene: Scene, x, y, ux, uy) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal distance from (x, y) along the unit direction (ux, uy) to the room's
    wall, and the wall's brightness there (stripes included)."""
    a = scene.arena
    if a.shape == "circle":
        b = x * ux + y * uy
        c = x * x + y * y - a.radius * a.radius
        s = np.sqrt(np.maximum(b * b - c, 0.0)) - b
    else:
        s, _ = _box_hits(a, x, y, ux, uy)
    if scene.wall_stripes <= 0:
        return s, np.full_like(s, scene.wall_brightness)
    hx = x + s * ux
    hy = y + s * uy
    if a.shape == "circle":
        pos = np.arctan2(hy, hx) % TWO_PI
        period = TWO_PI
    else:
        pos = perimeter_position(a, hx, hy)
        period = 2.0 * (a.width + a.depth)
    sector = np.floor(pos * (2 * scene.wall_stripes / period)).astype(np.int64)
    wall = np.where(sector % 2 == 1, scene.wall_stripe_brightness, scene.wall_brightness)
    return s, wall


def _box_hits(a: Arena, x, y, ux, uy) -> tuple[np.ndarray, np.ndarray]:
    """Distance to a rectangle's walls from inside, and whether the hit is on an x-wall."""
    hw, hd = a.width / 2, a.depth / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = np.where(ux > 0, (hw - x) / ux, np.where(ux < 0, (-hw - x) / ux, np.inf))
        sy = np.where(uy > 0, (hd - y) / uy, np.where(uy < 0, (-hd - y) / uy, np.inf))
    on_x = sx <= sy
    return np.where(on_x, sx, sy), on_x


def perimeter_position(a: Arena, hx, hy) -> np.ndarray:
    """Arc length along a rectangle's wall, CCW from the point (width/2, 0) on the +x wall.

    This places stripe boundaries the way the circle's start at azimuth 0 does.
    """
    hw, hd = a.width / 2, a.depth / 2
    w, d = a.width, a.depth
    # distances of the hit from each wall; the nearest one is the wall that was hit
    gaps = np.stack([np.abs(hw - hx), np.abs(hd - hy), np.abs(hx + hw), np.abs(hy + hd)])
    side = np.argmin(gaps, axis=0)
    east = hy + hd                       # from corner (hw, -hd), going up
    north = d + (hw - hx)
    west = d + w + (hd - hy)
    south = 2 * d + w + (hx + hw)
    pc = np.choose(side, [east, north, west, south])
    return (pc - hd) % (2.0 * (w + d))


def _shade(scene: Scene, z: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """Brightness given the ray's height where it reaches the wall: above the ceiling
    the ray met the ceiling first, below the floor the floor, else the wall."""
    return np.where(z > scene.wall_height, scene.ceiling_brightness,
                    np.where(z < 0.0, scene.floor_brightness, wall))


def receptor_values(
    scene: Scene,
    poses: np.ndarray,
    acceptance: np.ndarray,
    directions: np.ndarray,
    mask: np.ndarray,
    grid: int,
    eye_height: float,
    noise_std: float,
    levels: int | None,
    rng: np.random.Generator | None,
    *,
    time: float = 0.0,
    elevations: np.ndarray | None = None,
    acceptances: np.ndarray | None = None,
) -> np.ndarray:
    """Every robot's receptor readings: an (n, k) array in [0, 1].

    ``poses`` (n, 3); ``acceptance`` (n,) α per robot; ``directions`` (n, k) receptor
    azimuths relative to the heading; ``mask`` (n, k) False where a robot has no
    receptor (its column reads 0). Each value is the mean of the receptor's grid of
    rays, then ``+ N(0, noise_std)``, clipped to [0, 1], then quantised to ``levels``
    levels, ``round(v·(levels−1))/(levels−1)``. ``noise_std=0`` and ``levels`` None or 0
    switch noise and quantisation off (``rng`` may then be None). ``time`` places the
    scene's moving objects. ``elevations`` (n, k) tilt each receptor's axis
    (``rig.interface.Optics.elevations``); None is every axis horizontal.
    ``acceptances`` (n, k) give each receptor its own α (``Optics.acceptances``); None is
    each robot's ``acceptance`` for all its receptors.
    """
    poses = np.asarray(poses, dtype=float)
    n, k = np.shape(directions)
    if k == 0:
        return np.zeros((n, 0))
    if acceptances is None:
        off = ray_offsets(np.asarray(acceptance, dtype=float), grid)[:, None, :]   # (n, 1, g)
    else:
        off = ray_offsets(np.asarray(acceptances, dtype=float), grid)              # (n, k, g)
    x = poses[:, 0, None, None]
    y = poses[:, 1, None, None]
    az = (poses[:, 2, None] + directions)[:, :, None] + off              # (n, k, g) ray azimuths
    el = off if elevations is None else tilt(off, np.asarray(elevations, dtype=float)[:, :, None])
    if scene.objects or scene.shapes:
        v = _receptors_in_world(scene, x, y, az, el, mask, grid, eye_height, time)
    else:
        s, wall = wall_hits(scene, x, y, np.cos(az), np.sin(az))            # per azimuth column
        tan_el = np.tan(el)[:, :, None, :]                                    # (n, k|1, 1, g) elevations
        z = eye_height + s[..., None] * tan_el                                # (n, k, g_az, g_el)
        ceiling = z > scene.wall_height
        floor = z < 0.0
        n_ceil = ceiling.sum(axis=3)
        n_floor = floor.sum(axis=3)
        total = (n_ceil * scene.ceiling_brightness + n_floor * scene.floor_brightness
                 + (grid - n_ceil - n_floor) * wall).sum(axis=2)
        v = total / (grid * grid)
    if noise_std > 0:
        v += noise_std * rng.standard_normal((n, k))
        np.clip(v, 0.0, 1.0, out=v)
    if levels:
        if levels < 2:
            raise ValueError(f"levels must be at least 2 (or None/0 for no quantisation), got {levels}")
        q = levels - 1
        v = np.round(v * q) / q
    v[~np.asarray(mask, dtype=bool)] = 0.0
    return v


def _receptors_in_world(scene: Scene, x, y, az, el, mask, grid: int, eye_height: float, time: float) -> np.ndarray:
    """Unnoised receptor means through the objects: one column per azimuth of the grid,
    its rows the grid's elevations ``el`` (n, k or 1, g); receptors masked out are not cast."""
    n, k, _ = az.shape
    live = np.asarray(mask, dtype=bool)
    a = az[live]                                                         # (m, g)
    px = np.repeat(np.broadcast_to(x[:, :, 0], (n, k))[live], grid)
    py = np.repeat(np.broadcast_to(y[:, :, 0], (n, k))[live], grid)
    ux, uy = np.cos(a).ravel(), np.sin(a).ravel()
    s, wall = wall_hits(scene, px, py, ux, uy)
    tan_el = np.repeat(np.tan(np.broadcast_to(el, az.shape)[live]), grid, axis=0)   # (m·g, g)
    out = cast_world(world_for(scene), time, eye_height, px, py, ux, uy, s, wall, tan_el)
    v = np.zeros((n, k))
    v[live] = out.reshape(-1, grid * grid).sum(axis=1) / (grid * grid)
    return v
