"""toytown's rig package: the Rig contract, scenes, the gantry backend, recording, the CLI."""
