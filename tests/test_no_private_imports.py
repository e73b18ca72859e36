"""No module of mjilc imports another module's private name (`from .x import _y`): what one module offers
another is public and in its `__all__`. Read from the source with `ast`, module level and in functions.
`import ... as _alias` of a public name is fine (the alias is private to the importer)."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "mjilc"

# imports of private names still on main when this test was written, each in a module of the model and control
# layers (to go with the refactor of those layers); nothing may be added to this list
KNOWN = {("config.py", "_A"), ("config.py", "_show"), ("config.py", "_suggest"), ("config.py", "_table"),
         ("arm_control.py", "_quintic"), ("batch.py", "_g_h")}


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


def test_the_check_sees_a_private_import(tmp_path, monkeypatch):
    # the scan is not vacuous: a module importing a private name is reported
    pkg = tmp_path / "mjilc"
    pkg.mkdir()
    (pkg / "a.py").write_text("from .b import _secret, public\nfrom .c import public as _alias, _hidden as h\n")
    monkeypatch.setitem(globals(), "PKG", pkg)
    assert _private_imports() == [("a.py", "_secret", 1), ("a.py", "_hidden", 2)]
