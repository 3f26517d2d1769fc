"""Collisions with the walls: reflect, rotate to normal, skid parallel, never inside a wall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rig.interface import Optics
from rig.scene import Arena, Scene, cylinder
from sim import SimParams, SimRig
from sim.collision import BLOCK, NONE, REFLECT, SKID, TO_NORMAL, body_clearance, collide
from sim.physics import wrap

SP = SimParams()
R = SP.robot.radius
ROOM = cylinder()
BOX = Scene("box", Arena("rectangle", width=1.6, depth=1.0), 0.5)


def near_wall(psi: float, gap: float, incidence: float, backward: bool = False) -> tuple[float, float, float]:
    """A pose in the paper's room a ``gap`` off the wall whose outward normal points at
    ``psi``, its wall-facing end ``incidence`` off that normal."""
    d = ROOM.arena.radius - R - gap
    heading = psi + incidence + (math.pi if backward else 0.0)
    return (d * math.cos(psi), d * math.sin(psi), heading)


def drive_at(scene, poses, motors, steps, *, noise=False, seed=0):
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    rig = SimRig(len(poses), noise=noise)
    rig.reset(scene, Optics.blind(), poses, seed=seed)
    m = np.broadcast_to(np.asarray(motors, dtype=float), (len(poses), 2))
    track, kinds = [], []
    for _ in range(steps):
        rig.step(m)
        track.append(rig.poses())
        kinds.append(rig.collision.copy())
    return track, kinds


def axis_off_normal(pose) -> float:
    """|angle| between the robot's long axis and the room wall's normal at its position."""
    d = wrap(pose[2] - math.atan2(pose[1], pose[0]))
    return abs(wrap(d - math.pi)) if abs(d) > math.pi / 2 else abs(d)


# ------------------------------------------------------------------ never inside a wall


@pytest.mark.parametrize("scene", [ROOM, BOX], ids=["circle", "rectangle"])
def test_robots_driven_at_the_walls_from_every_direction_never_leave_the_room(scene):
    rng = np.random.default_rng(0)
    n = 400
    a = scene.arena
    lim = (a.radius - R) * 0.99 if a.shape == "circle" else None
    if lim:
        r, t = lim * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(-math.pi, math.pi, n)
        x, y = r * np.cos(t), r * np.sin(t)
    else:
        x = rng.uniform(-a.width / 2 + R, a.width / 2 - R, n)
        y = rng.uniform(-a.depth / 2 + R, a.depth / 2 - R, n)
    poses = np.stack([x, y, rng.uniform(-math.pi, math.pi, n)], axis=1)
    # a quarter full ahead, a quarter full astern, half random signals changing each step
    rig = SimRig(n)
    rig.reset(scene, Optics.blind(), poses, seed=1)
    hits = 0
    for step in range(150):
        m = rng.uniform(-1, 1, (n, 2))
        m[: n // 4] = 1.0
        m[n // 4: n // 2] = -1.0
        rig.step(m)
        gap = body_clearance(a, rig.poses(), R)
        assert gap.min() >= -1e-9, f"a body is {-gap.min():.2e} m in a wall at step {step}"
        hits += int(np.count_nonzero(rig.collision))
    assert hits > n   # the walls were really struck, many times


def test_collide_projects_a_proposal_far_outside_back_onto_the_wall():
    after = np.array([[1.4, 0.3, 0.0], [0.0, 0.0, 1.0]])
    out, impact = collide(ROOM.arena, after, np.array([0.2, 0.0]), SP)
    assert body_clearance(ROOM.arena, out, R).min() >= -1e-12
    assert impact.hit.tolist() == [True, False]
    np.testing.assert_array_equal(out[1], after[1])


# ------------------------------------------------------------------ the paper's three behaviours


@pytest.mark.parametrize("backward", [False, True])
@pytest.mark.parametrize("psi", [0.0, 2.0, -2.5])
def test_fast_near_normal_collision_reflects_heading_about_the_normal_and_bounces_back(psi, backward):
    incidence = 0.2
    start = near_wall(psi, 0.005, incidence, backward)
    motor = -1.0 if backward else 1.0
    track, kinds = drive_at(ROOM, [start], [motor, motor], 1)
    end = track[0][0]
    assert kinds[0][0] == REFLECT
    normal = math.atan2(end[1], end[0])
    facing = end[2] + (math.pi if backward else 0.0)
    assert wrap(facing - normal) == pytest.approx(-incidence, abs=0.02)  # mirrored about the normal
    gap = body_clearance(ROOM.arena, track[0], R)[0]
    overshoot = SP.robot.full_speed * SP.robot.control_period - 0.005
    assert gap == pytest.approx(SP.restitution * overshoot, rel=0.1)    # pushed back off the wall


def test_reflection_is_noisy_with_noise_on():
    start = [near_wall(0.5, 0.005, 0.1)] * 200
    track, kinds = drive_at(ROOM, start, [1.0, 1.0], 1, noise=True, seed=2)
    assert np.all(kinds[0] == REFLECT)
    spread = np.std(wrap(track[0][:, 2] - 0.5))
    assert 0.5 * SP.reflect_noise < spread < 2 * SP.reflect_noise


@pytest.mark.parametrize("incidence", [0.25, -0.35, 0.6])
def test_slow_near_normal_collision_rotates_the_robot_until_normal_to_the_wall(incidence):
    track, kinds = drive_at(ROOM, [near_wall(1.0, 0.005, incidence)], [0.5, 0.5], 12)
    assert kinds[0][0] == TO_NORMAL
    offs = [axis_off_normal(p[0]) for p in track]
    assert offs[-1] < 0.02
    assert offs[0] < abs(incidence)
    turns = np.abs(wrap(np.diff([p[0, 2] for p in track])))
    assert turns.max() <= SP.max_turn + 1e-9          # a bounded rotation per step


@pytest.mark.parametrize("incidence", [1.0, -1.2, 0.85])
def test_slow_oblique_collision_skids_the_robot_round_until_parallel_to_the_wall(incidence):
    track, kinds = drive_at(ROOM, [near_wall(-0.7, 0.001, incidence)], [0.5, 0.5], 10)
    assert kinds[0][0] == SKID
    offs = [axis_off_normal(p[0]) for p in track]
    assert offs[-1] > math.pi / 2 - 0.1
    turns = np.abs(wrap(np.diff([p[0, 2] for p in track])))
    assert turns.max() <= SP.max_turn + 1e-9


def test_fast_oblique_collision_skids_rather_than_reflects():
    track, kinds = drive_at(ROOM, [near_wall(2.2, 0.005, 1.1)], [1.0, 1.0], 8)
    assert kinds[0][0] == SKID
    assert axis_off_normal(track[-1][0]) > math.pi / 2 - 0.1


def test_slow_collision_at_a_rectangle_wall_rotates_to_its_normal():
    start = (0.8 - R - 0.004, 0.1, 0.3)           # facing the +x wall, 0.3 rad off its normal
    track, kinds = drive_at(BOX, [start], [0.5, 0.5], 6)
    assert kinds[0][0] == TO_NORMAL
    assert abs(wrap(track[-1][0, 2])) < 0.02


@pytest.mark.parametrize(
    "facing,motors",
    [(0.0, [1.0, -1.0]), (0.0, [-1.0, 1.0]), (math.pi / 2, [-1.0, 1.0]), (-math.pi / 2, [1.0, -1.0])],
)
def test_a_body_swinging_into_the_wall_while_turning_on_the_spot_turns_as_in_the_open(facing, motors):
    # body touching the wall (normal at 0.4 rad); turning on the spot swings the centre
    # (behind the axle) into the wall: the wall pushes it off but never holds back the
    # rotation the wheels give, so a robot against a wall can always turn away
    start = near_wall(0.4, 0.0, facing)
    steps = 6
    track, kinds = drive_at(ROOM, [start], motors, steps)
    free, _ = drive_at(ROOM, [(0.0, 0.0, start[2])], motors, steps)
    np.testing.assert_allclose(wrap(track[-1][0, 2] - free[-1][0, 2]), 0.0, atol=1e-9)
    assert all(k[0] in (NONE, BLOCK) for k in kinds)
    assert any(k[0] == BLOCK for k in kinds)
    assert min(body_clearance(ROOM.arena, p, R)[0] for p in track) >= -1e-9


def test_a_robot_clear_of_the_walls_has_no_collision():
    track, kinds = drive_at(ROOM, [(0.0, 0.0, 0.0)], [1.0, 1.0], 5)
    assert all(k[0] == NONE for k in kinds)
