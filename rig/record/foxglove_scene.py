"""The room, its objects and the robot's body as one ``foxglove.SceneUpdate``, so that
Foxglove's 3D panel draws the world the per-step ``/robot/transform`` messages move through.

Entities: ``room`` (frame ``world``): the arena wall as line loops at the floor and at the
wall's height, every object as its outline at the floor and at its top (height 0 = up to the
ceiling; floor marks are flat, filled discs); ``robot`` (frame ``robot``, frame-locked, so it
follows each FrameTransform): a cylinder of the robot's radius and an arrow along its heading.
Brightness is drawn as grey level. Units are metres, z up, as in the world frame.
"""

from __future__ import annotations

import numpy as np

from rig.record.geometry import outlines, scene_of

ROBOT_HEIGHT = 0.08   # drawn only: the sim's robot is a disc, its eyes at RobotParams.eye_height


def _fm():
    import foxglove.messages as fm  # heavy: only when a file is written

    return fm


def _grey(fm, b: float, a: float = 1.0):
    g = 0.25 + 0.6 * float(np.clip(b, 0, 1))
    return fm.Color(r=g, g=g, b=g, a=a)


def _loop(fm, pts: np.ndarray, z: float, color, thickness: float = 0.006):
    return fm.LinePrimitive(type=fm.LinePrimitiveLineType.LineStrip, thickness=thickness, scale_invariant=False,
                            points=[fm.Point3(x=float(x), y=float(y), z=z) for x, y in pts], color=color)


def scene_update(scene_dict: dict | None, robot_radius: float, timestamp_ns: int = 0) -> bytes:
    """An encoded ``foxglove.SceneUpdate`` with the ``room`` and ``robot`` entities."""
    fm = _fm()
    scene = scene_of(scene_dict)
    sec, nsec = divmod(int(timestamp_ns), 1_000_000_000)
    stamp = fm.Timestamp(sec=sec, nsec=nsec)
    lines, cylinders = [], []
    for i, o in enumerate(outlines(scene)):
        color = _grey(fm, o.brightness)
        if o.filled:  # a dark mark on the floor: a flat disc
            c = o.points[:-1].mean(axis=0)
            r = float(np.max(np.hypot(*(o.points - c).T)))
            cylinders.append(fm.CylinderPrimitive(
                pose=fm.Pose(position=fm.Vector3(x=float(c[0]), y=float(c[1]), z=0.001),
                             orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                size=fm.Vector3(x=2 * r, y=2 * r, z=0.002), bottom_scale=1.0, top_scale=1.0, color=color))
            continue
        top = scene.wall_height
        if i > 0:
            h = float(scene.objects[i - 1].height)
            top = h if h > 0 else scene.wall_height
        lines.append(_loop(fm, o.points, 0.0, color))
        lines.append(_loop(fm, o.points, float(top), color))
    room = fm.SceneEntity(timestamp=stamp, frame_id="world", id="room", frame_locked=False, lines=lines,
                          cylinders=cylinders)
    r = float(robot_radius)
    body = fm.CylinderPrimitive(
        pose=fm.Pose(position=fm.Vector3(x=0.0, y=0.0, z=ROBOT_HEIGHT / 2), orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
        size=fm.Vector3(x=2 * r, y=2 * r, z=ROBOT_HEIGHT), bottom_scale=1.0, top_scale=1.0,
        color=fm.Color(r=1.0, g=0.78, b=0.24, a=0.9))
    heading = fm.ArrowPrimitive(
        pose=fm.Pose(position=fm.Vector3(x=0.0, y=0.0, z=ROBOT_HEIGHT + 0.005), orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
        shaft_length=1.4 * r, shaft_diameter=0.15 * r, head_length=0.6 * r, head_diameter=0.4 * r,
        color=fm.Color(r=0.9, g=0.2, b=0.1, a=1.0))
    robot = fm.SceneEntity(timestamp=stamp, frame_id="robot", id="robot", frame_locked=True, cylinders=[body],
                           arrows=[heading])
    return fm.SceneUpdate(entities=[room, robot]).encode()
