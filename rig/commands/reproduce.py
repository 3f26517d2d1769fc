"""``rig reproduce``: the paper's experiments over several seeds, and a report."""

from __future__ import annotations

import time
from pathlib import Path

import click


@click.command("reproduce")
@click.option("--seeds", type=click.IntRange(min=2), default=None, help="Seeds per condition [8].")
@click.option("--generations", type=click.IntRange(min=1), default=None, help="Generations per run [200].")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("reproduce"), show_default=True)
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Runs in parallel [all cores].")
@click.option("--quick", is_flag=True, help="A tiny version (2 seeds, 3 generations, small population) for tests.")
def command(seeds, generations, out, workers, quick):
    """Run E1 sighted/blind, E2 sighted, E3 sighted/blind and write DIR/report.md."""
    import dataclasses

    from evolution.reproduce import QUICK, Plan, add_run_time, analyse, run_all
    from evolution.report import headline, write_report
    from rig.record.plot import plot_run

    plan = QUICK if quick else Plan()
    plan = dataclasses.replace(plan, **{k: v for k, v in
                                        {"seeds": seeds, "generations": generations, "workers": workers}.items()
                                        if v is not None})
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    click.echo(f"reproduce in {out}: 5 conditions x {plan.seeds} seeds x {plan.generations} generations "
               f"(population {plan.population}, {plan.trials} trials x {plan.steps} steps)")
    run_all(out, plan, progress=lambda msg: click.echo(f"  {msg}"))
    spent = add_run_time(out, plan, time.perf_counter() - t0)
    results = analyse(out, plan)
    figures = []
    fig_dir = out / "figures"
    for fit in ("e1", "e3"):
        pair = [out / "runs" / f"{fit}-{kind}-seed1" for kind in ("sighted", "blind")]
        d = fig_dir / fit
        d.mkdir(parents=True, exist_ok=True)
        made = plot_run(pair, d)
        figures += [p for p in made if p.name == "fitness.png" or "trajectory" in p.name or "signals" in p.name]
    d = fig_dir / "e2"
    d.mkdir(parents=True, exist_ok=True)
    figures += [p for p in plot_run([out / "runs" / "e2-sighted-seed1"], d)
                if "trajectory" in p.name or "optics" in p.name or "network" in p.name]
    report = write_report(out, results, plan, sorted(figures), spent)
    click.echo(f"report: {report}  (runs took {spent / 60:.1f} min in all; this call {(time.perf_counter() - t0) / 60:.1f} min)")
    click.echo(f"headline: {headline(results, plan)}")
