"""The paper's unit: a noisy linear threshold device with normal and veto links (§4.1).

Every unit is the same device. One *iteration* of a network updates all units at once
(synchronously) from the outputs of the previous iteration::

    vetoed(b)   = any veto link a→b has out(a) > veto            (a's own output, raw)
    sent(b)     = 0 if vetoed(b) else out(b)                     what b's normal links carry
    in(b)       = sensor(b) + ε + Σ sent(a) over normal links a→b   (unity weights)
    out'(b)     = clip((in(b) − lower) · gain, 0, 1),   gain = 1 / (upper − lower)

``sensor(b)`` is the sensor value for an input unit and 0 otherwise. ε is the unit's
noise for that iteration: Gaussian with s.d. ``noise``, truncated at ±``noise_clip``
s.d., added to the *input* so the output stays in [0, 1]. A vetoed unit still updates
its own value (and its own veto links still act, veto outputs are not "normal"
outputs); only what it sends along normal links is zero. An output unit that is vetoed
reports 0 as its motor signal too: the motors are driven by its normal outputs.
Outputs start at 0 (``NetworkBatch.reset``) and carry over from step to step.

Exactness: in(b) is summed in one fixed order — the sensor value, then ε (omitted when
noise is off), then the sources in increasing unit index — in every path (the numba
kernels, the numpy path, the scalar reference ``controller.reference``), so they agree bit for bit.

Noise is one byte per unit per iteration from each robot's own counter-based stream
(``rig.interface.stream_uniforms``' hash: word j of call c is
splitmix64(splitmix64(key + c·φ) + (j + 1)·φ), sliced into 8 little-endian bytes), so
a robot's noise never depends on the other robots in its batch. Both paths turn a
byte into ε with the same table of 256 quantiles of the truncated Gaussian
(``noise_table``; steps of about 0.01 s.d. near 0). The numba path hashes the bytes
as it uses them, inside the step (``step_edges``; ``fill_stream_codes`` writes the same
bytes to an array), the numpy path with array operations (``stream_codes``); they give
the same bytes, so the two paths agree bit for bit with noise on, at a fortieth of the
cost of drawing Gaussians (0.25 ns against 10 ns per value), which would otherwise
cost more than the whole network update.

Defaults and Figure 9 (§5): the right motor of the evolved network is "jammed on" by
an output unit linked only to itself: "once internal noise generates an input to the
unit it will amplify and then circulate forever". With lower = 0.05 and upper = 0.55
(gain 2), a self-loop x → clip((x + ε − 0.05)·2) has an unstable fixed point at 0.1:
noise above 2 s.d. (0.1) lifts it past that point and the loop gain of 2 carries it to
1, where it stays for good, because 1 − 3 s.d. = 0.85 is above ``upper`` (``jam_margin``
> 0). A unit with no input outputs at most (3 s.d. − lower)·gain = 0.2 (``idle_bound``),
so an unconnected output unit never moves a motor past the quantiser's stop band
(|s| < 0.25).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from statistics import NormalDist

import numpy as np
from numba import njit, uint64

from rig.interface import splitmix64, stream_normals, stream_normals_calls

GOLDEN = np.uint64(0x9E3779B97F4A7C15)

NOISE_BITS = 8
CODE_DTYPE = np.uint8
NOISE_LEVELS = 1 << NOISE_BITS
"""Number of distinct noise values: one per code."""


@dataclass(frozen=True)
class NetworkParams:
    """The unit and update constants every network of a run shares (the project's choice;
    the paper gives none of these numbers)."""

    lower: float = 0.05          # lower threshold: output 0 at or below this input
    upper: float = 0.55          # upper threshold: output 1 at or above this input
    veto: float = 0.75           # veto threshold on the vetoing unit's output
    noise: float = 0.05          # s.d. of the noise added to every unit's input, each iteration
    noise_clip: float = 3.0      # noise truncated at ± this many s.d. (so idle output is bounded)
    iterations: int = 100        # mean number of synchronous updates per time step (§5)
    iteration_sd: float = 10.0   # s.d. of the per-step, per-robot iteration count (rounded)
    min_iterations: int = 80     # the iteration count is clipped to [min, max]
    max_iterations: int = 120

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "veto", "noise", "noise_clip", "iteration_sd"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"NetworkParams.{name} must be finite, got {getattr(self, name)!r}")
        if not self.lower < self.upper:
            raise ValueError(f"NetworkParams: lower threshold {self.lower} must be below upper {self.upper}")
        if not self.veto > self.lower:
            raise ValueError(f"NetworkParams: veto threshold {self.veto} must be above the lower threshold {self.lower}")
        if self.noise < 0 or self.iteration_sd < 0:
            raise ValueError("NetworkParams: noise and iteration_sd must be >= 0")
        if not self.noise_clip > 0:
            raise ValueError(f"NetworkParams.noise_clip must be positive, got {self.noise_clip}")
        if not 1 <= self.min_iterations <= self.iterations <= self.max_iterations:
            raise ValueError(
                "NetworkParams: need 1 <= min_iterations <= iterations <= max_iterations, got "
                f"{self.min_iterations}, {self.iterations}, {self.max_iterations}"
            )

    @property
    def gain(self) -> float:
        """Slope of the transfer function between the thresholds."""
        return 1.0 / (self.upper - self.lower)

    @property
    def idle_bound(self) -> float:
        """The largest output of a unit with no input (noise alone)."""
        return min(1.0, max(0.0, (self.noise * self.noise_clip - self.lower) * self.gain))

    @property
    def jam_margin(self) -> float:
        """How far a saturated self-loop's input stays above ``upper`` under the worst
        noise; > 0 means a jammed-on unit never switches itself off (Figure 9)."""
        return 1.0 - self.noise * self.noise_clip - self.upper

    def to_dict(self) -> dict:
        return asdict(self)


def transfer(x: np.ndarray | float, params: NetworkParams) -> np.ndarray:
    """The piecewise-linear transfer function (no noise), in the kernels' exact arithmetic."""
    return np.clip((np.asarray(x, dtype=float) - params.lower) * params.gain, 0.0, 1.0)


