"""``rig calibrate mirror|gantry|touch|brightness``: measure a rig and write its calibration file.

The interactive front of ``calibration``: it opens the camera, the gantry and the touch
board, prompts the user to set up each target (the simulated gantry builds the target
itself when the camera is ``sim://``), calls the pure functions, reports what it
measured, and writes its section into the one TOML file (``--calibration``, keeping
the other sections; format version, rig id and date on top). ``--yes`` answers every
question with its default, for scripts. Run the steps in order: mirror, gantry, touch
(optional: without it touch is virtual), brightness.
"""

from __future__ import annotations

import math
from pathlib import Path

import click

from rig.commands.mock_gantry import enable_simulated_gantry, uses_simulated_gantry

TARGET_ARENA = 3.6
"""World metres across the square target scenes built for a simulated camera (cover the travel)."""


# ---------------------------------------------------------------------------- prompting


def _yes_no(question: str, yes: bool, default: bool = True) -> bool:
    """Ask once; ``--yes`` takes the default. An answer that is not yes or no is an error."""
    hint = "Y/n" if default else "y/N"
    if yes:
        click.echo(f"{question} [{hint}] {'yes' if default else 'no'} (--yes)")
        return default
    answer = click.prompt(f"{question} [{hint}]", default="", show_default=False).strip().lower()
    if answer in ("", "y", "yes", "n", "no"):
        return default if answer == "" else answer.startswith("y")
    raise click.UsageError(f"answer {answer!r} to {question!r} is not yes or no")


def _ready(instruction: str, yes: bool) -> None:
    click.echo(instruction)
    if not yes:
        click.prompt("Press Enter when ready", default="", show_default=False, prompt_suffix=" ")


