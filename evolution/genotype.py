"""A robot's genotype: two chromosomes of bits, network and optics (paper §3.2.1, §4.1).

The network chromosome is variable-length; its decoding is ``controller.encoding``.
The optics chromosome (format 1) is two 4-bit fields, most significant bit first::

    bits 0..3  i_alpha  →  acceptance α = (1 + i_alpha)·π/16     (π/16 .. π)
    bits 4..7  i_beta   →  eccentricity β = i_beta·π/15          (0 .. π)

giving the paper's bilaterally symmetric pair at ±β (``Optics.paired``). The paper
states β ∈ [0, π/2] but gives this formula, which reaches π (eyes looking backwards);
we follow the formula (docs/design.md). A blind
genotype (``blind=True``) has no eyes; its optics chromosome is empty or, if carried,
not expressed. On disk a genotype is JSON with a format tag::

    {"format": "toytown-genotype/1", "network": "0101...", "optics": "01101001", "blind": false}

plus an optional free-form ``"info"`` object (fitness, generation ...) that loading
ignores.

Format 2 (``toytown-genotype/2``) puts the number of receptors under genetic control
(paper §3.2.1: "the genome is currently being extended to allow the number of
photoreceptors to be placed under genetic control"). Its optics chromosome has 31 bits::

    bits 0..3    i_alpha  →  acceptance α = (1 + i_alpha)·π/16, shared by all receptors
    bits 4..6    c        →  receptor count k = 1 + (c mod MAX_EYES)        (1 .. 6)
    bits 7..30   six 4-bit fields i_j → direction of receptor j = (i_j − 7.5)·π/8
                 (±π/16 .. ±15π/16 off the heading); only the first k are expressed

so mutation can add or remove a receptor, and every bit string is a valid eye. Files
of format 1 stay valid; a genotype is written as format 2 only when its optics are.

Format 3 (``toytown-genotype/3``, ``Experiment.receptor_elevation``) places each
receptor anywhere on the panorama, as the gantry's evolved receptive fields were
(Harvey, Husbands & Cliff 1994): format 2's 31 bits, then six 4-bit fields::

    bits 31..54  e_j  →  elevation of receptor j's axis = (e_j − 8)·π/64
                 (−22.5° .. +19.7° in 2.8° steps; e_j = 8 is horizontal)

A format-2 genotype extended with ``1000`` six times (``with_elevations``) is the same
robot, so a curriculum stage can seed a format-3 population from a format-2 one.

Format 4 (``toytown-genotype/4``, ``Experiment.receptor_acceptance``) gives each receptor
its own field size too, as each of the gantry's receptive fields had its own radius:
format 3's 55 bits, then six 4-bit fields::

    bits 55..78  a_j  →  acceptance of receptor j = (1 + a_j)·π/16      (π/16 .. π)

and the shared field (bits 0..3) is no longer expressed. ``with_acceptances`` extends a
format-3 genotype with its shared field six times: the same robot, each receptor's width
now its own.

Every format records the crossover framing that wrote the network chromosome,
``"framing": "gene"`` (cut only at gene boundaries; generation 0 is gene-framed too)
or ``"bit"`` (cut at any bit, ``evolution.saga``). It is provenance, not phenotype:
it does not take part in equality. A file without it predates gene framing and loads
as ``"bit"``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controller.encoding import MAX_EYES, Network, decode_network, random_network_bits
from evolution.rundir import atomic_write
from rig import safeio
from rig.interface import Optics, ToytownError

GENOTYPE_FORMAT = "toytown-genotype/1"
GENOTYPE_FORMAT_2 = "toytown-genotype/2"
GENOTYPE_FORMAT_3 = "toytown-genotype/3"
GENOTYPE_FORMAT_4 = "toytown-genotype/4"
OPTICS_BITS = 8
GENETIC_COUNT_BITS = 3
GENETIC_OPTICS_BITS = 4 + GENETIC_COUNT_BITS + 6 * 4
"""Optics bits of format 2 (receptor count under genetic control)."""
COUNT_FIELD = slice(4, 4 + GENETIC_COUNT_BITS)
"""The receptor count's bits in a format-2, -3 or -4 optics chromosome (``Experiment.hold_receptor_count``)."""
ELEVATION_OPTICS_BITS = GENETIC_OPTICS_BITS + 6 * 4
"""Optics bits of format 3 (format 2 plus each receptor's elevation)."""
LEVEL_ELEVATION = "1000"
"""The elevation field of a horizontal receptor."""
FIELD_OPTICS_BITS = ELEVATION_OPTICS_BITS + 6 * 4
"""Optics bits of format 4 (format 3 plus each receptor's acceptance angle)."""
OPTICS_LENGTHS = {OPTICS_BITS: GENOTYPE_FORMAT, GENETIC_OPTICS_BITS: GENOTYPE_FORMAT_2,
                  ELEVATION_OPTICS_BITS: GENOTYPE_FORMAT_3, FIELD_OPTICS_BITS: GENOTYPE_FORMAT_4}
"""The format each optics chromosome length is written as."""
FIELD_BITS = 4
DEFAULT_GENES = 30
"""Genes (12 bits each) in a generation-0 network chromosome: ~17 expressed links."""

