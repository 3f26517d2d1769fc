"""The machine: GRBL's settings, the travel, soft limits inside it, and the steps per mm.

Functions take a connected ``rig.gantry.grbl.GrblClient`` (and, for the steps check, a
``grab() -> frame`` callable) and return results; nothing here prompts or prints.

- ``check_settings``: what GRBL reports ($$) that toytown cannot work with (problems) or
  that the user should know (warnings: homing, soft or hard limits off).
- ``home``: reset, then home (or unlock a machine without homing).
- ``probe_travel``: with hard limits on, find each far limit switch by crawling towards
  it with GRBL's soft limits off; the ALARM:1 it raises is the measurement. Recovery
  follows the firmware: wait for ``[MSG:Reset to continue]`` (a reset before it is
  dropped), reset (the position is kept), then with ``$21=0`` unlock and back off the
  switch (it shares its pin with the home switch, so homing from it fails with ALARM:8
  and releasing it with hard limits on is another ALARM:1), restore ``$21`` and home.
  ``$20`` and ``$21`` are restored on every way out. ``travel_from`` takes the smaller of
  the switch's distance and ``$130``/``$131``.
- Positions here are the table frame (``rig.gantry.grbl.MachineFrame``): [0, travel]
  whatever the machine's coordinate convention; the client sends machine coordinates.
- ``soft_limits`` a margin inside the travel; ``verify_reach`` drives to their corners.
- ``check_steps``: a target of two marks a known distance apart on the floor. The
  carriage views the first mark, moves by the marks' spacing and views the second: if
  the steps per mm are right the second looks exactly as the first did. What is left is
  measured by phase correlation (``cv2.phaseCorrelate``) of the patch round the mark and
  turned into millimetres by two small moves that give the image's local Jacobian, so
  no image scale or mirror model enters the result.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import cv2
import numpy as np

from rig.gantry.calibration import CalibrationError, MirrorCalibration
from rig.gantry.grbl import GrblAlarm, GrblClient, GrblTimeout
from rig.gantry.safety import absorb_interrupts

log = logging.getLogger(__name__)

STEP = "gantry"
REQUIRED = {100: "X steps/mm", 101: "Y steps/mm", 110: "X max rate", 111: "Y max rate", 120: "X acceleration",
            121: "Y acceleration", 130: "X max travel", 131: "Y max travel"}


@dataclass(frozen=True)
class SettingsReport:
    settings: dict[int, float]
    problems: tuple[str, ...]     # toytown cannot run the machine like this
    warnings: tuple[str, ...]     # it can, but the user should know

    @property
    def ok(self) -> bool:
        return not self.problems


def check_settings(settings: Mapping[int, float]) -> SettingsReport:
    """Check GRBL's ``$$`` settings for what toytown relies on."""
    s = dict(settings)
    problems, warnings = [], []
    for key, what in REQUIRED.items():
        if key not in s:
            problems.append(f"GRBL did not report ${key} ({what})")
        elif not s[key] > 0:
            problems.append(f"${key}={s[key]:g} ({what}) must be positive")
    if s.get(13, 0):
        problems.append("$13=1 reports positions in inches; set $13=0 (toytown works in mm)")
    if not s.get(22, 0):
        warnings.append("homing is off ($22=0): positions count from where the carriage stood at power-up, "
                        "so the calibration holds only if it always starts there")
    if not s.get(20, 0):
        warnings.append("GRBL's soft limits are off ($20=0): toytown checks every target itself, "
                        "but $20=1 also guards other senders")
    if not s.get(21, 0):
        warnings.append("hard limits are off ($21=0): nothing stops the carriage at the ends of its travel; "
                        "the travel cannot be probed")
    return SettingsReport(s, tuple(problems), tuple(warnings))


def home(client: GrblClient, *, homing: bool) -> tuple[float, float]:
    """Soft reset, then home (``homing``) or unlock; returns the machine position."""
    client.soft_reset()
    if homing:
        client.home()
    elif client.status().state == "Alarm":
        client.unlock()
    st = client.wait_idle(timeout=client.timeouts.homing)
    return client.table_position(st)


def move(client: GrblClient, x: float, y: float, feed: float) -> tuple[float, float]:
    """Absolute move (table frame), waited for; returns where GRBL says the carriage stopped."""
    client.move_to(x, y, feed)
    st = client.wait_idle()
    return client.table_position(st)


# ---------------------------------------------------------------------------- travel