@functools.lru_cache(maxsize=8)
def _quantiles(clip: float) -> np.ndarray:
    nd = NormalDist()
    lo = nd.cdf(-clip)
    span = 1.0 - 2.0 * lo
    half = NOISE_LEVELS // 2
    low = np.array([nd.inv_cdf(lo + (i + 0.5) / NOISE_LEVELS * span) for i in range(half)])
    return np.concatenate([low, -low[::-1]])  # exactly symmetric


def noise_table(params: NetworkParams) -> np.ndarray:
    """ε for each code: the NOISE_LEVELS quantiles of N(0, noise²) truncated at ±noise_clip s.d."""
    table = _quantiles(float(params.noise_clip)) * params.noise
    table.setflags(write=False)
    return table


def draw_iterations(keys: np.ndarray, counter: int, params: NetworkParams) -> np.ndarray:
    """Per-robot iteration counts for one step: iterations + round(N(0, sd)), clipped,
    from each robot's stream (call ``counter``)."""
    robots = len(keys)
    if params.iteration_sd == 0:
        return np.full(robots, params.iterations, dtype=np.int64)
    z = stream_normals(keys, counter, 1)[:, 0]
    n = params.iterations + np.rint(z * params.iteration_sd)
    return np.clip(n, params.min_iterations, params.max_iterations).astype(np.int64)


def draw_iterations_calls(keys: np.ndarray, counters: np.ndarray, params: NetworkParams) -> np.ndarray:
    """``draw_iterations`` for several steps at once: (len(counters), robots), row c bit
    for bit ``draw_iterations(keys, counters[c], params)``."""
    if params.iteration_sd == 0:
        return np.full((len(counters), len(keys)), params.iterations, dtype=np.int64)
    z = stream_normals_calls(keys, counters, 1)[:, :, 0].T
    n = params.iterations + np.rint(z * params.iteration_sd)
    return np.clip(n, params.min_iterations, params.max_iterations).astype(np.int64)


