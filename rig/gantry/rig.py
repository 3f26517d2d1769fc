"""GantryRig: the toytown gantry as a ``Rig`` of one robot (paper §6.1).

The carriage carries the camera and the conical mirror, which is the robot's body; the
robot's heading exists only in software. One step: motor signals (negated under
``polarity_reversal``) → the five wheel rates → wheel speeds (× 1 + ``motor_noise``·N(0,1)
each) → ``wheel_kinematics``, the sim's own → the virtual pose, stopped at the walls →
the machine target through the calibration → the soft-limit check (the target sent is
recorded in ``log``) → the move → a frame → the panorama → the receptors, rotated by
the virtual heading → touch (board, or virtual from the scene).

Wall model: the virtual body (``RobotParams.radius``, in world metres) stops where it
meets the arena's wall: it moves the largest fraction of its step's straight-line
displacement that keeps it inside, and turns as asked; the soft limits act as walls
too, so the carriage's axis never leaves them. A stopped body touches the wall, so a
bumper reads 1, as in the sim.

Modes: ``stepped`` (move with G1, wait for Idle, grab a frame: time slowed to suit the
machine) and ``continuous`` (a ``$J=`` jog per step at the control rate, frames taken
while moving; the carriage lags the virtual pose a little).

Every failure — an exception, Ctrl-C, a lost port, a timeout, an ALARM, the watchdog —
first sends feed hold (and jog cancel when jogging), then raises one RigError naming
the cause (Ctrl-C stays a KeyboardInterrupt). What was recorded before it stays in
``log``; the rig then refuses further steps until it is closed.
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
from rig.gantry.grbl import GrblClient
from rig.gantry.mirror import Retina, Unwarper, noisy_levels
from rig.gantry.safety import SoftLimits, Watchdog
from rig.gantry.touch import TouchBoard, body_clearance, virtual_touch, walls
from rig.interface import (
    Observation, Optics, RigBase, RigError, RobotParams, as_motor_array, quantise_motors, stack_optics, wheel_kinematics,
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
                 position_tolerance: float = 0.05, name: str | None = None, seed: int | None = None) -> None:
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
        self._pose = np.zeros(3)
        self._steps = 0
        self._sent: np.ndarray | None = None
        self._retina: Retina | None = None
        self._seeds = np.random.SeedSequence(seed)
        self._rng = np.random.default_rng(self._seeds.spawn(1)[0])
        self._camera_checked = False
        self.watchdog = Watchdog(watchdog_timeout, self._on_watchdog, self.name)

    # ------------------------------------------------------------------ the protocol

    def reset(self, scene: Scene, optics: Optics | Sequence[Optics], poses: np.ndarray, *, seed=None) -> Observation:
        self.watchdog.disarm()
        self._check_usable()
        if not isinstance(scene, Scene):
            raise RigError(f"{self.name}: reset needs a rig.scene.Scene, got {type(scene).__name__}")
        if scene.objects:
            raise RigError(f"{self.name}: scene {scene.name} has objects; the gantry's wall model knows only the arena's walls")
        rp = self.params
        if scene.arena.inscribed() <= rp.radius:
            raise RigError(f"{self.name}: scene {scene.name}: the arena is too small for a robot of radius {rp.radius} m")
        try:
            acc, dirs, mask = stack_optics(optics, 1)
        except ValueError as e:
            raise RigError(f"{self.name}: reset: {e}") from None
        grid = optics.grid if isinstance(optics, Optics) else optics[0].grid
        p = np.array(poses, dtype=float, copy=True)
        if p.shape != (1, 3):
            raise RigError(f"{self.name}: reset: poses must have shape (1, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise RigError(f"{self.name}: reset: poses must be finite")
        self._scene = scene
        self._check_arena(scene)
        gap = float(self._free(p[0, :2]))
        if gap < -1e-9:
            raise RigError(f"{self.name}: reset: start pose ({p[0, 0]:.3f}, {p[0, 1]:.3f}) puts the body {-gap:.3f} m into a wall "
                           f"of scene {scene.name} (or its carriage outside the soft limits)")
        p[0, 2] = math.atan2(math.sin(p[0, 2]), math.cos(p[0, 2]))
        self._retina = Retina(self.unwarper, self.cal.brightness, float(acc[0]), dirs[0, mask[0]], grid)
        if np.ndim(seed) > 0:
            seed = int(np.asarray(seed).reshape(-1)[0])
        self._rng = np.random.default_rng(seed if seed is not None else self._seeds.spawn(1)[0])
        self._steps = 0
        with self._guard("reset"):
            self.camera.stage(scene)
            self._pose = p[0]
            self._move(p[0], rapid=True)
            obs = self._observe(None)
        self.watchdog.arm()
        return obs

    def step(self, motors: np.ndarray) -> Observation:
        self.watchdog.disarm()
        self._check_usable()
        if self._scene is None:
            raise RigError(f"{self.name}: step before reset")
        m = as_motor_array(motors, 1)[0]
        with self._guard(f"step {self._steps + 1}"):
            if self.polarity_reversal:
                m = -m
            rates = quantise_motors(m)
            speed = rates * self.params.full_speed
            if self.motor_noise > 0:
                speed = speed * (1.0 + self.motor_noise * self._rng.standard_normal(2))
            proposed = wheel_kinematics(self._pose[None], speed[:1], speed[1:], self.params.control_period, self.params)[0]
            pose, normal = self._stop_at_walls(self._pose, proposed)
            self._pose = pose
            self._steps += 1
            self._move(pose, rapid=False)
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
                self._stop_motion()
                park = np.array(self.cal.gantry.park)
                sent, _ = self.limits.clip(park)
                self.client.move_to(sent[0], sent[1], self.cal.gantry.feed_rate)
                self.client.wait_idle()
                log.info("%s: parked at (%.1f, %.1f)", self.name, sent[0], sent[1])
            else:
                self._halt()
                log.warning("%s: not parking after a fault (%s)", self.name, self.fault)
        except BaseException as e:  # close must finish: stop and let go of the ports
            log.error("%s: close: %s; feed hold sent, not parked", self.name, e)
            self._halt()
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

    def _halt(self) -> None:
        """Feed hold, and jog cancel when jogging; never raises (the port may be gone)."""
        try:
            for _ in range(3):          # idempotent; repeated in case the link loses a byte
                self.client.feed_hold()
            if self._jogging or self.mode == "continuous":
                self.client.jog_cancel()
            self._jogging = False
        except Exception as e:
            log.error("%s: could not send feed hold: %s", self.name, e)

    def _on_watchdog(self, message: str) -> None:
        self._halt()
        self.fault = message

    @contextmanager
    def _guard(self, what: str):
        try:
            yield
        except BaseException as e:
            self._halt()
            if isinstance(e, KeyboardInterrupt):
                self.fault = f"interrupted during {what}"
                raise
            cause = str(e) if isinstance(e, RigError) else f"{type(e).__name__}: {e}"
            self.fault = f"{what}: {cause}"
            log.error("%s: %s; gantry stopped (feed hold)", self.name, self.fault)
            if isinstance(e, RigError):
                raise
            raise RigError(f"{self.name}: {what} failed ({cause}); gantry stopped") from e

    def _stop_motion(self) -> None:
        st = self.client.status()
        if st.state == "Jog":
            self.client.jog_cancel()
            self._jogging = False
            self.client.wait_idle()
        elif st.state in ("Run", "Hold"):
            self.client.feed_hold()
            self.client.soft_reset()
        self.client.wait_acks()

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

    def _free(self, xy: np.ndarray) -> np.ndarray:
        """How far (world m) a body at ``xy`` is from stopping: arena walls and soft limits."""
        arena = body_clearance(self._scene.arena, np.asarray(xy, float), self.params.radius)
        soft = self.limits.clearance(self.cal.arena.to_machine(xy)) / self.cal.arena.scale
        return np.minimum(arena, soft)

    def _stop_at_walls(self, before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, float | None]:
        """The pose after a step under the wall model, and the normal's angle of a wall it stopped at."""
        if not np.all(np.isfinite(after)):
            return before.copy(), None
        if self._free(after[:2]) >= 0:
            return after, None
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self._free(before[:2] + mid * (after[:2] - before[:2])) >= 0:
                lo = mid
            else:
                hi = mid
        out = after.copy()
        out[:2] = before[:2] + lo * (after[:2] - before[:2])
        clear, nx, ny = walls(self._scene.arena, out[:1], out[1:2])
        i = int(np.argmin(clear[:, 0]))
        return out, math.atan2(float(ny[i, 0]), float(nx[i, 0]))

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
                from rig.gantry.grbl import GrblAlarm
                raise GrblAlarm(None, c.port)
            tol = 3 * self.params.full_speed * self.cal.arena.scale * period + 2.0
        pos = np.array(st.position(c.wco)[:2])
        err = float(np.hypot(*(pos - sent)))
        if err > tol:
            raise RigError(f"{self.name}: carriage at ({pos[0]:.3f}, {pos[1]:.3f}) is {err:.3f} mm from its target "
                           f"({sent[0]:.3f}, {sent[1]:.3f}): a corrupted command or lost steps")
        self._sent = sent
        self.log.append(StepRecord(self._steps, tuple(float(v) for v in pose), tuple(float(v) for v in target),
                                   tuple(float(v) for v in sent), clipped, line))

    def _observe(self, struck_normal: float | None) -> Observation:
        heading_machine = float(self._pose[2]) + self.cal.arena.rotation
        eyes = np.zeros(0)
        if self._retina is not None and self._retina.count:
            frame = self.camera.capture(not_before=self.client.clock.now())
            if not self._camera_checked:
                self.cal.check_camera(frame.image.shape, self.camera.name)
                self._camera_checked = True
            pano = self.unwarper.unwarp(frame.image)
            raw = self._retina.brightness(pano, heading_machine)
            eyes = noisy_levels(raw, self.params.receptor_noise, self.params.brightness_levels, self._rng)
        touch = virtual_touch(self._scene.arena, self._pose, self.params, struck_normal)
        if self.touch_board is not None:
            board = self.touch_board.read(heading_machine, self.params)
            touch = np.where(np.isnan(board), touch, board)
        return Observation(eyes[None].astype(float), touch[None].astype(float), self._steps * self.params.control_period)