def probe_travel(client: GrblClient, settings: Mapping[int, float], axis: int, *, feed: float = 600.0,
                 beyond: float = 0.25, start: float = 0.5, back_off: float = 5.0) -> float | None:
    """How far (mm) from the homed end of ``axis`` (0 = X, 1 = Y) its far limit switch trips,
    or None if none trips within ``beyond`` × ``$13x`` past the configured travel.

    The carriage goes quickly to ``start`` × the travel from the home end, then crawls at
    ``feed`` mm/min on past the travel with GRBL's soft limits off; the hard-limit alarm
    stops it at the switch, and the position GRBL keeps across the reset is the
    measurement. Recovery as in the module docstring; on every way out (an error, Ctrl-C)
    the machine is stopped, reset, homed, and ``$20``/``$21`` are as they were. Needs hard
    limits ($21=1) and homing ($22=1) on, and ``client.frame`` (``read_frame``).
    """
    if not settings.get(21, 0) or not settings.get(22, 0):
        raise CalibrationError("probing the travel needs hard limits ($21=1) and homing ($22=1) on", STEP)
    frame = client.frame or client.read_frame(dict(settings))
    name = "XY"[axis]
    travel = float(settings[130 + axis])
    home_end = 0.0 if frame.homing_dir_mask >> axis & 1 else travel     # table coordinate of MPos's home corner
    away = 1.0 if home_end == 0.0 else -1.0
    soft, hard = int(settings.get(20, 0)), int(settings.get(21, 0))
    found = None
    try:
        if soft:
            client.command("$20=0")
        for s in (start, 0.0):
            here = list(client.table_position())
            target = list(here)
            target[axis] = home_end + away * s * travel
            try:
                if s:
                    move(client, *target, feed=feed * 5)
                target[axis] = home_end + away * travel * (1 + beyond)
                client.move_to(*target, feed)
                client.wait_idle()
            except GrblAlarm as e:
                if e.code != 1:
                    raise
                client.soft_reset()                      # after [MSG:Reset to continue]; GRBL keeps the position
                at = client.table_position()[axis]
                _off_the_switch(client, axis, away, back_off, hard)
                if s and abs(at - home_end) < s * travel:   # tripped on the quick approach: crawl from home instead
                    continue
                found = abs(at - home_end)
                log.info("%s: %s far limit switch %.2f mm from the home end", client.port, name, found)
            break
    finally:
        with absorb_interrupts("restoring the machine after the travel probe"):
            try:
                _recover(client, axis, away, back_off, hard)
            finally:
                for key, want in ((21, hard), (20, soft)):
                    try:
                        client.command(f"${key}={want}")
                    except Exception as e:      # reported, and the caller's error (if any) stays the one raised
                        log.error("%s: could not restore $%d=%d: %s; set it by hand", client.port, key, want, e)
    return found


def _off_the_switch(client: GrblClient, axis: int, away: float, back_off: float, hard: int) -> None:
    """Carriage on a far switch after ALARM:1 and a reset: with hard limits off, unlock,
    back off towards home, hard limits back, home (the position is marked lost)."""
    client.command("$21=0")
    client.unlock()
    here = list(client.table_position())
    here[axis] -= away * back_off
    client.move_to(*here, 600.0)
    client.wait_idle()
    client.command(f"$21={hard}")
    client.home()
    client.wait_idle(timeout=client.timeouts.homing)


def _recover(client: GrblClient, axis: int, away: float, back_off: float, hard: int) -> None:
    """Whatever state the probe left: stop, reset, get off a switch, and home."""
    if client.locked:
        client.soft_reset()
    else:
        try:
            client.stop()
        except GrblTimeout:
            client.soft_reset()
    st = client.status()
    if st.state == "Alarm":
        if "XYZ"[axis] in st.pins:
            _off_the_switch(client, axis, away, back_off, hard)
        else:
            client.home()
            client.wait_idle(timeout=client.timeouts.homing)


@dataclass(frozen=True)
class Travel:
    travel: tuple[float, float]          # mm, the usable travel per axis
    configured: tuple[float, float]      # $130, $131
    switches: tuple[float | None, float | None]   # where the far switches tripped (None: not probed / not found)

    @property
    def differs(self) -> bool:
        return any(abs(t - c) > 0.5 for t, c in zip(self.travel, self.configured))

    def start(self, frame) -> tuple[float, float]:
        """Table coordinate (mm) where the usable travel begins: 0 on an axis homing to its
        negative end; ``$13x`` − travel on one homing to its positive end (the table frame
        counts from −``$13x``, so a shorter travel starts further in)."""
        return tuple(0.0 if frame.homing_dir_mask >> i & 1 else self.configured[i] - self.travel[i] for i in range(2))


def travel_from(settings: Mapping[int, float], switches=(None, None), pull_off: float | None = None) -> Travel:
    """The usable travel: ``$130``/``$131``, or less where a far switch trips before it
    (``switches``: mm from the home end; less the homing pull-off ``$27``, so the carriage
    never reaches the switch)."""
    po = float(settings.get(27, 1.0)) if pull_off is None else pull_off
    conf = (float(settings[130]), float(settings[131]))
    t = tuple(c if sw is None else min(c, math.floor((sw - po) * 10) / 10) for c, sw in zip(conf, switches))
    if min(t) <= 0:
        raise CalibrationError(f"the measured travel {t} is not positive", STEP)
    return Travel(t, conf, tuple(switches))


