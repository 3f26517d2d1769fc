import numpy as np
import pytest
from matplotlib.image import imread

from rig.record import plot
from rig.record.episode import RecordError

from .conftest import NETWORK, make_generation, make_run


def _rgb(path) -> np.ndarray:
    return (imread(path)[..., :3] * 255).astype(int)


def _hex(color: str) -> np.ndarray:
    return np.array([int(color[i : i + 2], 16) for i in (1, 3, 5)])


def _mask(img: np.ndarray, color: str, tol: int = 12) -> np.ndarray:
    return (np.abs(img - _hex(color)) <= tol).all(axis=-1)


def test_trajectory_shows_the_whole_path_by_time_and_an_arrow_per_step_for_the_last_window(tmp_path):
    from matplotlib.collections import LineCollection
    from matplotlib.quiver import Quiver

    ep = make_generation(2, 1, 1, 120)[0]
    fig = plot.trajectory_figure(ep, "E3 sighted (run)")
    whole, window = fig.axes[:2]                       # then the two time colour bars
    path = next(c for c in whole.collections if isinstance(c, LineCollection))
    segs = np.asarray(path.get_segments())
    assert len(segs) == ep.steps and np.allclose(segs[:, 0], ep.poses[:-1, :2])
    assert np.allclose(path.get_array(), ep.time[1:])   # coloured by time
    assert path.get_linewidth()[0] < 1.0                # thin
    arrows = next(c for c in window.collections if isinstance(c, Quiver))
    assert arrows.N == plot.WINDOW + 1
    assert np.allclose(np.hypot(arrows.U, arrows.V), 2 * ep.meta.robot_radius)
    lo, hi = window.get_xlim()
    tail = ep.poses[-plot.WINDOW - 1:]
    assert lo < tail[:, 0].min() and tail[:, 0].max() < hi and hi - lo < 2.0   # zoomed to the window
    assert "E3 sighted (run)" in fig.get_suptitle()
    plot.plot_trajectory(ep, tmp_path / "t.png")
    assert _rgb(tmp_path / "t.png").std() > 10


def test_fitness_puts_best_and_median_and_worst_on_scales_that_show_each(tmp_path):
    runs = [make_run(tmp_path, "sighted", record=()), make_run(tmp_path, "blind", blind=True, record=())]
    img = _rgb(plot.plot_fitness(runs, tmp_path / "f.png"))
    for color in plot.RUN_COLORS[:2]:
        assert _mask(img, color).sum() > 200
    assert not _mask(img, plot.RUN_COLORS[2]).any()
    spiky = make_run(tmp_path, "spiky", record=())
    rows = (spiky / "fitness.csv").read_text().splitlines()
    rows[3] = rows[3].split(",", 1)[0] + ",500," + rows[3].split(",", 2)[2]       # one generation's best spikes
    (spiky / "fitness.csv").write_text("\n".join(rows) + "\n")
    fig = plot.fitness_figure([spiky])
    best, rest = fig.axes[:2]
    assert best.get_yscale() == "symlog"                                            # the spike and the rest both shown
    medians = [float(r.split(",")[2]) for r in rows[1:]]
    assert rest.get_ylim()[1] < 3 * max(medians) + 1                                # median and worst on their own scale
    assert [ln.get_linestyle() for ln in rest.get_lines()][:2] == ["--", ":"]


def test_run_labels_name_the_real_fitness_or_the_task(tmp_path):
    def label(table: str):
        run = tmp_path / f"r{abs(hash(table))}"
        run.mkdir()
        (run / "config.toml").write_text("[experiment]\n" + table)
        return plot.run_label(run)

    assert label('fitness = "e3"\nseed = 2\n').startswith("E3 = ΣD·ΣG, sighted, seed 2")
    assert label('fitness = "e1"\nblind = true\n').startswith("E1 = ΣD, blind")
    assert label('fitness = "task"\ntask = "maze"\n').startswith("task maze, sighted")
    assert label('fitness = "e3"\ntask = "doorway"\n').startswith("task doorway")   # an older task run's config


