"""Is the spin one mutation away? A shape champion's one-bit neighbourhood, scored.

``spin_probe.py`` shows that, made to spin on the spot while it searches (and only then), a
pivoting champion of triangle-not-square can gain a great deal on the level's scale, and that
made to spin at every pivot it mostly loses. SAGA's mutation flips about one bit of a
genotype a generation (``Experiment.mutation`` = 1.0 expected flips), so the champions that
pivot have had their one-bit neighbours tried, many times over, by their lineages. This script
tries them all at once: every genotype that differs from the champion in one bit of its network
chromosome (the optics chromosome is left alone: the turn is the network's), each decoded, and
each distinct network scored on the same ``--trials`` new trials as the champion (``rig run``'s
seeds from ``--seed``, the task's paired swaps, the same noise: common trials, so the
differences pair). A flip that leaves the decoded network as it was (a silent gene's address,
a repeat of a link already there) changes nothing and is counted, not run.

For each scored neighbour: its fitness on the level's scale (the worst of each group of 4, the
mean over the groups) and the share of its search, the steps before it first faces the triangle,
spent spinning on the spot (``search_time.search_wheels``). It prints how many neighbours lie
above and below the champion; the neighbours whose search spins at least ``SPINS`` points more
than the champion's (and, for a champion that spins, at least that much less), and how they
score; and the ``--top`` best on the screening trials (one of each distinct behaviour there,
``behaviours``), each scored again, with the champion, on ``--confirm-trials`` trials from
``--confirm-seed`` (the top of many on few trials is chosen for its luck, so only those new
trials count).

With ``--second K``, a second step (``second_step``): from each of the K best one-bit neighbours
that spin, every further one-bit flip, counting the two-flip genotypes that spin too and score
above the champion on the screening trials; the best of them are scored again as the top are.
One-bit spinners that score far below the champion, with two-flip ones above it, would make the
spin a valley: two mutations away, through a genotype that rank selection all but discards.

``--path BITS`` scores the steps of one path: the champion with each of the network bits BITS
(comma-separated) flipped alone, and with all of them flipped, on the confirming trials with the
champion (``path``). A two-flip genotype reached through a lethal first flip may be reached through
the other flip first: if that one alone costs the champion nothing, there is no valley.

``--write BITS --out FILE`` scores nothing: it writes the champion with the network bits BITS
(comma-separated, as the lines above name them) flipped, as a genotype file that ``rig run``,
``level_bar.py`` and the other scripts read, in the champion's setting (``written``). The file
says what it is: a neighbour found by this script, not an evolved genotype.

Usage (from the repository root)::

    python reports/scripts/neighbours.py [--trials 64] [--seed 9500] [--top 8] [--confirm-trials 512]
                                         [--confirm-seed 9300] [--second K] BEST.json
    python reports/scripts/neighbours.py --path 233,329 [--confirm-trials 512] [--confirm-seed 9300] BEST.json
    python reports/scripts/neighbours.py --write 233,293 --out FILE BEST.json
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

GROUP = 4
SPINS = 10.0
"""Percentage points of the search spent on the spot above the champion's that count as a
neighbour that spins."""
SECOND_TOP = 4
"""How many second steps that spin and screen above the champion are scored again when
``--top`` is 0 (with ``--top`` K, K of them)."""
CHUNK = 640
"""Episodes a rig runs at once."""


def flips(g) -> list:
    """Every genotype one bit of ``g``'s network chromosome away from it, in bit order."""
    flip = {"0": "1", "1": "0"}
    return [dataclasses.replace(g, network=g.network[:i] + flip[b] + g.network[i + 1:])
            for i, b in enumerate(g.network)]


def distinct(g, neighbours: list, network, also: tuple = ()) -> tuple[list, list[int]]:
    """(the neighbours whose decoded network differs from ``g``'s, from each of ``also``'s and
    from every earlier neighbour's, the bit index of each)."""
    seen = {_key(g, network), *(_key(h, network) for h in also)}
    keep, where = [], []
    for i, h in enumerate(neighbours):
        k = _key(h, network)
        if k not in seen:
            seen.add(k)
            keep.append(h)
            where.append(i)
    return keep, where


def _key(g, network) -> str:
    import json
    net, _ = g.decode(network)
    return json.dumps(net.to_dict(), sort_keys=True)