_KEYS = {"format", "network", "optics", "blind"}
FRAMINGS = ("gene", "bit")
"""Crossover framings a network chromosome can have been written by (``evolution.saga``)."""


class GenotypeError(ToytownError, ValueError):
    """A genotype (or genotype file) that is malformed."""


def _check_bits(bits: object, what: str) -> str:
    if not isinstance(bits, str):
        raise GenotypeError(f"{what} chromosome must be a string of 0/1, got {type(bits).__name__}")
    bad = set(bits) - {"0", "1"}
    if bad:
        raise GenotypeError(f"{what} chromosome holds characters other than 0 and 1: {''.join(sorted(bad))[:10]!r}")
    return bits


@dataclass(frozen=True)
class Genotype:
    """Two chromosomes as strings of '0'/'1': ``network`` (non-empty, any length) and
    ``optics`` (8 bits; empty allowed for a blind genotype)."""

    network: str
    optics: str = ""
    blind: bool = False
    framing: str = field(default="gene", compare=False)   # the crossover that wrote it: gene | bit

    def __post_init__(self) -> None:
        _check_bits(self.network, "network")
        _check_bits(self.optics, "optics")
        if not self.network:
            raise GenotypeError("network chromosome is empty")
        if not isinstance(self.blind, bool):
            raise GenotypeError(f"blind must be true or false, got {self.blind!r}")
        if self.framing not in FRAMINGS:
            raise GenotypeError(f"framing must be one of {', '.join(FRAMINGS)}, got {self.framing!r}")
        if len(self.optics) not in OPTICS_LENGTHS and not (self.blind and not self.optics):
            raise GenotypeError(f"optics chromosome must have {OPTICS_BITS} bits (paired eyes), "
                                f"{GENETIC_OPTICS_BITS} (genetic receptor count), {ELEVATION_OPTICS_BITS} "
                                f"(count and elevations) or {FIELD_OPTICS_BITS} (and each one's acceptance)"
                                f"{', or none (blind)' if self.blind else ''}, got {len(self.optics)}")

    @property
    def optics_fields(self) -> tuple[int, int] | None:
        """(i_alpha, i_beta), or None for a blind genotype without optics bits."""
        if len(self.optics) < OPTICS_BITS:
            return None
        return int(self.optics[:FIELD_BITS], 2), int(self.optics[FIELD_BITS:OPTICS_BITS], 2)

    def decode_optics(self) -> Optics:
        return decode_optics(self.optics, self.blind)

    def decode(self, params=None) -> tuple[Network, Optics]:
        """The phenotype: the network (for this robot's eye count) and the optics."""
        optics = self.decode_optics()
        return decode_network(self.network, optics.count, params), optics


def decode_optics(bits: str, blind: bool = False) -> Optics:
    """Format 1: α = (1 + i_alpha)π/16, β = i_beta·π/15, a pair at ±β. Format 2: α, a
    genetic count k and k directions (module docstring). Blind → no eyes."""
    if blind:
        return Optics.blind()
    bits = _check_bits(bits, "optics")
    if len(bits) in (GENETIC_OPTICS_BITS, ELEVATION_OPTICS_BITS, FIELD_OPTICS_BITS):
        def fields(start: int, k: int) -> list[int]:
            return [int(bits[start + FIELD_BITS * j: start + FIELD_BITS * (j + 1)], 2) for j in range(k)]

        i_alpha = int(bits[:FIELD_BITS], 2)
        k = 1 + int(bits[FIELD_BITS:FIELD_BITS + GENETIC_COUNT_BITS], 2) % MAX_EYES
        dirs = [(i - 7.5) * math.pi / 8 for i in fields(FIELD_BITS + GENETIC_COUNT_BITS, k)]
        els = [(i - 8) * math.pi / 64 for i in fields(GENETIC_OPTICS_BITS, k)] if len(bits) > GENETIC_OPTICS_BITS else []
        accs = [(1 + i) * math.pi / 16 for i in fields(ELEVATION_OPTICS_BITS, k)] if len(bits) == FIELD_OPTICS_BITS else []
        return Optics((1 + i_alpha) * math.pi / 16, tuple(dirs), elevations=tuple(els), acceptances=tuple(accs))
    if len(bits) != OPTICS_BITS:
        raise GenotypeError(f"optics chromosome must have {OPTICS_BITS}, {GENETIC_OPTICS_BITS}, "
                            f"{ELEVATION_OPTICS_BITS} or {FIELD_OPTICS_BITS} bits, got {len(bits)}")
    i_alpha, i_beta = int(bits[:FIELD_BITS], 2), int(bits[FIELD_BITS:], 2)
    return Optics.paired((1 + i_alpha) * math.pi / 16, i_beta * math.pi / 15)


