"""Ray casting through a world of objects on a uniform grid (2-D DDA), compiled with numba.

Every surface but the floor and ceiling is vertical, so a ray is cast as a *column*: one
eye point and azimuth in the floor plane with several elevations (the rows, given as
tan(elevation)) sharing its horizontal path. The column walks the grid cells its path
crosses in order (Amanatides & Woo), tests the objects listed in each cell once, and
stops as soon as every row has met a surface no farther than the cell's far edge. A
solid's footprint interval [s_in, s_out] along the path is hit by a row on its side
when the row's height at s_in is within the object's height, or on its top when the row
comes down through the top inside the footprint. Rows that end on the floor are then
looked up among the marks there. Moving objects are tested in every column.

The kernels are plain Python under ``@njit``; their ``.py_func`` runs the same code
uncompiled (the path used without numba, and checked against the compiled one).
"""

from __future__ import annotations

import math

import numpy as np

try:
    from numba import njit
except ImportError:                                                   # pragma: no cover
    def njit(*args, **kwargs):
        def wrap(f):
            f.py_func = f
            return f
        return wrap(args[0]) if args and callable(args[0]) else wrap

TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True, error_model="numpy")
def _footprint(ob, i, ox, oy, ux, uy):
    """Interval (s_in, s_out) of the path (ox, oy) + s·(ux, uy) inside solid ``i``'s
    footprint, s_in clamped to 0; (inf, inf) when the path misses it."""
    cx = ob[i, 0]
    cy = ob[i, 1]
    if ob[i, 11] == 0.0:                                    # cylinder: circle footprint
        rx = ox - cx
        ry = oy - cy
        b = rx * ux + ry * uy
        c = rx * rx + ry * ry - ob[i, 2] * ob[i, 2]
        disc = b * b - c
        if disc < 0.0:
            return math.inf, math.inf
        sq = math.sqrt(disc)
        s_out = -b + sq
        if s_out < 0.0:
            return math.inf, math.inf
        return max(-b - sq, 0.0), s_out
    ca = ob[i, 5]
    sa = ob[i, 6]
    lx = (ox - cx) * ca + (oy - cy) * sa
    ly = -(ox - cx) * sa + (oy - cy) * ca
    dx = ux * ca + uy * sa
    dy = -ux * sa + uy * ca
    hw = ob[i, 3]
    hd = ob[i, 4]
    lo = -math.inf
    hi = math.inf
    if dx == 0.0:
        if abs(lx) > hw:
            return math.inf, math.inf
    else:
        t1 = (-hw - lx) / dx
        t2 = (hw - lx) / dx
        lo = max(lo, min(t1, t2))
        hi = min(hi, max(t1, t2))
    if dy == 0.0:
        if abs(ly) > hd:
            return math.inf, math.inf
    else:
        t1 = (-hd - ly) / dy
        t2 = (hd - ly) / dy
        lo = max(lo, min(t1, t2))
        hi = min(hi, max(t1, t2))
    if lo > hi or hi < 0.0:
        return math.inf, math.inf
    return max(lo, 0.0), hi


@njit(cache=True, nogil=True, error_model="numpy")
def _side_brightness(ob, i, hx, hy):
    """Brightness of solid ``i``'s side at the point (hx, hy) of its outline: 2·stripes
    equal sectors alternating brightness, stripe_brightness on the odd ones. A cylinder's
    sectors run round it from its +x side, a box's along its perimeter CCW from the
    middle of its local +x face, a wall's along its length from (x, y)."""
    n = ob[i, 10]
    if n <= 0.0:
        return ob[i, 8]
    cx = ob[i, 0]
    cy = ob[i, 1]
    mode = ob[i, 11]
    if mode == 0.0:
        pos = math.atan2(hy - cy, hx - cx) % TWO_PI
        period = TWO_PI
    else:
        ca = ob[i, 5]
        sa = ob[i, 6]
        px = (hx - cx) * ca + (hy - cy) * sa
        py = -(hx - cx) * sa + (hy - cy) * ca
        hw = ob[i, 3]
        hd = ob[i, 4]
        if mode == 2.0:
            pos = min(max(px + hw, 0.0), 2.0 * hw)
            period = 2.0 * hw
        else:
            w = 2.0 * hw
            d = 2.0 * hd
            g0 = abs(hw - px)
            g1 = abs(hd - py)
            g2 = abs(px + hw)
            g3 = abs(py + hd)
            if g0 <= g1 and g0 <= g2 and g0 <= g3:
                pc = py + hd
            elif g1 <= g2 and g1 <= g3:
                pc = d + (hw - px)
            elif g2 <= g3:
                pc = d + w + (hd - py)
            else:
                pc = 2.0 * d + w + (px + hw)
            period = 2.0 * (w + d)
            pos = (pc - hd) % period
    sector = int(math.floor(pos * (2.0 * n / period)))
    if sector >= 2 * int(n):
        sector = 2 * int(n) - 1
    if sector % 2 == 1:
        return ob[i, 9]
    return ob[i, 8]


