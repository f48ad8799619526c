"""The package's layers, checked statically on every run: no import cycle anywhere in explorer/, and
each layer imports only the layers below it (README, Layout). Lazy imports inside functions count too."""

import ast
from pathlib import Path

from tests.support import ROOT

PKG = ROOT / "explorer"
# Lowest first. A module may import its own layer and any layer before it in this list.
LAYERS = ["errors", "jit", "memo", "osim", "paths", "dynamics", "analyses", "trials", "figures", "teaching",
          "app", "cli"]
RANK = {name: i for i, name in enumerate(LAYERS)} | {"jit": 0, "memo": 0, "files": 0}  # errors, jit, memo, files: the floor


def module_name(path: Path) -> str:
    return ".".join(("explorer", *path.relative_to(PKG).with_suffix("").parts)).removesuffix(".__init__")


def imports_of(path: Path, name: str) -> set[str]:
    """explorer modules this one imports (relative imports resolved, `from x import y` as x.y where y is a module)."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {t for t in out if t == "explorer" or t.startswith("explorer.")}


def graph() -> dict[str, set[str]]:
    mods = {module_name(p): p for p in PKG.rglob("*.py")}
    known = set(mods)
    return {name: {t for t in imports_of(p, name) if t in known and t != name} for name, p in mods.items()}


def layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else None  # None: the package itself (explorer/__init__.py)


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(g.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(g):
        if n not in state and (c := visit(n)):
            return c
    return None


def violations(g: dict[str, set[str]]) -> list[str]:
    """Each import of a higher layer. The package itself (explorer/__init__.py, the public API) ranks as
    the highest layer it imports: a layer above that may use `import explorer`."""
    facade = max((RANK[layer(t)] for t in g.get("explorer", ()) if layer(t) in RANK), default=0)
    rank = lambda n: facade if layer(n) is None else RANK.get(layer(n), len(LAYERS))  # noqa: E731
    return [f"{n} ({layer(n)}) imports {t} ({layer(t) or 'the package facade'})"
            for n, ts in sorted(g.items()) if layer(n) not in (None, "__main__")
            for t in sorted(ts) if layer(t) != "__main__" and rank(t) > rank(n)]


def test_no_import_cycle():
    assert find_cycle(graph()) is None


def test_the_cycle_finder_finds_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_every_module_is_in_a_known_layer():
    unknown = sorted(n for n in graph() if layer(n) not in RANK and layer(n) not in (None, "__main__"))
    assert unknown == []


def test_lower_layers_never_import_higher_ones():
    assert violations(graph()) == []


def test_an_upward_import_is_found():
    g = {"explorer": {"explorer.dynamics.evaluation"}, "explorer.paths.kinematics": {"explorer.dynamics.planar"},
         "explorer.osim.model": {"explorer"}, "explorer.analyses.groups": {"explorer"},
         "explorer.dynamics.planar": {"explorer.paths.kinematics"}}
    assert violations(g) == [
        "explorer.osim.model (osim) imports explorer (the package facade)",
        "explorer.paths.kinematics (paths) imports explorer.dynamics.planar (dynamics)"]


def test_the_core_never_imports_viser_or_the_gui():
    core = [p for p in PKG.rglob("*.py") if layer(module_name(p)) not in ("app", "cli", None, "__main__")]
    for p in core:
        text = p.read_text()
        assert "import viser" not in text and "from viser" not in text, p


def test_the_top_level_stays_small():
    top = sorted(p.name for p in PKG.glob("*.py"))
    assert len(top) <= 10, top


def test_modules_stay_short():
    long = sorted((str(p.relative_to(ROOT)), n) for p in PKG.rglob("*.py")
                  if (n := len(p.read_text().splitlines())) > 320)
    assert long == []
