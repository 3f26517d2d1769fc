"""``rig reproduce``: the paper's experiments over several seeds, and a report; ``--ablate`` the open choices."""

from __future__ import annotations

import time
from pathlib import Path

import click


def _figures(out: Path) -> list[Path]:
    from rig.record.plot import plot_run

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
    return sorted(figures)


@click.command("reproduce")
@click.option("--seeds", type=click.IntRange(min=2), default=None, help="Seeds per condition [8].")
@click.option("--generations", type=click.IntRange(min=1), default=None, help="Generations per run [200].")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("reproduce"), show_default=True)
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Runs in parallel [all cores].")
@click.option("--quick", is_flag=True, help="A tiny version (2 seeds, 3 generations, small population): a smoke test.")
@click.option("--ablate", default=None, metavar="CHOICE[,CHOICE]",
              help="Also run every condition under each other value of these open choices "
                   "(wall_response, distance_point, crossover_framing, initial_genes).")
@click.option("--pose-grid/--no-pose-grid", default=True, show_default=True,
              help="The sim's pose lattice (sim.lattice); the committed reports were made before it: --no-pose-grid.")
@click.option("--ablation-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Where the ablation's runs and report go [OUT/ablation].")
def command(seeds, generations, out, workers, quick, ablate, pose_grid, ablation_dir):
    """Run E1 sighted/blind, E2 sighted, E3 sighted/blind and write DIR/report.md."""
    import dataclasses

    from evolution.reproduce import QUICK, Plan, ablation_settings, add_run_time, analyse, run_settings
    from evolution.report import headline, write_ablation, write_report

    plan = QUICK if quick else Plan()
    plan = dataclasses.replace(plan, **{k: v for k, v in
                                        {"seeds": seeds, "generations": generations, "workers": workers,
                                         "pose_grid": pose_grid}.items()
                                        if v is not None})
    choices = [c.strip() for c in ablate.split(",") if c.strip()] if ablate else []
    try:
        settings = ablation_settings(choices)
    except ValueError as e:
        raise click.UsageError(str(e)) from None
    if ablate and len(settings) == 1:
        raise click.UsageError("--ablate names no choice")
    ab_dir = ablation_dir or out / "ablation"
    plans = [dataclasses.replace(plan, settings=s) for s in settings]
    pairs = [(out if not p.settings else ab_dir / p.label.replace("=", "-"), p) for p in plans]
    for root, _ in pairs:
        root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    click.echo(f"reproduce in {out}: 5 conditions x {plan.seeds} seeds x {plan.generations} generations "
               f"(population {plan.population}, {plan.trials} trials x {plan.steps} steps)"
               + (f", under {len(settings)} settings: " + "; ".join(p.label for _, p in pairs) if choices else ""))
    run_settings(pairs, progress=lambda msg: click.echo(f"  {msg}"))
    elapsed = time.perf_counter() - t0
    reports = []
    for root, p in pairs:
        spent = add_run_time(root, p, elapsed / len(pairs))
        results = analyse(root, p)
        figures = _figures(root) if root == out else []
        reports.append((p, results, write_report(root, results, p, figures, spent)))
    click.echo(f"report: {reports[0][2]}  (this call {(time.perf_counter() - t0) / 60:.1f} min)")
    click.echo(f"headline: {headline(reports[0][1], plan)}")
    if choices:
        path = write_ablation(ab_dir, [(p, r) for p, r, _ in reports], choices, reference=out)
        click.echo(f"ablation: {path}")
