"""The GUI's structure, checked statically: imports flow one way, modules stay small, panels stay apart."""

from pathlib import Path

import pytest

from tests import test_layers as layers
from tests.support import ROOT

APP = ROOT / "explorer" / "app"
MAX_LINES = 320


def modules():
    return {p: ".".join(("explorer", "app", *p.relative_to(APP).with_suffix("").parts)).removesuffix(".__init__")
            for p in APP.rglob("*.py")}


def imports_of(path: Path, name: str) -> set[str]:
    """explorer.app modules this one imports (relative imports resolved: tests/test_layers.py's reading)."""
    return {t for t in layers.imports_of(path, name) if t.startswith("explorer.app")}


def graph():
    mods = modules()
    known = set(mods.values())
    return {name: {t for t in imports_of(p, name) if t in known and t != name} for p, name in mods.items()}


def test_no_import_cycle():
    g = graph()
    state = {}

    def visit(n, stack):
        state[n] = "open"
        for m in g[n]:
            if state.get(m) == "open":
                pytest.fail("import cycle: " + " -> ".join(stack[stack.index(m):] + [m]))
            if m not in state:
                visit(m, stack + [m])
        state[n] = "done"

    for n in g:
        if n not in state:
            visit(n, [n])


def test_the_check_finds_a_cycle(tmp_path, monkeypatch):
    """The cycle check itself can fail: two modules importing each other are caught."""
    (tmp_path / "a.py").write_text("from . import b\n")
    (tmp_path / "b.py").write_text("from .a import x\n")
    import sys

    monkeypatch.setattr(sys.modules[__name__], "APP", tmp_path)
    with pytest.raises(pytest.fail.Exception, match="import cycle"):
        test_no_import_cycle()


def test_modules_are_small():
    big = {p.name: n for p in APP.rglob("*.py") if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, big


def test_panels_do_not_import_each_other_or_the_builder():
    for p, name in modules().items():
        if ".panels." not in name:
            continue
        bad = {t for t in imports_of(p, name) if t.startswith("explorer.app.panels") or t == "explorer.app.tab"
               or t == "explorer.app.server"}
        assert not bad, f"{name} imports {bad}"


def test_the_state_has_no_viser_and_only_it_evaluates():
    """explorer.evaluate is called from the state alone (and the core's own recipes); viser stays out of it."""
    for p, name in modules().items():
        text = p.read_text()
        if name == "explorer.app.state":
            assert "import viser" not in text and "from viser" not in text
        # the cache: the shared, read-only grid of every tab; uploads: a child process refuses an uploaded model
        # that does not evaluate at the paper's seated posture, before any tab holds it; updates: the update threads
        # evaluate the postures the waiting tabs' states want in one call, and hand each state its own
        elif name not in ("explorer.app.cache", "explorer.app.uploads", "explorer.app.updates"):
            assert "explorer.evaluate(" not in text and "evaluate(" not in text.replace("evaluate_many(", ""), name
