"""The network chromosome (format 1) and the decoded ``Network`` (paper §4.1).

The chromosome is a string of bits of any length. It is read as consecutive **genes of
12 bits**; a trailing partial gene (fewer than 12 bits) is ignored. Each gene codes at
most one link::

    bit  0  1 | 2  3  4  5  6 | 7  8  9 10 11      (bit 0 = first character)
       kind   |   source      |   target          source, target: 5-bit addresses, MSB first

    kind 00  silent: no link (an intron; one bit flip turns it into a normal link)
         01  normal link (unity weight)
         10  normal link
         11  veto link

An **address** (0..31) names a unit in a map that does not depend on how many units
a network has, so adding a unit never re-wires the others::

    0..5    touch input units, in the order of rig.interface.TOUCH_SENSORS
    6..9    output units S1..S4 (left motor = S1 − S2, right motor = S3 − S4)
    10..15  eye input units 0..5 (eye i is receptor i of the Optics; the paper's pair:
            eye 0 at +β, the left eye, and eye 1 at −β); eye i exists only if i < k
    16..31  hidden units H0..H15

A link is **expressed** when its kind is not silent and both its ends exist; a link to
an eye the robot does not have (a blind robot's, say) is dormant and comes alive if the
eye does. A **hidden unit exists exactly when an expressed link names it**, so the
number of hidden units is the number of distinct hidden addresses in use (at most 16).
Repeated genes for the same (kind, source, target) give one link. Self-links and links
into input units are allowed (evolution uses input units as internal nodes, §5).

So any bit string (the empty one too) decodes to a valid network, and a gene more or
fewer at a gene boundary adds or removes at most one link and at most two hidden units:
SAGA's gradual length changes are gradual changes of the network when crossover keeps
the frame (``evolution.saga.gene_crossover``; 12 bits inserted inside a gene shift it).

In the decoded ``Network`` units are numbered: inputs first (6 touch, then k eyes), then
the outputs S1..S4, then the hidden units in increasing address (their names keep the
address, H0..H15, so a unit keeps its name when others appear). Format 1 addresses at
most six eyes; a genetic receptor count beyond that needs a format 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

from rig.interface import TOUCH_SENSORS

GENE_BITS = 12
ADDRESS_BITS = 5
N_TOUCH = len(TOUCH_SENSORS)
N_OUTPUTS = 4
MAX_EYES = 6
MAX_HIDDEN = 16
NETWORK_FORMAT = "toytown-network/1"

_OUTPUT_ADDR = N_TOUCH                      # 6..9
_EYE_ADDR = _OUTPUT_ADDR + N_OUTPUTS        # 10..15
_HIDDEN_ADDR = _EYE_ADDR + MAX_EYES         # 16..31
_MOTORS = (("left", +1), ("left", -1), ("right", +1), ("right", -1))


def _links(pairs: Iterable[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    arr = np.array(sorted(set((int(s), int(d)) for s, d in pairs)), dtype=np.int64).reshape(-1, 2)
    src, dst = arr[:, 0].copy(), arr[:, 1].copy()
    src.setflags(write=False)
    dst.setflags(write=False)
    return src, dst


@dataclass(frozen=True, eq=False)
class Network:
    """A decoded network: its units (by role) and its normal and veto links.

    Link arrays are unit indices, sorted by (source, target), without repeats.
    """

    n_eyes: int
    hidden_ids: tuple[int, ...]
    normal_src: np.ndarray
    normal_dst: np.ndarray
    veto_src: np.ndarray
    veto_dst: np.ndarray

    n_outputs = N_OUTPUTS

    @classmethod
    def build(cls, n_eyes: int, normal: Iterable[tuple[int, int]] = (), veto: Iterable[tuple[int, int]] = (),
              hidden: int | Iterable[int] = 0) -> "Network":
        """A network from unit-index link lists (tests, hand-made nets); ``hidden`` is a
        count (H0..H{n-1}) or the hidden ids."""
        ids = tuple(range(hidden)) if isinstance(hidden, int) else tuple(sorted(set(int(h) for h in hidden)))
        ns, nd = _links(normal)
        vs, vd = _links(veto)
        return cls(n_eyes, ids, ns, nd, vs, vd)

    def __post_init__(self) -> None:
        if not 0 <= self.n_eyes <= MAX_EYES:
            raise ValueError(f"a network has 0..{MAX_EYES} eyes, got {self.n_eyes}")
        if len(set(self.hidden_ids)) != len(self.hidden_ids) or any(not 0 <= h < MAX_HIDDEN for h in self.hidden_ids):
            raise ValueError(f"hidden ids must be distinct in 0..{MAX_HIDDEN - 1}, got {self.hidden_ids}")
        for name in ("normal", "veto"):
            s, d = getattr(self, f"{name}_src"), getattr(self, f"{name}_dst")
            if s.shape != d.shape or s.ndim != 1:
                raise ValueError(f"{name} link arrays must be 1-d and of equal length")
            if s.size and (min(s.min(), d.min()) < 0 or max(s.max(), d.max()) >= self.n_units):
                raise ValueError(f"{name} link names a unit outside 0..{self.n_units - 1}")

    # ---- sizes and roles
    @property
    def n_inputs(self) -> int:
        return N_TOUCH + self.n_eyes

    @property
    def n_hidden(self) -> int:
        return len(self.hidden_ids)

    @property
    def n_units(self) -> int:
        return self.n_inputs + N_OUTPUTS + self.n_hidden

    @property
    def n_links(self) -> int:
        return int(self.normal_src.size + self.veto_src.size)

    @property
    def output_units(self) -> range:
        """Unit indices of S1..S4."""
        return range(self.n_inputs, self.n_inputs + N_OUTPUTS)

    def role(self, unit: int) -> str:
        if unit < N_TOUCH:
            return "touch"
        if unit < self.n_inputs:
            return "eye"
        if unit < self.n_inputs + N_OUTPUTS:
            return "output"
        return "hidden"

    def name(self, unit: int) -> str:
        role = self.role(unit)
        if role == "touch":
            return TOUCH_SENSORS[unit]
        if role == "eye":
            return f"eye{unit - N_TOUCH}"
        if role == "output":
            return f"S{unit - self.n_inputs + 1}"
        return f"H{self.hidden_ids[unit - self.n_inputs - N_OUTPUTS]}"

    def live_units(self) -> np.ndarray:
        """Boolean mask of units that can affect a motor: the outputs and every unit with a
        path of normal or veto links to one. The others cannot change the robot's behaviour."""
        live = np.zeros(self.n_units, dtype=bool)
        live[list(self.output_units)] = True
        src = np.concatenate([self.normal_src, self.veto_src])
        dst = np.concatenate([self.normal_dst, self.veto_dst])
        while True:
            grow = np.zeros_like(live)
            grow[src[live[dst]]] = True
            if not (grow & ~live).any():
                return live
            live |= grow

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Network):
            return NotImplemented
        return (self.n_eyes == other.n_eyes and self.hidden_ids == other.hidden_ids
                and all(np.array_equal(getattr(self, f), getattr(other, f))
                        for f in ("normal_src", "normal_dst", "veto_src", "veto_dst")))

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> dict:
        """JSON-ready description for plots and records: units with roles and names, links with types."""
        live = self.live_units()
        units = []
        for i in range(self.n_units):
            u = {"index": i, "name": self.name(i), "role": self.role(i), "live": bool(live[i])}
            if u["role"] == "output":
                motor, sign = _MOTORS[i - self.n_inputs]
                u.update(motor=motor, sign=sign)
            units.append(u)
        links = [{"src": int(s), "dst": int(d), "type": "normal"} for s, d in zip(self.normal_src, self.normal_dst)]
        links += [{"src": int(s), "dst": int(d), "type": "veto"} for s, d in zip(self.veto_src, self.veto_dst)]
        links.sort(key=lambda link: (link["src"], link["dst"], link["type"]))
        return {"format": NETWORK_FORMAT, "n_eyes": self.n_eyes, "n_hidden": self.n_hidden,
                "units": units, "links": links}


