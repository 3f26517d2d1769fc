"""A scripted, pose-aware controller per task: what a competent robot scores.

Each steers by the true pose and the scene (``evolution.panel`` explains the form); the
task's level is stated as a fraction of what this controller scores (``evolution.tasks``).
"""

from __future__ import annotations


import numpy as np

from evolution.panel import Policy, _avoid_then, go_to, steer, wrap


def _solids(scene):
    return [o for o in scene.objects if o.kind != "mark"]


def _face(target_of) -> Policy:
    def policy(p, t, s):
        tgt = np.broadcast_to(target_of(t, s), (len(p), 2))
        e = wrap(np.arctan2(tgt[:, 1] - p[:, 1], tgt[:, 0] - p[:, 0]) - p[:, 2])
        out = np.zeros((len(p), 2))
        out[e > 0.1] = (-0.5, 0.5)
        out[e < -0.1] = (0.5, -0.5)
        return out
    return policy


def _mover(scene):
    return next(o for o in scene.objects if o.moving)


def _orbit(scene, radius: float, fast: float = 1.0) -> Policy:
    """Circle the arena's centre at ``radius``, steering to a point ahead on the circle."""
    def policy(p, t, s):
        ang = np.arctan2(p[:, 1], p[:, 0]) + 0.5
        tgt = np.stack([radius * np.cos(ang), radius * np.sin(ang)], axis=1)
        return steer(p, tgt, fast)
    return _avoid_then(scene, policy)


def _sweep(scene, cell: float = 0.2, keep_off: float = 0.0, centre_clear: float = 0.0, turn_cost: float = 0.0) -> Policy:
    """Cover the floor: head by free paths for the nearest (by path, plus ``turn_cost`` m
    per radian of turn) cell not yet visited, ``keep_off`` m clear of the arena's wall."""
    from evolution.arena import arena_clearance
    nav = _nav(scene)
    a = scene.arena
    hw = a.radius if a.shape == "circle" else a.width / 2
    hd = a.radius if a.shape == "circle" else a.depth / 2
    gx, gy = (g.ravel() for g in np.meshgrid(np.arange(-hw + cell / 2, hw, cell), np.arange(-hd + cell / 2, hd, cell),
                                              indexing="ij"))
    from evolution.arena import solid_clearance
    ok = (nav.free[nav.index(gx, gy)] & (arena_clearance(scene, gx, gy) > keep_off)
          & (solid_clearance(scene, gx, gy) >= centre_clear))
    centres = np.stack([gx[ok], gy[ok]], axis=1)
    cidx = nav.index(centres[:, 0], centres[:, 1])

    def goals(p, t, s):
        n = len(p)
        seen = s.setdefault("seen", np.zeros((n, len(centres)), bool))
        goal = s.setdefault("goal", np.full(n, -1))
        seen |= np.floor_divide(p[:, None, :2] + [hw, hd], cell).astype(int).__eq__(
            np.floor_divide(centres[None] + [hw, hd], cell).astype(int)).all(axis=2)
        for i in range(n):
            if goal[i] < 0 or seen[i, goal[i]]:
                d = nav.field(p[i:i + 1, :2])[cidx]
                turn = np.abs(wrap(np.arctan2(centres[:, 1] - p[i, 1], centres[:, 0] - p[i, 0]) - p[i, 2]))
                d = np.where(seen[i], np.inf, d + turn_cost * turn)
                goal[i] = int(np.argmin(d)) if np.isfinite(d).any() else 0
        return centres[goal]
    return nav.go(goals)


_NAVS: dict = {}


def _nav(scene):
    from evolution.panel import Navigator
    key = scene.name
    if key not in _NAVS:
        _NAVS[key] = Navigator(scene)
    return _NAVS[key]