def score(genotypes: list, setting, n: int, seed: int) -> list[dict]:
    """Each genotype's level's-scale fitness ("level": the mean of its groups' worsts, "worsts")
    and the share of its search spent spinning on the spot ("spin", percent), on ``rig run``'s
    trials ``--trials n --seed seed``, all on the same trials."""
    from search_time import search_wheels, times
    from travel import reverse_share

    from evolution.episode import run_batch
    from sim import SimParams, SimRig

    from rig.commands.run import trial_specs

    _, exp, robot, network, scene, task, options = setting
    specs = trial_specs(exp, task, n, seed)
    per = max(1, CHUNK // n)
    out = []
    for lo in range(0, len(genotypes), per):
        batch = genotypes[lo: lo + per]
        all_specs = [dataclasses.replace(s, individual=j) for j in range(len(batch)) for s in specs]
        rig = SimRig(len(all_specs), SimParams(robot=robot, wall_response=exp.wall_response, pose_grid=exp.pose_grid),
                     **options)
        try:
            res = run_batch(rig, scene, batch, all_specs, steps=exp.steps, fitness=exp.fitness, robot=robot,
                            network=network, record=True, task=task, link_cost=exp.link_cost,
                            distance_point=exp.distance_point)
        finally:
            rig.close()
        for j in range(len(batch)):
            eps = res.episodes[j * n:(j + 1) * n]
            scores = res.scores[j * n:(j + 1) * n]
            back, total = np.sum([reverse_share(e.poses) for e in eps], axis=0)
            reverse = bool(total > 0 and back / total > 0.5)
            face = [times(e.poses, scene, reverse, len(e.poses) - 1)[0] for e in eps]
            w = scores.reshape(-1, GROUP).min(axis=1)
            out.append({"worsts": w, "level": float(w.mean()),
                        "spin": 100.0 * search_wheels(eps, face)["on the spot"]})
    return out


def behaviours(scored: list[dict]) -> list[int]:
    """The index of the first neighbour of each distinct behaviour on the screening trials (its
    groups' worsts, exactly): a flip can change the network where nothing reaches a motor."""
    seen, first = set(), []
    for i, s in enumerate(scored):
        k = np.asarray(s["worsts"]).tobytes()
        if k not in seen:
            seen.add(k)
            first.append(i)
    return first


def summary(base: dict, scored: list[dict], flipped: int, neutral: int) -> list[str]:
    """The neighbourhood's lines: how many flips were neutral, above and below the champion,
    and those that spin."""
    lv = np.array([s["level"] for s in scored])
    spin = np.array([s["spin"] for s in scored])
    up, down = int((lv > base["level"]).sum()), int((lv < base["level"]).sum())
    out = [f"{flipped} one-bit neighbours: {neutral} decode to the champion's network or an earlier "
           f"neighbour's; {len(scored)} scored, {up} above the champion's {base['level']:.1f} on these trials, "
           f"{down} below, {len(scored) - up - down} level with it; {len(behaviours(scored))} distinct behaviours "
           f"on these trials"]
    if len(scored):
        out.append(f"  their level's scale: median {np.median(lv):.1f}, best {lv.max():.1f}; their search on the "
                   f"spot: median {np.median(spin):.1f} %, most {spin.max():.1f} % (the champion's {base['spin']:.1f} %)")
    for what, rows in (("more", np.flatnonzero(spin >= base["spin"] + SPINS)),
                       ("less", np.flatnonzero(spin <= base["spin"] - SPINS))):
        if what == "less" and base["spin"] < SPINS:
            continue     # a champion that hardly spins has no spin to lose
        out.append(f"  {len(rows)} spin at least {SPINS:g} points {what} than the champion"
                   + (": " + ", ".join(f"{spin[i]:.0f} % at {lv[i]:.1f}" for i in rows[np.argsort(-lv[rows])][:10])
                      if len(rows) else ""))
    return out


def flipped(g, bits: list[int]):
    """``g`` with its network bits ``bits`` flipped. Raises ValueError for a bit outside the
    network chromosome or named twice."""
    net = list(g.network)
    if len(set(bits)) != len(bits):
        raise ValueError(f"a bit named twice in {bits}")
    for b in bits:
        if not 0 <= b < len(net):
            raise ValueError(f"bit {b} is outside the network chromosome (bits 0 to {len(net) - 1})")
        net[b] = "1" if net[b] == "0" else "0"
    return dataclasses.replace(g, network="".join(net))


def path(g, bits: list[int]) -> tuple[list, list[str]]:
    """The steps of the path to ``g`` with ``bits`` flipped: each bit flipped alone, then all of
    them (genotypes, labels)."""
    steps = [flipped(g, [b]) for b in bits] + [flipped(g, bits)]
    return steps, [f"bit {b} alone" for b in bits] + ["bits " + " and ".join(map(str, bits))]


def written(path: Path, bits: list[int]) -> dict:
    """The genotype file of ``path``'s champion with its network bits ``bits`` flipped: the same
    chromosomes otherwise, and its ``info`` the champion's setting (``config``, task, scene), where
    it came from and which bits were flipped; the champion's scores are left out (they are not this
    genotype's). Raises ValueError for a bit outside the network chromosome or named twice."""
    import json

    from evolution.genotype import genotype_from_json
    d = json.loads(path.read_text(encoding="utf-8"))
    net = flipped(genotype_from_json(json.dumps(d), str(path)), bits).network
    info = d.get("info") if isinstance(d.get("info"), dict) else {}
    keep = {k: info[k] for k in ("config", "fitness", "task", "scene") if k in info}
    return {**d, "network": net,
            "info": {"what": f"a {len(bits)}-flip neighbour of an evolved champion, found by reports/scripts/neighbours.py "
                             "(not an evolved genotype)", "from": str(path), "flipped_network_bits": sorted(bits), **keep}}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("genotype", type=Path)
    ap.add_argument("--trials", type=int, default=64, help="the screening trials of every neighbour")
    ap.add_argument("--seed", type=int, default=9500, help="rig run's --seed for the screening trials")
    ap.add_argument("--top", type=int, default=8, help="how many of the best on screening to score again")
    ap.add_argument("--confirm-trials", type=int, default=512)
    ap.add_argument("--confirm-seed", type=int, default=9300)
    ap.add_argument("--write", default=None, help="comma-separated network bits to flip: write that genotype to --out")
    ap.add_argument("--out", type=Path, default=None, help="the file --write writes (not overwritten)")
    ap.add_argument("--path", default=None,
                    help="comma-separated network bits: each flipped alone and all together, on the confirming trials")
    ap.add_argument("--second", type=int, default=0,
                    help="from this many of the best one-bit neighbours that spin, try every second flip")
    a = ap.parse_args(argv)
    for name in ("trials", "confirm_trials"):
        v = getattr(a, name)
        if v % GROUP or v < 2 * GROUP:
            ap.error(f"--{name.replace('_', '-')} must be a multiple of {GROUP}, at least {2 * GROUP} (given {v})")
    if a.top < 0 or a.second < 0:
        ap.error(f"--top and --second must be 0 or more (given {a.top} and {a.second})")
    if not a.genotype.is_file():
        ap.error(f"no such genotype file: {a.genotype}")
    if (a.write is None) != (a.out is None):
        ap.error("--write and --out go together")
    if a.write is not None and a.path is not None:
        ap.error("--write and --path are separate runs")
    bits = None
    for name in ("write", "path"):
        v = getattr(a, name)
        if v is not None:
            try:
                bits = [int(b) for b in v.split(",")]
            except ValueError:
                ap.error(f"--{name} takes comma-separated bit numbers, not {v!r}")
    if a.write is not None:
        import json
        if a.out.exists():
            sys.exit(f"neighbours.py: {a.out} exists; not overwritten")
        try:
            d = written(a.genotype, bits)
        except (ValueError, KeyError, TypeError) as e:
            sys.exit(f"neighbours.py: {a.genotype}: {e}")
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps(d, indent=1) + "\n", encoding="utf-8")
        print(f"{a.out}: {a.genotype} with network bits {', '.join(map(str, sorted(bits)))} flipped")
        return
    from spin_probe import setting as shape_setting

    try:
        setting = shape_setting(a.genotype)
    except ValueError as e:
        sys.exit(f"neighbours.py: {e}")
    g, network = setting[0], setting[3]
    if a.path is not None:
        try:
            steps, labels = path(g, bits)
        except ValueError as e:
            sys.exit(f"neighbours.py: {a.genotype}: {e}")
        confirm(g, steps, labels, None, setting, a, f"the path to {labels[-1]}")
        return
    neighbours = flips(g)
    kept, where = distinct(g, neighbours, network)
    base, *scored = score([g, *kept], setting, a.trials, a.seed)
    print(f"{a.genotype}: {len(g.network)} network bits; the champion {base['level']:.1f} on the level's scale "
          f"over {a.trials} trials (seed {a.seed}), {base['spin']:.1f} % of its search on the spot")
    print("\n".join(summary(base, scored, len(neighbours), len(neighbours) - len(kept))), flush=True)
    firsts = behaviours(scored)      # one neighbour of each behaviour
    if a.second:
        found = second_step(g, base, [kept[i] for i in firsts], [where[i] for i in firsts],
                            [scored[i] for i in firsts], setting, a)
    if a.top and scored:
        order = [firsts[i] for i in np.argsort([-scored[i]["level"] for i in firsts], kind="stable")[:a.top]]
        confirm(g, [kept[i] for i in order], [f"bit {where[i]}" for i in order],
                [scored[i]["level"] for i in order], setting, a, f"the top {len(order)} on screening")
    if a.second and found:
        found = sorted(found, key=lambda f: -f[2])[:a.top or SECOND_TOP]
        confirm(g, [f[0] for f in found], [f[1] for f in found], [f[2] for f in found], setting, a,
                f"the top {len(found)} second steps that spin and screened above the champion")


