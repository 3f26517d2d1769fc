"""The experiment configuration: one frozen dataclass, read from and written to TOML.

The defaults are the paper's settings (§5): population 40, crossover probability 1,
about one mutated bit per genotype, linear rank selection with the fittest twice as
likely to breed as the median, four trials scored by the worst, E3 on sighted robots.
Choices the paper does not name are off by default (``elitism = 0``) or stated here:
300 steps of 0.1 s per trial (30 s, enough to cross the 2 m room several times), and
generation-0 network chromosomes of ``initial_genes`` (30) random genes — about 17
expressed links; with 12 genes most first networks cannot move and runs stall in the
one-wheel spin that any jammed output unit gives.

The paper's open choices are named settings (``OPEN_CHOICES``; the README gives each
its reading of the paper): ``crossover_framing`` ("gene": cut at gene boundaries,
or "bit"), ``wall_response`` ("reflect": a fast near-normal hit reflects the motion,
or "mirror": the heading is mirrored about the normal), ``distance_point`` (D(t) of
the body "centre" or the "axle" midpoint) and ``initial_genes``. ``reevaluate``
champions (the best by noisy fitness) are scored again each generation on
``reevaluate_trials`` fresh trials, and ``best.json`` is the champion that beat every
challenger on common fresh trials (``evolution.champions``) — on the
sim; on the gantry, where that would be 40 real episodes a generation, only with
``reevaluate_on_gantry``. ``pose_grid`` puts the simulated robots' poses on a lattice of
2^-16 m and 2π·2^-14 rad (``sim.lattice``), far below the noise, so that every episode is
recorded exactly in a few bytes a step; runs made before it (no such key) ran without.

``trial_groups`` (not in the paper; 1 = the paper) gives each individual that many groups
of ``trials`` trials a generation, and its fitness is the mean over the groups of each
group's worst: the same quantity as the paper's worst of four, the scale a task's level is
set on (``evolution.champions.fresh_fitness``), estimated with less noise. Where a task's
worst of four is decided by luck (a controller that picks the right shape three times in
four has a worst of four that is its wrong choice two generations in three), selection on
one draw climbs on luck; on several it sees the controller. Runs made before it ran with 1.

``paired_swaps`` (a task with ``swap``, such as ``triangle-not-square``): each odd trial is its
even partner's start turned half round the room, under the same noise
(``evolution.tasks.Task.pair_trials``): one start with the shapes' places swapped, as the
gantry papers swapped them, so that only vision can decide. Without it (runs made before it,
no such key) each trial's start was drawn on its own and the odd ones turned, which leaves
the starts' distribution as it was: a controller that cannot tell the shapes apart then
went to the triangle in all four trials about one time in sixteen, and selection could climb
on that luck. Paired, it meets the square in every pair (``tests/evolution/test_visual_tasks.py``).

``hold_receptor_count`` (not in the paper, off by default; with ``genetic_receptors``): mutation
never flips the receptor count's bits (``evolution.breeding``), while the directions, elevations
and widths still evolve. A population given eyes (a test: ``reports/scripts/curriculum_report.py
regroup --side-eyes --hold-count``) then keeps all of them, where with the count genetic the
lineages can shed receptors before the networks find a use for them.

``challenge_trials`` (64 by default; 0 in runs made before it, no such key): a champion that
beats the run's best on the challenge's ``2 × reevaluate_trials`` common trials is scored
with it on more common trials of their own, up to ``challenge_trials`` in all, and replaces it
only if it is still the higher on all of them (``evolution.champions.challenge``). The first
round alone is a race between two scores of 16 trials, and a run challenges its best in many
generations: a best that loses one lucky round to a worse champion is gone, so the best a
long run keeps drifts down to the luck of its last challenge. The second round is run only for
a challenger that won the first, so its cost is in the generations that could change the best;
0 (or no more than the first round) decides on the first round alone.

``common_trials`` (not in the paper, off by default): every individual of a generation is
scored on the same trials, the generation's ``trials_per_individual`` seeds drawn once (the
starts, the swaps and the noise streams; common random numbers). The starts are still random
and new every generation, as the paper's are, but rank selection then compares individuals on
the same starts, so a difference in their fitness is theirs and not their starts': under the
worst of four a hard start (facing away from the target, the square nearer) weighs heavily in a
fitness, so with starts of their own two individuals' ranks differ partly by which starts each
drew. (On the shape task it did not help: ``reports/scripts/curriculum_notes.md``.) Runs made
before it (no such key) drew each individual's own.

``hold_optics`` (not in the paper, off by default; a test): mutation never flips any optics bit,
so the eyes are the ones generation 0 was given (crossover still takes a parent's, which changes
nothing where every genotype has the same) and only the networks evolve. It asks whether
evolution finds a network for eyes known to suffice (``regroup --side-eyes --hold-optics``), apart
from whether it keeps and places them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from rig import safeio
from rig.interface import ToytownError


class ConfigError(ToytownError, ValueError):
    """An experiment config that cannot be used; the message names the file or key."""


BACKENDS = ("sim", "gantry")
FITNESS_NAMES = ("e1", "e2", "e3")
TASK_FITNESS = "task"
"""``fitness`` of a run with a ``task``: the task's own score (``evolution.tasks``)."""
RECORD_MODES = ("all", "best", "none")
CROSSOVER_FRAMINGS = ("gene", "bit")
WALL_RESPONSES = ("reflect", "mirror")
DISTANCE_POINTS = ("centre", "axle")
OPEN_CHOICES: dict[str, tuple] = {
    "wall_response": WALL_RESPONSES,
    "distance_point": DISTANCE_POINTS,
    "crossover_framing": CROSSOVER_FRAMINGS,
    "initial_genes": (30, 12),
}
"""The paper's open choices: each setting's values, the default first (``rig reproduce --ablate``)."""
LEGACY_SETTINGS: dict[str, Any] = {"crossover_framing": "bit", "wall_response": "mirror", "distance_point": "centre",
                                   "reevaluate": 0, "pose_grid": False, "paired_swaps": False, "challenge_trials": 0}
