"""``rig replay FILE.mcap``: episodes of a generation file into the Rerun viewer."""

from __future__ import annotations

import contextlib
import logging
import signal
import time
from pathlib import Path

import click


@click.command("replay")
@click.argument("mcap_file", metavar="FILE.mcap", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--episode", "episode_id", default=None, help="Replay only this episode (e.g. g0003-i017-t2).")
@click.option("--best", is_flag=True, help="Replay only the episode with the highest fitness.")
@click.option("--save", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write a Rerun .rrd file instead of opening the viewer.")
@click.option("--serve", is_flag=True, help="Serve over gRPC on 127.0.0.1 (until Ctrl-C) instead of opening the viewer.")
@click.option("--port", type=click.IntRange(1, 65535), default=9876, show_default=True,
              help="Port of the spawned viewer or of --serve.")
@click.option("--recover", is_flag=True,
              help="Salvage a cut file first: write FILE.recovered.mcap with every whole episode, replay that.")
def command(mcap_file: Path, episode_id: str | None, best: bool, save: Path | None, serve: bool, port: int,
            recover: bool) -> None:
    """Replay FILE.mcap (all its episodes, one, or the best) in the Rerun viewer."""
    from rig.record.episode import RecordError
    from rig.record.mcap_io import best_episode, read_episodes, salvage

    if episode_id is not None and best:
        raise click.UsageError("give --episode or --best, not both")
    if save is not None and serve:
        raise click.UsageError("give --save or --serve, not both")
    if recover:
        out = mcap_file.with_name(mcap_file.stem + ".recovered.mcap")
        kept = salvage(mcap_file, out)
        click.echo(f"salvaged {kept} episode(s) from {mcap_file} into {out}")
        mcap_file = out
    with _held_warnings("rig.record") as notes:
        try:
            if best:
                episodes = [best_episode(mcap_file)]
            else:
                episodes = list(read_episodes(mcap_file, episode=episode_id))
            if not episodes:
                raise RecordError(f"{mcap_file}: holds no complete episode")
        except RecordError as e:  # one line: the failure and why, not the reader's warnings and then it
            why = f" ({notes[0].getMessage().removeprefix(f'{mcap_file}: ').split(';')[0]})" if notes else ""
            notes.clear()
            raise RecordError(f"{e}{why}") from None

    from rig.record.rerun_log import log_episode, log_room, open_recording, replay_blueprint, server_url

    scene = episodes[0].meta.scene
    if len(episodes) == 1:
        prefixes = [""]
    else:
        prefixes = [f"episodes/{e.meta.episode_id}/" for e in episodes]
    blueprint = replay_blueprint(prefixes=prefixes, scene=scene)
    rec = open_recording("toytown", spawn=save is None and not serve, save=save, serve=serve,
                         port=port, blueprint=blueprint)
    rec.send_recording_name(mcap_file.stem)
    log_room(scene, recording=rec)
    for ep, prefix in zip(episodes, prefixes):
        log_episode(ep, recording=rec, prefix=prefix, room=False)
    rec.flush()
    if save is not None:
        rec.disconnect()  # closes the .rrd with its footer
    what = episodes[0].meta.episode_id if len(episodes) == 1 else f"{len(episodes)} episodes"
    if save is not None:
        click.echo(f"replayed {what} from {mcap_file} into {save}")
    elif serve:
        click.echo(f"serving {what} from {mcap_file} on {server_url(port=port)} "
                   f"(open it with: rerun {server_url(port=port)}); Ctrl-C stops")
        def stop(*_):
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, stop)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            click.echo("stopped serving")
        finally:
            rec.disconnect()
    else:
        click.echo(f"replayed {what} from {mcap_file} in the Rerun viewer")


@contextlib.contextmanager
def _held_warnings(logger: str):
    """Hold the records ``logger`` emits; on the way out, emit those still held (a failure that
    folds them into its one line clears them first)."""
    held: list[logging.LogRecord] = []

    class Hold(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            held.append(record)

    lg = logging.getLogger(logger)
    h, propagate = Hold(), lg.propagate
    lg.addHandler(h)
    lg.propagate = False
    try:
        yield held
    finally:
        lg.removeHandler(h)
        lg.propagate = propagate
        for r in held:
            lg.handle(r)
