"""What one receptor reads facing the triangle and facing the square of ``triangle-square``,
by distance, acceptance angle and elevation: the sim's own ``sim.vision.receptor_values``
(4 × 4 rays, noise and quantisation off), the robot on the room's long axis looking
straight at the shape's centre. It asks whether a receptor's reading can tell the shapes
apart at the distances a trial starts from (about 0.6 to 1.6 m), whatever the distance:
a receptor whose triangle-minus-square difference changes sign with distance cannot.

Usage (from the repository root)::

    python reports/scripts/shape_signal.py [--alphas 11.25,22.5,45] [--elevations -8,0,8]
"""

from __future__ import annotations

import argparse
import math

DISTANCES = (0.3, 0.5, 0.8, 1.2, 1.6)
"""Eye to wall (m): from the shape's front point (0.3) to a far start."""


def readings(alpha_deg: float, elevation_deg: float, distances=DISTANCES) -> list[tuple[float, float]]:
    """(triangle, square) readings of one receptor at each distance from the wall."""
    import numpy as np

    import evolution.tasks  # noqa: F401  (the visual tasks register with it)
    from evolution.tasks import get_task
    from rig.interface import RobotParams
    from sim.vision import receptor_values

    scene = get_task("triangle-not-square").scene
    tri = next(s for s in scene.shapes if s.kind == "triangle")
    sq = next(s for s in scene.shapes if s.kind == "rectangle")
    out = []
    for d in distances:
        poses = np.array([[tri.x + d * math.cos(tri.facing), tri.y + d * math.sin(tri.facing), tri.facing + math.pi],
                          [sq.x + d * math.cos(sq.facing), sq.y + d * math.sin(sq.facing), sq.facing + math.pi]])
        v = receptor_values(scene, poses, np.full(2, math.radians(alpha_deg)), np.zeros((2, 1)),
                            np.ones((2, 1), bool), 4, RobotParams().eye_height, 0.0, None, None,
                            elevations=np.full((2, 1), math.radians(elevation_deg)))
        out.append((float(v[0, 0]), float(v[1, 0])))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--alphas", default="11.25,22.5,45")
    ap.add_argument("--elevations", default="-8,0,8")
    a = ap.parse_args(argv)
    print("| α | elevation | " + " | ".join(f"{d} m: triangle, square" for d in DISTANCES) + " | sign of the difference |")
    print("|---|---|" + "---|" * (len(DISTANCES) + 1))
    for alpha in (float(x) for x in a.alphas.split(",")):
        for el in (float(x) for x in a.elevations.split(",")):
            r = readings(alpha, el)
            signs = {(t > s) - (t < s) for t, s in r if abs(t - s) > 1e-9}
            verdict = "triangle brighter" if signs == {1} else "square brighter" if signs == {-1} else \
                "none (equal)" if not signs else "changes with distance"
            print(f"| {alpha:g}° | {el:+g}° | " + " | ".join(f"{t:.2f}, {s:.2f}" for t, s in r) + f" | {verdict} |")


if __name__ == "__main__":
    main()
