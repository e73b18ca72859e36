"""Lazy package namespaces (PEP 562): a package's `__init__` names what it exports and from which submodule, and
the submodule is imported on first use (`import mjilc` and `import mjilc.cli` import no numpy, scipy or MuJoCo;
docs/architecture.md, "Import time")."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def exports(package: str, table: dict[str, str], *, aliases: dict[str, str] | None = None
            ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The `__getattr__` and `__dir__` of `package`: `table` maps an exported name to the submodule (relative to
    `package`, or relative to it with leading dots: "..core"; "" for a submodule named like the name) that defines it; `aliases` maps a former submodule name of
    the package to its full dotted name now (`mjilc.control.loop` -> `mjilc.control.loop`), imported on attribute access."""
    aliases = aliases or {}

    def __getattr__(name: str) -> Any:
        if name in table:
            where = table[name]
            if where == "":  # the name is a submodule
                value: Any = importlib.import_module(f"{package}.{name}")
            else:
                module = importlib.import_module(where if where.startswith(".") else f".{where}", package)
                value = getattr(module, name)
        elif name in aliases:
            value = importlib.import_module(aliases[name])
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        globals_of(package)[name] = value  # the next access is a plain attribute
        return value

    def __dir__() -> list[str]:
        return sorted(set(globals_of(package)) | set(table))

    return __getattr__, __dir__


def globals_of(package: str) -> dict[str, Any]:
    import sys

    return vars(sys.modules[package])


__all__ = ["exports", "globals_of"]
