"""How much a robot uses its eyes: its trial scores sighted against the same genotype made
blind, on the same trial starts (``rig run GENOTYPE --trials N --seed S``, then the same
with ``"blind": true`` in a copy of the file). The two samples pair trial by trial (the
same start seeds), so the gain is the mean of the paired differences with its Student-t
95 % interval; 0 inside it means the robot's score does not show it uses sight.

Usage (from the repository root)::

    python reports/scripts/sight_gain.py [--trials 32] [--seed 5] BEST.json [BEST.json ...]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

TRIAL = re.compile(r"^\s*trial\s+(\d+):\s+(\S+)\s*$")


def swaps_flags(swaps: str | None) -> list[str]:
    """``rig run``'s flag for ``swaps``: "paired", "independent", or None (the genotype's setting)."""
    if swaps not in (None, "paired", "independent"):
        raise ValueError(f"swaps must be paired, independent or None, got {swaps!r}")
    return [] if swaps is None else [f"--{swaps}-swaps"]


def trial_scores(genotype: Path, trials: int, seed: int, swaps: str | None = None) -> list[float]:
    """Each trial's score as ``rig run`` prints it (a swap task's trials ``swaps``: ``swaps_flags``)."""
    r = subprocess.run([sys.executable, "-c", "from rig.cli import main; main()", "run", str(genotype),
                        "--trials", str(trials), "--seed", str(seed), *swaps_flags(swaps)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"rig run {genotype}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
    scores = [float(m.group(2)) for m in map(TRIAL.match, r.stdout.splitlines()) if m]
    if len(scores) != trials:
        sys.exit(f"rig run {genotype}: {len(scores)} trial lines, {trials} expected")
    return scores


def sight_gain(genotype: Path, trials: int = 32, seed: int = 5) -> dict:
    """Sighted and blind means and the paired gain (an ``evolution.stats.Interval``)."""
    from evolution.stats import mean_interval

    sighted = trial_scores(genotype, trials, seed)
    d = json.loads(Path(genotype).read_text(encoding="utf-8"))
    d["blind"] = True
    with tempfile.TemporaryDirectory() as tmp:
        blind_file = Path(tmp) / "blind.json"
        blind_file.write_text(json.dumps(d), encoding="utf-8")
        blind = trial_scores(blind_file, trials, seed)
    gain = mean_interval([s - b for s, b in zip(sighted, blind)])
    return {"sighted": mean_interval(sighted), "blind": mean_interval(blind), "gain": gain}


def genotype_args(description: str, argv, trials: int, seed: int) -> argparse.Namespace:
    """The command line the champion scripts share: GENOTYPE files, ``--trials``, ``--seed``,
    ``--swaps`` (a swap task's trials paired or independent; the genotype's setting unless given)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("genotypes", nargs="+", type=Path)
    p.add_argument("--trials", type=int, default=trials)
    p.add_argument("--seed", type=int, default=seed)
    p.add_argument("--swaps", choices=("paired", "independent"), default=None,
                   help="a swap task's trials (Experiment.paired_swaps) [the genotype's setting]")
    return p.parse_args(argv)


def main(argv=None) -> None:
    a = genotype_args(__doc__.splitlines()[0], argv, 32, 5)
    for g in a.genotypes:
        r = sight_gain(g, a.trials, a.seed)
        gi = r["gain"]
        print(f"{g}: sighted {r['sighted'].mean:.1f}, blind {r['blind'].mean:.1f}, "
              f"gain {gi.mean:+.1f} [{gi.lo:+.1f}, {gi.hi:+.1f}] (paired t, {a.trials} trials)")


if __name__ == "__main__":
    main()
