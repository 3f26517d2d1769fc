"""Soft limits and the watchdog."""

from __future__ import annotations

import time

import numpy as np

from rig.gantry.safety import SoftLimits, Watchdog


def test_a_target_outside_the_soft_limits_is_clipped_and_reported():
    lim = SoftLimits((5.0, 5.0), (595.0, 400.0))
    sent, clipped = lim.clip(np.array([700.0, -3.0]))
    assert list(sent) == [595.0, 5.0] and clipped
    sent, clipped = lim.clip(np.array([100.0, 200.0]))
    assert list(sent) == [100.0, 200.0] and not clipped


def test_a_non_finite_target_falls_back_to_the_last_one_sent():
    lim = SoftLimits((5.0, 5.0), (595.0, 400.0))
    sent, clipped = lim.clip(np.array([np.nan, 1.0]), fallback=np.array([50.0, 60.0]))
    assert list(sent) == [50.0, 60.0] and clipped
    assert lim.contains(lim.clip(np.array([np.inf, -np.inf]))[0])


def test_the_watchdog_fires_once_when_not_kicked_and_never_while_disarmed():
    fired = []
    dog = Watchdog(0.1, fired.append)
    time.sleep(0.25)
    assert fired == []                      # not armed yet
    dog.arm()
    time.sleep(0.35)
    dog.stop()
    assert len(fired) == 1 and "did not call step()" in fired[0]
