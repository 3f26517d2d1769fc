"""Gantry episodes carry the unwarped panoramas into the MCAP as lossless PNG foxglove.CompressedImage."""

import math

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from rig.commands.mock_gantry import gantry_rig_factory
from rig.interface import Optics
from rig.record import GenerationWriter, RecordingRig, read_episodes
from rig.scene import cylinder
from sim.gantry import new_bench


def test_a_recorded_gantry_episode_holds_a_panorama_per_observation(tmp_path):
    b = new_bench("rec-pano")
    rig = RecordingRig(gantry_rig_factory(f"mockgrbl://{b.name}", f"sim://{b.name}")())
    try:
        rig.reset(cylinder(), Optics.paired(math.pi / 3, math.pi / 5), np.array([[0.1, 0.0, 0.3]]), seed=1)
        for _ in range(4):
            rig.step(np.array([[1.0, 0.5]]))
        (ep,) = rig.episodes()
    finally:
        rig.close()
    assert len(ep.images) == 5 and ep.images[0][1].dtype == np.uint8
    path = tmp_path / "g.mcap"
    with GenerationWriter(path, 0) as w:
        w.write(ep)
    with open(path, "rb") as f:
        msgs = [m for _, ch, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/gantry/panorama"])]
    assert len(msgs) == 5
    import cv2

    assert msgs[0].format == "png" and msgs[0].frame_id == "panorama"
    assert np.array_equal(cv2.imdecode(np.frombuffer(msgs[2].data, np.uint8), cv2.IMREAD_UNCHANGED), ep.images[2][1])
    (back,) = read_episodes(path)
    assert np.array_equal(back.poses, ep.poses)
    assert [t for t, _ in back.images] == [t for t, _ in ep.images]
    assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(back.images, ep.images))
