"""The tests' shared helpers (``tests/inprocess.py``) importable from every test module.

A test run started in the background by a non-interactive shell (``nohup pytest &``) has
SIGINT ignored, and every process it starts inherits that: the tests that stop a run as a
terminal's Ctrl-C does (``rig evolve``, ``rig mock-gantry``) would find the signal never
delivered. So the test process takes SIGINT back as Python's default, which its children
then start with, as they would at a terminal."""

import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
