"""Hypothesis strategies for malformed input: one damage applied to a sound value.

Every strategy here builds something invalid by construction (a field set to a value its
loader must refuse, a required key dropped, a table of the wrong type, nesting thousands
deep, bytes that are not the format), so "accepted" is always a finding. Damage that may
leave a valid file (a cut at a random byte) is drawn by the tests themselves, which then
allow either outcome but still forbid tracebacks, hangs and changed files.
"""

from __future__ import annotations

import copy
import math

from hypothesis import strategies as st

NAN, INF = math.nan, math.inf
WRONG_TYPES = st.sampled_from(["0.5", True, [1.0], {"a": 1}, [], "", [[1, 2]]])
NON_FINITE = st.sampled_from([NAN, INF, -INF, 10**400, -(10**400)])


def bad_number(*ranges) -> st.SearchStrategy:
    """A wrong type, a non-finite or enormous number, or one in the given bad ranges ((lo, hi) floats)."""
    parts = [WRONG_TYPES, NON_FINITE]
    for lo, hi in ranges:
        parts.append(st.floats(lo, hi, allow_nan=False, allow_infinity=False))
    return st.one_of(*parts)


def bad_int(*ranges) -> st.SearchStrategy:
    parts = [WRONG_TYPES, st.sampled_from([1.5, NAN, 2**64, -(2**64), 10**400])]
    for lo, hi in ranges:
        parts.append(st.integers(lo, hi))
    return st.one_of(*parts)


def damaged(base: dict, bad: dict[str, st.SearchStrategy], extra_keys: bool = True) -> st.SearchStrategy:
    """``base`` with one path (``"a.b"``, ``"objects.2.x"``) of ``bad`` set to one of its bad values,
    or (with ``extra_keys``) one unknown key added, or one required path dropped."""

    def setter(path, value):
        d = copy.deepcopy(base)
        *head, last = path.split(".")
        t = d
        for k in head:
            t = t[int(k)] if isinstance(t, list) else t[k]
        if value is _DROP:
            del t[int(last) if isinstance(t, list) else last]
        else:
            t[int(last) if isinstance(t, list) else last] = value
        return d

    options = [st.tuples(st.just(p), s).map(lambda pv: setter(*pv)) for p, s in bad.items()]
    if extra_keys:
        paths = [""] + sorted({p.rsplit(".", 1)[0] for p in bad if "." in p})
        options.append(st.tuples(st.sampled_from(paths), st.sampled_from(["colour", "x_", "Radius", "\u00e9"]))
                       .map(lambda pk: _add_key(base, *pk)))
    return st.one_of(*options)


class _Drop:
    def __repr__(self) -> str:
        return "<dropped>"


_DROP = _Drop()
DROP = st.just(_DROP)


def _add_key(base: dict, path: str, key: str) -> dict:
    d = copy.deepcopy(base)
    t = d
    for k in filter(None, path.split(".")):
        t = t[int(k)] if isinstance(t, list) else t[k]
    if isinstance(t, dict):
        t[key] = 1
    else:
        d[key] = 1
    return d


def deep_json(n: int, kind: str) -> str:
    return ("[" * n + "]" * n) if kind == "list" else ('{"a":' * n + "1" + "}" * n)


DEEP = st.tuples(st.integers(40, 20000), st.sampled_from(["list", "dict"]))


def deep_toml(n: int, kind: str) -> str:
    if kind == "list":
        return "x = " + "[" * n + "]" * n + "\n"
    if kind == "dict":
        return "x = " + "{a = " * n + "1" + "}" * n + "\n"
    return "[" + ".".join(["a"] * n) + "]\n"


DEEP_TOML = st.tuples(st.integers(40, 20000), st.sampled_from(["list", "dict", "dotted"]))
JUNK = st.binary(min_size=0, max_size=300)
