"""The body against solid objects, compiled: exact circle-against-footprint contacts.

A robot's body is a circle of radius r; a solid's footprint is a circle (cylinder) or an
oriented rectangle (box, wall), as ``sim.world`` rows. ``deepest_contacts`` gives each
body's deepest overlap (depth, unit normal from the body into the object, the object),
``object_touch`` the bumpers and whiskers the objects press. Each visits only the grid
cells round the body (and the moving objects), so the cost stays flat as objects are
added; they replace pymunk's shape queries, which cost a Python call per robot per step.
Kernels under ``@njit``; their ``.py_func`` runs the same code uncompiled.
"""

from __future__ import annotations

import math

import numpy as np

from sim.raycast import _solid_distance, njit


@njit(cache=True, nogil=True, error_model="numpy")
def _cells(px, py, reach, x0, y0, cell, gnx, gny):
    """The grid cells (ix0, ix1, iy0, iy1, inclusive) a disc of radius ``reach`` round (px, py) overlaps."""
    ix0 = min(max(int(math.floor((px - reach - x0) / cell)), 0), gnx - 1)
    ix1 = min(max(int(math.floor((px + reach - x0) / cell)), 0), gnx - 1)
    iy0 = min(max(int(math.floor((py - reach - y0) / cell)), 0), gny - 1)
    iy1 = min(max(int(math.floor((py + reach - y0) / cell)), 0), gny - 1)
    return ix0, ix1, iy0, iy1


@njit(cache=True, nogil=True, error_model="numpy")
def _contact(ob, i, px, py, r):
    """Depth (r less the distance from (px, py) to solid ``i``'s footprint; > 0 overlapping)
    and the unit normal from the body's centre into the solid."""
    cx = ob[i, 0]
    cy = ob[i, 1]
    rx = cx - px
    ry = cy - py
    if ob[i, 11] == 0.0:
        d = math.sqrt(rx * rx + ry * ry)
        if d > 0.0:
            return r + ob[i, 2] - d, rx / d, ry / d
        return r + ob[i, 2], 1.0, 0.0
    ca = ob[i, 5]
    sa = ob[i, 6]
    lx = (px - cx) * ca + (py - cy) * sa
    ly = -(px - cx) * sa + (py - cy) * ca
    hw = ob[i, 3]
    hd = ob[i, 4]
    qx = abs(lx) - hw
    qy = abs(ly) - hd
    if qx > 0.0 or qy > 0.0:
        vx = min(max(lx, -hw), hw) - lx
        vy = min(max(ly, -hd), hd) - ly
        d = math.sqrt(vx * vx + vy * vy)
        nlx = vx / d
        nly = vy / d
        depth = r - d
    elif qx > qy:                       # centre inside: out through the nearer face
        nlx = -1.0 if lx > 0.0 else 1.0
        nly = 0.0
        depth = r - qx
    else:
        nlx = 0.0
        nly = -1.0 if ly > 0.0 else 1.0
        depth = r - qy
    return depth, nlx * ca - nly * sa, nlx * sa + nly * ca


@njit(cache=True, nogil=True, error_model="numpy")
def deepest_contacts(x, y, r, solids, gp, sstart, sitems, movers, depth, nx_, ny_, which):
    """For every body (x[k], y[k]) of radius r: its deepest overlap's depth (0 when clear),
    normal and object (-1 none; a still solid's row, or solids.shape[0] + a mover's)."""
    x0 = gp[0]
    y0 = gp[1]
    cell = gp[2]
    gnx = int(gp[3])
    gny = int(gp[4])
    m = solids.shape[0]
    for k in range(x.shape[0]):
        px = x[k]
        py = y[k]
        best = 0.0
        bx = 1.0
        by = 0.0
        bi = -1
        for j in range(movers.shape[0]):
            d, ux, uy = _contact(movers, j, px, py, r)
            if d > best:
                best, bx, by, bi = d, ux, uy, m + j
        if m > 0:
            ix0, ix1, iy0, iy1 = _cells(px, py, r, x0, y0, cell, gnx, gny)
            for ix in range(ix0, ix1 + 1):
                for iy in range(iy0, iy1 + 1):
                    cc = ix * gny + iy
                    for q in range(sstart[cc], sstart[cc + 1]):
                        i = sitems[q]
                        d, ux, uy = _contact(solids, i, px, py, r)
                        if d > best or (d == best and d > 0.0 and i < bi):
                            best, bx, by, bi = d, ux, uy, i
        depth[k] = best
        nx_[k] = bx
        ny_[k] = by
        which[k] = bi


@njit(cache=True, nogil=True, error_model="numpy")
def _touch_one(ob, i, px, py, hx, hy, feel, tips, out, k):
    d, ux, uy = _contact(ob, i, px, py, feel)
    if d > 0.0:
        if ux * hx + uy * hy >= 0.0:
            out[k, 0] = 1.0
        else:
            out[k, 1] = 1.0
    for w in range(tips.shape[1]):
        if _solid_distance(ob, i, tips[k, w, 0], tips[k, w, 1]) < 0.0:
            out[k, 2 + w] = 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def object_touch(x, y, hx, hy, feel, reach, tips, solids, gp, sstart, sitems, movers, out):
    """Touch from objects into ``out`` (n, 6): a bumper (0 front, 1 back) where an object
    comes within ``feel`` of the body's centre on that half (normal ahead of or behind
    the unit heading (hx, hy)), a whisker (2..5) whose tip ``tips[k, w]`` lies inside an object. Objects
    farther than ``reach`` from the centre are not looked at."""
    x0 = gp[0]
    y0 = gp[1]
    cell = gp[2]
    gnx = int(gp[3])
    gny = int(gp[4])
    m = solids.shape[0]
    stamp = np.full(max(m, 1), -1, dtype=np.int64)
    for k in range(x.shape[0]):
        px = x[k]
        py = y[k]
        for j in range(movers.shape[0]):
            _touch_one(movers, j, px, py, hx[k], hy[k], feel, tips, out, k)
        if m > 0:
            ix0, ix1, iy0, iy1 = _cells(px, py, reach, x0, y0, cell, gnx, gny)
            for ix in range(ix0, ix1 + 1):
                for iy in range(iy0, iy1 + 1):
                    cc = ix * gny + iy
                    for q in range(sstart[cc], sstart[cc + 1]):
                        i = sitems[q]
                        if stamp[i] == k:
                            continue
                        stamp[i] = k
                        _touch_one(solids, i, px, py, hx[k], hy[k], feel, tips, out, k)
