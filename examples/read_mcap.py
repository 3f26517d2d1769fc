"""Read a run's episodes: list an MCAP file's channels with the ``mcap`` package, then take
the per-step arrays with toytown's own reader (``rig.record.read_episodes``).

    python examples/read_mcap.py [RUN_OR_FILE.mcap] [--quick]

Without an argument, a tiny run is evolved first so there is a file to read. The plain
``mcap`` reader shows what any MCAP tool sees (topics, schemas, message counts); the
arrays of an episode (time, poses, receptors, touch, motors, output units) come from
``read_episodes``, which decodes whatever encoding the file uses, so this script keeps
working when the episode encoding changes.
"""

from __future__ import annotations

import argparse
import collections
import tempfile
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from rig.record import best_episode, read_episodes, read_metas


def tiny_run() -> Path:
    from evolution.config import Experiment
    from evolution.executors import LocalExecutor
    from evolution.loop import Evolution
    from evolution.rundir import RunDir
    from rig.scene import load_scene

    run = RunDir(Path(tempfile.mkdtemp(prefix="toytown-read-")) / "run")
    ev = Evolution(Experiment(population=4, generations=1, trials=2, steps=30, seed=5), run, load_scene("cylinder"))
    ev.start()
    ev.run_all(LocalExecutor())
    return run.episode_file(0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path", nargs="?", type=Path, help="a run directory or an episodes/gen-NNNN.mcap file")
    ap.add_argument("--quick", action="store_true", help="(the tiny run is the same size either way)")
    a = ap.parse_args()
    path = a.path or tiny_run()
    if path.is_dir():
        path = sorted((path / "episodes").glob("gen-*.mcap"))[-1]

    with open(path, "rb") as f:                                # what any MCAP tool sees
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = collections.Counter()
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] += 1
    print(f"{path}: {len(summary.channels)} channels")
    for ch in sorted(summary.channels.values(), key=lambda c: c.topic):
        schema = summary.schemas.get(ch.schema_id)
        print(f"  {ch.topic:32} {schema.name if schema else '(no schema)':32} {counts[ch.topic]:5d} messages")

    metas = read_metas(path)                                   # cheap: no per-step arrays decoded
    print(f"{len(metas)} episodes, e.g. {metas[0].episode_id}: seed {metas[0].seed}, fitness {metas[0].fitness:.4g}")
    for ep in read_episodes(path):                             # the arrays, exact float64
        travelled = np.hypot(*np.diff(ep.poses[:, :2], axis=0).T).sum()
        print(f"  {ep.meta.episode_id}: {ep.steps} steps, {travelled:.2f} m, mean brightness "
              f"{ep.eyes.mean() if ep.eyes.size else float('nan'):.3f}, touched on {int((ep.touch > 0).any(axis=1).sum())} steps")
        break
    best = best_episode(path)
    print(f"best episode {best.meta.episode_id}: fitness {best.meta.fitness:.4g}, poses {best.poses.shape}, "
          f"motors {best.motors.shape}")


if __name__ == "__main__":
    main()
