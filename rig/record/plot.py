"""The paper's figures from one or more run directories (matplotlib, Agg, no pyplot state).

Per run: ``<run>-trajectory-gNNNN.png`` (Figures 5-8 and 10: the whole path in the room,
coloured by time, beside the paper's arrow-per-step view of the last few seconds, each arrow
as long as the robot is wide) and ``<run>-signals-gNNNN.png`` (Figures 7-8: receptors and
motors against time; blind robots get the motor panel only) for the best episode of the
first and the last recorded generation; ``<run>-network.png`` (Figure 9: normal links black,
veto links red and dashed with a bar head, a legend for the units' shading); ``<run>-optics.png``
(α and β of the population per generation, sighted runs only). For all runs together:
``fitness.png`` (best per generation in one panel, median and worst in another, so each is
on a scale that shows it). Legends and titles name each run's real fitness: E1/E2/E3 with
their formulas, or the task.
"""

from __future__ import annotations

import csv
import logging
import math
import io
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Patch
from matplotlib.path import Path as MPath
from matplotlib.ticker import MaxNLocator

from rig import safeio
from rig.record.episode import Episode, RecordError
from rig.record.geometry import extent, outlines, scene_of
from rig.record.mcap_io import best_episode

log = logging.getLogger(__name__)

WALL = "#202020"        # the room's wall (the paper's black wall)
PATH = "#1060e0"        # the trajectory and its heading arrows
RUN_COLORS = ["#d03020", "#1060e0", "#20a040", "#a040c0", "#e08000", "#008080"]
EYE_COLORS = ["#e05030", "#3080e0", "#30a050", "#c0a020"]
MOTOR_COLORS = ["#e07010", "#1090c0"]
NORMAL = "#000000"
VETO = "#e01010"
UNIT_FILL = {"input": "#f0e0a0", "touch": "#f0e0a0", "eye": "#a0d0f0", "output": "#b0e0b0", "hidden": "#e0e0e0"}


# ---------------------------------------------------------------------------- run files


MAX_CSV_BYTES = 2 << 30


def _read_csv(path: Path, need: Sequence[str] = ("generation",)) -> list[dict[str, float]]:
    text = safeio.read_text(path, limit=MAX_CSV_BYTES, error=RecordError, what="CSV file")
    try:
        reader = csv.DictReader(io.StringIO(text, newline=""))
        missing = [c for c in need if c not in (reader.fieldnames or ())]
        rows = list(reader)
    except csv.Error as e:
        raise RecordError(f"{path}: not a readable CSV: {e}") from None
    if missing:
        raise RecordError(f"{path}: no column(s) {', '.join(missing)} in its header")
    out = []
    for i, r in enumerate(rows):
        try:
            out.append({k: float(v) if v not in ("", None) else math.nan for k, v in r.items() if k})
        except ValueError as e:
            raise RecordError(f"{path}: row {i + 2}: {e}") from None
    return out


def run_config(run: Path) -> dict:
    """The ``[experiment]`` table of a run's config.toml ({} when absent)."""
    p = run / "config.toml"
    if not p.exists():
        return {}
    d = safeio.load_toml(p, limit=1 << 20, error=RecordError, what="run config").get("experiment", {})
    return d if isinstance(d, dict) else {}


FITNESS_NAMES = {"e1": "E1 = ΣD", "e2": "E2 = ΣD·ΣB", "e3": "E3 = ΣD·ΣG"}
"""The paper's evaluation functions (§4) as a figure names them."""


def fitness_name(c: dict) -> str:
    """The fitness a run's ``[experiment]`` table names: the task (which brings its own
    score, whatever ``fitness`` says) or E1/E2/E3 with its formula."""
    if c.get("task"):
        return f"task {c['task']}"
    f = str(c.get("fitness", "?")).lower()
    return FITNESS_NAMES.get(f, f.upper())


