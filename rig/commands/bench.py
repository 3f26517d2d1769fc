"""``rig bench``: how fast this machine runs the paper's setting, as a table and as JSON.

The figures are measured by the scripts in the repository's ``benchmarks/`` directory
(``benchmarks/bench_suite.py`` names them; each script also runs on its own). They are not
part of the installed packages: ``rig bench`` finds ``benchmarks/`` beside the ``rig``
package of a source checkout (an editable install), puts it on ``sys.path`` and imports
it lazily. An installed copy without the checkout says so in one line.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from rig.interface import ToytownError

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


class BenchError(ToytownError):
    """``rig bench`` cannot run here (no benchmarks directory, a bad group, an unwritable file)."""


def _suite():
    if not (BENCHMARKS / "bench_suite.py").is_file():
        raise BenchError(f"rig bench needs the repository's benchmarks/ directory (looked in {BENCHMARKS}); "
                         "run it from a source checkout installed with pip install -e '.[bench]'")
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    import bench_suite as suite

    return suite


def _show(name: str, fig: dict) -> None:
    if "skipped" in fig:
        click.echo(f"  {name:34} skipped: {fig['skipped']}")
        return
    spread = ""
    if len(fig.get("runs", ())) > 1:
        spread = f"  runs {_fmt(min(fig['runs']))} .. {_fmt(max(fig['runs']))}"
    if "before" in fig:
        spread += f"  (before: {_fmt(fig['before'])})"
    click.echo(f"  {name:34} {_fmt(fig['value']):>10} {fig['unit']:<14}{spread}")


def _fmt(v: float) -> str:
    return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.1f}" if abs(v) >= 10 else f"{v:.3g}"


@click.command("bench")
@click.option("--quick", is_flag=True, help="3 repeats and 100-step episodes: rough figures in about ten seconds.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the figures (machine, git commit, units, runs) to this JSON file.")
@click.option("--repeats", type=click.IntRange(min=1), default=None,
              help="Runs per figure; each figure is their median (default 5, --quick 3).")
@click.option("--only", default=None, metavar="GROUPS",
              help="Comma-separated figure groups: sim, reference, generation, executor, vision, gantry, gym, "
                   "record, clutter.")
def command(quick: bool, json_path: Path | None, repeats: int | None, only: str | None) -> None:
    """Measure robot-steps per second of the paper's setting (one core and all cores), the
    scalar reference and neat-python's network in the same run, one default generation
    with recording on and off, the process executor on 2 cores against 1 (and Ray beside it),
    vision among 10 to 1,000 objects, the gantry path and the Gymnasium environments (vector
    against SyncVectorEnv); each figure the median of repeated runs."""
    suite = _suite()
    settings = suite.Settings.make(quick, repeats)
    groups = [g.strip() for g in only.split(",") if g.strip()] if only else None
    bad = [g for g in groups or () if g not in suite.GROUPS]
    if bad:
        raise BenchError(f"unknown figure group(s) {', '.join(bad)}; choose from {', '.join(suite.GROUPS)}")
    if json_path is not None and not json_path.parent.exists():
        raise BenchError(f"{json_path}: its directory does not exist")
    click.echo(f"rig bench: median of {settings.repeats} runs per figure ({2 * settings.repeats + 1} for the executor), "
               f"{settings.steps}-step episodes"
               f"{' (quick)' if quick else ''}")
    doc = suite.run(settings, groups, _show)
    m, busy = doc["machine"], doc["load"]["others_busy_cores"]
    click.echo(f"machine: {m['cpu']}, {m['cores']} cores, python {m['python']}, numpy {m['numpy']}, "
               f"numba {m['numba']}; commit {(doc['git']['commit'] or 'unknown')[:10]}"
               f"{' (dirty)' if doc['git']['dirty'] else ''}; {doc['seconds']} s")
    if busy is not None:
        click.echo(f"other processes kept {busy:.2f} of {m['cores']} cores busy during the run"
                   f"{' (figures on all cores are low)' if busy > 0.2 else ''}")
    for t in doc["targets"]:
        click.echo(f"  target {t['figure']} {t['target']}: {_fmt(t['value'])} {'met' if t['met'] else 'MISSED'}")
    if json_path is not None:
        try:
            json_path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        except OSError as e:
            raise BenchError(f"{json_path}: cannot write ({e.strerror})") from None
        click.echo(f"figures written to {json_path}")