def _nav_shuttle(scene, a, b, reach: float = 0.12, via=None) -> Policy:
    """Alternate arrivals within ``reach`` of a and of b, driving by free paths to a and b
    (or to the points ``via`` beside them, when a and b are inside objects)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ga, gb = (a, b) if via is None else (np.asarray(via[0], float), np.asarray(via[1], float))

    def goals(p, t, s):
        g = s.setdefault("to_b", np.hypot(*(p[:, :2] - a).T) <= np.hypot(*(p[:, :2] - b).T))
        tgt = np.where(g[:, None], b, a)
        g ^= np.hypot(*(p[:, :2] - tgt).T) < reach
        return np.where(g[:, None], gb, ga)
    return _nav(scene).go(goals)


TURN_COST = 0.15
"""m of path a radian of turn is worth when the maze explorer picks its next cell."""


def scripted(task) -> Policy:
    """The scripted controller of ``task`` (its base name decides)."""
    scene = task.scene
    name = task.name.partition("+")[0]
    prm = task.params
    if name == "wander":
        return _orbit(scene, 0.45 * scene.arena.inscribed())
    if name == "approach-mark":
        m = next(o for o in scene.objects if o.kind == "mark")
        return go_to(lambda t, s: np.array([m.x, m.y]))
    if name == "face-moving":
        o = _mover(scene)
        return _face(lambda t, s: np.array(o.position_at(t)))
    if name == "avoid-obstacles":
        return _sweep(scene, keep_off=task.params.get("keep_off", 0.4))
    if name == "maze":
        return _sweep(scene, centre_clear=task.params.get("centre_clear", 0.2), turn_cost=TURN_COST)
    if name == "between-objects":
        a, b = [(o.x, o.y) for o in _solids(scene)[:2]]
        r = task.params.get("reach", 0.15) + max(o.radius for o in _solids(scene)[:2])
        return _nav_shuttle(scene, a, b, r - 0.01, via=((a[0] + r - 0.02, a[1]), (b[0] + r - 0.02, b[1])))
    if name == "corridor":
        half = scene.arena.width / 2 - 0.3

        def run(p, t, s):
            d = s.setdefault("dir", np.ones(len(p)))
            d[p[:, 0] * d > half] *= -1
            return steer(p, np.stack([p[:, 0] + 0.4 * d, np.zeros(len(p))], axis=1))
        return run
    if name == "doorway":
        return _nav_shuttle(scene, (-0.5, 0.0), (0.5, 0.0))
    if name == "return-to-place":
        nav = _nav(scene)

        def trip(p, t, s):
            start = s.setdefault("start", p[:, :2].copy())
            if "out" not in s:  # a free point 0.8 m off, towards the centre
                d = -start / np.maximum(np.hypot(*start.T), 1e-9)[:, None]
                out = start + 0.8 * d
                s["out"] = nav.centres[[int(np.argmin(np.where(nav.free, np.hypot(*(nav.centres - o).T), np.inf)))
                                        for o in out]]
            back = s.setdefault("back", np.zeros(len(p), bool))
            back |= np.hypot(*(p[:, :2] - s["out"]).T) < 0.1
            return np.where(back[:, None], start, s["out"])
        go = nav.go(trip)

        def stop_home(p, t, s):
            m = go(p, t, s)
            m[s["back"] & (np.hypot(*(p[:, :2] - s["start"]).T) < 0.05)] = (0.0, 0.0)
            return m
        return stop_home
    if name == "navigate-points":
        return _nav_shuttle(scene, prm.get("a", (-0.7, 0.25)), prm.get("b", (0.8, -0.2)), 0.1)
    if name == "dynamic-world":
        return _orbit(scene, 0.2, 0.5)
    if name in ("approach-target", "follow-target") or name.startswith("triangle-not-square"):
        from evolution.visual_tasks import goal_points
        stop = task.params.get("keep", 0.3) if name == "follow-target" else 0.0
        return go_to(lambda t, s: goal_points(task, scene, s["seeds"], t), stop=stop)
    raise KeyError(name)


