"""GantryRig: the toytown gantry as a ``Rig`` of one robot (paper §6.1).

The carriage carries the camera and the conical mirror, which is the robot's body; the
robot's heading exists only in software. One step: motor signals (negated under
``polarity_reversal``) → the five wheel rates → wheel speeds (× 1 + ``motor_noise``·N(0,1)
each) → ``wheel_kinematics``, the sim's own → the virtual pose, stopped at the walls →
the machine target through the calibration → the soft-limit check (the target sent is
recorded in ``log``) → the move → a frame → the panorama → the receptors, rotated by
the virtual heading → touch (board, or virtual from the scene).

Wall model: the virtual body is a disc of ``RobotParams.radius`` world metres (on the
table, radius × the calibration's arena scale mm). Solid things are the arena's walls,
the footprints of the scene's cylinders, boxes and walls (``rig.gantry.obstacles``;
marks are floor paint) and the soft limits, which act as walls so the carriage's axis
never leaves them. Objects are placed where they stand at the step's end time (steps ×
control period, as in the sim), so a moving object is met where it has got to. The body
*stops*: its step's straight-line displacement is cut back to the last clear point along
the path (the path is sampled every quarter radius, then the first blocked stretch is
bisected to 1e-9 of the step), and it turns as asked (a disc's turn cannot collide).
Nothing is tunnelled through, since every sample of the path is checked. A stopped body
touches what stopped it, so the bumper on that side reads 1, as in the sim (which
bounces or skids by the paper's rules instead: the gantry's body only stops). A moving
object that comes onto the body pushes it out along the contact normal (a few passes,
the room's walls included) before the step's own motion; a body squeezed so it cannot
be cleared keeps its pose for the step (logged; the only case a body may overlap an
object). The body never ends a step inside a still object. Targets then pass the
soft-limit check as before, whatever the wall model did.

Scene time for the camera: before each frame the rig calls ``set_scene_time(t)`` on the
camera's frame source if it has one (the simulated camera ``sim://`` does: it renders
moving objects at ``t``); a real camera has no such method and sees the real table.

Modes: ``stepped`` (move with G1, wait for Idle, grab a frame: time slowed to suit the
machine; status polled at 5 Hz after the move's expected time) and ``continuous`` (a
``$J=`` jog per step at the control rate, frames taken while moving, one status report
per control period: 10 Hz at 0.1 s, interface.md's "10Hz may be possible"; the carriage
lags the virtual pose a little).

Every failure — an exception, Ctrl-C, a lost port, a timeout, an ALARM, the watchdog —
first stops motion: feed hold while a move is under way (then, once the hold is
complete, a reset so the firmware is not left suspended), jog cancel while jogging,
nothing while idle (a feed hold while idle suspends GRBL: state Hold:0). The stop
sequence is shielded from a second Ctrl-C. Then it raises one RigError naming the cause
and how the gantry was left (Ctrl-C stays a KeyboardInterrupt); details go to logging.
What was recorded before it stays in ``log``; the rig then refuses further steps until
it is closed, and close() parks only a machine that stopped cleanly.

Coordinates: targets, soft limits and the arena live in the table frame ([0, travel],
``rig.gantry.calibration``); the client sends them in machine coordinates with G53 (no
work offset applies) at the calibrated convention's ``machine_low``, and reads positions
back from MPos (or WPos + WCO).
"""

from __future__ import annotations

import logging
import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from rig.gantry.calibration import Calibration
from rig.gantry.camera import Camera
from rig.gantry.grbl import RESET, GrblAlarm, GrblClient, GrblPortError
from rig.gantry.mirror import Retina, Unwarper, noisy_levels
from rig.gantry.obstacles import Footprints, nearest_contact
from rig.gantry.safety import SoftLimits, Watchdog, absorb_interrupts
from rig.gantry.touch import TouchBoard, body_clearance, virtual_touch
from rig.interface import (
    Observation, Optics, RigBase, RigError, RobotParams, as_motor_array, quantise_motors, stack_acceptances, stack_elevations, stack_optics,
    wheel_kinematics,
)
from rig.scene import Scene

log = logging.getLogger(__name__)

MODES = ("stepped", "continuous")