def run_label(run: Path) -> str:
    c = run_config(run)
    if not c:
        return run.name
    sight = "blind" if c.get("blind") else "sighted"
    return f"{fitness_name(c)}, {sight}, seed {c.get('seed', '?')} ({run.name})"


def episode_files(run: Path) -> list[Path]:
    return sorted((run / "episodes").glob("gen-[0-9][0-9][0-9][0-9].mcap"))


# ---------------------------------------------------------------------------- figures


def fitness_figure(runs: Sequence[Path]) -> Figure:
    """Best fitness per generation in the upper panel, median and worst in the lower, one
    colour per run: a spiky best no longer flattens the median and worst onto zero."""
    fig = Figure(figsize=(8, 7), dpi=100)
    ax_best, ax_rest = fig.subplots(2, 1, sharex=True)
    trials: set = set()
    for i, run in enumerate(runs):
        rows = _read_csv(run / "fitness.csv", ("generation", "best", "median", "worst"))
        if not rows:
            raise RecordError(f"{run / 'fitness.csv'}: no generations yet")
        g = np.array([r["generation"] for r in rows])
        color = RUN_COLORS[i % len(RUN_COLORS)]
        ax_best.plot(g, [r["best"] for r in rows], color=color, lw=1.8, label=run_label(run))
        ax_rest.plot(g, [r["median"] for r in rows], color=color, lw=1.5, ls="--")
        ax_rest.plot(g, [r["worst"] for r in rows], color=color, lw=1.2, ls=":")
        trials.add(run_config(run).get("trials"))
    ax_best.set_ylabel("best")
    ax_rest.set_ylabel("median and worst")
    for ax in (ax_best, ax_rest):
        _spread_scale(ax)
        ax.grid(alpha=0.3)
    ax_rest.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_rest.set_xlabel("generation")
    n = trials.pop() if len(trials) == 1 else None
    scored = f"the worst of {n} trials" if isinstance(n, int) else "the worst of its trials"
    ax_best.set_title(f"Fitness per generation (an individual's fitness: {scored})", fontsize=11)
    ax_best.legend(fontsize=7, loc="best")
    ax_rest.legend(handles=[Line2D([], [], color="#404040", ls="--", lw=1.5, label="median"),
                            Line2D([], [], color="#404040", ls=":", lw=1.2, label="worst")], fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def _spread_scale(ax, span: float = 30.0) -> None:
    """A symmetric-log y axis when the panel's positive values span more than ``span``×
    (a spiky best beside a steady one, or overlaid fitness functions of different sizes),
    linear near zero up to the smallest decade in the data; else linear from 0."""
    ys = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()] or [np.zeros(1)])
    pos = ys[np.isfinite(ys) & (ys > 0)]
    if pos.size and pos.max() / np.percentile(pos, 10) > span:
        ax.set_yscale("symlog", linthresh=10 ** math.floor(math.log10(np.percentile(pos, 10))), linscale=0.5)
        ax.set_ylim(bottom=0.0)
    else:
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    label = ax.get_ylabel()
    if ax.get_yscale() == "symlog" and "log" not in label:
        ax.set_ylabel(f"{label} (symlog)")


def _room(ax, scene: dict | None) -> None:
    sc = scene_of(scene)
    for i, o in enumerate(outlines(sc)):
        if i == 0:
            ax.plot(o.points[:, 0], o.points[:, 1], color=WALL, lw=3, solid_capstyle="butt")
        elif o.filled:
            ax.fill(o.points[:, 0], o.points[:, 1], color=str(0.2 + 0.6 * o.brightness))
        else:
            ax.fill(o.points[:, 0], o.points[:, 1], facecolor=str(0.2 + 0.6 * o.brightness), edgecolor=WALL)
    half = extent(sc) * 1.05
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")


WINDOW = 50
"""Steps in the arrow-per-step panel of a trajectory figure (the last 5 s of a 30 s trial)."""


