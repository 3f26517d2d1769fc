"""A batch of networks stepped together: one batch = a whole population's trials.

Each robot's network keeps its state between steps (the nets are recurrent). A step
feeds the sensor values in, runs every network for its own iteration count (about 100,
drawn per robot per step) and reads the motor signals off the outputs::

    batch = NetworkBatch(networks, params)            # backend="numba" (default) or "numpy"
    batch.reset(seeds)                                # one seed per robot (or one int)
    motors, outputs = batch.step(obs.touch, obs.eyes)  # (n, 2) in [-1, 1], (n, 4) in [0, 1]

Units that cannot reach an output (``Network.live_units``) are dropped when the batch
is built: they cannot change what the robot does, and skipping them is free speed.
Random numbers come from per-robot counter-based streams keyed at ``reset``: at step
s, call 2s of each robot's stream gives its iteration count (``draw_iterations``) and
call 2s + 1 one noise byte per kept unit per iteration (``stream_codes``). A robot's
numbers depend only on its own seed, never on the batch it is in, and both backends
consume them identically, so they agree bit for bit. The numba path draws the iteration
counts ``ITERATION_BLOCK`` steps ahead and hashes the noise inside its one kernel call
per step (``step_edges``): about 3 µs per robot-step for a network of the typical
evolved size, noise on (``benchmarks/bench_network.py``).
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from controller.encoding import N_OUTPUTS, N_TOUCH, Network
from controller.units import (CODE_DTYPE, NetworkParams, draw_iterations, draw_iterations_calls, iterate_edges,
                              iterate_numpy, noise_table, step_edges, stream_codes)
from rig.interface import robot_keys

log = logging.getLogger(__name__)

BACKENDS = ("numba", "numpy")
ITERATION_BLOCK = 64
"""Steps of iteration counts the numba path draws at once (the same numbers, drawn ahead)."""


def motor_signals(outputs: np.ndarray) -> np.ndarray:
    """Left = S1 − S2, right = S3 − S4: (n, 4) outputs in [0, 1] → (n, 2) in [-1, 1]."""
    return np.stack([outputs[:, 0] - outputs[:, 1], outputs[:, 2] - outputs[:, 3]], axis=1)


def _local(net: Network, prune: bool):
    """One network's kept units renumbered 0..m-1 (order kept), its sensor columns,
    its normal and veto edges as (source, target) pairs sorted, and its output units."""
    keep = net.live_units() if prune else np.ones(net.n_units, dtype=bool)
    units = np.flatnonzero(keep)
    new = np.full(net.n_units, -1, dtype=np.int64)
    new[units] = np.arange(units.size)

    def edges(src, dst):
        s, d = new[src], new[dst]
        ok = (s >= 0) & (d >= 0)
        return sorted(zip(s[ok].tolist(), d[ok].tolist()))

    sensor = np.where(units < net.n_inputs, units, -1)  # column in [touch | eyes]
    outs = new[list(net.output_units)]
    return units.size, sensor, edges(net.normal_src, net.normal_dst), edges(net.veto_src, net.veto_dst), outs


class NetworkBatch:
    """``len(networks)`` networks (any sizes, any eye counts) stepped as one batch."""

    def __init__(self, networks: Sequence[Network], params: NetworkParams | None = None,
                 backend: str = "numba", *, prune: bool = True) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"unknown network backend {backend!r}; choose one of {', '.join(BACKENDS)}")
        self.networks = list(networks)
        self.params = params or NetworkParams()
        self.backend = backend
        self.robots = len(self.networks)
        self.n_eyes = np.array([n.n_eyes for n in self.networks], dtype=np.int64)
        self.k_max = int(self.n_eyes.max(initial=0))
        self._table = noise_table(self.params)
        self._noisy = self.params.noise > 0
        self._keys: np.ndarray | None = None
        self._counter = 0
        self._no_eyes = np.zeros((self.robots, 0))
        self._build([_local(n, prune) for n in self.networks])
        self.reset()

    # ------------------------------------------------------------------ layout
    def _build(self, locs) -> None:
        """Concatenate the robots' units and edges into flat arrays (global unit indices)."""
        n = self.robots
        sizes = np.array([m for m, *_ in locs], dtype=np.int64)
        ustart = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(sizes, out=ustart[1:])
        e_src, e_dst, v_src, v_dst = [], [], [], []
        estart = np.zeros(n + 1, dtype=np.int64)
        vstart = np.zeros(n + 1, dtype=np.int64)
        sensor_col = np.full(int(ustart[-1]), -1, dtype=np.int64)
        out_idx = np.zeros((n, N_OUTPUTS), dtype=np.int64)
        for r, (m, sensor, normal, vetoes, outs) in enumerate(locs):
            g0 = int(ustart[r])
            sensor_col[g0:g0 + m] = sensor
            out_idx[r] = g0 + outs
            for edges, gs, gd, start in ((normal, e_src, e_dst, estart), (vetoes, v_src, v_dst, vstart)):
                gs.extend(g0 + s for s, _ in edges)  # sorted by source: each target sums in source order
                gd.extend(g0 + d for _, d in edges)
                start[r + 1] = len(gs)
        self.n_units = sizes
        self._ustart = ustart
        self._g_total = int(ustart[-1])
        u32 = lambda x: np.array(x, dtype=np.uint32)  # noqa: E731
        # the kernel wants unsigned indices (see controller.units); the numpy path signed ones
        self._arrays = dict(ustart=ustart.astype(np.uint64), estart=estart.astype(np.uint64),
                            vstart=vstart.astype(np.uint64), sensor_col=sensor_col, e_src=u32(e_src),
                            e_dst=u32(e_dst), v_src=u32(v_src), v_dst=u32(v_dst), out_idx=out_idx.astype(np.uint64))
        self._arrays_np = {k: (v.astype(np.intp) if v.dtype.kind == "u" else v) for k, v in self._arrays.items()}
        log.debug("network batch: %d robots, %d kept units, %d normal and %d veto links",
                  n, self._g_total, len(e_src), len(v_src))

    # ------------------------------------------------------------------ state
    def reset(self, seed=None) -> None:
        """All unit outputs to 0, and the noise streams keyed afresh from ``seed``: one
        int, one seed per robot, or a ``numpy.random.Generator`` to draw the keys from.
        ``None`` keeps the streams already keyed (starting them over)."""
        if isinstance(seed, np.random.Generator):
            seed = seed.integers(0, 2**63 - 1, size=self.robots)
        if seed is not None:
            self._keys = robot_keys(seed, self.robots)
        self._counter = 0
        self._state = np.zeros(self._g_total)
        self._scratch = np.zeros((3, self._g_total))  # the kernel's sent, acc, bias
        self._iter_block: np.ndarray | None = None    # iteration counts of steps _iter_first.. drawn ahead
        self._iter_first = 0

    def state(self) -> list[np.ndarray]:
        """Each robot's unit outputs now, for the units kept (all live units), in unit order."""
        s = self._ustart
        return [self._state[s[r]:s[r + 1]].copy() for r in range(self.robots)]

    def _sensors(self, touch: np.ndarray, eyes: np.ndarray | None) -> np.ndarray:
        touch = np.asarray(touch, dtype=float)
        if touch.shape != (self.robots, N_TOUCH):
            raise ValueError(f"touch must have shape ({self.robots}, {N_TOUCH}), got {touch.shape}")
        eyes = np.zeros((self.robots, 0)) if eyes is None else np.asarray(eyes, dtype=float)
        if eyes.ndim != 2 or eyes.shape[0] != self.robots or eyes.shape[1] < self.k_max:
            raise ValueError(f"eyes must have shape ({self.robots}, >= {self.k_max}), got {eyes.shape}")
        return np.nan_to_num(np.concatenate([touch, eyes], axis=1), nan=0.0, posinf=1.0, neginf=0.0)

    # ------------------------------------------------------------------ stepping
    def _need_keys(self) -> np.ndarray:
        if self._keys is None:
            if self.params.iteration_sd > 0 or self._noisy:
                raise ValueError("a noisy network batch needs seeds: call reset(seed) first")
            self._keys = robot_keys(0, self.robots)
        return self._keys

    def draw(self) -> tuple[np.ndarray, np.ndarray]:
        """One step's random numbers — iteration counts (n,), then the noise codes —
        and advance the streams to the next step."""
        keys = self._need_keys()
        c = self._counter
        self._counter += 1
        iters = draw_iterations(keys, 2 * c, self.params)
        if not self._noisy:
            return iters, np.zeros(1, dtype=CODE_DTYPE)
        return iters, stream_codes(keys, 2 * c + 1, iters * self.n_units)

    def _iterations_ahead(self, keys: np.ndarray, c: int) -> np.ndarray:
        """Step ``c``'s iteration counts, from a block of ``ITERATION_BLOCK`` steps drawn at once."""
        block = self._iter_block
        if block is None or not self._iter_first <= c < self._iter_first + block.shape[0]:
            counters = 2 * np.arange(c, c + ITERATION_BLOCK, dtype=np.uint64)
            self._iter_block = block = draw_iterations_calls(keys, counters, self.params)
            self._iter_first = c
        return block[c - self._iter_first]

    def step(self, touch: np.ndarray, eyes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One time step: sensors in, ~100 iterations → (motors (n, 2) in [-1, 1], outputs (n, 4) in [0, 1]).

        ``eyes`` may have more columns than a robot has receptors (``Observation.eyes``
        pads with zeros); each network reads its own first k. The numba path runs the
        fused kernel ``step_edges`` (noise hashed as it is used); the numpy path draws
        the codes and calls ``advance``. Both consume the same numbers in the same order.
        """
        if self.backend == "numpy" or not self._noisy:
            sensors = self._sensors(touch, eyes)
            iters, codes = self.draw()
            return self.advance(sensors, iters, codes)
        touch = np.ascontiguousarray(touch, dtype=float)
        if touch.shape != (self.robots, N_TOUCH):
            raise ValueError(f"touch must have shape ({self.robots}, {N_TOUCH}), got {touch.shape}")
        eyes = self._no_eyes if eyes is None else np.ascontiguousarray(eyes, dtype=float)
        if eyes.ndim != 2 or eyes.shape[0] != self.robots or eyes.shape[1] < self.k_max:
            raise ValueError(f"eyes must have shape ({self.robots}, >= {self.k_max}), got {eyes.shape}")
        keys = self._need_keys()
        c = self._counter
        self._counter += 1
        iters = self._iterations_ahead(keys, c)
        p = self.params
        a = self._arrays
        sent, acc, bias = self._scratch
        outputs = np.empty((self.robots, N_OUTPUTS))
        motors = np.empty((self.robots, 2))
        step_edges(a["ustart"], a["estart"], a["vstart"], a["sensor_col"], touch, eyes, a["e_src"], a["e_dst"],
                   a["v_src"], a["v_dst"], a["out_idx"], iters, keys, np.uint64(2 * c + 1), self._table,
                   p.lower, p.gain, p.veto, self._state, sent, acc, bias, outputs, motors)
        return motors, outputs

    def advance(self, sensors: np.ndarray, iters: np.ndarray, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The deterministic core of ``step``: sensors (n, 6 + k_max) as [touch | eyes],
        the iteration counts (n,) and the noise codes (robot r's start at Σ_{q<r} iters[q]·n_units[q])."""
        p = self.params
        sensors = np.ascontiguousarray(sensors, dtype=float)
        iters = np.ascontiguousarray(iters, dtype=np.int64)
        codes = np.ascontiguousarray(codes, dtype=CODE_DTYPE)
        if sensors.ndim != 2 or sensors.shape[0] != self.robots or sensors.shape[1] < N_TOUCH + self.k_max:
            raise ValueError(f"sensors must have shape ({self.robots}, >= {N_TOUCH + self.k_max}), got {sensors.shape}")
        if iters.shape != (self.robots,):
            raise ValueError(f"iters must have shape ({self.robots},), got {iters.shape}")
        need = int(iters @ self.n_units)
        if self._noisy and codes.size < need:
            raise ValueError(f"need {need} noise codes, got {codes.size}")
        base = np.zeros(self.robots, dtype=np.int64)
        np.cumsum((iters * self.n_units)[:-1], out=base[1:])
        if self.backend == "numba":
            a = self._arrays
            outputs = np.empty((self.robots, N_OUTPUTS))
            sent, acc, bias = self._scratch
            iterate_edges(a["ustart"], a["estart"], a["vstart"], a["sensor_col"], sensors, a["e_src"], a["e_dst"],
                          a["v_src"], a["v_dst"], a["out_idx"], iters, codes, base.astype(np.uint64), self._table,
                          self._noisy, p.lower, p.gain, p.veto, self._state, sent, acc, bias, outputs)
        else:
            a = self._arrays_np
            outputs = iterate_numpy(a["ustart"], a["sensor_col"], sensors, a["e_src"], a["e_dst"], a["v_src"],
                                    a["v_dst"], a["out_idx"], iters, codes, base, self._table, self._noisy,
                                    p.lower, p.gain, p.veto, self._state)
        return motor_signals(outputs), outputs