@dataclass(frozen=True)
class StepRecord:
    """One move the rig made: the virtual pose, the target it asked for, what it sent."""

    step: int
    pose: tuple[float, float, float]
    target: tuple[float, float]
    sent: tuple[float, float]
    clipped: bool
    line: str


class GantryRig(RigBase):
    """One robot on the gantry; a ``rig.interface.Rig`` (see the module docstring)."""

    robots = 1

    def __init__(self, client: GrblClient, camera: Camera, calibration: Calibration, *, touch: TouchBoard | None = None,
                 params: RobotParams | None = None, mode: str = "stepped", motor_noise: float = 0.0,
                 polarity_reversal: bool = False, watchdog_timeout: float = 5.0, panorama: tuple[int, int] = (360, 90),
                 position_tolerance: float = 0.05, name: str | None = None, seed: int | None = None,
                 first_step_grace: float = 120.0) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if motor_noise < 0:
            raise ValueError(f"motor_noise must be >= 0, got {motor_noise}")
        self.client, self.camera, self.cal, self.touch_board = client, camera, calibration, touch
        self.params = params or RobotParams()
        self.mode = mode
        self.motor_noise = float(motor_noise)
        self.polarity_reversal = bool(polarity_reversal)
        self.name = name or client.port
        self.limits = SoftLimits.from_calibration(calibration.gantry)
        self.unwarper = Unwarper(calibration.mirror, *panorama)
        self.position_tolerance = position_tolerance
        self.log: list[StepRecord] = []
        self.fault: str | None = None
        self._closed = False
        self._jogging = False
        self._scene: Scene | None = None
        self._objects: Footprints | None = None
        self._pose = np.zeros(3)
        self._steps = 0
        self._sent: np.ndarray | None = None
        self._retina: Retina | None = None
        self.panorama: np.ndarray | None = None
        """The panorama (elevation × azimuth, grey levels) the receptors were last sampled from."""
        self.struck = np.full(1, np.nan)
        """(1,) angle of the direction to what stopped the body in the last step; NaN if nothing (``rig.swap``)."""
        self._seeds = np.random.SeedSequence(seed)
        self._rng = np.random.default_rng(self._seeds.spawn(1)[0])
        self._camera_checked = False
        self.first_step_grace = float(first_step_grace)
        """s the watchdog allows before the first step after a reset (a cold run compiles kernels then)."""
        low = tuple(calibration.gantry.machine_low)
        if client.frame is None:
            client.origin = low
        elif tuple(client.origin) != low:
            raise RigError(f"{self.name}: the machine's coordinate convention ({client.frame.describe()}) is not the "
                           f"calibration's ({calibration.gantry.convention}); re-run `rig calibrate gantry`")
        self.watchdog = Watchdog(watchdog_timeout, self._on_watchdog, self.name)

    # ------------------------------------------------------------------ the protocol

    def reset(self, scene: Scene, optics: Optics | Sequence[Optics], poses: np.ndarray, *, seed=None) -> Observation:
        self.watchdog.disarm()
        self._check_usable()
        if not isinstance(scene, Scene):
            raise RigError(f"{self.name}: reset needs a rig.scene.Scene, got {type(scene).__name__}")
        rp = self.params
        if scene.arena.inscribed() <= rp.radius:
            raise RigError(f"{self.name}: scene {scene.name}: the arena is too small for a robot of radius {rp.radius} m")
        try:
            acc, dirs, mask = stack_optics(optics, 1)
            elev = stack_elevations(optics, 1)
            accs = stack_acceptances(optics, 1)
        except ValueError as e:
            raise RigError(f"{self.name}: reset: {e}") from None
        grid = optics.grid if isinstance(optics, Optics) else optics[0].grid
        p = np.array(poses, dtype=float, copy=True)
        if p.shape != (1, 3):
            raise RigError(f"{self.name}: reset: poses must have shape (1, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise RigError(f"{self.name}: reset: poses must be finite")
        self._scene = scene
        self._objects = Footprints.of(scene)
        self._check_arena(scene)
        gap = float(self._free(p[0, :2], 0.0))
        if gap < -1e-9:
            raise RigError(f"{self.name}: reset: start pose ({p[0, 0]:.3f}, {p[0, 1]:.3f}) puts the body {-gap:.3f} m into "
                           f"{self._what_at(p[0, :2], 0.0)} of scene {scene.name}")
        p[0, 2] = math.atan2(math.sin(p[0, 2]), math.cos(p[0, 2]))
        self._retina = Retina(self.unwarper, self.cal.brightness, float(acc[0]) if accs is None else accs[0, mask[0]],
                              dirs[0, mask[0]], grid, None if elev is None else elev[0, mask[0]])
        if np.ndim(seed) > 0:
            seed = int(np.asarray(seed).reshape(-1)[0])
        self._rng = np.random.default_rng(seed if seed is not None else self._seeds.spawn(1)[0])
        self._steps = 0
        self.struck = np.full(1, np.nan)
        with self._guard("reset"):
            self.camera.stage(scene)
            self._pose = p[0]
            self._move(p[0], rapid=True)
            obs = self._observe(None)
        self.watchdog.arm(self.first_step_grace)
        return obs

    def step(self, motors: np.ndarray) -> Observation:
        self.watchdog.disarm()
        self._check_usable()
        if self._scene is None:
            raise RigError(f"{self.name}: step before reset")
        m = as_motor_array(motors, 1)[0]  # a malformed array is refused before anything moves
        with self._guard(f"step {self._steps + 1}"):
            if self.polarity_reversal:
                m = -m
            rates = quantise_motors(m)
            speed = rates * self.params.full_speed
            if self.motor_noise > 0:
                speed = speed * (1.0 + self.motor_noise * self._rng.standard_normal(2))
            proposed = wheel_kinematics(self._pose[None], speed[:1], speed[1:], self.params.control_period, self.params)[0]
            pose, normal = self._stop_at_walls(self._pose, proposed, (self._steps + 1) * self.params.control_period)
            self._pose = pose
            self._steps += 1
            self.struck = np.array([np.nan if normal is None else normal])
            self._move(pose, rapid=False)
            obs = self._observe(normal)
        self.watchdog.arm()
        return obs

    def sense_at(self, pose: np.ndarray, struck_normal: float | None = None, *, move: bool = True) -> Observation:
        """One step's senses with the body put at ``pose`` (x, y, heading) by another backend's
        motion (``rig.swap``): the carriage moves there (``move``; through the soft-limit check
        like every move) and the receptors and touch are read there; ``struck_normal`` as in
        ``virtual_touch``. Without ``move`` only virtual touch is read (no frame, no board)."""
        self.watchdog.disarm()
        self._check_usable()
        if self._scene is None:
            raise RigError(f"{self.name}: sense_at before reset")
        p = np.array(pose, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise RigError(f"{self.name}: sense_at needs one finite pose (x, y, heading), got {pose!r}")
        p[2] = math.atan2(math.sin(p[2]), math.cos(p[2]))
        normal = None if struck_normal is None or not math.isfinite(struck_normal) else float(struck_normal)
        with self._guard(f"sense at step {self._steps + 1}"):
            self._pose = p
            self._steps += 1
            self.struck = np.array([np.nan if normal is None else normal])
            if not move:
                t = self._steps * self.params.control_period
                touch = virtual_touch(self._scene.arena, p, self.params, normal, objects=self._objects, time=t)
                obs = Observation(np.zeros((1, 0)), touch[None].astype(float), t)
            else:
                self._move(p, rapid=False)
                obs = self._observe(normal)
        self.watchdog.arm()
        return obs

    def poses(self) -> np.ndarray:
        return self._pose[None].copy()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.watchdog.stop()
        try:
            if self.fault is None:
                with absorb_interrupts("stopping the gantry before parking"):
                    how = self.client.stop()
                log.debug("%s: %s", self.name, how)
                if self.client.status().state == "Alarm":
                    log.warning("%s: not parking: GRBL is in alarm", self.name)
                else:
                    park = np.array(self.cal.gantry.park)
                    sent, _ = self.limits.clip(park)
                    self.client.move_to(sent[0], sent[1], self.cal.gantry.feed_rate)
                    self.client.wait_idle()
                    log.info("%s: parked at (%.1f, %.1f)", self.name, sent[0], sent[1])
            else:
                log.info("%s: not parking after a fault (%s)", self.name, self.fault)
        except BaseException as e:  # close must finish: stop and let go of the ports
            with absorb_interrupts():
                how = self._halt()
            log.warning("%s: close: %s; %s, not parked", self.name, e, how)
        finally:
            for part in (self.client, self.camera, self.touch_board):
                if part is not None:
                    try:
                        part.close()
                    except Exception as e:
                        log.debug("%s: closing %s: %s", self.name, type(part).__name__, e)

    # ------------------------------------------------------------------ safety

    def _check_usable(self) -> None:
        if self._closed:
            raise RigError(f"{self.name}: the gantry rig is closed")
        if self.fault is not None:
            raise RigError(f"{self.name}: the gantry stopped after a fault ({self.fault}); close the rig and reconnect")

    def _halt(self, settle: bool = False) -> str:
        """Stop motion (module docstring); never raises (the port may be gone). Returns how
        the gantry was left, for the fault's one line. ``settle``: after a feed hold, wait
        for the hold to complete and reset, so the firmware is left idle, not suspended."""
        c = self.client
        try:
            if self._jogging or (self.mode == "continuous" and c.moving):
                c.jog_cancel()
                how = "gantry stopped (jog cancel)"
            elif c.moving:
                for _ in range(3):          # idempotent; repeated in case the link loses a byte
                    c.feed_hold()
                how = "gantry stopped (feed hold)"
            else:
                return "gantry idle"
            self._jogging = False
        except Exception as e:
            log.info("%s: could not send feed hold: %s", self.name, e)
            return f"could not send feed hold ({e}): the gantry may still be moving; press its stop button"
        if settle and how.endswith("(feed hold)"):
            try:
                c.stop()
                how = "gantry stopped (feed hold, then reset: position kept)"
            except Exception as e:      # no word from GRBL: wait out the deceleration, then reset blind
                log.info("%s: after the feed hold: %s", self.name, e)
                st = c.settings
                decel = max((st.get(110 + i, 6000.0) / 60.0) / max(st.get(120 + i, 100.0), 1e-3) for i in range(2))
                try:
                    c.clock.sleep(decel + 0.1)
                    c.realtime(RESET)
                    how = "gantry stopped (feed hold, then reset)"
                except Exception as e2:
                    log.info("%s: reset after the feed hold: %s", self.name, e2)
        return how

    def _on_watchdog(self, message: str) -> None:
        self.fault = message            # first: a step racing the watchdog is refused
        how = self._halt()
        log.info("%s: %s; %s", self.name, message, how)

    @contextmanager
    def _guard(self, what: str):
        try:
            yield
        except BaseException as e:
            cause = str(e) if isinstance(e, RigError) else f"{type(e).__name__}: {e}"
            if isinstance(e, KeyboardInterrupt):
                cause = "interrupted"
            self.fault = f"{what}: {cause}"           # recorded before anything else can interrupt
            lost = isinstance(e, GrblPortError)
            with absorb_interrupts():
                if lost and self.client.moving:
                    how = "could not send feed hold: the port is lost; press the gantry's stop button"
                elif isinstance(e, GrblAlarm):
                    how = "GRBL stopped the gantry itself (it needs a reset and homing)"
                else:
                    how = self._halt(settle=not lost and not isinstance(e, GrblAlarm))
            log.info("%s: %s; %s", self.name, self.fault, how)
            if isinstance(e, KeyboardInterrupt):
                self.fault = f"interrupted during {what}"
                raise
            if isinstance(e, RigError):
                e.args = (f"{e.args[0] if e.args else cause}; {how}",)
                raise
            raise RigError(f"{self.name}: {what} failed ({cause}); {how}") from e

    # ------------------------------------------------------------------ geometry

    def _check_arena(self, scene: Scene) -> None:
        a, r = scene.arena, self.params.radius
        hx = (a.radius if a.shape == "circle" else a.width / 2) - r
        hy = (a.radius if a.shape == "circle" else a.depth / 2) - r
        corners = self.cal.arena.to_machine(np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]))
        travel = self.cal.gantry.travel
        if np.any(corners < 0) or np.any(corners[:, 0] > travel[0]) or np.any(corners[:, 1] > travel[1]):
            raise RigError(f"{self.name}: scene {scene.name} at {self.cal.arena.scale:g} mm per metre does not fit the machine's "
                           f"travel {travel[0]:g} x {travel[1]:g} mm")
        if not all(self.limits.contains(c) for c in corners):
            log.warning("%s: the soft limits cut scene %s's arena: the body stops at them as at a wall", self.name, scene.name)

    def _free(self, xy: np.ndarray, t: float) -> np.ndarray:
        """How far (world m) a body at ``xy`` (..., 2) is from stopping at scene time ``t``:
        the arena's walls, the solid objects (placed at ``t``) and the soft limits."""
        xy = np.asarray(xy, float)
        arena = body_clearance(self._scene.arena, xy, self.params.radius)
        soft = self.limits.clearance(self.cal.arena.to_machine(xy)) / self.cal.arena.scale
        free = np.minimum(arena, soft)
        if self._objects is not None and len(self._objects):
            free = np.minimum(free, self._objects.clearance(xy, t) - self.params.radius)
        return free

    def _what_at(self, xy: np.ndarray, t: float) -> str:
        """Names what a body at ``xy`` overlaps most, for messages."""
        xy = np.asarray(xy, float)
        d, _, _, which = nearest_contact(self._scene.arena, self._objects, xy, t)
        soft = self.limits.clearance(self.cal.arena.to_machine(xy)) / self.cal.arena.scale
        if float(soft) < float(d) - self.params.radius:
            return "the soft limits (its carriage outside them)"
        return "a wall" if int(which) < 0 else f"the {self._objects.label(int(which))}"

    def _contact_angle(self, xy: np.ndarray, t: float) -> float:
        """Angle (world) of the direction from a body at ``xy`` to the nearest thing that
        stops it: a room wall, an object's footprint or a side of the soft limits."""
        d, tx, ty, _ = nearest_contact(self._scene.arena, self._objects, xy, t)
        best, angle = float(d) - self.params.radius, math.atan2(float(ty), float(tx))
        m = self.cal.arena.to_machine(xy)
        lo, hi = self.limits.lo, self.limits.hi
        sides = ((m[0] - lo[0], -1.0, 0.0), (hi[0] - m[0], 1.0, 0.0), (m[1] - lo[1], 0.0, -1.0), (hi[1] - m[1], 0.0, 1.0))
        for gap_mm, ux, uy in sides:
            if gap_mm / self.cal.arena.scale < best:
                best = gap_mm / self.cal.arena.scale
                angle = math.atan2(uy, ux) - self.cal.arena.rotation     # machine direction into the world frame
        return angle

    def _yield_to(self, start: np.ndarray, t: float) -> np.ndarray:
        """The body at ``start`` pushed clear of what overlaps it at time ``t`` (a moving
        object came onto it), along the contact normal; ``start`` itself if it cannot be
        cleared in a few passes (squeezed between an object and a wall)."""
        r = self.params.radius
        out = start.copy()
        for _ in range(8):
            if self._free(out[:2], t) >= 0:
                return out
            d, tx, ty, _ = nearest_contact(self._scene.arena, self._objects, out[:2], t)
            depth = r - float(d)
            if depth <= 0:     # only the soft limits overlap: nothing pushes there
                break
            out[0] -= (depth + 1e-9) * float(tx)
            out[1] -= (depth + 1e-9) * float(ty)
        if self._free(out[:2], t) >= 0:
            return out
        log.debug("%s: the body is squeezed at (%.3f, %.3f), t = %.2f s: it keeps its pose", self.name, start[0], start[1], t)
        return start.copy()

    def _stop_at_walls(self, before: np.ndarray, after: np.ndarray, t: float) -> tuple[np.ndarray, float | None]:
        """The pose after a step under the wall model (module docstring), with the solid
        objects at scene time ``t``, and the angle of the direction to what it stopped at."""
        start = before
        if self._objects is not None and self._objects.moving and self._free(before[:2], t) < 0:
            start = self._yield_to(before, t)
        if not np.all(np.isfinite(after)):
            return start.copy(), None
        out = after.copy()
        out[:2] += start[:2] - before[:2]
        delta = out[:2] - start[:2]
        length = float(np.hypot(*delta))
        n = max(1, math.ceil(length / (self.params.radius / 4)))
        s = np.linspace(0.0, 1.0, n + 1)
        free = self._free(start[:2] + s[:, None] * delta, t)
        if np.all(free >= 0):
            return out, None
        if free[0] < 0:          # squeezed: no clear point on the path
            out[:2] = start[:2]
            return out, self._contact_angle(out[:2], t)
        j = int(np.argmax(free < 0))
        lo, hi = float(s[j - 1]), float(s[j])
        while (hi - lo) * max(length, 1e-12) > 1e-9 and hi - lo > 1e-15:
            mid = 0.5 * (lo + hi)
            if self._free(start[:2] + mid * delta, t) >= 0:
                lo = mid
            else:
                hi = mid
        out[:2] = start[:2] + lo * delta
        return out, self._contact_angle(out[:2], t)

    # ------------------------------------------------------------------ motion and sensing

    def _move(self, pose: np.ndarray, rapid: bool) -> None:
        target = self.cal.arena.to_machine(pose[:2])
        sent, clipped = self.limits.clip(target, self._sent)
        if not self.limits.contains(sent):   # cannot happen; the one line no target passes
            raise RigError(f"{self.name}: refusing target {sent} outside the soft limits")
        c = self.client
        if self.mode == "stepped" or rapid:
            if self._jogging:
                c.jog_cancel()
                self._jogging = False
                c.wait_idle()
            line = c.move_to(sent[0], sent[1], self.cal.gantry.feed_rate)
            st = c.wait_idle()
            tol = self.position_tolerance
        else:
            step = 0.0 if self._sent is None else float(np.hypot(*(sent - self._sent)))
            period = self.params.control_period
            t_next = c.clock.now() + period
            line = ""
            if step > 1e-3:
                line = c.jog_to(sent[0], sent[1], 60.0 * step / period * 1.25)
                self._jogging = True
            c.sleep_until(t_next)
            st = c.status()
            if st.state == "Alarm":
                raise GrblAlarm(c.alarm_code if c.lock_pending else None, c.port)
            tol = 3 * self.params.full_speed * self.cal.arena.scale * period + 2.0
        pos = np.array(c.table_position(st))
        err = float(np.hypot(*(pos - sent)))
        if not err <= tol:  # NaN counts as off target
            raise RigError(f"{self.name}: carriage at ({pos[0]:.3f}, {pos[1]:.3f}) is {err:.3f} mm from its target "
                           f"({sent[0]:.3f}, {sent[1]:.3f}): a corrupted command or lost steps")
        self._sent = sent
        self.log.append(StepRecord(self._steps, tuple(float(v) for v in pose), tuple(float(v) for v in target),
                                   tuple(float(v) for v in sent), clipped, line))

    def _observe(self, struck_normal: float | None) -> Observation:
        heading_machine = float(self._pose[2]) + self.cal.arena.rotation
        t = self._steps * self.params.control_period
        eyes = np.zeros(0)
        self.panorama = None
        if self._retina is not None and self._retina.count:
            set_time = getattr(getattr(self.camera, "source", None), "set_scene_time", None)
            if set_time is not None:
                set_time(t)
            frame = self.camera.capture(not_before=self.client.clock.now())
            if not self._camera_checked:
                self.cal.check_camera(frame.image.shape, self.camera.name)
                self._camera_checked = True
            pano = self.unwarper.unwarp(frame.image)
            self.panorama = pano  # the latest unwarped view, for recorders (rig.record)
            raw = self._retina.brightness(pano, heading_machine)
            eyes = noisy_levels(raw, self.params.receptor_noise, self.params.brightness_levels, self._rng)
        touch = virtual_touch(self._scene.arena, self._pose, self.params, struck_normal, objects=self._objects, time=t)
        if self.touch_board is not None:
            board = self.touch_board.read(heading_machine, self.params)
            touch = np.where(np.isnan(board), touch, board)
        return Observation(eyes[None].astype(float), touch[None].astype(float), t)