def as_bits(bits: str | np.ndarray | Iterable[int]) -> np.ndarray:
    """A chromosome as a uint8 array of 0/1; raises ValueError on anything else."""
    if isinstance(bits, str):
        arr = np.frombuffer(bits.encode("ascii", errors="replace"), dtype=np.uint8) - ord("0")
    else:
        arr = np.asarray(bits)
        if arr.dtype == bool:
            arr = arr.astype(np.uint8)
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(f"a chromosome must hold 0/1 integers, got dtype {arr.dtype}")
        arr = arr.reshape(-1)
    if arr.size and (arr.min() < 0 or arr.max() > 1):
        raise ValueError("a chromosome may hold only the bits 0 and 1")
    return arr.astype(np.uint8)


def read_genes(bits: str | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The genes of a chromosome: kind (0 silent, 1/2 normal, 3 veto), source and target addresses."""
    b = as_bits(bits)
    genes = b[: b.size // GENE_BITS * GENE_BITS].reshape(-1, GENE_BITS).astype(np.int64)
    weights = 1 << np.arange(ADDRESS_BITS - 1, -1, -1)
    kind = genes[:, 0] * 2 + genes[:, 1]
    src = genes[:, 2:7] @ weights
    dst = genes[:, 7:12] @ weights
    return kind, src, dst


def decode_network(bits: str | np.ndarray, n_eyes: int, params=None) -> Network:
    """Decode a network chromosome for a robot with ``n_eyes`` receptors (see module doc).

    ``params`` (a NetworkParams) is accepted so callers can pass one object everywhere;
    format 1's decoding does not depend on it.
    """
    if not 0 <= n_eyes <= MAX_EYES:
        raise ValueError(f"network format 1 addresses 0..{MAX_EYES} eyes, got {n_eyes}")
    kind, src, dst = read_genes(bits)
    n_in = N_TOUCH + n_eyes
    # address → unit index in a fixed layout with all 16 hidden slots; -1 = no such unit
    table = np.full(1 << ADDRESS_BITS, -1, dtype=np.int64)
    table[:N_TOUCH] = np.arange(N_TOUCH)
    table[_OUTPUT_ADDR:_EYE_ADDR] = n_in + np.arange(N_OUTPUTS)
    table[_EYE_ADDR:_EYE_ADDR + n_eyes] = N_TOUCH + np.arange(n_eyes)
    table[_HIDDEN_ADDR:] = n_in + N_OUTPUTS + np.arange(MAX_HIDDEN)
    s, d = table[src], table[dst]
    on = (kind != 0) & (s >= 0) & (d >= 0)
    s, d, veto = s[on], d[on], kind[on] == 3
    # keep only the hidden slots in use, renumbered in address order
    first_hidden = n_in + N_OUTPUTS
    used = np.unique(np.concatenate([s, d]))
    hidden = used[used >= first_hidden] - first_hidden
    remap = np.arange(first_hidden + MAX_HIDDEN)
    remap[first_hidden + hidden] = first_hidden + np.arange(hidden.size)
    s, d = remap[s], remap[d]
    return Network.build(n_eyes, zip(s[~veto], d[~veto]), zip(s[veto], d[veto]), hidden=hidden.tolist())


def random_network_bits(rng: np.random.Generator, genes: int) -> str:
    """A random chromosome of ``genes`` genes (uniform bits) for generation 0."""
    if genes < 0:
        raise ValueError(f"genes must be >= 0, got {genes}")
    return (rng.integers(0, 2, size=genes * GENE_BITS, dtype=np.uint8) + ord("0")).tobytes().decode("ascii")
