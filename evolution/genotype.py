"""A robot's genotype: two chromosomes of bits, network and optics (paper §3.2.1, §4.1).

The network chromosome is variable-length; its decoding is ``controller.encoding``.
The optics chromosome (format 1) is two 4-bit fields, most significant bit first::

    bits 0..3  i_alpha  →  acceptance α = (1 + i_alpha)·π/16     (π/16 .. π)
    bits 4..7  i_beta   →  eccentricity β = i_beta·π/15          (0 .. π)

giving the paper's bilaterally symmetric pair at ±β (``Optics.paired``). The paper
states β ∈ [0, π/2] but gives this formula, which reaches π (eyes looking backwards);
we follow the formula (DESIGN.md). A blind
genotype (``blind=True``) has no eyes; its optics chromosome is empty or, if carried,
not expressed. On disk a genotype is JSON with a format tag::

    {"format": "toytown-genotype/1", "network": "0101...", "optics": "01101001", "blind": false}

plus an optional free-form ``"info"`` object (fitness, generation ...) that loading
ignores. A later format (``toytown-genotype/2``) can add optics fields — a receptor
count and per-receptor directions — after these eight bits; format 1 files stay valid.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controller.encoding import Network, decode_network, random_network_bits
from rig.interface import Optics, ToytownError

GENOTYPE_FORMAT = "toytown-genotype/1"
OPTICS_BITS = 8
FIELD_BITS = 4
DEFAULT_GENES = 30
"""Genes (12 bits each) in a generation-0 network chromosome: ~17 expressed links."""

_KEYS = {"format", "network", "optics", "blind"}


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

    def __post_init__(self) -> None:
        _check_bits(self.network, "network")
        _check_bits(self.optics, "optics")
        if not self.network:
            raise GenotypeError("network chromosome is empty")
        if not isinstance(self.blind, bool):
            raise GenotypeError(f"blind must be true or false, got {self.blind!r}")
        allowed = (0, OPTICS_BITS) if self.blind else (OPTICS_BITS,)
        if len(self.optics) not in allowed:
            raise GenotypeError(f"optics chromosome must have {OPTICS_BITS} bits"
                                f"{' (or none, blind)' if self.blind else ''}, got {len(self.optics)}")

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
    """Format-1 optics: α = (1 + i_alpha)π/16, β = i_beta·π/15, a pair at ±β; blind → no eyes."""
    if blind:
        return Optics.blind()
    bits = _check_bits(bits, "optics")
    if len(bits) != OPTICS_BITS:
        raise GenotypeError(f"optics chromosome must have {OPTICS_BITS} bits, got {len(bits)}")
    i_alpha, i_beta = int(bits[:FIELD_BITS], 2), int(bits[FIELD_BITS:], 2)
    return Optics.paired((1 + i_alpha) * math.pi / 16, i_beta * math.pi / 15)


def random_genotype(rng: np.random.Generator, blind: bool = False, genes: int = DEFAULT_GENES) -> Genotype:
    """A generation-0 genotype: uniform random bits (blind genotypes carry no optics bits)."""
    if genes < 1:
        raise ValueError(f"a genotype needs at least one gene, got {genes}")
    network = random_network_bits(rng, genes)
    optics = "" if blind else "".join(map(str, rng.integers(0, 2, OPTICS_BITS)))
    return Genotype(network, optics, blind)


# ------------------------------------------------------------------ JSON


def genotype_to_dict(g: Genotype, info: dict | None = None) -> dict:
    d = {"format": GENOTYPE_FORMAT, "network": g.network, "optics": g.optics, "blind": g.blind}
    if info is not None:
        d["info"] = info
    return d


def genotype_from_dict(d: object, source: str = "<genotype>") -> Genotype:
    """A genotype from its parsed JSON; every problem raises GenotypeError naming ``source``."""
    if not isinstance(d, dict):
        raise GenotypeError(f"{source}: a genotype must be a JSON object, got {type(d).__name__}")
    fmt = d.get("format")
    if fmt != GENOTYPE_FORMAT:
        raise GenotypeError(f"{source}: format must be {GENOTYPE_FORMAT!r}, got {fmt!r}")
    missing = sorted(_KEYS - d.keys())
    if missing:
        raise GenotypeError(f"{source}: missing key(s) {', '.join(missing)}")
    extra = sorted(d.keys() - _KEYS - {"info"})
    if extra:
        raise GenotypeError(f"{source}: unknown key(s) {', '.join(extra)}")
    try:
        return Genotype(d["network"], d["optics"], d["blind"])
    except GenotypeError as e:
        raise GenotypeError(f"{source}: {e}") from None


def genotype_to_json(g: Genotype, info: dict | None = None) -> str:
    return json.dumps(genotype_to_dict(g, info), indent=1) + "\n"


def genotype_from_json(text: str, source: str = "<string>") -> Genotype:
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise GenotypeError(f"{source}: not valid JSON ({e.msg} at line {e.lineno} column {e.colno})") from None
    return genotype_from_dict(d, source)


def load_genotype(path: str | os.PathLike) -> Genotype:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise GenotypeError(f"{path}: no such genotype file") from None
    except UnicodeDecodeError:
        raise GenotypeError(f"{path}: not a text (UTF-8) file") from None
    except OSError as e:
        raise GenotypeError(f"{path}: cannot read ({e.strerror})") from None
    return genotype_from_json(text, str(path))


def save_genotype(path: str | os.PathLike, g: Genotype, info: dict | None = None) -> Path:
    """Write ``g`` as JSON atomically (a temporary file in the same directory, then rename)."""
    path = Path(path)
    text = genotype_to_json(g, info)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
