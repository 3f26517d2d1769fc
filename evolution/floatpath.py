"""The floating-point path a process computes on, kept with each checkpoint.

The same seed gives the same run only on the same path (README, "Same seed, same run"). numpy
picks the SIMD code of its ``sin``, ``cos``, ``exp`` and other loops by the CPU's instruction
set at import, and the last bit of a result can differ between those code paths; the sim and
the networks call them every step, so one changed bit can change a selection, after which a run
goes its own way. Measured here: the gantry succession's to-level runs (24 stage runs),
made on an AVX2 machine and made again on an AVX-512 one with the same command, came back the
same in 1 seed of 8, with digit-level differences that changed no selection in 4, and as
another lineage in 3; made again on the AVX-512 machine with numpy's AVX-512 loops turned off
(``NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"``), all 24 came back the same in
every column but the wall time (README, "Same seed, same run").

``float_path()`` names the path: numpy's version and the SIMD targets its loops dispatch to in
this process (after ``NPY_DISABLE_CPU_FEATURES``), and numba's version. ``Evolution`` stores it
in every checkpoint and, on resume, warns when the stored path differs from this process's
(``differences``): the run goes on, as valid as before, but may no longer be the one its seed
gave there. A checkpoint written before this was kept has no path and is not compared.
"""

from __future__ import annotations

import platform
from typing import Any

DISABLE_ENV = "NPY_DISABLE_CPU_FEATURES"


def numpy_simd() -> list[str] | None:
    """The SIMD targets numpy's loops dispatch to in this process, in numpy's order; None
    where this numpy does not say (its dispatch tables are not public API)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:
        return None
    return [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]


def float_path() -> dict[str, Any]:
    """This process's floating-point path: ``numpy``, ``numpy_simd``, ``numba`` (None if not
    installed) and ``machine`` (``platform.machine()``)."""
    import numpy as np
    try:
        import numba
        nb = numba.__version__
    except ImportError:
        nb = None
    return {"numpy": np.__version__, "numpy_simd": numpy_simd(), "numba": nb, "machine": platform.machine()}


def differences(stored: Any, current: dict[str, Any]) -> list[str]:
    """What differs between a stored path and ``current``, one ``key stored -> current`` each;
    nothing for a checkpoint without a path (or one that is not a dict)."""
    if not isinstance(stored, dict):
        return []
    return [f"{k} {stored.get(k)!r} -> {v!r}" for k, v in current.items() if stored.get(k) != v]
