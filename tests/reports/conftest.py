"""Shared by the report scripts' tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def script():
    """``script(NAME, *args)``: ``reports/scripts/NAME`` run as a user runs it, from the
    repository root, its output captured as text."""
    def run(name: str, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, str(ROOT / "reports" / "scripts" / name), *args],
                              capture_output=True, text=True, cwd=ROOT)
    return run
