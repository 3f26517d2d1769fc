"""``rig replay FILE.mcap``: episodes of a generation file into the Rerun viewer."""

from __future__ import annotations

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
    if serve:
        _check_port_free(port)
    if recover:
        out = mcap_file.with_name(mcap_file.stem + ".recovered.mcap")
        tmp = out.with_name(out.name + ".tmp")
        try:
            kept = salvage(mcap_file, out)
        except KeyboardInterrupt:
            tmp.unlink(missing_ok=True)
            raise
        except OSError as e:  # a read-only directory, a full disk: one line, no temporary file left
            tmp.unlink(missing_ok=True)
            raise RecordError(f"{mcap_file}: cannot write the salvaged copy {out.name} beside it "
                              f"({e.strerror or e}); copy the file to a writable directory and recover it there") from None
        click.echo(f"salvaged {kept} episode(s) from {mcap_file} into {out}")
        mcap_file = out
    if best:
        episodes = [best_episode(mcap_file)]
    else:
        episodes = list(read_episodes(mcap_file, episode=episode_id))
    if not episodes:
        raise RecordError(f"{mcap_file}: holds no complete episode")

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


def _check_port_free(port: int, host: str = "127.0.0.1") -> None:
    """Refuse a busy port in one line (Rerun's server would only fail later, in its own thread)."""
    import errno
    import socket
    with socket.socket() as s:
        try:
            s.bind((host, port))
        except OSError as e:
            if e.errno == errno.EADDRINUSE:
                raise click.BadParameter(f"port {port} on {host} is in use (another viewer or server?); "
                                         "choose another one", param_hint="--port") from None
            raise click.BadParameter(f"cannot serve on {host}:{port}: {e.strerror or e}", param_hint="--port") from None