def stream_codes(keys: np.ndarray, counter: int, counts: np.ndarray) -> np.ndarray:
    """Robot r's ``counts[r]`` noise codes from its stream (call ``counter``), all robots'
    concatenated in robot order — the numpy twin of ``fill_stream_codes``."""
    counts = np.asarray(counts, dtype=np.int64)
    words = (counts + 7) // 8
    robot = np.repeat(np.arange(len(keys)), words)
    first = np.zeros(len(keys), dtype=np.int64)
    np.cumsum(words[:-1], out=first[1:])
    j = (np.arange(int(words.sum())) - first[robot] + 1).astype(np.uint64)
    with np.errstate(over="ignore"):
        call = splitmix64(np.asarray(keys, dtype=np.uint64) + np.uint64(counter) * GOLDEN)
        h = splitmix64(call[robot] + j * GOLDEN)
    raw = h.astype("<u8").view(CODE_DTYPE).reshape(-1, 8)
    wstart = np.repeat(first, counts)
    within = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    flat = (wstart + within // 8) * 8 + within % 8
    out = raw.reshape(-1)[flat] if flat.size else np.zeros(0, dtype=CODE_DTYPE)
    return out if out.size else np.zeros(1, dtype=CODE_DTYPE)


@njit(cache=True, inline="always")
def _splitmix(z):
    z = z + uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(cache=True, nogil=True)
def fill_stream_codes(keys, counter, counts, out):
    """``stream_codes`` in a kernel: writes every robot's codes into ``out`` in robot order."""
    phi = uint64(0x9E3779B97F4A7C15)
    pos = 0
    for r in range(keys.shape[0]):
        call = _splitmix(keys[r] + uint64(counter) * phi)
        n = counts[r]
        j = uint64(1)
        q = 0
        while q < n:
            h = _splitmix(call + j * phi)
            j += uint64(1)
            for b in range(8):
                if q >= n:
                    break
                out[pos + q] = (h >> uint64(8 * b)) & uint64(0xFF)
                q += 1
        pos += n


# ------------------------------------------------------------------ the numba kernel
# Indices are unsigned on purpose: numba then skips its negative-index wraparound code,
# which halves the kernel's time. Edges are sorted by (source, target) within a robot,
# so each target's sum runs over its sources in increasing order, as in the numpy path.


@njit(cache=True, nogil=True)
def iterate_edges(ustart, estart, vstart, sensor_col, sensors, e_src, e_dst, v_src, v_dst, out_idx,
                  iters, codes, code_base, table, noisy, lower, gain, veto, state, sent, acc, bias, outputs):
    """Run every robot's network for its own number of iterations (edge lists).

    Robot r owns global units ustart[r]..ustart[r+1], normal edges estart[r]..estart[r+1]
    (e_src → e_dst, global unit indices) and veto edges vstart[r]..vstart[r+1]. Its
    noise codes start at code_base[r], one per unit per iteration in (iteration, unit)
    order. Updates ``state`` in place and writes the reported ``outputs`` (n, 4);
    ``sent``, ``acc`` and ``bias`` are scratch arrays of the state's size.
    """
    one = uint64(1)
    n = ustart.shape[0] - 1
    for r in range(n):
        ru = uint64(r)
        g0 = ustart[ru]
        g1 = ustart[ru + one]
        e0 = estart[ru]
        e1 = estart[ru + one]
        w0 = vstart[ru]
        w1 = vstart[ru + one]
        for g in range(g0, g1):
            col = sensor_col[g]
            bias[g] = sensors[r, col] if col >= 0 else 0.0
        steps = iters[r]
        c = code_base[ru] - g0  # wraps; c + g is robot r's next code
        if steps > 0:
            for g in range(g0, g1):
                sent[g] = state[g]
                acc[g] = bias[g] + table[codes[c + g]] if noisy else bias[g]
            if noisy:
                c += g1 - g0
        for it in range(steps):
            for k in range(w0, w1):
                d = v_dst[k]
                sent[d] = 0.0 if state[v_src[k]] > veto else sent[d]
            for k in range(e0, e1):
                acc[e_dst[k]] += sent[e_src[k]]
            if it + 1 < steps:  # finish this iteration and start the next in one pass
                for g in range(g0, g1):
                    x = min(max((acc[g] - lower) * gain, 0.0), 1.0)
                    state[g] = x
                    sent[g] = x
                    acc[g] = bias[g] + table[codes[c + g]] if noisy else bias[g]
                if noisy:
                    c += g1 - g0
            else:
                for g in range(g0, g1):
                    state[g] = min(max((acc[g] - lower) * gain, 0.0), 1.0)
        for j in range(out_idx.shape[1]):
            outputs[r, j] = state[out_idx[ru, j]]
        for k in range(w0, w1):
            if state[v_src[k]] > veto:
                for j in range(out_idx.shape[1]):
                    if out_idx[ru, j] == v_dst[k]:
                        outputs[r, j] = 0.0


@njit(cache=True, nogil=True)
def step_edges(ustart, estart, vstart, sensor_col, touch, eyes, e_src, e_dst, v_src, v_dst, out_idx,
               iters, keys, counter, table, lower, gain, veto, state, sent, acc, bias, outputs, motors):
    """One noisy step of every robot, fused: ``iterate_edges`` with its noise codes hashed
    as they are used (the bytes ``fill_stream_codes(keys, counter, ...)`` would write)
    and its sensors read from ``touch`` (n, 6) and ``eyes`` (n, >= k) with non-finite
    values mapped as ``NetworkBatch`` maps them (NaN and -inf to 0, +inf to 1). Writes
    ``outputs`` (n, 4) and ``motors`` (n, 2) as ``motor_signals`` computes them."""
    one = uint64(1)
    phi = uint64(0x9E3779B97F4A7C15)
    n = ustart.shape[0] - 1
    n_touch = touch.shape[1]
    for r in range(n):
        ru = uint64(r)
        g0 = ustart[ru]
        g1 = ustart[ru + one]
        e0 = estart[ru]
        e1 = estart[ru + one]
        w0 = vstart[ru]
        w1 = vstart[ru + one]
        for g in range(g0, g1):
            col = sensor_col[g]
            if col < 0:
                x = 0.0
            elif col < n_touch:
                x = touch[r, col]
            else:
                x = eyes[r, col - n_touch]
            if x != x:
                x = 0.0
            elif x == np.inf:
                x = 1.0
            elif x == -np.inf:
                x = 0.0
            bias[g] = x
        steps = iters[r]
        call = _splitmix(keys[r] + uint64(counter) * phi)
        j = uint64(0)          # words of the stream used so far
        h = uint64(0)
        b = 8                  # bytes of h used so far
        if steps > 0:
            for g in range(g0, g1):
                sent[g] = state[g]
                if b == 8:
                    j += one
                    h = _splitmix(call + j * phi)
                    b = 0
                acc[g] = bias[g] + table[(h >> uint64(8 * b)) & uint64(0xFF)]
                b += 1
        for it in range(steps):
            for k in range(w0, w1):
                d = v_dst[k]
                sent[d] = 0.0 if state[v_src[k]] > veto else sent[d]
            for k in range(e0, e1):
                acc[e_dst[k]] += sent[e_src[k]]
            if it + 1 < steps:
                for g in range(g0, g1):
                    x = min(max((acc[g] - lower) * gain, 0.0), 1.0)
                    state[g] = x
                    sent[g] = x
                    if b == 8:
                        j += one
                        h = _splitmix(call + j * phi)
                        b = 0
                    acc[g] = bias[g] + table[(h >> uint64(8 * b)) & uint64(0xFF)]
                    b += 1
            else:
                for g in range(g0, g1):
                    state[g] = min(max((acc[g] - lower) * gain, 0.0), 1.0)
        for q in range(out_idx.shape[1]):
            outputs[r, q] = state[out_idx[ru, q]]
        for k in range(w0, w1):
            if state[v_src[k]] > veto:
                for q in range(out_idx.shape[1]):
                    if out_idx[ru, q] == v_dst[k]:
                        outputs[r, q] = 0.0
        motors[r, 0] = outputs[r, 0] - outputs[r, 1]
        motors[r, 1] = outputs[r, 2] - outputs[r, 3]


# ------------------------------------------------------------------ the numpy path


def iterate_numpy(ustart, sensor_col, sensors, e_src, e_dst, v_src, v_dst, out_idx,
                  iters, codes, code_base, table, noisy, lower, gain, veto, state):
    """The same update as ``iterate_edges``, every robot at once with whole-array operations.

    Takes the kernel's arrays as signed integers; ``np.add.at`` adds edge by edge in
    the edges' order, which keeps the kernel's summation order exactly. Robots whose
    iteration count is used up are frozen. Updates ``state``, returns outputs (n, 4).
    """
    sizes = np.diff(ustart)
    robot = np.repeat(np.arange(sizes.size), sizes)             # robot of each unit
    local = np.arange(state.size) - ustart[robot]
    bias = np.where(sensor_col >= 0, sensors[robot, np.maximum(sensor_col, 0)], 0.0)
    unit_iters = iters[robot]
    code0 = code_base[robot] + local           # robot r's code for unit g, iteration 0
    stride = sizes[robot]
    for it in range(int(iters.max(initial=0))):
        sent = state.copy()
        if v_src.size:
            sent[v_dst[state[v_src] > veto]] = 0.0
        if noisy:
            acc = bias + table[codes[np.where(unit_iters > it, code0 + it * stride, 0)]]
        else:
            acc = bias.copy()
        np.add.at(acc, e_dst, sent[e_src])
        x = np.clip((acc - lower) * gain, 0.0, 1.0)
        state[:] = np.where(unit_iters > it, x, state)
    outputs = state[out_idx]
    if v_src.size:
        vetoed = np.zeros(state.size, dtype=bool)
        vetoed[v_dst[state[v_src] > veto]] = True
        outputs[vetoed[out_idx]] = 0.0
    return outputs
