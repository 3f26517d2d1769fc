"""Episodes onto Rerun's own archetypes, a blueprint to lay them out, and a live streamer.

Entities (under ``prefix``; timelines ``step`` (sequence) and ``time`` (sim seconds)):

- ``room/wall``, ``room/objects/*``: LineStrips2D outlines (static); marks as Points2D discs
- ``{prefix}robot/body`` Ellipses2D, ``robot/heading`` Arrows2D (length = the diameter),
  ``robot/receptors`` LineStrips2D fans of each field's azimuth rays out to the wall, coloured
  by the receptor's brightness, ``robot/touch`` Points2D (red when on) — one row per step
- ``{prefix}trajectory/path`` LineStrips2D and ``trajectory/headings`` Arrows2D at every step
  (the paper's Figures 5-8 and 10)
- ``{prefix}signals/{eyes,motors,touch,outputs}/*`` Scalars with SeriesLines names
- ``{prefix}fitness`` TextDocument (markdown)
- ``{prefix}camera/panorama`` Image: the gantry's unwarped panorama at every observation

Rerun's 2-D views put +y down; the room is drawn with y negated so that it looks as it does
from above with the world's y up (headings likewise mirrored).
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from rig.interface import TOUCH_SENSORS
from rig.record.episode import Episode, RecordError
from rig.record.geometry import extent, outlines, ray_ends, scene_of, touch_positions

EYE_COLORS = [(230, 80, 60), (60, 130, 230), (60, 180, 90), (200, 160, 40), (150, 90, 200), (90, 190, 190)]
MOTOR_COLORS = [(230, 120, 40), (40, 150, 200)]
DEFAULT_PORT = 9876


def _flip(xy: np.ndarray) -> np.ndarray:
    out = np.array(xy, dtype=np.float32)
    out[..., 1] *= -1
    return out


def log_room(scene_dict: dict | None, *, recording=None, path: str = "room") -> None:
    """The arena wall and its objects, static."""
    scene = scene_of(scene_dict)
    for i, o in enumerate(outlines(scene)):
        grey = int(60 + 160 * o.brightness)
        entity = f"{path}/wall" if i == 0 else f"{path}/objects/{i - 1}"
        if o.filled:
            c = o.points[:-1].mean(axis=0)
            r = float(np.max(np.hypot(*(o.points - c).T)))
            rr.log(entity, rr.Points2D(_flip(c[None]), radii=r, colors=[(grey, grey, grey)], labels=[o.label]),
                   static=True, recording=recording)
        else:
            color = (200, 200, 200) if i == 0 else (grey, grey, 255 if o.brightness < 0.5 else grey)
            rr.log(entity, rr.LineStrips2D([_flip(o.points)], radii=0.006, colors=[color], labels=[o.label]),
                   static=True, recording=recording)


def _fitness_text(ep: Episode, generation: int | None = None) -> str:
    m = ep.meta
    lines = [
        f"## {m.episode_id}",
        "",
        f"- generation **{m.generation}**, individual **{m.individual}**, trial **{m.trial}** (seed {m.seed})",
        f"- fitness **{m.fitness:.4g}**, this trial's score **{m.trial_score:.4g}**",
        f"- acceptance α = {m.acceptance:.3f} rad, eccentricity β = {m.eccentricity:.3f} rad,"
        f" {len(m.directions)} receptor(s)" if m.directions else "- blind (touch sensors only)",
        f"- task {m.task}, {ep.steps} steps, {ep.duration:.1f} s",
    ]
    if m.network:
        units = m.network.get("units", [])
        links = m.network.get("links", [])
        hidden = sum(u.get("role") == "hidden" for u in units)
        veto = sum(link.get("type") == "veto" for link in links)
        lines.append(f"- network: {hidden} hidden units, {len(links)} links ({veto} veto)")
    if generation is not None:
        lines.insert(1, f"best of generation {generation}")
    return "\n".join(lines)


def log_episode(episode: Episode, *, recording=None, prefix: str = "", room: bool = True,
                step_offset: int = 0, time_offset: float = 0.0, generation: int | None = None,
                grid: int = 4) -> None:
    """Log one episode; ``step_offset``/``time_offset`` place it later on the timelines
    (the live stream puts each generation's best after the previous one)."""
    ep, m = episode, episode.meta
    scene = scene_of(m.scene)
    if room:
        log_room(m.scene, recording=recording)
    p = prefix
    n = ep.poses.shape[0]
    steps = np.arange(n) + step_offset
    times = np.asarray(ep.time, dtype=float) - (ep.time[0] if n else 0.0) + time_offset

    def index(rows: slice = slice(None)):
        cols = [rr.TimeColumn("step", sequence=steps[rows]), rr.TimeColumn("time", duration=times[rows])]
        if generation is not None:
            cols.append(rr.TimeColumn("generation", sequence=np.full(len(steps[rows]), generation)))
        return cols

    def first():
        rr.set_time("step", sequence=int(steps[0]), recording=recording)
        rr.set_time("time", duration=float(times[0]), recording=recording)
        if generation is not None:
            rr.set_time("generation", sequence=generation, recording=recording)

    r = float(m.robot_radius)
    centres = _flip(ep.poses[:, :2])
    head = np.stack([np.cos(ep.poses[:, 2]), -np.sin(ep.poses[:, 2])], axis=1) * 2 * r

    # the paper's picture: the path, and an arrow at every step as long as the robot is wide
    first()
    rr.log(f"{p}trajectory/path", rr.LineStrips2D([centres], radii=0.003, colors=[(120, 170, 255)]), recording=recording)
    rr.log(f"{p}trajectory/headings", rr.Arrows2D(origins=centres, vectors=head.astype(np.float32), radii=0.002,
                                                  colors=[(160, 160, 160)]), recording=recording)
    rr.log(f"{p}fitness", rr.TextDocument(_fitness_text(ep, generation), media_type=rr.MediaType.MARKDOWN),
           recording=recording)
    rr.reset_time(recording=recording)

    # the robot, one row per step
    rr.send_columns(f"{p}robot/body", index(), rr.Ellipses2D.columns(
        centers=centres, half_sizes=np.full((n, 2), r, np.float32), colors=np.tile([[255, 200, 60]], (n, 1)),
        line_radii=np.full(n, 0.006, np.float32)), recording=recording)
    rr.send_columns(f"{p}robot/heading", index(), rr.Arrows2D.columns(
        origins=centres, vectors=head.astype(np.float32), colors=np.tile([[255, 200, 60]], (n, 1))), recording=recording)
    k = ep.eyes.shape[1]
    if k and m.directions:
        ends = ray_ends(scene, ep.poses, m.directions[:k], m.acceptance, grid)      # (n, k, g, 2)
        starts = np.broadcast_to(ep.poses[:, None, None, :2], ends.shape)
        strips = _flip(np.stack([starts, ends], axis=-2).reshape(-1, 2, 2))
        base = np.array(EYE_COLORS[:k] + EYE_COLORS[: max(0, k - len(EYE_COLORS))])[:k]
        v = np.clip(np.nan_to_num(ep.eyes), 0, 1)[:, :, None]
        col = (60 + (base[None] - 60) * (0.25 + 0.75 * v)).astype(np.uint8)        # brighter = seeing light
        col = np.broadcast_to(col[:, :, None, :], (n, k, grid, 3)).reshape(-1, 3)
        rr.send_columns(f"{p}robot/receptors", index(), rr.LineStrips2D.columns(
            strips=list(strips), colors=col, radii=np.full(len(strips), 0.002, np.float32)).partition([k * grid] * n),
            recording=recording)
    tp = _flip(touch_positions(ep.poses, r)).reshape(-1, 2)
    on = (ep.touch > 0.5).reshape(-1)
    tcol = np.where(on[:, None], [[255, 40, 40]], [[90, 90, 90]]).astype(np.uint8)
    rr.send_columns(f"{p}robot/touch", index(), rr.Points2D.columns(
        positions=tp, colors=tcol, radii=np.where(on, 0.02, 0.01).astype(np.float32)).partition([6] * n),
        recording=recording)

    # time series
    def series(path: str, values: np.ndarray, name: str, color, rows: slice = slice(None)) -> None:
        rr.log(path, rr.SeriesLines(names=name, colors=[color]), static=True, recording=recording)
        rr.send_columns(path, index(rows), rr.Scalars.columns(scalars=np.asarray(values, float)), recording=recording)

    for j in range(k):
        series(f"{p}signals/eyes/{j}", ep.eyes[:, j], f"receptor {j} ({m.directions[j]:+.2f} rad)"
               if j < len(m.directions) else f"receptor {j}", EYE_COLORS[j % len(EYE_COLORS)])
    t = ep.steps
    for j, side in enumerate(("left", "right")):
        series(f"{p}signals/motors/{side}", ep.motors[:, j], f"{side} motor", MOTOR_COLORS[j], slice(0, t))
    for j, name in enumerate(TOUCH_SENSORS):
        series(f"{p}signals/touch/{name}", ep.touch[:, j] + 0.02 * j, name.replace("_", " "),
               EYE_COLORS[j % len(EYE_COLORS)])
    if not np.isnan(ep.outputs).all():
        for j in range(4):
            series(f"{p}signals/outputs/S{j + 1}", ep.outputs[:, j], f"S{j + 1}", EYE_COLORS[j], slice(0, t))
    log_panoramas(ep, recording=recording, prefix=p, step_offset=step_offset, time_offset=time_offset)


def log_panoramas(ep: Episode, *, recording=None, prefix: str = "", step_offset: int = 0,
                  time_offset: float = 0.0) -> int:
    """The gantry's panoramas (what the camera saw at each observation) as Images; how many."""
    if not ep.images:
        return 0
    t = np.asarray(ep.time, dtype=float)
    t0 = float(t[0]) if t.size else 0.0
    for t_img, img in ep.images:
        i = int(np.clip(np.searchsorted(t, t_img), 0, max(0, t.size - 1)))
        rr.set_time("step", sequence=i + step_offset, recording=recording)
        rr.set_time("time", duration=float(t_img) - t0 + time_offset, recording=recording)
        rr.log(f"{prefix}camera/panorama", rr.Image(np.ascontiguousarray(img)), recording=recording)
    rr.reset_time(recording=recording)
    return len(ep.images)


def replay_blueprint(prefix: str = "", *, prefixes: Sequence[str] | None = None, scene: dict | None = None,
                     panorama: bool = False) -> rrb.Blueprint:
    """2-D room view beside time series of receptors, motors, touch, and the fitness text;
    ``panorama``: the gantry's camera panorama under the room.

    ``prefixes``: several episodes in one room (their signals overlaid)."""
    ps = list(prefixes) if prefixes else [prefix]
    return rrb.Blueprint(_layout(ps, scene, panorama), rrb.TimePanel(timeline="time"))


def _layout(ps: list[str], scene: dict | None, panorama: bool = False) -> rrb.Horizontal:
    half = extent(scene_of(scene)) * 1.08

    def contents(sub: str) -> list[str]:
        return [f"/{q}{sub}/**" for q in ps]

    room = rrb.Spatial2DView(
        name="room (from above)", origin="/", contents=["/room/**"] + contents("robot") + contents("trajectory"),
        visual_bounds=rrb.VisualBounds2D(x_range=[-half, half], y_range=[-half, half]),
    )
    plots = rrb.Vertical(
        rrb.TimeSeriesView(name="receptors", origin="/", contents=contents("signals/eyes")),
        rrb.TimeSeriesView(name="motors", origin="/", contents=contents("signals/motors")),
        rrb.TimeSeriesView(name="touch", origin="/", contents=contents("signals/touch")),
        rrb.TextDocumentView(name="fitness", origin="/", contents=[f"/{q}fitness" for q in ps[:1]]),
        row_shares=[2, 2, 1.5, 1.5],
    )
    if panorama:
        room = rrb.Vertical(room, rrb.Spatial2DView(name="panorama (gantry camera)", origin=f"/{ps[0]}camera"),
                            row_shares=[3, 1])
    return rrb.Horizontal(room, plots, column_shares=[3, 2])


# ---------------------------------------------------------------------------- sinks


def _port_open(bind: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((bind, port)) == 0


def _rerun_executable() -> str:
    here = Path(sys.executable).with_name("rerun")
    exe = str(here) if here.exists() else shutil.which("rerun")
    if not exe:
        raise RecordError("cannot start the Rerun viewer: no 'rerun' executable (pip install rerun-sdk)")
    return exe


def spawn_viewer(*, bind: str = "127.0.0.1", port: int = DEFAULT_PORT) -> str:
    """Start a Rerun viewer listening on ``bind:port`` (unless one already is); its gRPC URL."""
    url = f"rerun+http://{bind}:{port}/proxy"
    if _port_open(bind, port):
        return url
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RecordError("cannot start the Rerun viewer: no display (DISPLAY is unset); "
                          "use --save FILE.rrd or --serve instead")
    proc = subprocess.Popen([_rerun_executable(), "--bind", bind, "--port", str(port), "--hide-welcome-screen"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            err = (proc.stderr.read().decode(errors="replace").strip().splitlines() or ["exited"])[-1]
            raise RecordError(f"cannot start the Rerun viewer: {err}")
        if _port_open(bind, port):
            return url
        time.sleep(0.05)
    return url


def open_recording(app_id: str = "toytown", *, spawn: bool = False, save: Path | None = None, serve: bool = False,
                   connect: str | None = None, bind: str = "127.0.0.1", port: int = DEFAULT_PORT,
                   blueprint: rrb.Blueprint | None = None, recording_id: str | None = None) -> rr.RecordingStream:
    """A recording stream sending to the chosen sinks: a spawned viewer, an .rrd file, a gRPC
    server on ``bind:port`` (127.0.0.1 by default) and/or a viewer at ``connect``."""
    rec = rr.RecordingStream(app_id, recording_id=recording_id)
    sinks = []
    if save is not None:
        try:
            Path(save).parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise RecordError(f"{save}: cannot write: {e.strerror or e}") from None
        sinks.append(rr.FileSink(str(save)))
    if serve:
        try:
            sinks.append(rr.GrpcServerSink(bind_ip=bind, port=port))
        except Exception as e:
            raise RecordError(f"cannot serve Rerun on {bind}:{port}: {e}") from None
    if spawn:
        sinks.append(rr.GrpcSink(spawn_viewer(bind=bind, port=port)))
    if connect:
        sinks.append(rr.GrpcSink(connect))
    if not sinks:
        raise ValueError("open_recording needs a sink: spawn, save, serve or connect")
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if blueprint is not None:
        rec.send_blueprint(blueprint)
    return rec


def server_url(bind: str = "127.0.0.1", port: int = DEFAULT_PORT) -> str:
    return f"rerun+http://{bind}:{port}/proxy"


class LiveStreamer:
    """Streams the best episode of each generation while ``rig evolve --rerun`` runs.

    Each generation's best plays after the previous one on the ``step``/``time`` timelines
    (and at its number on ``generation``); the best fitness so far is a time series."""

    GAP_STEPS = 10

    def __init__(self, *, spawn: bool = False, serve: bool = False, connect: str | None = None,
                 save: Path | None = None, bind: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 app_id: str = "toytown") -> None:
        self.blueprint = _live_blueprint()
        self.rec = open_recording(app_id, spawn=spawn, serve=serve, connect=connect, save=save, bind=bind,
                                  port=port, blueprint=self.blueprint)
        self._step, self._time, self._room = 0, 0.0, False

    def log_best(self, episode: Episode, generation: int) -> None:
        log_episode(episode, recording=self.rec, prefix="best/", room=not self._room, step_offset=self._step,
                    time_offset=self._time, generation=generation)
        self._room = True
        rr.set_time("generation", sequence=generation, recording=self.rec)
        rr.log("evolution/best_fitness", rr.Scalars(float(episode.meta.fitness)), recording=self.rec)
        rr.reset_time(recording=self.rec)
        n = episode.poses.shape[0]
        self._step += n + self.GAP_STEPS
        self._time += float(episode.duration) + 1.0

    def close(self) -> None:
        """Send what is buffered and close the sinks (an .rrd gets its footer); idempotent."""
        if self.rec is not None:
            self.rec.flush()
            self.rec.disconnect()
            self.rec = None

    def __enter__(self) -> "LiveStreamer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _live_blueprint() -> rrb.Blueprint:
    fitness = rrb.TimeSeriesView(name="best fitness per generation", origin="/evolution")
    return rrb.Blueprint(rrb.Horizontal(_layout(["best/"], None), fitness, column_shares=[5, 2]),
                         rrb.TimePanel(timeline="time"))
