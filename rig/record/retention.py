"""Which recorded episodes a long run keeps: every one by default; an explicit policy for runs
of days, applied only as the run's ``config.toml`` states it and written down when it acts.

Policies (``[experiment] retain``, ``retain_generations = K``):

- ``all`` (the default): every episode of every generation stays on disk.
- ``recent``: every episode of the last K generations, and of every generation whose best
  improved on the best so far; in every other generation only the best individual's episodes
  (all its trials) are kept. A generation is thinned once, when K newer generations are on
  disk; each thinning is logged and appended to ``episodes/retention.csv`` (generation,
  episodes before, after, which individual was kept, why), so nothing goes silently.

Thinning rewrites the file through a temporary copy and an atomic rename: a stop mid-way
leaves the whole file or the thinned one, never a cut one. What a file holds is in its
``toytown`` metadata (``run_info``: ``best_individual``, ``improved``, and ``thinned``).
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

from rig.record.episode import RecordError

log = logging.getLogger(__name__)

POLICIES = ("all", "recent")
LOG_NAME = "retention.csv"


@dataclass(frozen=True)
class Retention:
    """A retention policy: ``all``, or ``recent`` with the last ``generations`` kept whole."""

    policy: str = "all"
    generations: int = 10

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"retain must be one of {', '.join(POLICIES)}, got {self.policy!r}")
        if self.generations < 1:
            raise ValueError(f"retain_generations must be at least 1, got {self.generations}")

    def apply(self, episodes_dir: Path, generation: int) -> int | None:
        """After ``generation``'s file is on disk: thin the one that just left the window
        (if the policy says so); returns the generation thinned, or None."""
        if self.policy == "all":
            return None
        old = generation - self.generations
        path = Path(episodes_dir) / f"gen-{old:04d}.mcap"
        if old < 0 or not path.exists():
            return None
        return old if thin(path, reason=f"retain = recent; retain_generations = {self.generations}") else None


def thin(path: Path, *, reason: str) -> bool:
    """Keep only the best individual's episodes of a generation file whose best did not
    improve (and that is not thinned already); True if it was thinned."""
    from rig.record.mcap_io import GenerationWriter, read_episodes, read_run_info

    path = Path(path)
    info = read_run_info(path)
    run_info = info["run_info"]
    if run_info.get("thinned") or run_info.get("improved", True) or "best_individual" not in run_info:
        return False  # improved (kept whole), already thinned, or a file that cannot say who was best
    best = int(run_info["best_individual"])
    episodes = list(read_episodes(path, recover=False))
    kept = [e for e in episodes if e.meta.individual == best]
    tmp = path.with_name(path.name + ".thin.tmp")
    new_info = dict(run_info, thinned=f"kept individual {best}'s {len(kept)} of {len(episodes)} episodes ({reason})")
    try:
        shown = min(kept, key=lambda e: e.meta.trial_score).meta.episode_id if kept else None  # its worst trial
        with GenerationWriter(tmp, info["generation"], run_info=new_info) as w:
            w.write_many(kept, show=[shown])
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise RecordError(f"{path}: cannot thin: {e.strerror or e}") from None
    line = f"{info['generation']},{len(episodes)},{len(kept)},{best},{reason},{time.strftime('%Y-%m-%dT%H:%M:%S')}\n"
    log_path = path.parent / LOG_NAME
    new = not log_path.exists()
    with open(log_path, "a", encoding="utf-8") as f:
        if new:
            f.write("generation,episodes_before,episodes_kept,individual_kept,reason,time\n")
        f.write(line)
    log.info("%s: thinned to individual %d's %d of %d episodes (%s)", path, best, len(kept), len(episodes), reason)
    return True
