"""The paper's figures from one or more run directories (matplotlib, Agg, no pyplot state).

Per run: ``<run>-trajectory-gNNNN.png`` (Figures 5-8 and 10: the path in the room with an
arrow at every step, as long as the robot is wide) and ``<run>-signals-gNNNN.png`` (Figures
7-8: receptors and motors against time) for the best episode of the first and the last
recorded generation; ``<run>-network.png`` (Figure 9: normal links black, veto links red
and dashed with a bar head); ``<run>-optics.png`` (α and β of the population per
generation). For all runs together: ``fitness.png`` (best, median, worst per generation;
sighted and blind runs overlaid).
"""

from __future__ import annotations

import csv
import logging
import math
import io
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch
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


def run_label(run: Path) -> str:
    c = run_config(run)
    if not c:
        return run.name
    sight = "blind" if c.get("blind") else "sighted"
    return f"{str(c.get('fitness', '?')).upper()} {sight}, seed {c.get('seed', '?')} ({run.name})"


def episode_files(run: Path) -> list[Path]:
    return sorted((run / "episodes").glob("gen-[0-9][0-9][0-9][0-9].mcap"))


# ---------------------------------------------------------------------------- figures


def plot_fitness(runs: Sequence[Path], out: Path) -> Path:
    """Best, median and worst fitness per generation; one colour per run."""
    fig = Figure(figsize=(8, 5), dpi=100)
    ax = fig.add_subplot()
    for i, run in enumerate(runs):
        rows = _read_csv(run / "fitness.csv", ("generation", "best", "median", "worst"))
        if not rows:
            raise RecordError(f"{run / 'fitness.csv'}: no generations yet")
        g = np.array([r["generation"] for r in rows])
        color = RUN_COLORS[i % len(RUN_COLORS)]
        label = run_label(run)
        ax.fill_between(g, [r["worst"] for r in rows], [r["best"] for r in rows], color=color, alpha=0.12, lw=0)
        ax.plot(g, [r["best"] for r in rows], color=color, lw=2.2, label=f"{label}: best")
        ax.plot(g, [r["median"] for r in rows], color=color, lw=1.5, ls="--", label="median")
        ax.plot(g, [r["worst"] for r in rows], color=color, lw=1.2, ls=":", label="worst")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (worst of trials)")
    ax.set_title("Fitness per generation")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(out)
    return out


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


