"""The package's import graph has no cycle: every `import` inside mjilc (module level or in a function, since a
lazy import still makes two modules depend on each other) is read from the source with `ast`."""

from __future__ import annotations

import ast
from pathlib import Path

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
    assert "mjilc.loop" in g["mjilc.driver"] and "mjilc.approach" in g["mjilc.driver"]


def test_no_import_cycle_inside_mjilc():
    # a package's __init__ re-exports its modules, so edges into a package name are ignored for cycles that
    # run through the package itself (importing mjilc.plants.x imports mjilc.plants first, by Python's rules)
    graph = {m: {d for d in deps if not m.startswith(d + ".") and d != "mjilc"} for m, deps in _graph().items()}
    cycle = _find_cycle(graph)
    assert cycle is None, " -> ".join(cycle)


def test_every_module_declares_its_public_names():
    missing = [str(p.relative_to(PKG.parent)) for p in PKG.rglob("*.py")
               if not any(isinstance(n, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in n.targets)
                          for n in ast.parse(p.read_text()).body)]
    assert not missing, f"no __all__ in {missing}"
