"""The docs: a reference page for every public module, listing what it offers; links that
resolve; docstrings that cite the design contract where it is (docs/design.md)."""

import importlib
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
REGENERATE = "run `python docs/gen_api.py` to (re)write the API pages"


def _generator():
    spec = importlib.util.spec_from_file_location("gen_api", DOCS / "gen_api.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_public_module_has_its_page_naming_each_public_class_and_function():
    gen = _generator()
    names = gen.public_modules()
    assert {"rig.interface", "sim.rig", "evolution.env", "controller.batch", "calibration.mirror"} <= set(names)
    assert not any(n.startswith("rig.commands") for n in names)
    index = (DOCS / "api" / "index.md").read_text(encoding="utf-8")
    for name in names:
        page = DOCS / "api" / f"{name}.md"
        assert page.exists(), f"{name} has no page: {REGENERATE}"
        text = page.read_text(encoding="utf-8")
        assert text.startswith(f"# `{name}`\n"), page
        for member, _ in gen.public_members(importlib.import_module(name)):
            assert f"## {member}\n" in text, f"{page.name} lacks {member}: {REGENERATE}"
        assert f"({name}.md)" in index, f"the API index lacks {name}: {REGENERATE}"


def test_the_guide_links_resolve_and_cover_every_part():
    pages = sorted(DOCS.glob("*.md"))
    names = {p.name for p in pages}
    assert {"index.md", "design.md", "simrig.md", "genotypes.md", "tasks.md", "evolution.md", "episodes.md",
            "gym.md", "gantry.md", "cli.md"} <= names
    for p in pages:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", p.read_text(encoding="utf-8")):
            assert (p.parent / target).exists(), f"{p.name} links to {target}, which does not exist"
    guide = (DOCS / "index.md").read_text(encoding="utf-8")
    for p in pages:
        assert p.name == "index.md" or f"({p.name})" in guide, f"the guide's index does not link {p.name}"


def test_docstrings_cite_the_design_contract_at_docs_design_md():
    cited = []
    for pkg in ("rig", "sim", "controller", "evolution", "calibration"):
        for f in (ROOT / pkg).rglob("*.py"):
            text = f.read_text(encoding="utf-8")
            assert not re.search(r"(?<!docs/)DESIGN\.md", text), f"{f} cites DESIGN.md; it is docs/design.md"
            cited += ["docs/design.md" in text]
    assert any(cited) and (DOCS / "design.md").exists()
