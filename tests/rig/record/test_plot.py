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


def test_trajectory_is_drawn_inside_the_room_circle(tmp_path):
    ep = make_generation(2, 1, 1, 120)[0]
    img = _rgb(plot.plot_trajectory(ep, tmp_path / "t.png"))
    wall = np.argwhere(_mask(img, plot.WALL, 3))
    path = np.argwhere(_mask(img, plot.PATH, 25))
    assert len(wall) > 2000 and len(path) > 300
    centre = np.median(wall, axis=0)
    radius = np.median(np.hypot(*(wall - centre).T))
    assert np.hypot(*(path - centre).T).max() < radius
    # drawn to scale: the farthest path pixel is the farthest pose (as a fraction of the 1 m
    # room radius) plus at most an arrow, which is as long as the robot is wide (0.2 m)
    frac = np.hypot(ep.poses[:, 0], ep.poses[:, 1]).max()
    assert radius * (frac - 0.05) < np.hypot(*(path - centre).T).max() < radius * (frac + 0.25)


def test_fitness_overlays_each_run_in_its_colour(tmp_path):
    runs = [make_run(tmp_path, "sighted", record=()), make_run(tmp_path, "blind", blind=True, record=())]
    img = _rgb(plot.plot_fitness(runs, tmp_path / "f.png"))
    for color in plot.RUN_COLORS[:2]:
        assert _mask(img, color).sum() > 200
    assert not _mask(img, plot.RUN_COLORS[2]).any()


def test_network_shows_veto_links_in_red_only_when_there_are_some(tmp_path):
    with_veto = _rgb(plot.plot_network(NETWORK, tmp_path / "n.png"))
    no_veto = dict(NETWORK, links=[link for link in NETWORK["links"] if link["type"] == "normal"])
    without = _rgb(plot.plot_network(no_veto, tmp_path / "n2.png"))
    assert _mask(with_veto, plot.VETO, 40).sum() > 50
    assert _mask(without, plot.VETO, 40).sum() == 0
    assert _mask(without, plot.NORMAL, 30).sum() > 500  # links and labels
    assert _mask(without, plot.UNIT_FILL["output"], 6).sum() > 500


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