def test_network_labels_sit_inside_their_circles_and_a_legend_explains_the_shading():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.patches import Circle

    fig = plot.network_figure(NETWORK)
    renderer = FigureCanvasAgg(fig).get_renderer()
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    texts = [t for t in ax.texts if t.get_text()]
    assert len(circles) == len(texts) == len(NETWORK["units"])
    for c, t in zip(circles, texts):
        box, disc = t.get_window_extent(renderer), c.get_window_extent(renderer)
        assert disc.x0 <= box.x0 and box.x1 <= disc.x1 and disc.y0 <= box.y0 and box.y1 <= disc.y1, t.get_text()
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("faded" in t for t in legend) and any("veto" in t for t in legend)
    assert any("output unit" in t for t in legend) and any("normal link" in t for t in legend)


def test_network_shows_veto_links_in_red_only_when_there_are_some(tmp_path):
    with_veto = _rgb(plot.plot_network(NETWORK, tmp_path / "n.png"))
    no_veto = dict(NETWORK, links=[link for link in NETWORK["links"] if link["type"] == "normal"])
    without = _rgb(plot.plot_network(no_veto, tmp_path / "n2.png"))
    assert _mask(with_veto, plot.VETO, 40).sum() > 50
    assert _mask(without, plot.VETO, 40).sum() == 0
    assert _mask(without, plot.NORMAL, 30).sum() > 500  # links and labels
    assert _mask(without, plot.UNIT_FILL["output"], 6).sum() > 500


def test_a_blind_robots_signals_figure_has_no_empty_brightness_panel():
    sighted = plot.signals_figure(make_generation(1, 1, 1, 80)[0])
    blind = plot.signals_figure(make_generation(1, 1, 1, 80, blind=True)[0])
    assert [a.get_ylabel() for a in sighted.axes] == ["brightness", "motor signal"]
    assert [a.get_ylabel() for a in blind.axes] == ["motor signal"]


def test_signals_show_receptors_and_motors_and_blind_ones_no_receptors(tmp_path):
    sighted = _rgb(plot.plot_signals(make_generation(1, 1, 1, 80)[0], tmp_path / "s.png"))
    blind = _rgb(plot.plot_signals(make_generation(1, 1, 1, 80, blind=True)[0], tmp_path / "b.png"))
    for color in plot.EYE_COLORS[:2] + plot.MOTOR_COLORS:
        assert _mask(sighted, color, 20).sum() > 100
    assert _mask(blind, plot.EYE_COLORS[0], 20).sum() < 10
    assert _mask(blind, plot.MOTOR_COLORS[0], 20).sum() > 100


def test_plot_run_writes_every_figure_with_content(tmp_path):
    runs = [make_run(tmp_path, "sighted"), make_run(tmp_path, "blind", blind=True)]
    written = plot.plot_run(runs, tmp_path / "plots")
    names = sorted(p.name for p in written)
    assert names == sorted([
        "fitness.png",
        "sighted-trajectory-g0000.png", "sighted-trajectory-g0004.png", "sighted-signals-g0000.png",
        "sighted-signals-g0004.png", "sighted-network.png", "sighted-optics.png",
        "blind-trajectory-g0000.png", "blind-trajectory-g0004.png", "blind-signals-g0000.png",
        "blind-signals-g0004.png", "blind-network.png",
    ])
    for p in written:
        img = _rgb(p)
        assert img.std() > 10, p.name  # not blank
    optics = _rgb(tmp_path / "plots" / "sighted-optics.png")
    assert _mask(optics, "#d03020").sum() > 100 and _mask(optics, "#1060e0").sum() > 100


def test_plot_run_refuses_a_directory_that_is_not_a_run(tmp_path):
    with pytest.raises(RecordError, match="not a run directory"):
        plot.plot_run([tmp_path], tmp_path / "plots")