def _episode_title(ep: Episode, label: str | None) -> str:
    m = ep.meta
    optics = f"α {m.acceptance:.2f}, β {m.eccentricity:.2f}" if m.directions else "blind"
    head = f"{label}\n" if label else ""
    return (f"{head}generation {m.generation}, individual {m.individual}, trial {m.trial}: "
            f"fitness {m.fitness:.3g} ({optics})")


def _time_path(ax, x, y, t):
    """The path as a thin line whose colour runs with time (viridis, dark = early)."""
    pts = np.stack([x, y], axis=1)
    lines = LineCollection(np.stack([pts[:-1], pts[1:]], axis=1), cmap="viridis", lw=0.9)
    lines.set_array(t[1:])
    lines.set_clim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1)
    ax.add_collection(lines)
    return lines


def trajectory_figure(ep: Episode, label: str | None = None) -> Figure:
    """The path figure: left, the whole path in the room coloured by time; right, the paper's
    view (an arrow per step showing the heading, as long as the robot's diameter) for the
    last ``WINDOW`` steps, zoomed in, so a robot circling on the spot is a readable ring."""
    m = ep.meta
    fig = Figure(figsize=(11, 5.8), dpi=100, layout="constrained")
    ax, ax_w = fig.subplots(1, 2)
    x, y, th, t = ep.poses[:, 0], ep.poses[:, 1], ep.poses[:, 2], ep.time
    d = 2 * m.robot_radius
    _room(ax, m.scene)
    lines = _time_path(ax, x, y, t)
    ax.add_patch(Circle((x[0], y[0]), m.robot_radius, fill=False, ec="#20a040", lw=1.5))
    ax.add_patch(Circle((x[-1], y[-1]), m.robot_radius, fill=False, ec="#e08000", lw=1.5))
    fig.colorbar(lines, ax=ax, fraction=0.046, pad=0.03, label="time (s)")
    ax.set_title("whole trial: path coloured by time\nbody at the start green, at the end orange", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    w = slice(max(0, len(x) - WINDOW - 1), len(x))
    xw, yw, tw = x[w], y[w], th[w]
    _room(ax_w, m.scene)
    ax_w.plot(xw, yw, color=PATH, lw=0.6, alpha=0.5)
    tt = t[w]
    arrows = ax_w.quiver(xw, yw, d * np.cos(tw), d * np.sin(tw), tt, cmap="plasma", angles="xy", scale_units="xy",
                         scale=1, width=0.0025, headwidth=4, headlength=5, headaxislength=4.5,
                         clim=(tt[0], max(tt[-1], tt[0] + 0.1)))
    fig.colorbar(arrows, ax=ax_w, fraction=0.046, pad=0.03, label="time (s), this window")
    pad = d * 1.3
    cx, cy = (xw.min() + xw.max()) / 2, (yw.min() + yw.max()) / 2
    half = max(xw.max() - xw.min(), yw.max() - yw.min()) / 2 + pad
    ax_w.set_xlim(cx - half, cx + half)
    ax_w.set_ylim(cy - half, cy + half)
    ax_w.set_title(f"the last {t[w][-1] - t[w][0]:.1f} s ({len(xw) - 1} steps): an arrow per step,\n"
                   f"its length the robot's diameter ({d:.2f} m)", fontsize=9)
    ax_w.set_xlabel("x (m)")
    fig.suptitle(_episode_title(ep, label), fontsize=10)
    return fig


def signals_figure(ep: Episode, label: str | None = None) -> Figure:
    """Receptor values and motor signals against time (Figures 7-8), touch as marks; a blind
    robot's figure is the motor panel alone (it has no brightness to show)."""
    m = ep.meta
    t = ep.time
    sighted = ep.eyes.shape[1] > 0
    fig = Figure(figsize=(8, 5.5 if sighted else 3.6), dpi=100)
    if sighted:
        ax_eye, ax_mot = fig.subplots(2, 1, sharex=True)
    else:
        ax_eye, ax_mot = None, fig.subplots(1, 1)
    touched = np.flatnonzero((ep.touch > 0.5).any(axis=1))
    if sighted:
        for j in range(ep.eyes.shape[1]):
            name = f"receptor {j} ({m.directions[j]:+.2f} rad)" if j < len(m.directions) else f"receptor {j}"
            ax_eye.plot(t, ep.eyes[:, j], color=EYE_COLORS[j % len(EYE_COLORS)], lw=1.4, label=name)
        if touched.size:
            ax_eye.plot(t[touched], np.full(touched.size, -0.05), "|", color="#606060", ms=6, label="touch")
        ax_eye.set_ylim(-0.1, 1.05)
        ax_eye.set_ylabel("brightness")
        ax_eye.legend(fontsize=8, loc="lower right")
        ax_eye.grid(alpha=0.3)
    for j, side in enumerate(("left", "right")):
        ax_mot.step(t[:-1], ep.motors[:, j], where="post", color=MOTOR_COLORS[j], lw=1.4, label=f"{side} motor")
    if not sighted and touched.size:
        ax_mot.plot(t[touched], np.full(touched.size, -1.05), "|", color="#606060", ms=6, label="touch")
    ax_mot.set_ylim(-1.15, 1.1)
    ax_mot.set_ylabel("motor signal")
    ax_mot.set_xlabel("time (s)")
    ax_mot.legend(fontsize=8, loc="lower right")
    ax_mot.grid(alpha=0.3)
    what = "visual and motor signals" if sighted else "motor signals (no photoreceptors: touch only)"
    (ax_eye or ax_mot).set_title(f"{_episode_title(ep, label)}\n{what}", fontsize=9)
    fig.tight_layout()
    return fig


def _role(u: dict) -> str:
    r = u.get("role", "hidden")
    return "input" if r in ("input", "touch", "eye") else r


def _spread(n: int, height: float) -> np.ndarray:
    return np.linspace(height / 2, -height / 2, n) if n > 1 else np.zeros(n)


def _unit_positions(units: list[dict]) -> dict[int, tuple[float, float]]:
    """Inputs in a column on the left, outputs on the right, hidden units between."""
    groups: dict[str, list[int]] = {"input": [], "hidden": [], "output": []}
    for u in units:
        groups.setdefault(_role(u), []).append(u["index"])
    height = float(max(len(groups["input"]), len(groups["output"]), 2) - 1)
    pos: dict[int, tuple[float, float]] = {}
    for role, x in (("input", 0.0), ("output", 4.0)):
        for i, y in zip(groups[role], _spread(len(groups[role]), height)):
            pos[i] = (x, float(y))
    hidden = groups["hidden"]
    ncol = max(1, math.ceil(len(hidden) / (height + 1)))
    rows = math.ceil(len(hidden) / ncol) if hidden else 0
    ys = _spread(rows, height * 0.8)
    for k, i in enumerate(hidden):
        col, row = k % ncol, k // ncol
        pos[i] = (2.0 + (col - (ncol - 1) / 2) * 0.95, float(ys[row]) + (0.3 if col % 2 else 0.0))
    return pos


SHORT = {"front_bumper": "FB", "back_bumper": "BB", "front_left_whisker": "FLW", "front_right_whisker": "FRW",
         "back_left_whisker": "BLW", "back_right_whisker": "BRW"}
"""Touch units' labels inside their circles; the figure's key spells them out."""

ROLE_NAMES = {"touch": "touch sensor", "eye": "photoreceptor", "input": "input unit", "output": "output unit",
              "hidden": "hidden unit"}


def _unit_label(u: dict) -> str:
    name = str(u.get("name", u.get("index")))
    if u.get("role") == "touch":
        return SHORT.get(name, name)
    if u.get("role") == "eye":
        return name.replace("eye", "E")
    if "motor" in u:
        return f"{name}\n{u['motor'][0].upper()}{'+' if u.get('sign', 1) > 0 else '−'}"
    return name


def network_figure(network: dict, title: str = "Evolved network") -> Figure:
    """Figure 9: inputs left, hidden units middle, outputs right; normal and veto links; a
    legend for the unit kinds, their shading (faded: cannot reach a motor) and the links."""
    units = list(network.get("units", []))
    links = list(network.get("links", []))
    pos = _unit_positions(units)
    live = {u["index"]: u.get("live", True) for u in units}
    fig = Figure(figsize=(9, 7.5), dpi=100)
    ax = fig.add_axes((0.02, 0.14, 0.66, 0.76))
    ax.set_axis_off()
    r = 0.36
    for link in links:
        s, d = link.get("src"), link.get("dst")
        if s not in pos or d not in pos:
            continue
        veto = link.get("type") == "veto"
        color = VETO if veto else NORMAL
        alpha = 1.0 if live.get(d, True) else 0.35   # a link into a unit that reaches no motor does nothing
        style = dict(arrowstyle="-[" if veto else "-|>", mutation_scale=12, color=color, lw=1.3,
                     ls="--" if veto else "-", alpha=alpha)
        if s == d:  # a unit feeding back into itself: a loop over its top
            x, y = pos[s]
            a, b = (x - 0.5 * r, y + 0.87 * r), (x + 0.5 * r, y + 0.87 * r)
            loop = MPath([a, (x - 2.0 * r, y + 2.6 * r), (x + 2.0 * r, y + 2.6 * r), b],
                         [MPath.MOVETO, MPath.CURVE4, MPath.CURVE4, MPath.CURVE4])
            ax.add_patch(FancyArrowPatch(path=loop, **style))
            continue
        ax.add_patch(FancyArrowPatch(pos[s], pos[d], connectionstyle="arc3,rad=0.18", shrinkA=15, shrinkB=15, **style))
    for u in units:
        x, y = pos[u["index"]]
        alive = u.get("live", True)
        ax.add_patch(Circle((x, y), r, fc=UNIT_FILL.get(u.get("role"), "#e0e0e0"), ec="#404040",
                            lw=1.2 if alive else 0.8, alpha=1.0 if alive else 0.35, zorder=3))
        ax.text(x, y, _unit_label(u), ha="center", va="center", fontsize=7, zorder=4, linespacing=0.95,
                alpha=1.0 if alive else 0.6)
    xs = [p[0] for p in pos.values()] or [0]
    ys = [p[1] for p in pos.values()] or [0]
    ax.set_xlim(min(xs) - 0.6, max(xs) + 0.6)
    ax.set_ylim(min(ys) - 0.6, max(ys) + 1.1)
    ax.set_aspect("equal")
    roles = [r_ for r_ in ROLE_NAMES if any(u.get("role") == r_ for u in units)]
    handles = [Patch(fc=UNIT_FILL[r_], ec="#404040", label=ROLE_NAMES[r_]) for r_ in roles]
    handles += [Patch(fc="#e0e0e0", ec="#404040", alpha=0.35, label="faded: reaches no motor, nor do\nlinks into it (no effect on behaviour)"),
                Line2D([], [], color=NORMAL, lw=1.3, marker=">", markevery=[-1], label="normal link (unity weight)")]
    if any(link.get("type") == "veto" for link in links):
        handles.append(Line2D([], [], color=VETO, lw=1.3, ls="--", label="veto link: silences the target\n"
                              "while the source > 0.75"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.69, 0.88), fontsize=8, frameon=False)
    key = ("FB, BB: front and back bumper;  FLW, FRW, BLW, BRW: front-left, front-right, back-left, back-right "
           "whisker;\nE0, E1: photoreceptors;  S1-S4: output units, left motor = S1 − S2 (L+, L−), right = S3 − S4 "
           "(R+, R−);  H: hidden units")
    fig.text(0.02, 0.04, key, fontsize=7.5, va="bottom")
    nveto = sum(link.get("type") == "veto" for link in links)
    nlive = sum(bool(v) for v in live.values())
    fig.suptitle(f"{title}\n{len(units)} units ({nlive} reach a motor), {len(links) - nveto} normal and "
                 f"{nveto} veto links", fontsize=10)
    return fig


def plot_optics(run: Path, out: Path) -> Path:
    """α (acceptance) and β (eccentricity) of every individual per generation, with medians."""
    rows = _read_csv(run / "population.csv", ("generation", "acceptance", "eccentricity"))
    if not rows:
        raise RecordError(f"{run / 'population.csv'}: no individuals yet")
    g = np.array([r["generation"] for r in rows])
    fig = Figure(figsize=(8, 5.5), dpi=100)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, key, name, color in ((axes[0], "acceptance", "acceptance α (rad)", "#d03020"),
                                 (axes[1], "eccentricity", "eccentricity β (rad)", "#1060e0")):
        v = np.array([r[key] for r in rows])
        jitter = (np.random.default_rng(0).random(g.size) - 0.5) * 0.3
        ax.scatter(g + jitter, v, s=10, color=color, alpha=0.45, lw=0)
        gens = np.unique(g)
        ax.plot(gens, [np.nanmedian(v[g == k]) for k in gens], color=color, lw=2, label="median")
        ax.set_ylabel(name)
        ax.set_ylim(0, math.pi * 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[1].set_xlabel("generation")
    axes[0].set_title(f"Photoreceptors of the population: {run_label(run)}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    return out


def plot_fitness(runs: Sequence[Path], out: Path) -> Path:
    fitness_figure(runs).savefig(out)
    return out


def plot_trajectory(ep: Episode, out: Path, label: str | None = None) -> Path:
    trajectory_figure(ep, label).savefig(out)
    return out


def plot_signals(ep: Episode, out: Path, label: str | None = None) -> Path:
    signals_figure(ep, label).savefig(out)
    return out


def plot_network(network: dict, out: Path, title: str = "Evolved network") -> Path:
    network_figure(network, title).savefig(out)
    return out


# ---------------------------------------------------------------------------- a whole run


def plot_run(run_dirs: Sequence[Path], out_dir: Path, *, networks: dict[str, dict] | None = None) -> list[Path]:
    """Every figure for the runs in ``run_dirs``; returns the PNGs written."""
    runs = [Path(r) for r in run_dirs]
    if not runs:
        raise RecordError("plot: no run directory given")
    for run in runs:
        if not (run / "fitness.csv").exists():
            raise RecordError(f"{run}: not a run directory (no fitness.csv)")
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RecordError(f"{out_dir}: cannot create: {e.strerror or e}") from None
    written = [plot_fitness(runs, out_dir / "fitness.png")]
    for run in runs:
        stem = run.name
        files = episode_files(run)
        best_last = None
        for f in dict.fromkeys([files[0], files[-1]]) if files else []:
            try:
                ep = best_episode(f)
            except RecordError as e:
                log.warning("%s", e)
                continue
            g = ep.meta.generation
            label = run_label(run)
            written.append(plot_trajectory(ep, out_dir / f"{stem}-trajectory-g{g:04d}.png", label))
            written.append(plot_signals(ep, out_dir / f"{stem}-signals-g{g:04d}.png", label))
            best_last = ep
        if not files:
            log.warning("%s: no episode files; no trajectory or signal figures", run)
        net = (networks or {}).get(stem) or (best_last.meta.network if best_last else None)
        if net:
            written.append(plot_network(net, out_dir / f"{stem}-network.png", f"Evolved network: {run_label(run)}"))
        else:
            log.warning("%s: no network to draw (no decoded best genotype, no recorded network)", run)
        if run_config(run).get("blind"):
            log.info("%s: blind run; no optics figure", run)
        elif (run / "population.csv").exists():
            written.append(plot_optics(run, out_dir / f"{stem}-optics.png"))
    return written
