"""``rig tasks``: the task curriculum, one line each."""

from __future__ import annotations

import click


@click.command("tasks")
def command():
    """List the tasks `rig evolve --task` and `rig curriculum --tasks` take."""
    from evolution.tasks import TASKS

    width = max(len(n) for n in TASKS)
    for name, t in TASKS.items():
        click.echo(f"{name:<{width}}  {t.summary}  [scene {t.scene_name}, level {t.level:g}]")
    click.echo(f"{'NAME+reversal':<{width}}  any task above, each trial with random motor polarity (paper §6.1)")
