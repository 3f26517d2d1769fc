"""The tests' shared helpers (``tests/inprocess.py``) importable from every test module."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
