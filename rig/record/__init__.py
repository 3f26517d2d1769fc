"""Recording episodes: the ``RecordingRig`` wrapper, one MCAP file per generation, Rerun
replay (``rig.record.rerun_log``) and the paper's figures (``rig.record.plot``).

Only the light parts are imported eagerly; ``LiveStreamer`` (Rerun) loads on first use.
"""

from rig.record.episode import Episode, EpisodeMeta, PackedEpisode, RecordError, RecordingRig, pack_episodes, unpack
from rig.record.mcap_io import GenerationWriter, best_episode, read_episodes, read_metas, salvage

__all__ = [
    "Episode", "EpisodeMeta", "PackedEpisode", "RecordError", "RecordingRig", "pack_episodes", "unpack",
    "GenerationWriter", "best_episode", "read_episodes", "read_metas", "salvage", "LiveStreamer",
]


def __getattr__(name: str):
    if name == "LiveStreamer":
        from rig.record.rerun_log import LiveStreamer

        return LiveStreamer
    raise AttributeError(f"module 'rig.record' has no attribute {name!r}")