@njit(cache=True, nogil=True, error_model="numpy")
def _offer(ob, i, ox, oy, ux, uy, tan_el, c, nrows, eye, best_s, best_b, floor_pending, vert):
    """Test solid ``i`` against every row of the column, keeping each row's nearest hit."""
    s_in, s_out = _footprint(ob, i, ox, oy, ux, uy)
    if s_in == math.inf:
        return
    h = ob[i, 7]
    for j in range(nrows):
        if s_in >= best_s[j]:
            continue
        t = tan_el[c, j]
        z = eye + s_in * t
        if z <= h:
            best_s[j] = s_in
            best_b[j] = _side_brightness(ob, i, ox + s_in * ux, oy + s_in * uy)
            floor_pending[j] = False
            vert[j] = True
        elif t < 0.0:
            s_top = (h - eye) / t
            if s_top <= s_out and s_top < best_s[j]:
                best_s[j] = s_top
                best_b[j] = ob[i, 8]
                floor_pending[j] = False
                vert[j] = False


@njit(cache=True, nogil=True, error_model="numpy")
def _floor_brightness(fx, fy, floor_b, marks, gp, mstart, mitems, mmov):
    """The floor's brightness at (fx, fy): that of the top mark covering it, if any."""
    best_order = -1.0
    b = floor_b
    if marks.shape[0] > 0:
        cell = gp[2]
        nx = int(gp[3])
        ny = int(gp[4])
        ix = int(math.floor((fx - gp[0]) / cell))
        iy = int(math.floor((fy - gp[1]) / cell))
        if 0 <= ix < nx and 0 <= iy < ny:
            c = ix * ny + iy
            for q in range(mstart[c], mstart[c + 1]):
                k = mitems[q]
                ddx = fx - marks[k, 0]
                ddy = fy - marks[k, 1]
                if ddx * ddx + ddy * ddy <= marks[k, 2] * marks[k, 2] and marks[k, 4] > best_order:
                    best_order = marks[k, 4]
                    b = marks[k, 3]
    for k in range(mmov.shape[0]):
        ddx = fx - mmov[k, 0]
        ddy = fy - mmov[k, 1]
        if ddx * ddx + ddy * ddy <= mmov[k, 2] * mmov[k, 2] and mmov[k, 4] > best_order:
            best_order = mmov[k, 4]
            b = mmov[k, 3]
    return b


DECAL_COLUMNS = ("cx", "cy", "tx", "ty", "z", "half_width", "half_height", "triangle", "brightness")
"""Columns of a shape drawn on a vertical surface (``rig.scene.Shape``): centre, unit
tangent along the surface, centre height, half sizes, 1.0 for a triangle (apex up)."""
DECAL_TOLERANCE = 0.005
"""m: a vertical surface this close to a shape's plane carries the shape."""


@njit(cache=True, nogil=True, error_model="numpy")
def _decal_brightness(decals, hx, hy, hz, b):
    """Brightness ``b`` of a vertical surface at (hx, hy, hz), or of the last shape drawn there."""
    for k in range(decals.shape[0]):
        rx = hx - decals[k, 0]
        ry = hy - decals[k, 1]
        tx = decals[k, 2]
        ty = decals[k, 3]
        if abs(ry * tx - rx * ty) > DECAL_TOLERANCE:
            continue
        u = abs(rx * tx + ry * ty)
        v = hz - decals[k, 4]
        hh = decals[k, 6]
        if v < -hh or v > hh:
            continue
        hw = decals[k, 5]
        if decals[k, 7] != 0.0:
            hw = hw * (hh - v) / (2.0 * hh)
        if u <= hw:
            b = decals[k, 8]
    return b