def plot_trajectory(ep: Episode, out: Path) -> Path:
    """The paper's path figure: an arrow at every step showing the heading, as long as the robot's diameter."""
    m = ep.meta
    fig = Figure(figsize=(6, 6.4), dpi=100)
    ax = fig.add_subplot()
    _room(ax, m.scene)
    x, y, th = ep.poses[:, 0], ep.poses[:, 1], ep.poses[:, 2]
    d = 2 * m.robot_radius
    ax.plot(x, y, color=PATH, lw=0.8, alpha=0.6)
    ax.quiver(x, y, d * np.cos(th), d * np.sin(th), angles="xy", scale_units="xy", scale=1, color=PATH,
              width=0.003, headwidth=4, headlength=5, headaxislength=4.5)
    ax.add_patch(Circle((x[0], y[0]), m.robot_radius, fill=False, ec="#20a040", lw=1.5))
    ax.add_patch(Circle((x[-1], y[-1]), m.robot_radius, fill=False, ec="#e08000", lw=1.5))
    optics = f"α {m.acceptance:.2f}, β {m.eccentricity:.2f}" if m.directions else "blind"
    ax.set_title(f"{m.episode_id}: fitness {m.fitness:.3g} ({optics})\nstart green, end orange", fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(out)
    return out


def plot_signals(ep: Episode, out: Path) -> Path:
    """Receptor values and motor signals against time (Figures 7-8), touch as marks."""
    m = ep.meta
    fig = Figure(figsize=(8, 5.5), dpi=100)
    ax_eye, ax_mot = fig.subplots(2, 1, sharex=True)
    t = ep.time
    for j in range(ep.eyes.shape[1]):
        name = f"receptor {j} ({m.directions[j]:+.2f} rad)" if j < len(m.directions) else f"receptor {j}"
        ax_eye.plot(t, ep.eyes[:, j], color=EYE_COLORS[j % len(EYE_COLORS)], lw=1.4, label=name)
    touched = np.flatnonzero((ep.touch > 0.5).any(axis=1))
    if touched.size:
        ax_eye.plot(t[touched], np.full(touched.size, -0.05), "|", color="#606060", ms=6, label="touch")
    ax_eye.set_ylim(-0.1, 1.05)
    ax_eye.set_ylabel("brightness")
    ax_eye.set_title(f"{m.episode_id}: visual signals" if ep.eyes.shape[1] else f"{m.episode_id}: blind (touch only)")
    if ax_eye.get_legend_handles_labels()[0]:
        ax_eye.legend(fontsize=8, loc="lower right")
    for j, side in enumerate(("left", "right")):
        ax_mot.step(t[:-1], ep.motors[:, j], where="post", color=MOTOR_COLORS[j], lw=1.4, label=f"{side} motor")
    ax_mot.set_ylim(-1.1, 1.1)
    ax_mot.set_ylabel("motor signal")
    ax_mot.set_xlabel("time (s)")
    ax_mot.legend(fontsize=8, loc="lower right")
    for ax in (ax_eye, ax_mot):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    return out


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
        pos[i] = (2.0 + (col - (ncol - 1) / 2) * 0.9, float(ys[row]) + (0.25 if col % 2 else 0.0))
    return pos


def plot_network(network: dict, out: Path, title: str = "Evolved network") -> Path:
    """Figure 9: inputs left, hidden units middle, outputs right; normal and veto links."""
    units = list(network.get("units", []))
    links = list(network.get("links", []))
    pos = _unit_positions(units)
    fig = Figure(figsize=(8, 7), dpi=100)
    ax = fig.add_subplot()
    ax.set_axis_off()
    r = 0.3
    for link in links:
        s, d = link.get("src"), link.get("dst")
        if s not in pos or d not in pos:
            continue
        veto = link.get("type") == "veto"
        color = VETO if veto else NORMAL
        if s == d:  # a unit feeding back into itself: a loop over its top
            x, y = pos[s]
            a, b = (x - 0.5 * r, y + 0.87 * r), (x + 0.5 * r, y + 0.87 * r)
            loop = MPath([a, (x - 2.2 * r, y + 3.2 * r), (x + 2.2 * r, y + 3.2 * r), b],
                         [MPath.MOVETO, MPath.CURVE4, MPath.CURVE4, MPath.CURVE4])
            ax.add_patch(FancyArrowPatch(path=loop, arrowstyle="-[" if veto else "-|>", mutation_scale=12,
                                         color=color, lw=1.3, ls="--" if veto else "-"))
            continue
        ax.add_patch(FancyArrowPatch(pos[s], pos[d], connectionstyle="arc3,rad=0.18",
                                     arrowstyle="-[" if veto else "-|>", mutation_scale=12, shrinkA=19, shrinkB=19,
                                     color=color, lw=1.3, ls="--" if veto else "-"))
    for u in units:
        i = u["index"]
        x, y = pos[i]
        alive = u.get("live", True)
        ax.add_patch(Circle((x, y), r, fc=UNIT_FILL.get(u.get("role"), "#e0e0e0"), ec="#404040",
                            lw=1.0, alpha=1.0 if alive else 0.4, zorder=3))
        name = str(u.get("name", i)).replace("_whisker", " wh.").replace("_bumper", " bump.").replace("_", " ")
        if "motor" in u:
            name += f"\n{u['motor'][0].upper()}{'+' if u.get('sign', 1) > 0 else '-'}"
        ax.text(x, y, name, ha="center", va="center", fontsize=5.5, zorder=4)
    xs = [p[0] for p in pos.values()] or [0]
    ys = [p[1] for p in pos.values()] or [0]
    ax.set_xlim(min(xs) - 0.6, max(xs) + 0.6)
    ax.set_ylim(min(ys) - 0.8, max(ys) + 0.6)
    ax.set_aspect("equal")
    nveto = sum(link.get("type") == "veto" for link in links)
    ax.set_title(f"{title}\n{len(units)} units, {len(links) - nveto} normal links (black), "
                 f"{nveto} veto links (red, dashed)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    return out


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
            written.append(plot_trajectory(ep, out_dir / f"{stem}-trajectory-g{g:04d}.png"))
            written.append(plot_signals(ep, out_dir / f"{stem}-signals-g{g:04d}.png"))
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
