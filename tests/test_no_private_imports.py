"""No module of mjilc imports another module's private name (`from .x import _y`), and none reads a private
attribute of another mjilc object or module (`x._y` with x not `self` or `cls`): what one module offers another is
public and in its `__all__`. Read from the source with `ast`, module level and in functions. `import ... as
_alias` of a public name is fine (the alias is private to the importer); dunders are exempt, and so are the
private names of the standard library's and third-party modules (`os._exit`), which are not mjilc's to keep."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "mjilc"

# imports of private names still allowed (the six of main before the folders are gone); nothing may be
# added to this list
KNOWN: set[tuple[str, str]] = set()


def _private_imports() -> list[tuple[str, str, int]]:
    out = []
    for path in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("mjilc")):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        out.append((str(path.relative_to(PKG)), a.name, node.lineno))
    return out


def test_no_module_imports_another_modules_private_name():
    found = [(f, n, line) for f, n, line in _private_imports() if (f, n) not in KNOWN]
    assert not found, "private names imported across modules (make them public, in __all__): " + ", ".join(
        f"{f}:{line} {n}" for f, n, line in found)


def _foreign_names(tree: ast.Module) -> set[str]:
    """Names a module binds to the standard library or a third-party package (`import os`, `import numpy as np`,
    `from scipy import linalg`): their private attributes are not mjilc's."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {(a.asname or a.name).split(".")[0] for a in node.names if not a.name.startswith("mjilc")}
        elif isinstance(node, ast.ImportFrom) and not node.level and not (node.module or "").startswith("mjilc"):
            out |= {a.asname or a.name for a in node.names}
    return out


def _private_attributes() -> list[tuple[str, str, int]]:
    out = []
    for path in sorted(PKG.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        foreign = _foreign_names(tree) | {"self", "cls"}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in foreign)):
                out.append((str(path.relative_to(PKG)), ast.unparse(node), node.lineno))
    return out


def test_no_module_reads_a_private_attribute_of_another_object():
    found = _private_attributes()
    assert not found, "private attributes read from outside their class (make them public): " + ", ".join(
        f"{f}:{line} {n}" for f, n, line in found)


def test_the_attribute_check_sees_a_private_read(tmp_path, monkeypatch):
    pkg = tmp_path / "mjilc"
    pkg.mkdir()
    (pkg / "a.py").write_text("import os\nfrom .b import thing\n\n\ndef f(p):\n    os._exit(0)\n"
                              "    return p._x + thing.y._z + self._ok\n")
    monkeypatch.setitem(globals(), "PKG", pkg)
    assert sorted(_private_attributes()) == [("a.py", "p._x", 7), ("a.py", "thing.y._z", 7)]


def test_the_check_sees_a_private_import(tmp_path, monkeypatch):
    # the scan is not vacuous: a module importing a private name is reported
    pkg = tmp_path / "mjilc"
    pkg.mkdir()
    (pkg / "a.py").write_text("from .b import _secret, public\nfrom .c import public as _alias, _hidden as h\n")
    monkeypatch.setitem(globals(), "PKG", pkg)
    assert _private_imports() == [("a.py", "_secret", 1), ("a.py", "_hidden", 2)]
