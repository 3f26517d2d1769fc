"""``python -m rig``: the ``rig`` command (``rig.cli.main``)."""

from rig.cli import main

main()
