"""Recording episodes: the ``RecordingRig`` wrapper, one MCAP file per generation, Rerun
replay (``rig.record.rerun_log``) and the paper's figures (``rig.record.plot``).

Only the light parts are imported here; Rerun and matplotlib load when their modules do.
"""

from rig.record.episode import Episode, EpisodeMeta, RecordError, RecordingRig
from rig.record.mcap_io import GenerationWriter, best_episode, read_episodes, read_metas, salvage

__all__ = [
    "Episode", "EpisodeMeta", "RecordError", "RecordingRig",
    "GenerationWriter", "best_episode", "read_episodes", "read_metas", "salvage",
]
