"""Write the API reference, one Markdown page per public module, from the code's docstrings.

    python docs/gen_api.py            # (re)write docs/api/*.md and docs/api/index.md
    python docs/gen_api.py --check    # exit 1 if a page is missing or out of date

A public module is every module of the packages ``rig``, ``sim``, ``controller``,
``evolution`` and ``calibration`` with no part of its name starting with ``_``, except the
command modules ``rig.commands.*`` (the CLI: ``docs/cli.md``). A page holds the module's
docstring, then each public class (with its public methods) and function defined in it,
with its signature and docstring; ``__all__`` decides what is public where a module has one.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api"
PACKAGES = ("rig", "controller", "sim", "evolution", "calibration")
EXCLUDED = ("rig.commands",)


def public_modules() -> list[str]:
    """Dotted names of the public modules (module docstring), packages included."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    names = []
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names.append(pkg)
        for info in pkgutil.walk_packages(mod.__path__, prefix=f"{pkg}."):
            parts = info.name.split(".")
            if any(p.startswith("_") for p in parts) or info.name.startswith(EXCLUDED):
                continue
            names.append(info.name)
    return sorted(names)


def public_members(module) -> list[tuple[str, object]]:
    """(name, object) of the classes and functions a module defines and makes public."""
    names = getattr(module, "__all__", None)
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if names is not None:
            if name not in names:
                continue
        elif getattr(obj, "__module__", None) != module.__name__:
            continue
        out.append((name, obj))
    return sorted(out, key=lambda m: _line(m[1]))


def _line(obj) -> int:
    try:
        return inspect.getsourcelines(obj)[1]
    except (OSError, TypeError):
        return 10**9


def _signature(obj, returns: bool = True) -> str:
    """A signature as the source spells it (annotations unquoted, no address-bearing reprs)."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return "(...)"
    parts, star = [], False
    for p in sig.parameters.values():
        if p.kind is p.KEYWORD_ONLY and not star:
            parts.append("*")
            star = True
        text = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name
        star = star or p.kind is p.VAR_POSITIONAL
        if p.annotation is not p.empty:
            text += f": {_annotation(p.annotation)}"
        if p.default is not p.empty:
            text += f" = {_default(p.default)}" if p.annotation is not p.empty else f"={_default(p.default)}"
        parts.append(text)
    out = f"({', '.join(parts)})"
    if returns and sig.return_annotation is not sig.empty and sig.return_annotation not in ("None", None):
        out += f" -> {_annotation(sig.return_annotation)}"
    return out


def _annotation(a) -> str:
    return a if isinstance(a, str) else inspect.formatannotation(a)


def _default(v) -> str:
    text = repr(v)
    if " at 0x" in text or len(text) > 60:
        return f"{type(v).__name__}(...)" if not callable(v) else getattr(v, "__name__", "...")
    return text


def _doc(obj) -> str:
    return inspect.cleandoc(obj.__doc__) if obj.__doc__ else "*(no docstring)*"


def page(name: str) -> str:
    module = importlib.import_module(name)
    lines = [f"# `{name}`", "", _doc(module), ""]
    members = public_members(module)
    if members:
        lines += ["## Contents", ""] + [f"- [`{n}`](#{n.lower()})" for n, _ in members] + [""]
    for n, obj in members:
        where = "" if getattr(obj, "__module__", name) == name else f" (from `{obj.__module__}`)"
        if inspect.isclass(obj):
            lines += [f"## {n}", "", f"```python\nclass {n}{_signature(obj, returns=False)}\n```{where}", "", _doc(obj), ""]
            for m, fn in vars(obj).items():
                if m.startswith("_") or not (inspect.isfunction(fn) or isinstance(fn, (classmethod, staticmethod, property))):
                    continue
                if isinstance(fn, property):
                    lines += [f"- **`{m}`** (property): {_doc(fn.fget).splitlines()[0] if fn.fget.__doc__ else ''}"]
                    continue
                f = fn.__func__ if isinstance(fn, (classmethod, staticmethod)) else fn
                first = inspect.cleandoc(f.__doc__).split("\n\n")[0].replace("\n", " ") if f.__doc__ else ""
                lines += [f"- **`{m}{_signature(f)}`**" + (f": {first}" if first else "")]
            lines += [""]
        else:
            lines += [f"## {n}", "", f"```python\ndef {n}{_signature(obj)}\n```{where}", "", _doc(obj), ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def index(names: list[str]) -> str:
    lines = ["# API reference", "", "One page per public module, written from the docstrings by "
             "`python docs/gen_api.py`. The user guide is [docs/index.md](../index.md); the design "
             "contract, [docs/design.md](../design.md).", ""]
    for name in names:
        first = (importlib.import_module(name).__doc__ or "").strip().split("\n")[0]
        lines.append(f"- [`{name}`]({name}.md): {first}")
    return "\n".join(lines) + "\n"


def pages() -> dict[Path, str]:
    names = public_modules()
    out = {API / f"{n}.md": page(n) for n in names}
    out[API / "index.md"] = index(names)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="report pages that are missing or stale; write nothing")
    a = ap.parse_args()
    want = pages()
    if a.check:
        stale = [p for p, text in want.items() if not p.exists() or p.read_text(encoding="utf-8") != text]
        for p in stale:
            print(f"out of date: {p.relative_to(ROOT)}")
        return 1 if stale else 0
    API.mkdir(parents=True, exist_ok=True)
    for p, text in want.items():
        p.write_text(text, encoding="utf-8")
    extra = sorted(set(API.glob("*.md")) - set(want))
    for p in extra:
        print(f"no such module any more, removed: {p.relative_to(ROOT)}")
        p.unlink()
    print(f"{len(want)} pages in {API.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
