"""``rig plot RUN [RUN...]``: the paper's figures from run directories, as PNGs."""

from __future__ import annotations

import logging
from pathlib import Path

import click

log = logging.getLogger(__name__)


def _decoded_networks(runs: list[Path]) -> dict[str, dict]:
    """Each run's best genotype (best.json) decoded to a network dict, where it can be."""
    try:
        from controller import NetworkParams
        from evolution.genotype import load_genotype
    except ImportError as e:  # evolution not there: fall back to the networks recorded in the episodes
        log.info("cannot decode best.json (%s); using the recorded networks", e)
        return {}
    out = {}
    for run in runs:
        best = run / "best.json"
        if not best.exists():
            continue
        try:
            net, _ = load_genotype(best).decode(NetworkParams())
            out[run.name] = net.to_dict()
        except Exception as e:  # a genotype that does not decode still leaves the other figures
            log.warning("%s: cannot decode the best genotype: %s", best, e)
    return out


@click.command("plot")
@click.argument("runs", metavar="RUN [RUN...]", nargs=-1, required=True,
                type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Where the PNGs go (default: RUN/plots of the first RUN).")
def command(runs: tuple[Path, ...], out_dir: Path | None) -> None:
    """Draw fitness per generation (runs overlaid), the best episodes' paths and signals,
    the evolved network and the population's optics for each RUN directory."""
    from rig.record.plot import plot_run

    runs_l = list(runs)
    out = out_dir if out_dir is not None else runs_l[0] / "plots"
    written = plot_run(runs_l, out, networks=_decoded_networks(runs_l))
    for p in written:
        click.echo(str(p))
    click.echo(f"{len(written)} figure(s) in {out}")
