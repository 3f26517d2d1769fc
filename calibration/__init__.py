"""Calibration of the toytown gantry rig: pure functions from frames and moves to results."""
