"""The package's modules import only downward: no import cycles, and the layers hold.

Reference: the import statements themselves, read with :mod:`ast` (module level *and*
function level, where cycles hide), resolved to files of this repository.  The test
fails if any two modules of ``wetgran``, ``validation`` or the app (``app/wgdash``, the
package ``wgdash``, and its entry point ``app/app.py``) reach each other through their
imports, e.g. if ``wetgran/bridges.py`` imported ``wetgran.limits`` again inside a function;
if ``wetgran`` imports the studies or the app; or if the app imports more of ``wetgran``
than its public API (:data:`APP_MAY_IMPORT`) or anything of ``validation``.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: package -> the folder that holds it (module names are relative to that folder)
PACKAGES = {"wetgran": ROOT, "validation": ROOT, "wgdash": ROOT / "app"}
#: single-file modules outside the packages: name -> file
SCRIPTS = {"app_entry": ROOT / "app" / "app.py"}
#: the modules of wetgran that the app may import: the package's public API (``import
#: wetgran as wg``), the MD engine's package, the reproduction table and the tolerances
APP_MAY_IMPORT = {"wetgran", "wetgran.md", "wetgran.reproduce", "wetgran.tolerances"}


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg, base in PACKAGES.items():
        for f in sorted((base / pkg).rglob("*.py")):
            parts = list(f.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = f
    mods.update(SCRIPTS)
    return mods


def _resolve(name: str, mods) -> str | None:
    """The module of this repository that ``import name`` executes last (None if foreign)."""
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def import_graph() -> dict[str, set[str]]:
    """module -> modules it imports (explicitly; implicit parent-package imports left out)."""
    mods = _modules()
    graph = {}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = mod if is_pkg else mod.rpartition(".")[0]
        out = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module
                # "from pkg import sub" imports the submodule pkg.sub when it is one
                targets = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in mods else stem for a in node.names]
            for t in targets:
                r = _resolve(t, mods)
                if r is not None and r != mod:
                    out.add(r)
        graph[mod] = out
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def test_graph_sees_the_imports():
    # the reader must see what is there, or an empty graph would pass: known edges
    g = import_graph()
    assert "wetgran.bridge_geometry" in g["wetgran.limits"] and "wetgran.limits" in g["wetgran.bridges"]
    assert "validation.studies" in g["validation.cost"] and "validation.studies" in g["validation.run_all"]
    assert "wetgran.md.simulation" in g["wetgran.md"]


def test_detector_finds_a_planted_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(g) == [["a", "b", "c"]]


def test_graph_sees_the_app():
    g = import_graph()
    assert "wgdash.measure" in g["wgdash.measurepanel"] and "wgdash.simparams" in g["wgdash.live"]
    assert "wetgran" in g["wgdash.dashboard"] and "wetgran.md" in g["wgdash.live"]
    assert "wgdash" in g["app_entry"]


def test_layers():
    g = import_graph()
    bad = []
    for mod, targets in sorted(g.items()):
        top = mod.split(".")[0]
        for t in sorted(targets):
            if top == "wetgran" and not t.startswith("wetgran"):
                bad.append(f"{mod} -> {t} (the library imports neither the studies nor the app)")
            if top in ("wgdash", "app_entry"):
                if t.startswith("validation"):
                    bad.append(f"{mod} -> {t} (the app reads the studies' tables, not their code)")
                elif t.startswith("wetgran") and t not in APP_MAY_IMPORT:
                    bad.append(f"{mod} -> {t} (the app imports only wetgran's public API: {sorted(APP_MAY_IMPORT)})")
    assert bad == [], "\n".join(bad)


def test_no_import_cycles():
    cycles = find_cycles(import_graph())
    # package __init__ files re-export their submodules; a submodule importing a sibling
    # through the package name would show up here as well
    assert cycles == [], f"modules importing each other: {cycles}"
