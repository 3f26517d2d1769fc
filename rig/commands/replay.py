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

    from rig.record.rerun_log import server_url

    if len(episodes) > 1:  # one Rerun recording per episode, the fittest first: one at a time, selectable
        episodes.sort(key=lambda e: -e.meta.fitness if e.meta.fitness == e.meta.fitness else float("inf"))
    recs = _replay(episodes, mcap_file, save, serve, port)
    what = episodes[0].meta.episode_id if len(episodes) == 1 else f"{len(episodes)} episodes, each its own recording"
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
            for rec in recs:
                rec.disconnect()
    else:
        click.echo(f"replayed {what} from {mcap_file} in the Rerun viewer")


def _replay(episodes, mcap_file: Path, save: Path | None, serve: bool, port: int) -> list:
    """Log each episode as its own recording (named by its id) to the viewer, the server or
    ``save`` (one .rrd holding them all, merged by ``rerun rrd merge``); the open streams."""
    import subprocess
    import tempfile

    from rig.record.episode import RecordError
    from rig.record.rerun_log import _rerun_executable, log_episode, open_recording, replay_blueprint, server_url

    single = len(episodes) == 1
    tmp = tempfile.TemporaryDirectory(prefix="toytown-replay-") if save is not None and not single else None
    recs, parts = [], []
    try:
        for i, ep in enumerate(episodes):
            bp = replay_blueprint(scene=ep.meta.scene, panorama=bool(ep.images))
            rid = f"{mcap_file.stem}/{ep.meta.episode_id}"
            if save is not None:
                out = save if single else Path(tmp.name) / f"{i:04d}.rrd"
                rec = open_recording("toytown", save=out, blueprint=bp, recording_id=rid)
                parts.append(out)
            elif serve:
                rec = open_recording("toytown", serve=i == 0, connect=server_url(port=port) if i else None,
                                     port=port, blueprint=bp, recording_id=rid)
            else:
                rec = open_recording("toytown", spawn=True, port=port, blueprint=bp, recording_id=rid)
            rec.send_recording_name(mcap_file.stem if single else f"{ep.meta.episode_id} (fitness {ep.meta.fitness:.4g})")
            log_episode(ep, recording=rec)
            rec.flush()
            if save is not None:
                rec.disconnect()  # closes the .rrd with its footer
            else:
                recs.append(rec)
        if tmp is not None:
            try:
                save.parent.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise RecordError(f"{save}: cannot write: {e.strerror or e}") from None
            res = subprocess.run([_rerun_executable(), "rrd", "merge", *map(str, parts), "-o", str(save)],
                                 capture_output=True, text=True)
            if res.returncode != 0:
                err = (res.stderr.strip().splitlines() or ["failed"])[-1]
                raise RecordError(f"{save}: cannot merge the episodes' recordings: {err}")
    finally:
        if tmp is not None:
            tmp.cleanup()
    return recs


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
