"""``rig replay`` and ``rig plot`` end to end (click runner; a subprocess for the one-line error)."""

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from rig.cli import cli
from rig.record.mcap_io import GenerationWriter, read_episodes

from .conftest import make_generation, make_run


def _rerun() -> str:
    here = Path(sys.executable).with_name("rerun")
    return str(here) if here.exists() else shutil.which("rerun")


def _file(tmp_path, n=3, steps=50) -> tuple[Path, list]:
    eps = make_generation(2, n, 2, steps)
    path = tmp_path / "gen-0002.mcap"
    with GenerationWriter(path, 2) as w:
        for ep in eps:
            w.write(ep)
    return path, eps


def test_replay_save_writes_an_rrd_that_rerun_verifies(tmp_path):
    path, eps = _file(tmp_path)
    best = max(eps, key=lambda e: e.meta.fitness).meta.episode_id
    for args, what in ((["--best"], best), ([], "6 episodes"), (["--episode", "g0002-i001-t0"], "g0002-i001-t0")):
        rrd = tmp_path / f"out{len(args)}.rrd"
        res = CliRunner().invoke(cli, ["replay", str(path), *args, "--save", str(rrd)])
        assert res.exit_code == 0, res.output
        assert what in res.output
        subprocess.run([_rerun(), "rrd", "verify", str(rrd)], check=True, capture_output=True)


def test_replay_recover_salvages_a_cut_file_and_replays_it(tmp_path):
    path, _ = _file(tmp_path)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size * 2 // 3])
    res = CliRunner().invoke(cli, ["replay", str(cut), "--recover", "--save", str(tmp_path / "c.rrd")])
    assert res.exit_code == 0, res.output
    kept = int(res.output.split("salvaged ")[1].split()[0])
    assert 0 < kept < 6
    assert len(list(read_episodes(tmp_path / "cut.recovered.mcap", recover=False))) == kept


def test_replay_without_a_display_fails_with_one_clear_line(tmp_path):
    path, _ = _file(tmp_path, n=1, steps=5)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    port = _free_port()
    res = subprocess.run([sys.executable, "-m", "rig.cli", "replay", str(path), "--port", str(port)],
                         capture_output=True, text=True, env=env, timeout=60)
    assert res.returncode == 1
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert lines == ["rig: error: cannot start the Rerun viewer: no display (DISPLAY is unset); "
                     "use --save FILE.rrd or --serve instead"]


def test_replay_refuses_both_episode_and_best(tmp_path):
    path, _ = _file(tmp_path, n=1, steps=5)
    res = CliRunner().invoke(cli, ["replay", str(path), "--best", "--episode", "x", "--save", str(tmp_path / "x.rrd")])
    assert res.exit_code != 0 and "not both" in res.output


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serving_listens_on_localhost(tmp_path):
    from rig.record.rerun_log import open_recording

    port = _free_port()
    rec = open_recording("toytown-test", serve=True, port=port)
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5):
            pass
    finally:
        rec.disconnect()


def test_plot_command_writes_the_figures(tmp_path):
    a, b = make_run(tmp_path, "sighted", steps=30), make_run(tmp_path, "blind", blind=True, steps=30)
    out = tmp_path / "figs"
    res = CliRunner().invoke(cli, ["plot", str(a), str(b), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "12 figure(s)" in res.output
    assert len(list(out.glob("*.png"))) == 12