def random_genotype(rng: np.random.Generator, blind: bool = False, genes: int = DEFAULT_GENES,
                    genetic_receptors: bool = False, receptor_elevation: bool = False,
                    receptor_acceptance: bool = False) -> Genotype:
    """A generation-0 genotype: uniform random bits (blind genotypes carry no optics bits);
    ``genetic_receptors`` gives format-2 optics with the receptor count under genetic control,
    ``receptor_elevation`` format 3 (their elevations too), ``receptor_acceptance`` format 4
    (each one's acceptance angle too)."""
    if genes < 1:
        raise ValueError(f"a genotype needs at least one gene, got {genes}")
    network = random_network_bits(rng, genes)
    n = (FIELD_OPTICS_BITS if receptor_acceptance else ELEVATION_OPTICS_BITS if receptor_elevation
         else GENETIC_OPTICS_BITS if genetic_receptors else OPTICS_BITS)
    optics = "" if blind else "".join(map(str, rng.integers(0, 2, n)))
    return Genotype(network, optics, blind)


def with_elevations(g: Genotype) -> Genotype:
    """A format-2 genotype as format 3 with every receptor horizontal: the same robot, its
    elevations now under genetic control. Other genotypes come back unchanged."""
    if len(g.optics) != GENETIC_OPTICS_BITS:
        return g
    return Genotype(g.network, g.optics + LEVEL_ELEVATION * 6, g.blind, g.framing)


def with_acceptances(g: Genotype) -> Genotype:
    """A format-2 or format-3 genotype as format 4, each receptor as wide as the shared
    acceptance angle was: the same robot, each receptor's width now its own. Other
    genotypes come back unchanged."""
    g = with_elevations(g)
    if len(g.optics) != ELEVATION_OPTICS_BITS:
        return g
    return Genotype(g.network, g.optics + g.optics[:FIELD_BITS] * 6, g.blind, g.framing)


# ------------------------------------------------------------------ JSON


def genotype_to_dict(g: Genotype, info: dict | None = None) -> dict:
    fmt = OPTICS_LENGTHS.get(len(g.optics), GENOTYPE_FORMAT)
    d = {"format": fmt, "network": g.network, "optics": g.optics, "blind": g.blind, "framing": g.framing}
    if info is not None:
        d["info"] = info
    return d


def genotype_from_dict(d: object, source: str = "<genotype>") -> Genotype:
    """A genotype from its parsed JSON; every problem raises GenotypeError naming ``source``."""
    if not isinstance(d, dict):
        raise GenotypeError(f"{source}: a genotype must be a JSON object, got {type(d).__name__}")
    fmt = d.get("format")
    if fmt not in OPTICS_LENGTHS.values():
        raise GenotypeError(f"{source}: format must be {GENOTYPE_FORMAT!r}, {GENOTYPE_FORMAT_2!r} or "
                            f"{GENOTYPE_FORMAT_3!r}, got {fmt!r}")
    missing = sorted(_KEYS - d.keys())
    if missing:
        raise GenotypeError(f"{source}: missing key(s) {', '.join(missing)}")
    extra = sorted(d.keys() - _KEYS - {"info", "framing"})
    if extra:
        raise GenotypeError(f"{source}: unknown key(s) {', '.join(extra)}")
    if isinstance(d["network"], str) and len(d["network"]) > MAX_NETWORK_BITS:
        raise GenotypeError(f"{source}: 'network' has {len(d['network'])} bits, more than {MAX_NETWORK_BITS} "
                            f"({MAX_NETWORK_BITS // 12} genes)")
    try:
        g = Genotype(d["network"], d["optics"], d["blind"], d.get("framing", "bit"))
    except GenotypeError as e:
        raise GenotypeError(f"{source}: {e}") from None
    if g.optics and OPTICS_LENGTHS[len(g.optics)] != fmt:
        raise GenotypeError(f"{source}: format {fmt!r} does not match an optics chromosome of {len(g.optics)} bits")
    return g


def genotype_to_json(g: Genotype, info: dict | None = None) -> str:
    return json.dumps(genotype_to_dict(g, info), indent=1) + "\n"


def genotype_from_json(text: str, source: str = "<string>") -> Genotype:
    if not isinstance(text, (str, bytes)):
        raise GenotypeError(f"{source}: a genotype must be JSON text, got {type(text).__name__}")
    if len(text) > MAX_GENOTYPE_BYTES:
        raise GenotypeError(f"{source}: {len(text)} characters, more than the {MAX_GENOTYPE_BYTES} a genotype may be")
    return genotype_from_dict(safeio.parse_json(text, source, error=GenotypeError), source)


MAX_NETWORK_BITS = 12 * 100_000
"""A network chromosome of more than 100,000 genes is refused (SAGA grows a run's by a gene or so a generation)."""
MAX_GENOTYPE_BYTES = 4 * MAX_NETWORK_BITS


def load_genotype(path: str | os.PathLike) -> Genotype:
    path = Path(path)
    text = safeio.read_text(path, limit=MAX_GENOTYPE_BYTES, error=GenotypeError, what="genotype file")
    return genotype_from_json(text, str(path))


def save_genotype(path: str | os.PathLike, g: Genotype, info: dict | None = None) -> Path:
    """Write ``g`` as JSON atomically (a temporary file in the same directory, then rename)."""
    path = Path(path)
    atomic_write(path, genotype_to_json(g, info))
    return path