def second_step(g, base: dict, ones: list, bits: list[int], scored: list[dict], setting, a) -> list:
    """From the ``a.second`` best of the one-bit neighbours that spin (``SPINS`` points more than
    the champion), every further one-bit flip: how many of those two-flip genotypes spin too and
    score above the champion on the screening trials. Returns them as (genotype, label, level)."""
    network = setting[3]
    spinners = [i for i in np.argsort([-s["level"] for s in scored], kind="stable")
                if scored[i]["spin"] >= base["spin"] + SPINS][:a.second]
    print(f"second steps, from the {len(spinners)} best one-bit neighbours that spin:")
    found = []
    for i in spinners:
        h = ones[i]
        twos, at = distinct(h, flips(h), network, also=(g,))
        res = score(twos, setting, a.trials, a.seed)
        good = [j for j in behaviours(res) if res[j]["spin"] >= base["spin"] + SPINS and res[j]["level"] > base["level"]]
        best = max(good, key=lambda j: res[j]["level"], default=None)
        top = max(range(len(res)), key=lambda j: res[j]["level"], default=None)
        print(f"  from bit {bits[i]} ({scored[i]['spin']:.0f} % on the spot, {scored[i]['level']:.1f}): {len(twos)} second "
              f"flips scored, their best {res[top]['level']:.1f}; {len(good)} behaviours spin and score above the "
              f"champion's {base['level']:.1f}"
              + (f", the best bits {bits[i]} and {at[best]}: {res[best]['spin']:.0f} % at {res[best]['level']:.1f}"
                 if best is not None else ""), flush=True)
        found += [(twos[j], f"bits {bits[i]} and {at[j]}", res[j]["level"]) for j in good]
    return found


def confirm(g, genotypes: list, labels: list[str], screened: list[float], setting, a, what: str) -> None:
    """``genotypes`` scored again, with the champion ``g``, on the confirming trials: each against
    the champion, paired by group."""
    from search_time import p_text

    from evolution.stats import mean_interval, paired_permutation_test

    b, *again = score([g, *genotypes], setting, a.confirm_trials, a.confirm_seed)
    print(f"{what}, scored again on {a.confirm_trials} trials (seed {a.confirm_seed}): "
          f"the champion {b['level']:.1f}, {b['spin']:.1f} % on the spot")
    for label, sc, r in zip(labels, screened or [None] * len(labels), again):
        d = mean_interval(r["worsts"] - b["worsts"])
        print(f"  {label}: " + (f"screened {sc:.1f}; again " if sc is not None else "") + f"{r['level']:.1f}, against the champion "
              f"{d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] a group (Student t), sign-flip p "
              f"{p_text(paired_permutation_test(r['worsts'], b['worsts']))}; {r['spin']:.1f} % of its search on the spot",
              flush=True)


if __name__ == "__main__":
    main()