@njit(cache=True, nogil=True, error_model="numpy")
def cast_columns(ox, oy, ux, uy, s_wall, wall_b, tan_el, eye, height, floor_b, ceil_b,
                 solids, gp, sstart, sitems, movers, marks, mstart, mitems, mmov, out, decals):
    """Brightness of every (column, row) ray into ``out`` (C, R).

    Column c leaves (ox[c], oy[c]) along the unit (ux[c], uy[c]) and meets the room's wall
    at horizontal distance s_wall[c] with brightness wall_b[c]; its rows rise at
    tan_el[c, :]. ``solids``/``movers`` are solid rows (``sim.world.SOLID_COLUMNS``),
    ``marks``/``mmov`` mark rows; ``gp`` is (x0, y0, cell, nx, ny) of the grid whose cell
    c lists solids sitems[sstart[c]:sstart[c+1]] and marks likewise. ``decals``
    (``DECAL_COLUMNS`` rows) are the shapes drawn on walls and objects' sides.
    """
    ncols, nrows = tan_el.shape
    best_s = np.empty(nrows)
    best_b = np.empty(nrows)
    floor_pending = np.empty(nrows, dtype=np.bool_)
    vert = np.empty(nrows, dtype=np.bool_)
    stamp = np.full(solids.shape[0], -1, dtype=np.int64)
    x0 = gp[0]
    y0 = gp[1]
    cell = gp[2]
    nx = int(gp[3])
    ny = int(gp[4])
    for c in range(ncols):
        px = ox[c]
        py = oy[c]
        dx = ux[c]
        dy = uy[c]
        sw = s_wall[c]
        smax = 0.0
        for j in range(nrows):
            t = tan_el[c, j]
            z = eye + sw * t
            floor_pending[j] = False
            vert[j] = False
            if z > height:
                best_s[j] = (height - eye) / t
                best_b[j] = ceil_b
            elif z < 0.0:
                best_s[j] = -eye / t
                floor_pending[j] = True
            else:
                best_s[j] = sw
                best_b[j] = wall_b[c]
                vert[j] = True
            if best_s[j] > smax:
                smax = best_s[j]
        for k in range(movers.shape[0]):
            _offer(movers, k, px, py, dx, dy, tan_el, c, nrows, eye, best_s, best_b, floor_pending, vert)
        smax = 0.0
        for j in range(nrows):
            if best_s[j] > smax:
                smax = best_s[j]
        if solids.shape[0] > 0:
            ix = min(max(int(math.floor((px - x0) / cell)), 0), nx - 1)
            iy = min(max(int(math.floor((py - y0) / cell)), 0), ny - 1)
            if dx > 0.0:
                stx, tmx, tdx = 1, ((ix + 1) * cell + x0 - px) / dx, cell / dx
            elif dx < 0.0:
                stx, tmx, tdx = -1, (ix * cell + x0 - px) / dx, -cell / dx
            else:
                stx, tmx, tdx = 0, math.inf, math.inf
            if dy > 0.0:
                sty, tmy, tdy = 1, ((iy + 1) * cell + y0 - py) / dy, cell / dy
            elif dy < 0.0:
                sty, tmy, tdy = -1, (iy * cell + y0 - py) / dy, -cell / dy
            else:
                sty, tmy, tdy = 0, math.inf, math.inf
            while True:
                cc = ix * ny + iy
                for q in range(sstart[cc], sstart[cc + 1]):
                    i = sitems[q]
                    if stamp[i] == c:
                        continue
                    stamp[i] = c
                    _offer(solids, i, px, py, dx, dy, tan_el, c, nrows, eye, best_s, best_b, floor_pending, vert)
                smax = 0.0
                for j in range(nrows):
                    if best_s[j] > smax:
                        smax = best_s[j]
                if tmx < tmy:
                    if tmx >= smax:
                        break
                    ix += stx
                    tmx += tdx
                    if ix < 0 or ix >= nx:
                        break
                else:
                    if tmy >= smax:
                        break
                    iy += sty
                    tmy += tdy
                    if iy < 0 or iy >= ny:
                        break
        for j in range(nrows):
            if floor_pending[j]:
                s = best_s[j]
                out[c, j] = _floor_brightness(px + s * dx, py + s * dy, floor_b, marks, gp, mstart, mitems, mmov)
            elif vert[j] and decals.shape[0] > 0:
                s = best_s[j]
                out[c, j] = _decal_brightness(decals, px + s * dx, py + s * dy, eye + s * tan_el[c, j], best_b[j])
            else:
                out[c, j] = best_b[j]


@njit(cache=True, nogil=True, error_model="numpy")
def _solid_distance(ob, i, x, y):
    """Signed distance (m) from (x, y) to solid ``i``'s footprint (negative inside)."""
    rx = x - ob[i, 0]
    ry = y - ob[i, 1]
    if ob[i, 11] == 0.0:
        return math.sqrt(rx * rx + ry * ry) - ob[i, 2]
    ca = ob[i, 5]
    sa = ob[i, 6]
    qx = abs(rx * ca + ry * sa) - ob[i, 3]
    qy = abs(-rx * sa + ry * ca) - ob[i, 4]
    out = math.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2)
    return out + min(max(qx, qy), 0.0)


@njit(cache=True, nogil=True, error_model="numpy")
def near_solids(x, y, reach, solids, gp, sstart, sitems, movers, out):
    """out[r] = True where a solid's footprint comes within ``reach`` of point r: the
    broad phase that picks the few robots the contact physics must look at."""
    x0 = gp[0]
    y0 = gp[1]
    cell = gp[2]
    nx = int(gp[3])
    ny = int(gp[4])
    for r in range(x.shape[0]):
        px = x[r]
        py = y[r]
        found = False
        for k in range(movers.shape[0]):
            if _solid_distance(movers, k, px, py) <= reach:
                found = True
                break
        if not found and solids.shape[0] > 0:
            ix0 = min(max(int(math.floor((px - reach - x0) / cell)), 0), nx - 1)
            ix1 = min(max(int(math.floor((px + reach - x0) / cell)), 0), nx - 1)
            iy0 = min(max(int(math.floor((py - reach - y0) / cell)), 0), ny - 1)
            iy1 = min(max(int(math.floor((py + reach - y0) / cell)), 0), ny - 1)
            for ix in range(ix0, ix1 + 1):
                for iy in range(iy0, iy1 + 1):
                    cc = ix * ny + iy
                    for q in range(sstart[cc], sstart[cc + 1]):
                        if _solid_distance(solids, sitems[q], px, py) <= reach:
                            found = True
                            break
                    if found:
                        break
                if found:
                    break
        out[r] = found