"""What a stored experiment without these keys ran with (runs made before they existed)."""


@dataclass(frozen=True)
class Experiment:
    """Everything that determines a run's result (with the code version)."""

    backend: str = "sim"
    fitness: str = "e3"
    blind: bool = False
    scene: str = "cylinder"
    task: str = ""                  # a named task of the curriculum; "" = the paper's room
    population: int = 40
    generations: int = 50
    trials: int = 4                 # trials per group, scored by the worst (§5)
    trial_groups: int = 1           # groups of ``trials`` per individual; fitness the mean of their worsts
    steps: int = 300
    seed: int = 1
    crossover: float = 1.0          # probability that a child is made by crossover
    mutation: float = 1.0           # expected flipped bits per genotype
    selection_pressure: float = 2.0 # expected offspring of the best (median: 1)
    elitism: int = 0                # best individuals copied unchanged (not in the paper)
    initial_genes: int = 30         # network genes per chromosome in generation 0
    record: str = "all"             # all | best | none episodes to MCAP
    link_cost: float = 0.0          # fitness cost per link (off in the paper)
    genetic_receptors: bool = False # receptor count and directions under genetic control (§3.2.1)
    retain: str = "all"             # all | recent: which recorded episodes stay (rig.record.retention)
    retain_generations: int = 10    # recent: the last N generations kept whole
    robust: float = 0.0             # Jakobi-style widened, per-trial-varied sim (sim.robust); 0 = plain
    crossover_framing: str = "gene" # network crossover cuts at gene boundaries ("gene") or any bit ("bit")
    wall_response: str = "reflect"  # fast near-normal wall hit: "reflect" the motion or "mirror" the heading
    distance_point: str = "centre"  # D(t) measured at the body "centre" or the "axle" midpoint
    reevaluate: int = 3             # champions (best by noisy fitness) re-evaluated per generation; 0 = none
    reevaluate_trials: int = 8      # fresh trials per re-evaluated champion
    reevaluate_on_gantry: bool = False  # the gantry's episodes take real time: re-evaluate there only if asked
    pose_grid: bool = True          # the sim's poses on a 15 µm / 0.022° lattice (sim.lattice): exact, small records
    receptor_elevation: bool = False  # each receptor's elevation under genetic control too (genotype format 3)
    receptor_acceptance: bool = False  # and each receptor's own acceptance angle (genotype format 4)
    paired_swaps: bool = True       # a swap task's odd trial: its even partner's start, half turned (Task.pair_trials)
    hold_receptor_count: bool = False  # genetic receptors: mutation leaves the count bits (directions still evolve)
    hold_optics: bool = False       # mutation leaves the whole optics chromosome: the eyes generation 0 had (a test)
    common_trials: bool = False     # every individual of a generation scored on the same trials (common random numbers)
    challenge_trials: int = 64      # a challenger that wins on 2 × reevaluate_trials is decided on this many (0: on those)

    def __post_init__(self) -> None:
        def need(cond: bool, msg: str) -> None:
            if not cond:
                raise ConfigError(msg)

        if self.task:  # a task scores by its own fitness: the config says so rather than a stale "e3"
            object.__setattr__(self, "fitness", TASK_FITNESS)
        need(self.backend in BACKENDS, f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        need(self.fitness in FITNESS_NAMES or (self.fitness == TASK_FITNESS and self.task),
             f"fitness must be one of {', '.join(FITNESS_NAMES)} (or {TASK_FITNESS!r} with a task), got {self.fitness!r}")
        need(not (self.blind and self.fitness == "e2"),
             "E2 scores the photoreceptors' brightness: it cannot evolve blind robots (the paper ran E2 sighted only)")
        need(self.population >= 2, f"population must be at least 2, got {self.population}")
        need(self.generations >= 1, f"generations must be at least 1, got {self.generations}")
        need(self.trials >= 1, f"trials must be at least 1, got {self.trials}")
        need(self.trial_groups >= 1, f"trial_groups must be at least 1, got {self.trial_groups}")
        need(self.steps >= 1, f"steps must be at least 1, got {self.steps}")
        need(0 <= self.seed < 2**63, f"seed must be in [0, 2^63), got {self.seed}")
        need(0.0 <= self.crossover <= 1.0, f"crossover probability must be in [0, 1], got {self.crossover}")
        need(self.mutation >= 0, f"mutation must be >= 0 bits per genotype, got {self.mutation}")
        need(1.0 <= self.selection_pressure <= 2.0, f"selection_pressure must be in [1, 2], got {self.selection_pressure}")
        need(0 <= self.elitism < self.population, f"elitism must be in [0, population), got {self.elitism}")
        need(self.initial_genes >= 1, f"initial_genes must be at least 1, got {self.initial_genes}")
        need(self.record in RECORD_MODES, f"record must be one of {', '.join(RECORD_MODES)}, got {self.record!r}")
        need(self.link_cost >= 0, f"link_cost must be >= 0, got {self.link_cost}")
        need(self.retain in ("all", "recent"), f"retain must be all or recent, got {self.retain!r}")
        need(self.retain_generations >= 1, f"retain_generations must be at least 1, got {self.retain_generations}")
        need(0.0 <= self.robust <= 5.0, f"robust must be in [0, 5] (0 = the plain sim), got {self.robust}")
        need(not (self.robust and self.backend != "sim"),
             "robust widens and varies the simulation: it needs --backend sim (the gantry is the real thing)")
        for name, values in (("crossover_framing", CROSSOVER_FRAMINGS), ("wall_response", WALL_RESPONSES),
                             ("distance_point", DISTANCE_POINTS)):
            need(getattr(self, name) in values,
                 f"{name} must be one of {', '.join(values)}, got {getattr(self, name)!r}")
        need(self.genetic_receptors or not self.receptor_elevation,
             "receptor_elevation places the genetic receptors on the panorama: it needs genetic_receptors = true")
        need(self.receptor_elevation or not self.receptor_acceptance,
             "receptor_acceptance gives each placed receptor its own width: it needs receptor_elevation = true")
        need(self.genetic_receptors or not self.hold_receptor_count,
             "hold_receptor_count holds the genetic receptor count: it needs genetic_receptors = true")
        need(self.reevaluate >= 0, f"reevaluate must be >= 0 (0 = no re-evaluation), got {self.reevaluate}")
        need(self.reevaluate_trials >= 2, f"reevaluate_trials must be at least 2, got {self.reevaluate_trials}")
        need(self.challenge_trials >= 0, f"challenge_trials must be >= 0 (0 = decided on the first round), "
                                         f"got {self.challenge_trials}")
        _check_round_trip(self)

    @property
    def trials_per_individual(self) -> int:
        """Trials each individual is scored on a generation: ``trial_groups`` groups of ``trials``."""
        return self.trials * self.trial_groups

    def replace(self, **changes: Any) -> "Experiment":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


MAX_INT = 2**63 - 1
"""Every whole number of a config fits TOML's and the checkpoint's 64-bit integers."""
MAX_MUTATION = 1e6
MAX_INITIAL_GENES = 100_000
"""= evolution.genotype.MAX_NETWORK_BITS / 12: a longer chromosome could not be read back."""


def _check_round_trip(exp: Experiment) -> None:
    """Every value must survive TOML (config.toml) and JSON (checkpoint.json) and come back
    equal: finite floats (``inf`` would be written as ``Infinity`` and never read back),
    64-bit integers, plain strings."""
    for f in fields(exp):
        v = getattr(exp, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{f.name} must be finite, got {v!r}")
        if isinstance(v, int) and not isinstance(v, bool) and not -MAX_INT - 1 <= v <= MAX_INT:
            raise ConfigError(f"{f.name} must fit a 64-bit integer, got a number of {len(str(abs(v)))} digits")
        if isinstance(v, str) and (len(v) > 4096 or "\x00" in v):
            raise ConfigError(f"{f.name} must be a short string without NUL characters")
    if exp.initial_genes > MAX_INITIAL_GENES:
        raise ConfigError(f"initial_genes must be at most {MAX_INITIAL_GENES} (the most a genotype file holds), "
                          f"got {exp.initial_genes}")
    if exp.mutation > MAX_MUTATION:
        raise ConfigError(f"mutation must be at most {MAX_MUTATION:g} bits per genotype, got {exp.mutation!r}")


def experiment_from_dict(d: dict[str, Any], source: str) -> Experiment:
    """Validate a parsed ``[experiment]`` table: unknown keys and wrong types refused."""
    if not isinstance(d, dict):
        raise ConfigError(f"{source}: the experiment must be a table, got {type(d).__name__}")
    known = {f.name: f for f in fields(Experiment)}
    extra = sorted(set(d) - set(known))
    if extra:
        raise ConfigError(f"{source}: unknown experiment key(s) {', '.join(extra)}")
    kw: dict[str, Any] = {}
    defaults = Experiment()
    for k, v in d.items():
        want = type(getattr(defaults, k))
        if want is float and isinstance(v, int) and not isinstance(v, bool):
            if abs(v) > 2**1000:
                raise ConfigError(f"{source}: '{k}' is too large")
            v = float(v)
        if type(v) is not want:
            raise ConfigError(f"{source}: '{k}' must be {want.__name__}, got {type(v).__name__} {v!r}")
        if want is float and not math.isfinite(v):
            raise ConfigError(f"{source}: '{k}' must be finite")
        kw[k] = v
    try:
        return Experiment(**kw)
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None


def stored_experiment(d: dict[str, Any], source: str) -> Experiment:
    """A run's stored experiment (checkpoint): keys it lacks take ``LEGACY_SETTINGS``, what
    the code that wrote it did, so an old run resumes as it began."""
    if isinstance(d, dict):
        d = {**{k: v for k, v in LEGACY_SETTINGS.items() if k not in d}, **d}
    return experiment_from_dict(d, source)


MAX_CONFIG_BYTES = 1 << 20


def load_experiment(path: Path) -> Experiment:
    """Read an experiment TOML (an ``[experiment]`` table; other tables are ignored)."""
    d = safeio.load_toml(path, limit=MAX_CONFIG_BYTES, error=ConfigError, what="config file")
    if "experiment" not in d or not isinstance(d["experiment"], dict):
        raise ConfigError(f"{path}: missing the [experiment] table")
    return experiment_from_dict(d["experiment"], str(path))


def toml_value(v: Any) -> str:
    """A TOML literal for a scalar, string or list (what the run files need)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if math.isnan(v):
            return "nan"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dump_toml(tables: dict[str, dict[str, Any]], header: str = "") -> str:
    """Tables of scalars as TOML text (a tiny writer: the stdlib reads TOML only)."""
    out = [f"# {line}" for line in header.splitlines()]
    for name, table in tables.items():
        out.append(f"\n[{name}]")
        out.extend(f"{k} = {toml_value(v)}" for k, v in table.items())
    return "\n".join(out).lstrip("\n") + "\n"