def soft_limits(travel: tuple[float, float], margin: float, start: tuple[float, float] = (0.0, 0.0)
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    """``margin`` mm inside [start, start + travel] (table frame) on each axis: (soft_min, soft_max)."""
    if margin < 0 or any(2 * margin >= t for t in travel):
        raise CalibrationError(f"a soft-limit margin of {margin:g} mm leaves no room in a travel of {travel}", STEP)
    return (start[0] + margin, start[1] + margin), (start[0] + travel[0] - margin, start[1] + travel[1] - margin)


def verify_reach(client: GrblClient, soft_min, soft_max, feed: float) -> list[tuple[float, float]]:
    """Drive to the soft limits' four corners; GRBL must take each without an alarm."""
    out = []
    for x, y in ((soft_min[0], soft_min[1]), (soft_max[0], soft_min[1]), (soft_max[0], soft_max[1]), (soft_min[0], soft_max[1])):
        got = move(client, x, y, feed)
        if math.dist(got, (x, y)) > 0.05:
            raise CalibrationError(f"asked for ({x:.1f}, {y:.1f}) mm, GRBL stopped at ({got[0]:.2f}, {got[1]:.2f})", STEP)
        out.append(got)
    return out


# ---------------------------------------------------------------------------- steps per mm


@dataclass(frozen=True)
class StepsCheck:
    axis: int                  # 0 = X, 1 = Y
    commanded: float           # mm asked for (the marks' spacing)
    moved: float               # mm the carriage really moved along the axis
    across: float              # mm the second mark sits off the axis through the first (the target's misalignment)
    steps_per_mm: float        # what GRBL uses ($100/$101)
    response: float            # phase correlation peak (0..1): how clear the mark was

    @property
    def error(self) -> float:
        """Fraction by which the real move differs from the commanded one."""
        return self.moved / self.commanded - 1.0

    @property
    def corrected(self) -> float:
        """The steps per mm that would make the move exact."""
        return self.steps_per_mm * self.commanded / self.moved


def find_mark(frame: np.ndarray, mirror: MirrorCalibration, margin: float = 6.0) -> tuple[float, float, float]:
    """The clearest dark mark in the mirror: (x, y) centroid and size (px, the blob's radius)."""
    img = frame.astype(np.float32)
    bg = cv2.medianBlur(np.clip(frame, 0, 255).astype(np.uint8), 41).astype(np.float32)
    dark = cv2.GaussianBlur(bg - img, (0, 0), 1.0)
    h, w = img.shape
    v, u = np.mgrid[0:h, 0:w]
    rho = np.hypot(u - mirror.centre[0], v - mirror.centre[1])
    dark[(rho < mirror.inner_radius + margin * 3) | (rho > mirror.outer_radius - margin)] = 0.0
    peak = float(dark.max())
    if peak < 15.0:
        raise CalibrationError("no mark seen in the mirror (is the target on the floor, dark marks on white?)", STEP)
    n, labels, stats, cents = cv2.connectedComponentsWithStats((dark > 0.5 * peak).astype(np.uint8))
    mass = np.array([dark[labels == i].sum() for i in range(1, n)])
    i = int(np.argmax(mass)) + 1
    return float(cents[i][0]), float(cents[i][1]), float(math.sqrt(stats[i][cv2.CC_STAT_AREA] / math.pi))


def _patch(img: np.ndarray, cx: float, cy: float, half: int, mirror: MirrorCalibration | None):
    """The square round (cx, cy), kept inside the image, and its corner; what lies off the
    mirror's annulus (rim and apex do not move with the carriage) is filled with the median."""
    h, w = img.shape
    if 2 * half > min(h, w):
        raise CalibrationError("the mark looks too big to compare", STEP)
    x0 = min(max(int(round(cx)) - half, 0), w - 2 * half)
    y0 = min(max(int(round(cy)) - half, 0), h - 2 * half)
    p = img[y0: y0 + 2 * half, x0: x0 + 2 * half].astype(np.float64)
    if mirror is not None:
        v, u = np.mgrid[y0: y0 + 2 * half, x0: x0 + 2 * half]
        rho = np.hypot(u - mirror.centre[0], v - mirror.centre[1])
        off = (rho > mirror.outer_radius - 3.0) | (rho < mirror.inner_radius + 3.0)
        if off.all():
            raise CalibrationError("the mark lies off the mirror", STEP)
        p[off] = np.median(p[~off])
    return p, np.array([x0, y0], float)


def _dark_centre(p: np.ndarray) -> np.ndarray | None:
    wgt = np.clip(np.median(p) - p, 0.0, None)
    if wgt.sum() <= 0:
        return None
    ys, xs = np.mgrid[0: p.shape[0], 0: p.shape[1]]
    return np.array([(wgt * xs).sum(), (wgt * ys).sum()]) / wgt.sum()


def image_shift(a: np.ndarray, b: np.ndarray, at: tuple[float, float], half: int = 32,
                mirror: MirrorCalibration | None = None) -> tuple[np.ndarray, float]:
    """How far (px, x right / y down) the pattern round ``at`` in ``a`` has moved in ``b``:
    a coarse step from the dark mass, then ``cv2.phaseCorrelate`` of windowed patches."""
    pa, oa = _patch(a, at[0], at[1], half, mirror)
    ca = _dark_centre(pa)
    guess = np.zeros(2)
    for _ in range(3):
        pb, ob = _patch(b, at[0] + guess[0], at[1] + guess[1], half, mirror)
        cb = _dark_centre(pb)
        if ca is None or cb is None:
            break
        step = np.round(ob + cb - (oa + ca) - guess)
        if not step.any():
            break
        guess += step
    pb, ob = _patch(b, at[0] + guess[0], at[1] + guess[1], half, mirror)
    win = cv2.createHanningWindow((2 * half, 2 * half), cv2.CV_64F)
    (dx, dy), response = cv2.phaseCorrelate(pa - pa.mean(), pb - pb.mean(), win)
    return ob - oa + np.array([dx, dy]), float(response)


def check_steps(client: GrblClient, grab: Callable[[], np.ndarray], mirror: MirrorCalibration, mark_a, mark_b, *,
                view_distance: float = 100.0, steps_per_mm: float, feed: float = 3000.0, probe: float = 3.0,
                approach: float = 5.0, half: int = 32) -> StepsCheck:
    """Measure the real length of a commanded move of ``mark_b − mark_a`` (machine mm, along X
    or Y) with the target's marks: see the module docstring. Every stop is approached from
    the same side (``approach`` mm before it) so backlash does not enter."""
    a, b = np.asarray(mark_a, float), np.asarray(mark_b, float)
    spacing = b - a
    axis = int(np.argmax(np.abs(spacing)))
    length = float(spacing[axis])
    if abs(length) < 20.0 or abs(spacing[1 - axis]) > 0.05 * abs(length):
        raise CalibrationError(f"the target's marks must lie at least 20 mm apart along X or Y, got spacing {spacing}", STEP)
    side = np.zeros(2)
    side[1 - axis] = -view_distance                     # view the mark from beside the move: its shift shows tangentially
    p1 = a + side

    def stop(p: np.ndarray) -> np.ndarray:
        move(client, *(p - approach), feed=feed)
        move(client, *p, feed=feed)
        return np.asarray(grab(), dtype=np.float32)

    f0 = stop(p1)
    mx, my, size = find_mark(f0, mirror)
    half = int(max(half, 3 * size))
    fx = stop(p1 + np.array([probe, 0.0]))
    fy = stop(p1 + np.array([0.0, probe]))
    sx, rx = image_shift(f0, fx, (mx, my), half, mirror)
    sy, ry = image_shift(f0, fy, (mx, my), half, mirror)
    jac = np.column_stack([sx, sy]) / probe             # px per mm of carriage move
    if abs(np.linalg.det(jac)) < 1e-3:
        raise CalibrationError("the mark's image did not move with the carriage: is the camera on the carriage?", STEP)
    asked = spacing.copy()
    last = math.inf
    for _ in range(3):
        # the second mark, seen from ``asked`` further on, looks like the first seen from a
        # carriage displaced by delta (= the real move of ``asked`` − the marks' spacing)
        w, rw = image_shift(f0, stop(p1 + asked), (mx, my), half, mirror)
        delta = np.linalg.solve(jac, w)
        if abs(delta[axis]) >= last / 2 or abs(delta[axis]) > 0.2 * abs(length):
            raise CalibrationError(f"lost the second mark (a residual of {delta[axis]:.1f} mm); is the target's spacing "
                                   "right, and the view distance such that the marks are well inside the mirror?", STEP)
        if abs(delta[axis]) < 0.5:
            break
        last = abs(delta[axis])
        asked = asked - delta                           # a null measurement: look again from where it should match
    ratio = (length + float(delta[axis])) / float(asked[axis])
    response = min(rx, ry, rw)
    if response < 0.05:
        raise CalibrationError(f"the mark is not clear enough to compare (phase correlation peak {response:.2f})", STEP)
    moved = length * ratio
    log.info("%s: commanded %.2f mm on %s, moved %.3f mm (%+.3f %%)", client.port, length, "XY"[axis], moved,
             100 * (moved / length - 1))
    across = ratio * float(asked[1 - axis]) - float(delta[1 - axis])
    return StepsCheck(axis, length, moved, across, float(steps_per_mm), response)
