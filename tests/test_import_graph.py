"""The package's import graph has no cycle and keeps its layers: every `import` inside mjilc (module level or in
a function, since a lazy import still makes two modules depend on each other) is read from the source with `ast`.

The layers, bottom up (docs/architecture.md, "Layers"); every edge stays in its layer or goes down:

| layer | modules |
|---|---|
| 0 base | `mjilc.errors`, `mjilc.core`, `mjilc.startup`, `mjilc.plugin`, `mjilc.sanity`, `mjilc._lazy`, `mjilc._aliases` |
| 1 model | `mjilc.model.*` |
| 2 plants | `mjilc.plants.*` |
| 3 control | `mjilc.control.*` |
| 4 analysis | `mjilc.analysis.*` |
| 5 learning | `mjilc.learning.*` |
| 6 io | `mjilc.io.*` |
| 7 servo, experiments | `mjilc.servo.*`, `mjilc.experiments.*` |
| 8 cli | `mjilc.cli`, `mjilc` (the package's namespace, which names everything lazily) |
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "mjilc"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - node.level + 1]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            for t in targets:
                if t in modules and t != name and not name.startswith(t + "."):
                    graph[name].add(t)
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                found = visit(d)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_graph_is_read():
    g = _graph()
    assert "mjilc.control.loop" in g["mjilc.learning.driver"] and "mjilc.learning.approach" in g["mjilc.learning.driver"]


def test_no_import_cycle_inside_mjilc():
    # a package's __init__ re-exports its modules, so edges into a package name are ignored for cycles that
    # run through the package itself (importing mjilc.plants.x imports mjilc.plants first, by Python's rules)
    graph = {m: {d for d in deps if not m.startswith(d + ".") and d != "mjilc"} for m, deps in _graph().items()}
    cycle = _find_cycle(graph)
    assert cycle is None, " -> ".join(cycle)


LAYERS = {"model": 1, "plants": 2, "control": 3, "analysis": 4, "learning": 5, "io": 6, "servo": 7, "experiments": 7}
BASE = {"mjilc.errors", "mjilc.core", "mjilc.startup", "mjilc.plugin", "mjilc.sanity", "mjilc._lazy", "mjilc._aliases"}
TOP = {"mjilc", "mjilc.cli"}
# Edges that go up, each with its reason; nothing may be added without one.
UPWARD = {
    # `build` reads every experiment file; the servo's twin (docs/servo.md) is a kind of file whose reading lives
    # with the servo (its tables, its plant): a lazy import inside `build`, the one call from io up to the servo
    ("mjilc.io.config", "mjilc.servo.experiment"),
}


def layer(module: str) -> int:
    """The layer of a module of mjilc (table above); a module outside every layer fails the test."""
    if module in BASE:
        return 0
    if module in TOP:
        return 8
    return LAYERS[module.split(".")[1]]


def test_every_module_has_a_layer():
    unplaced = []
    for m in _graph():
        try:
            layer(m)
        except (KeyError, IndexError):
            unplaced.append(m)
    assert not unplaced, f"modules in no layer (add their folder to LAYERS and docs/architecture.md): {unplaced}"


def test_every_import_stays_in_its_layer_or_goes_down():
    up = sorted((m, d) for m, deps in _graph().items() for d in deps
                if layer(d) > layer(m) and (m, d) not in UPWARD)
    assert not up, "imports that go up a layer: " + ", ".join(f"{m} ({layer(m)}) -> {d} ({layer(d)})" for m, d in up)


def test_the_upward_allow_list_is_used():
    # an allowed edge that no longer exists is removed from the list, so the list stays the truth
    g = _graph()
    assert all(d in g[m] for m, d in UPWARD), [e for e in UPWARD if e[1] not in g[e[0]]]


def test_the_layer_rule_sees_an_upward_edge(monkeypatch):
    # not vacuous: a model module importing the control layer is reported
    g = {"mjilc.model.robot": {"mjilc.control.loop"}, "mjilc.control.loop": set()}
    monkeypatch.setitem(globals(), "_graph", lambda: g)
    with pytest.raises(AssertionError, match="mjilc.model.robot"):
        test_every_import_stays_in_its_layer_or_goes_down()


def test_every_module_declares_its_public_names():
    missing = [str(p.relative_to(PKG.parent)) for p in PKG.rglob("*.py")
               if not any(isinstance(n, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in n.targets)
                          for n in ast.parse(p.read_text()).body)]
    assert not missing, f"no __all__ in {missing}"
