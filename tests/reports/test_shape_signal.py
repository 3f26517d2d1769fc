"""``reports/scripts/shape_signal.py``: one receptor's reading facing each shape."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "reports" / "scripts"))

import shape_signal  # noqa: E402


def test_close_up_a_narrow_receptor_is_filled_by_either_shape():
    assert shape_signal.readings(11.25, 0.0, (0.3,)) == [(1.0, 1.0)]


def test_a_level_receptor_tells_the_shapes_apart_one_way_near_and_the_other_far():
    r = shape_signal.readings(22.5, 0.0)
    d = [t - s for t, s in r]
    assert min(d) < 0 < max(d)


def test_a_receptor_tilted_down_reads_the_triangles_wide_base_brighter_at_every_distance():
    for alpha in (11.25, 22.5):
        r = shape_signal.readings(alpha, -8.0)
        assert all(t >= s for t, s in r) and sum(t > s for t, s in r) >= 2
        up = shape_signal.readings(alpha, 8.0)   # and tilted up, the triangle's apex reads darker
        assert all(t <= s for t, s in up) and sum(t < s for t, s in up) >= 3
