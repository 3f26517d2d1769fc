"""The subcommands of ``rig``; each module exposes a click command named ``command``."""
