"""What evolution made of one champion: the ``from-champion`` replicates scored against it.

``curriculum_report.py from-champion`` starts new runs of the shape task from copies of one
seed's saved best, each replicate with its own run seed. This script takes such a set of
replicates (the folders ``PREFIX-rR``), finds the champion each started from (its
``grouped.json``'s ``from_champion``), and scores the champion and every replicate's saved best on
the same new trials (``rig run``'s, ``--trials`` from ``--seed``; the task's paired swaps, common
noise, so the differences pair by group of 4): each best's fitness on the level's scale (the
worst of each group, averaged) and against the champion's, a group at a time (Student-t interval,
sign-flip p), and the share of its search (the steps before it first faces the triangle) spent
spinning on the spot (``neighbours.score``).

A replicate counts as having found a spin (``found_spin``) when its best spins at least
``neighbours.SPINS`` points more of its search than the champion and scores above it, the paired
interval wholly above 0: the test of whether a lineage started from the champion crosses to the
spin that ``neighbours.py --second`` found two flips away. Each line also says whether the
replicate reached the level (confirmed by its level rule, ``grouped.json``) and at which
generation, the generation its best was saved at, and how many network bits its best differs from
the champion in, where the chromosomes are the same length.

With ``--trace R --bits B1,B2,...`` it scores nothing: it makes replicate R again, in a temporary
folder, and counts in each generation's population the robots whose network, the champion's
length, has each of the bits flipped against the champion's, and those with B1 flipped together
with any of the others (``trace``): the order in which a two-flip path's steps came. Bit positions
are compared as they stand; a network whose length has changed is not counted, and a bit may have
moved within one that has not. It then checks that the run made again is the committed one
(fitness.csv the same in every row but the wall time).

Usage (from the repository root)::

    python reports/scripts/from_champion.py [--trials 512] [--seed 9300] reports/curriculum/runs/PREFIX
    python reports/scripts/from_champion.py --trace 5 --bits 233,518,286 [--every 10] reports/curriculum/runs/PREFIX
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


GROUP = 4
ROOT = Path(__file__).resolve().parents[2]


def replicates(prefix: Path) -> list[Path]:
    """The replicate folders ``PREFIX-rR``, in replicate order."""
    found = [d for d in prefix.parent.glob(f"{prefix.name}-r*") if d.name.rsplit("-r", 1)[1].isdigit()]
    return sorted(found, key=lambda d: int(d.name.rsplit("-r", 1)[1]))


def champion_of(reps: list[Path]) -> Path:
    """The saved best the replicates started from (all of them the same one), as a path."""
    folders = {json.loads((d / "grouped.json").read_text())["from_champion"]["folder"] for d in reps}
    if len(folders) != 1:
        raise ValueError(f"the replicates started from different champions: {', '.join(sorted(folders))}")
    return reps[0].parent / folders.pop() / "run" / "best.json"


def found_spin(champion: dict, best: dict, lo: float) -> bool:
    """Whether a best spins ``neighbours.SPINS`` points more than the champion and scores above it
    (``lo``, the paired interval's lower end, above 0)."""
    from neighbours import SPINS
    return best["spin"] >= champion["spin"] + SPINS and lo > 0


def differing_bits(a: str, b: str) -> int | None:
    """How many bits two chromosomes differ in; None if their lengths differ."""
    return sum(x != y for x, y in zip(a, b)) if len(a) == len(b) else None


def table(champion: Path, reps: list[Path], n: int, seed: int) -> list[str]:
    """The report's lines: the champion, one line per replicate, and the count of spins found."""
    from neighbours import score
    from search_time import p_text
    from spin_probe import setting

    from evolution.genotype import load_genotype
    from evolution.stats import mean_interval, paired_permutation_test, wilson_interval

    s = setting(champion)
    g = s[0]
    bests = [load_genotype(d / "run" / "best.json") for d in reps]
    base, *scored = score([g, *bests], s, n, seed)
    out = [f"{champion}: the champion {base['level']:.1f} on the level's scale over {n} trials (seed {seed}), "
           f"{base['spin']:.1f} % of its search on the spot"]
    recs = [json.loads((d / "grouped.json").read_text()) for d in reps]
    found = 0
    for d, h, r, rec in zip(reps, bests, scored, recs):
        saved = json.loads((d / "run" / "best.json").read_text()).get("info", {}).get("generation")
        diff = mean_interval(r["worsts"] - base["worsts"])
        hit = found_spin(base, r, diff.lo)
        found += hit
        bits = differing_bits(g.network, h.network)
        out.append(f"  {d.name}: {rec['generations']} generations, "
                   + (f"reached the level at {rec['reached_at']}" if rec["reached_at"] is not None else "level not reached")
                   + f", {rec.get('unconfirmed', 0)} refused; best saved at {saved}: {r['level']:.1f}, against the "
                   f"champion {diff.mean:+.1f} [{diff.lo:+.1f}, {diff.hi:+.1f}] a group, sign-flip p "
                   f"{p_text(paired_permutation_test(r['worsts'], base['worsts']))}; {r['spin']:.1f} % on the spot; "
                   + ("the champion's network length, " + f"{bits} bits changed" if bits is not None
                      else f"network {len(h.network)} bits (the champion's {len(g.network)})")
                   + ("; FOUND A SPIN" if hit else ""))
    lo, hi = wilson_interval(found, len(reps))
    reached = sum(rec["reached_at"] is not None for rec in recs)
    rlo, rhi = wilson_interval(reached, len(reps))
    out.append(f"found a spin above the champion: {found} of {len(reps)} [Wilson {100 * lo:.0f} %, {100 * hi:.0f} %]; "
               f"reached the level: {reached} of {len(reps)} [{100 * rlo:.0f} %, {100 * rhi:.0f} %]")
    return out


def carriers(population: list, champion: str, bits: list[int]) -> tuple[int, list[int], int]:
    """(robots whose network is the champion's length, how many of them have each of ``bits``
    flipped against ``champion``, how many have ``bits[0]`` flipped with any of the others)."""
    same = [g.network for g in population if len(g.network) == len(champion)]
    counts = [sum(n[b] != champion[b] for n in same) for b in bits]
    both = sum(n[bits[0]] != champion[bits[0]] and any(n[b] != champion[b] for b in bits[1:]) for n in same)
    return len(same), counts, both


def _rows(path: Path) -> list[dict]:
    import csv
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def trace(rep: Path, bits: list[int], every: int) -> list[str]:
    """Replicate ``rep`` made again in a temporary folder, its populations' carriers of ``bits``
    (``carriers``) every ``every`` generations, at each generation where a count first leaves 0
    and at the last; and whether the run made again is ``rep``'s own."""
    import tempfile
    import tomllib

    import curriculum_report

    from evolution.genotype import load_genotype

    rec = json.loads((rep / "grouped.json").read_text())
    src = rep.parent / rec["from_champion"]["folder"]
    champion = load_genotype(src / "run" / "best.json").network
    for b in bits:
        if not 0 <= b < len(champion):
            raise ValueError(f"bit {b} is outside the champion's network chromosome (bits 0 to {len(champion) - 1})")
    exp = tomllib.loads((rep / "run" / "config.toml").read_text())["experiment"]
    seen: list[tuple] = []
    with tempfile.TemporaryDirectory() as tmp:
        dst = Path(tmp) / rep.name
        job = (src, dst, exp["task"], int(exp["generations"]), rec["replicate"], rec.get("mutation", 0))
        curriculum_report._from_champion(
            job, watch=lambda ev: seen.append((ev.generation, *carriers(ev.population, champion, bits))))
        same = _rows(dst / "run" / "fitness.csv") == _rows(rep / "run" / "fitness.csv")
    names = ", ".join(f"bit {b}" for b in bits)
    out = [f"{rep.name}, made again: robots of the champion's network length, and of them those with {names} "
           f"flipped, and with bit {bits[0]} and another of them, in the population bred after each generation"]
    started = [False] * (len(bits) + 1)
    for i, (gen, n, counts, both) in enumerate(seen):
        first = [not s and c > 0 for s, c in zip(started, [*counts, both])]
        started = [s or f for s, f in zip(started, first)]
        if gen % every == 0 or any(first) or i == len(seen) - 1:
            out.append(f"  {gen:4d}: {n:3d} robots; "
                       + ", ".join(f"{b}: {c}" for b, c in zip(bits, counts)) + f"; {bits[0]} with another: {both}")
    out.append("the run made again is the committed one (fitness.csv the same in every row but the wall time)" if same
               else "the run made again differs from the committed one: the counts are not that run's")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("prefix", type=Path, help="the replicates' folder, without its -rR")
    ap.add_argument("--trials", type=int, default=512)
    ap.add_argument("--seed", type=int, default=9300)
    ap.add_argument("--trace", type=int, default=None, help="make this replicate again and count --bits' carriers")
    ap.add_argument("--bits", default="", help="with --trace: comma-separated network bits of the champion")
    ap.add_argument("--every", type=int, default=10, help="with --trace: a line every this many generations")
    a = ap.parse_args(argv)
    if a.trace is not None:
        try:
            bits = [int(b) for b in a.bits.split(",")]
        except ValueError:
            ap.error(f"--bits takes comma-separated bit numbers, not {a.bits!r}")
        if len(bits) < 2 or a.every < 1:
            ap.error("--trace needs at least two --bits, and --every at least 1")
        rep = a.prefix.parent / f"{a.prefix.name}-r{a.trace}"
        if not (rep / "grouped.json").is_file() or not (rep / "run" / "config.toml").is_file():
            sys.exit(f"from_champion.py: no replicate {rep}")
        try:
            print("\n".join(trace(rep, bits, a.every)))
        except (ValueError, KeyError) as e:
            sys.exit(f"from_champion.py: {e}")
        return
    if a.trials % GROUP or a.trials < 2 * GROUP:
        ap.error(f"--trials must be a multiple of {GROUP}, at least {2 * GROUP} (given {a.trials})")
    reps = replicates(a.prefix)
    if not reps:
        sys.exit(f"from_champion.py: no replicates {a.prefix}-rR")
    missing = [d.name for d in reps if not (d / "grouped.json").is_file() or not (d / "run" / "best.json").is_file()]
    if missing:
        sys.exit(f"from_champion.py: no grouped.json or run/best.json in {', '.join(missing)}")
    try:
        champion = champion_of(reps)
        if not champion.is_file():
            raise ValueError(f"the champion {champion} is not there")
        print("\n".join(table(champion, reps, a.trials, a.seed)))
    except (ValueError, KeyError) as e:
        sys.exit(f"from_champion.py: {e}")


if __name__ == "__main__":
    sys.path[:0] = [str(ROOT), str(Path(__file__).parent)]
    main()
