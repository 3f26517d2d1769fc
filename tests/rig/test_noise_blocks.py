"""rig.interface.stream_normals_calls: many calls of the per-robot streams at once, bit for bit."""

import numpy as np

from rig.interface import robot_keys, stream_normals, stream_normals_calls


def test_many_calls_at_once_equal_the_calls_one_by_one():
    keys = robot_keys(4, 33)
    counters = np.array([0, 1, 7, 8, 2**40 + 3], dtype=np.uint64)
    for count in (1, 2, 3, 6):
        z = stream_normals_calls(keys, counters, count)
        assert z.shape == (33, len(counters), count)
        for i, c in enumerate(counters):
            assert np.array_equal(z[:, i], stream_normals(keys, int(c), count))