def _pair(text: str, what: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ValueError
        return a, b
    except ValueError:
        raise click.BadParameter(f"expected two numbers X,Y, got {text!r}", param_hint=what) from None


def _numbers(text: str, what: str) -> list[float]:
    try:
        out = [float(v) for v in text.split(",") if v.strip()]
        if not out or not all(math.isfinite(v) and v > 0 for v in out):
            raise ValueError
        return out
    except ValueError:
        raise click.BadParameter(f"expected positive numbers separated by commas, got {text!r}", param_hint=what) from None


def common(f):
    f = click.option("--yes", "-y", is_flag=True, help="Answer every question with its default (no prompts).")(f)
    f = click.option("--rig-id", default=None, help="The rig's name, written into the file (default: the file's, else toytown-1).")(f)
    f = click.option("--calibration", "--out", "calibration", type=click.Path(dir_okay=False, path_type=Path),
                     default=Path("calibration.toml"), show_default=True, help="The calibration file to update.")(f)
    return f


# ---------------------------------------------------------------------------- devices


def _camera(src: str, clock=None):
    from rig.gantry.camera import open_camera

    if uses_simulated_gantry(None, src):
        enable_simulated_gantry()
    cam = open_camera(src, clock=clock)
    cam.capture()
    return cam


def _frames(cam, n: int):
    return [cam.capture(not_before=cam.clock.now()).image for _ in range(n)]


def _gantry(port: str):
    from rig.gantry import GrblClient, open_serial

    if uses_simulated_gantry(port, None):
        enable_simulated_gantry()
    client = GrblClient(open_serial(port, "gantry port"), port=port)
    try:
        client.soft_reset()
        settings = client.read_settings()
        client.read_frame(settings)          # the coordinate convention: positions below are in its table frame
    except BaseException:
        client.close()
        raise
    return client, settings


def _arena(path: Path):
    from calibration.file import read_sections
    from rig.gantry.calibration import ArenaCalibration

    _, have = read_sections(path)
    return have.get("arena", ArenaCalibration())


def _target(name: str, arena, *, brightness: float = 1.0, objects=()):
    """A calibration target as a scene in world metres (a real rig logs it; a simulated one builds it)."""
    from rig.scene import Arena, Scene

    side = TARGET_ARENA * 180.0 / arena.scale
    return Scene(name=name, arena=Arena("rectangle", width=side, depth=side), wall_height=side / 3,
                 wall_brightness=brightness, floor_brightness=brightness, ceiling_brightness=brightness, objects=tuple(objects))


def _world(arena, xy_mm) -> tuple[float, float]:
    import numpy as np

    w = arena.to_world(np.asarray(xy_mm, dtype=float))
    return float(w[0]), float(w[1])


def _written(path: Path, sections: str, missing) -> None:
    click.echo(f"wrote {sections} to {path}")
    if missing:
        click.echo("still to run: " + ", ".join(f"rig calibrate {s}" for s in missing))
    else:
        click.echo(f"complete: rig evolve --backend gantry --calibration {path} ...")


def _need(path: Path, section: str, step: str):
    from calibration.file import read_sections
    from rig.gantry.calibration import CalibrationError

    _, have = read_sections(path)
    if section not in have:
        raise CalibrationError(f"{path} has no [{section}] section yet; run `rig calibrate {step}` first", step)
    return have[section]


# ---------------------------------------------------------------------------- the group


@click.group("calibrate")
def command() -> None:
    """Measure the gantry rig and write its calibration file, one step at a time:
    mirror, gantry, touch (optional), brightness."""


@command.command("mirror")
@click.option("--camera", "camera_src", required=True, help="Camera: device index, file, stream URL, or sim://NAME.")
@click.option("--frames", default=8, show_default=True, type=click.IntRange(1, 200), help="Frames averaged for the detection.")
@click.option("--method", type=click.Choice(["auto", "hough", "contour"]), default="auto", show_default=True,
              help="First estimate of the mirror: Hough circles with the contour fallback, or one of them.")
@click.option("--half-angle", type=float, default=None, help="Cone model: the cone's half-angle, degrees.")
@click.option("--focal-px", type=float, default=None, help="Cone model: the camera's focal length in pixels.")
@click.option("--camera-height", type=float, default=None, help="Cone model: the pinhole's height above the apex, mm.")
@click.option("--rim-radius", type=float, default=None, help="Cone model: the mirror's rim radius, mm.")
@click.option("--azimuth-offset", type=float, default=0.0, show_default=True, help="Cone model: image angle of machine +x, degrees.")
@click.option("--flipped", is_flag=True, help="Cone model: the image angle runs clockwise with machine azimuth.")
@click.option("--marker", "markers", multiple=True, metavar="X,Y,HEIGHT",
              help="Marker map: a dark post of HEIGHT mm at table X,Y mm (repeat; two heights, one above and one "
                   "below the mirror, fit the map best). Needs --port.")
@click.option("--marker-radius", type=float, default=10.0, show_default=True, help="The posts' radius, mm.")
@click.option("--distances", default="90,110,140,180,230,300,380", show_default=True,
              help="Carriage distances from each post, mm (seen from +x and from +y of it).")
@click.option("--eye-height", type=float, default=30.0, show_default=True,
              help="Roughly the mirror's height above the floor, mm (tells a post's near rim from its far one).")
@click.option("--port", default=None, help="The gantry (GRBL) port, to move for the marker map.")
@click.option("--image", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Where to write the image with the detection drawn (default: next to the file).")
@click.option("--scene", "use_scene", is_flag=True, help="Detect in the scene as it is (no white target).")
@common
def mirror(camera_src, frames, method, half_angle, focal_px, camera_height, rim_radius, azimuth_offset, flipped, markers,
           marker_radius, distances, eye_height, port, image, use_scene, calibration, rig_id, yes) -> None:
    """Find the mirror in the image and its radial-to-elevation map."""
    import cv2

    from calibration.file import write_sections
    from calibration.gantry import move
    from calibration.mirror import (
        cone_focal, detect_mirror, draw_detection, fit_azimuth, fit_elevation_map, marker_radii, mirror_calibration,
        post_sightings,
    )

    posts = [_post(m) for m in markers]
    cone = half_angle is not None
    if posts and cone:
        raise click.UsageError("give either the cone model (--half-angle ...) or --marker, not both")
    if not posts and not cone:
        raise click.UsageError("the radial-to-elevation map needs --half-angle with --focal-px (or --camera-height "
                               "and --rim-radius), or --marker posts")
    if posts and port is None:
        raise click.UsageError("--marker needs --port: the carriage moves to view each post from several distances")
    arena = _arena(calibration)
    client = None
    cam = None
    try:
        if posts:
            client, settings = _gantry(port)
            _home(client, settings)
        cam = _camera(camera_src, clock=client.clock if client else None)
        if not use_scene:
            cam.stage(_target("white-target", arena))
            _ready("Surround the mirror with white (a white card under and round it), lit as evenly as you can.", yes)
        shots = _frames(cam, frames)
        det = detect_mirror(shots, method=method)
        click.echo(f"mirror ({det.method}): centre ({det.centre[0]:.2f}, {det.centre[1]:.2f}) px, inner radius "
                   f"{det.inner_radius:.2f} px, outer radius {det.outer_radius:.2f} px, rim fit rms {det.outer_rms:.2f} px")
        if det.concentricity > 2.0:
            click.echo(f"warning: the apex sits {det.concentricity:.1f} px off the rim's centre: is the camera square over the mirror?")
        if cone:
            theta = math.radians(half_angle)
            if focal_px is None:
                focal_px = cone_focal(det.outer_radius, theta, camera_height_mm=camera_height, rim_radius_mm=rim_radius)
            cal = mirror_calibration(det, half_angle=theta, focal_px=focal_px, azimuth_offset=math.radians(azimuth_offset),
                                     flipped=flipped)
            click.echo(f"cone model: half-angle {half_angle:g} deg, focal length {focal_px:.2f} px")
        else:
            sights, bearings, angles = [], [], []
            limit = (settings[130], settings[131])
            for x, y, h in posts:
                cam.stage(_target("marker-post", arena, objects=[_post_object(arena, x, y, h, marker_radius)]))
                _ready(f"Stand a dark post {h:g} mm tall, {2 * marker_radius:g} mm across, at machine ({x:g}, {y:g}) mm "
                       f"on the white floor, nothing else dark nearby.", yes)
                for dx, dy in ((1, 0), (0, 1)):
                    for d in _numbers(distances, "--distances"):
                        px, py = x + dx * d, y + dy * d
                        if not (5 <= px <= limit[0] - 5 and 5 <= py <= limit[1] - 5):
                            continue
                        move(client, px, py, feed=min(settings[110], settings[111]))
                        ang, top, foot = marker_radii(_frames(cam, 1)[0], det.centre, det.inner_radius, det.outer_radius)
                        sights += post_sightings(top, foot, d, height_mm=h, radius_mm=marker_radius, eye_height_mm=eye_height)
                        bearings.append(math.atan2(y - py, x - px))
                        angles.append(ang)
                        click.echo(f"  post {h:g} mm seen from {d:g} mm along {'+x' if dx else '+y'}: "
                                   f"top {_px(top)}, foot {_px(foot)}")
            r, hh, dd = zip(*sights) if sights else ((), (), ())
            radii, elevations, rms = fit_elevation_map(r, hh, dd, det.inner_radius, det.outer_radius)
            offset, flip, arms = fit_azimuth(bearings, angles)
            cal = mirror_calibration(det, radii=radii, elevations=elevations, azimuth_offset=offset, flipped=flip)
            click.echo(f"marker map: {len(sights)} sightings, fit rms {rms:.2f} mm; azimuth offset "
                       f"{math.degrees(offset):.2f} deg{' (flipped)' if flip else ''}, rms {math.degrees(arms):.2f} deg")
        lo, hi = cal.band
        click.echo(f"the mirror shows elevations {math.degrees(lo):.1f} to {math.degrees(hi):.1f} deg")
        out_image = image or calibration.with_name(calibration.stem + "-mirror.png")
        if not cv2.imwrite(str(out_image), draw_detection(shots[0], det, cal)):
            raise click.ClickException(f"cannot write the image {out_image}")
        click.echo(f"check the detection drawn on {out_image}")
        path, missing = write_sections(calibration, rig_id, mirror=cal)
        _written(path, "[mirror]", missing)
    finally:
        if cam is not None:
            cam.close()
        if client is not None:
            _stop(client)
            client.close()


def _px(v) -> str:
    return "out of view" if v is None else f"{v:.1f} px"


def _post(text: str) -> tuple[float, float, float]:
    try:
        x, y, h = (float(v) for v in text.split(","))
        if not (all(math.isfinite(v) for v in (x, y, h)) and h > 0):
            raise ValueError
        return x, y, h
    except ValueError:
        raise click.BadParameter(f"expected X,Y,HEIGHT in mm (HEIGHT > 0), got {text!r}", param_hint="--marker") from None


def _post_object(arena, x, y, h, radius):
    from rig.scene import SceneObject

    wx, wy = _world(arena, (x, y))
    return SceneObject("cylinder", x=wx, y=wy, radius=radius / arena.scale, height=h / arena.scale, brightness=0.0)


def _home(client, settings) -> None:
    from calibration.gantry import home

    click.echo("homing ..." if settings.get(22, 0) else "unlocking (homing is off) ...")
    home(client, homing=bool(settings.get(22, 0)))


@command.command("gantry")
@click.option("--port", required=True, help="The gantry (GRBL) port: /dev/ttyUSB0, socket://..., mockgrbl://NAME.")
@click.option("--camera", "camera_src", default=None, help="Camera for the steps-per-mm check (needs the [mirror] section).")
@click.option("--target", default="150,200", show_default=True, help="Table X,Y (mm, [0, travel]) of the target's corner mark.")
@click.option("--spacing", default="200,200", show_default=True,
              help="Distance (mm) from the corner mark to the mark along +X and to the one along +Y.")
@click.option("--view-distance", default=100.0, show_default=True, help="How far beside a mark the carriage views it, mm.")
@click.option("--tolerance", default=0.2, show_default=True, help="Steps-per-mm error (%) above which to offer a correction.")
@click.option("--margin", default=5.0, show_default=True, help="Soft limits this many mm inside the travel.")
@click.option("--probe-travel/--no-probe-travel", default=True, show_default=True,
              help="Find the far limit switches (needs $21=1 and $22=1); else trust $130/$131.")
@click.option("--arena-origin", default=None, help="Table X,Y (mm, [0, travel]) of the world origin (default: the soft limits' centre).")
@click.option("--arena-scale", default=180.0, show_default=True, help="Machine mm per world metre.")
@click.option("--arena-rotation", default=0.0, show_default=True, help="Machine angle of world +x, degrees.")
@common
def gantry(port, camera_src, target, spacing, view_distance, tolerance, margin, probe_travel, arena_origin, arena_scale,
           arena_rotation, calibration, rig_id, yes) -> None:
    """Check GRBL's settings, the steps per mm and the travel; set the soft limits."""
    import numpy as np

    from calibration import gantry as g
    from calibration.file import write_sections
    from rig.gantry.calibration import ArenaCalibration, CalibrationError, GantryCalibration

    a = np.array(_pair(target, "--target"))
    lx, ly = _pair(spacing, "--spacing")
    origin = _pair(arena_origin, "--arena-origin") if arena_origin else None
    if not arena_scale > 0:
        raise click.BadParameter("must be positive", param_hint="--arena-scale")
    mirror_cal = _need(calibration, "mirror", "mirror") if camera_src else None
    client, settings = _gantry(port)
    cam = None
    try:
        report = g.check_settings(settings)
        for w in report.warnings:
            click.echo(f"warning: {w}")
        if not report.ok:
            raise CalibrationError(f"{port}: " + "; ".join(report.problems), "gantry")
        homing = bool(settings.get(22, 0))
        click.echo(f"coordinate convention: {client.frame.describe()} (from $22, $23 and $I's [OPT:]); "
                   f"positions below are table mm, [0, travel]")
        _home(client, settings)
        feed = min(settings[110], settings[111])
        if cam is None and camera_src:
            cam = _camera(camera_src, clock=client.clock)
        if cam is not None:
            marks = [a, a + (lx, 0.0), a + (0.0, ly)]
            arena = _arena(calibration)
            from rig.scene import SceneObject

            cam.stage(_target("steps-target", arena, objects=[
                SceneObject("mark", x=_world(arena, m)[0], y=_world(arena, m)[1], radius=6.0 / arena.scale, brightness=0.0)
                for m in marks]))
            _ready(f"Lay the target on the floor: dark marks on white at machine ({a[0]:g}, {a[1]:g}), "
                   f"{lx:g} mm along +X and {ly:g} mm along +Y of it.", yes)
            for axis, far in ((0, marks[1]), (1, marks[2])):
                for attempt in range(2):
                    key = 100 + axis
                    grab = (lambda: cam.capture(not_before=client.clock.now()).image)
                    r = g.check_steps(client, grab, mirror_cal, a, far, view_distance=view_distance,
                                      steps_per_mm=settings[key], feed=feed)
                    click.echo(f"{'XY'[axis]}: asked {r.commanded:g} mm, moved {r.moved:.3f} mm: error {100 * r.error:+.3f} % "
                               f"at ${key}={settings[key]:g} (right would be {r.corrected:.3f})")
                    if attempt or abs(100 * r.error) <= tolerance:
                        break
                    if not _yes_no(f"Set ${key} from {settings[key]:g} to {r.corrected:.3f}?", yes):
                        click.echo(f"warning: {'XY'[axis]} moves are {100 * r.error:+.2f} % off; runs will be distorted")
                        break
                    client.command(f"${key}={r.corrected:.3f}")
                    settings = client.read_settings()
                    g.home(client, homing=homing)
        switches = (None, None)
        if probe_travel and settings.get(21, 0) and homing and _yes_no(
                "Drive slowly into the far limit switches to measure the travel?", yes):
            switches = tuple(g.probe_travel(client, settings, axis) for axis in (0, 1))
            for axis, sw in enumerate(switches):
                click.echo(f"{'XY'[axis]} far switch: " + (f"{sw:.2f} mm" if sw is not None else "none found past the travel"))
        elif probe_travel:
            click.echo("travel not probed (needs hard limits $21=1 and homing $22=1): using $130/$131")
        tr = g.travel_from(settings, switches)
        if tr.differs:
            click.echo(f"warning: the travel is {tr.travel[0]:g} x {tr.travel[1]:g} mm, GRBL's $130/$131 say "
                       f"{tr.configured[0]:g} x {tr.configured[1]:g}")
            if _yes_no(f"Set $130={tr.travel[0]:g} and $131={tr.travel[1]:g}?", yes):
                client.command(f"$130={tr.travel[0]:.3f}")
                client.command(f"$131={tr.travel[1]:.3f}")
                settings = client.read_settings()
        client.read_frame(settings)                       # $130/$131 may have changed: the table frame with them
        tr = g.travel_from(settings, tuple(None if sw is None else sw for sw in switches))
        soft_min, soft_max = g.soft_limits(tr.travel, margin, tr.start(client.frame))
        click.echo(f"soft limits: X {soft_min[0]:g}..{soft_max[0]:g} mm, Y {soft_min[1]:g}..{soft_max[1]:g} mm; checking the corners ...")
        g.verify_reach(client, soft_min, soft_max, feed)
        o = origin or ((soft_min[0] + soft_max[0]) / 2, (soft_min[1] + soft_max[1]) / 2)
        park = tuple(min(max(o[i], soft_min[i]), soft_max[i]) for i in range(2))
        client.read_frame(settings)
        wco = client.work_offset()
        if any(abs(v) > 1e-6 for v in wco):
            click.echo(f"work offset (G54 + G92): ({', '.join(f'{v:g}' for v in wco)}) mm; toytown moves in machine "
                       f"coordinates (G53) and refuses to run if it changes")
        gcal = GantryCalibration(steps_per_mm=(settings[100], settings[101], settings.get(102, 1.0)),
                                 travel=(settings[130], settings[131], settings.get(132, 1.0)), soft_min=soft_min,
                                 soft_max=soft_max, park=park, feed_rate=feed, home_on_connect=homing,
                                 force_origin=client.frame.force_origin, homing_dir_mask=client.frame.homing_dir_mask,
                                 work_offset=wco)
        acal = ArenaCalibration(origin=o, scale=arena_scale, rotation=math.radians(arena_rotation))
        room = min(o[0] - soft_min[0], soft_max[0] - o[0], o[1] - soft_min[1], soft_max[1] - o[1]) / arena_scale
        lo = client.frame.low
        click.echo(f"world origin at table ({o[0]:g}, {o[1]:g}) mm (machine {o[0] + lo[0]:g}, {o[1] + lo[1]:g}), "
                   f"{arena_scale:g} mm per m: room for an arena "
                   f"{room:.2f} m in radius")
        g.move(client, *park, feed=feed)
        path, missing = write_sections(calibration, rig_id, gantry=gcal, arena=acal)
        _written(path, "[gantry] and [arena]", missing)
    finally:
        if cam is not None:
            cam.close()
        _stop(client)
        client.close()


def _stop(client) -> None:
    """Stop motion on every way out of a step that moves the carriage (error, Ctrl-C or done):
    feed hold and reset while moving, nothing while idle (a feed hold then would suspend GRBL)."""
    from rig.gantry.safety import absorb_interrupts

    with absorb_interrupts():
        try:
            if client.locked or client.moving:
                client.stop() if not client.locked else client.soft_reset()
        except Exception:  # the port may be gone already; closing is all that is left
            try:
                if client.moving:
                    client.feed_hold()
            except Exception:
                pass


@command.command("touch")
@click.option("--port", required=True, help="The touch board's port (mocktouch://NAME simulates one).")
@click.option("--layout", default=None, help="Sensors round the mirror, KIND@DEGREES,... (machine bearings; "
                                              "default: 4 bumpers at 0/90/180/270 and 4 whiskers at +-40 and +-140).")
@click.option("--timeout", default=30.0, show_default=True, help="Seconds to wait for each press.")
@common
def touch(port, layout, timeout, calibration, rig_id, yes) -> None:
    """Press each touch sensor in turn; record which channel it is and its threshold."""
    import numpy as np

    from calibration.file import write_sections
    from calibration.touch import DEFAULT_LAYOUT, parse_layout, rest_levels, touch_calibration, wait_for_press, wait_for_release
    from rig.gantry import open_serial
    from rig.gantry.calibration import TouchCalibration
    from rig.gantry.grbl import MonotonicClock
    from rig.gantry.touch import TouchBoard

    sensors = parse_layout(layout or DEFAULT_LAYOUT)
    if port.startswith("mocktouch://"):
        enable_simulated_gantry()
    transport = open_serial(port, "touch board")
    clock = getattr(transport, "clock", None) or MonotonicClock()
    board = TouchBoard(transport, TouchCalibration(), clock, port=port)
    try:
        click.echo(f"touch board {port}: {board.identify()}; bearings below are machine angles (+x = 0, +y = 90 deg)")
        _ready("Keep every sensor released.", yes)
        rest = []
        for _ in range(10):
            rest.append(board.raw())
            clock.sleep(0.02)
        mean, noise = rest_levels(np.array(rest))
        click.echo(f"{mean.size} channels at rest: " + " ".join(f"{v:.0f}" for v in mean))
        presses = []
        for i, s in enumerate(sensors, 1):
            click.echo(f"[{i}/{len(sensors)}] press and hold {s.describe()} ...")
            p = wait_for_press(board.raw, clock, mean, noise, timeout=timeout)
            click.echo(f"  channel {p.channel}: {p.rest:.0f} at rest, {p.pressed:.0f} pressed; release it")
            wait_for_release(board.raw, clock, mean, noise, timeout=timeout)
            presses.append(p)
        cal = touch_calibration(sensors, presses)
        path, missing = write_sections(calibration, rig_id, touch=cal)
        _written(path, "[touch]", missing)
    finally:
        board.close()


@command.command("brightness")
@click.option("--camera", "camera_src", required=True, help="Camera: device index, file, stream URL, or sim://NAME.")
@click.option("--from", "source", type=click.Choice(["targets", "scene"]), default="targets", show_default=True,
              help="Black and white targets round the mirror, or the scene's own darkest and brightest surfaces.")
@click.option("--frames", default=8, show_default=True, type=click.IntRange(1, 200), help="Frames averaged for each level.")
@common
def brightness(camera_src, source, frames, calibration, rig_id, yes) -> None:
    """The pixel levels that receptors read as brightness 0 and 1."""
    from calibration.brightness import from_scene, from_targets
    from calibration.file import write_sections

    mirror_cal = _need(calibration, "mirror", "mirror")
    cam = _camera(camera_src)
    try:
        if source == "targets":
            arena = _arena(calibration)
            cam.stage(_target("black-target", arena, brightness=0.0))
            _ready("Surround the mirror with black (matt black card under and round it), in the rig's usual light.", yes)
            dark = _frames(cam, frames)
            cam.stage(_target("white-target", arena, brightness=1.0))
            _ready("Now surround it with white, in the same light.", yes)
            res = from_targets(dark, _frames(cam, frames), mirror_cal)
        else:
            res = from_scene(_frames(cam, frames), mirror_cal)
        for w in res.warnings:
            click.echo(f"warning: {w}")
        b = res.calibration
        click.echo(f"brightness: level {b.dark:g} reads 0, level {b.bright:g} reads 1")
        path, missing = write_sections(calibration, rig_id, brightness=b)
        _written(path, "[brightness]", missing)
    finally:
        cam.close()
