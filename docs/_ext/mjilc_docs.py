"""Sphinx extension of the mjilc site: pages generated from the code at build time.

At ``builder-inited`` it writes, into ``docs/_generated/`` (not committed; docs/index.md links to it):

- ``api.md`` and ``api/<name>.md``: one page per public name of ``mjilc.__all__`` (dunders left out), each an
  autodoc directive, so the API reference follows ``__all__`` as it changes instead of a hand-written list;
- ``schema.md``: the experiment-file schema, ``mjilc.io.schema.schema_markdown()`` under a short preface.

It also lets docstrings keep the code's plain-text maths: ``|x|`` (an absolute value, ``||e||`` a norm) is
escaped before docutils reads it as an RST substitution reference (``escape_bars``), so ``help()`` and the site
show the same formula.

The functions are importable without Sphinx, so tests/test_docs_site.py checks the pages without building.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import mjilc
from mjilc.io.schema import schema_markdown

__all__ = ["GENERATED", "api_index", "api_page", "escape_bars", "escape_docstring", "generate", "public_names", "schema_page", "setup"]

GENERATED = Path(__file__).resolve().parents[1] / "_generated"


def public_names() -> list[str]:
    """The public API: ``mjilc.__all__`` without dunders (``__version__``), sorted case-insensitively."""
    return sorted((n for n in mjilc.__all__ if not n.startswith("__")), key=str.lower)


def api_page(name: str) -> str:
    """The MyST source of the page of ``mjilc.<name>``: a module, a class (with its members) or a function."""
    obj = getattr(mjilc, name)
    if inspect.ismodule(obj):
        kind, directive = "module", f".. automodule:: {obj.__name__}\n   :members:\n"
    elif inspect.isclass(obj):
        kind, directive = "class", f".. autoclass:: mjilc.{name}\n   :members:\n"
    else:
        kind, directive = "function", f".. autofunction:: mjilc.{name}\n"
    where = f"`{obj.__name__}`" if inspect.ismodule(obj) else f"defined in `{getattr(obj, '__module__', '?')}`"
    return f"# `mjilc.{name}`\n\n*{kind}*, {where}\n\n```{{eval-rst}}\n{directive}```\n"


def api_index(names: list[str]) -> str:
    """The API reference's front page: what it covers and a toctree of every name's page."""
    return "\n".join([
        "# API reference", "",
        "The public names of `mjilc` (its `__all__`), one page each, generated at build time from their",
        "docstrings (numpydoc). Everything else is reached through these: a module's page documents that",
        "module's own `__all__`. The tutorials are in [Python API](../python-api.md).", "",
        "```{toctree}", ":maxdepth: 1", "", *(f"api/{n}" for n in names), "```", ""])


def schema_page() -> str:
    """The experiment-file schema page: ``mjilc.io.schema.schema_markdown()`` under a preface."""
    return ("# Experiment-file schema\n\n"
            "Generated at build time from `mjilc.io.schema.SCHEMA` (the same text as `python -m mjilc.io.config`): every key\n"
            "of an experiment file, its type, default, unit and meaning. A file is validated against it before\n"
            "anything runs; [Experiments from files](../experiments.md) says how a file is run.\n\n"
            + schema_markdown())


# spans in which a bar is not RST markup and must stay as written: ``literal``, :role:`text`, `interpreted`
_VERBATIM = re.compile(r"``.+?``|:[\w:.+-]+:`[^`]+`|`[^`]+`_{0,2}")


def escape_bars(line: str) -> str:
    """``line`` with every ``|`` outside literal and interpreted spans escaped (``\\|``), so that ``|u|`` and
    ``||e||`` print as written instead of being RST substitution references."""
    out, pos = [], 0
    for m in _VERBATIM.finditer(line):
        out += [line[pos:m.start()].replace("|", "\\|"), m.group(0)]
        pos = m.end()
    out.append(line[pos:].replace("|", "\\|"))
    return "".join(out)


def escape_docstring(lines: list[str]) -> list[str]:
    """``escape_bars`` on every line of a docstring except those of literal blocks (after a line ending in
    ``::``, while indented deeper) and doctest blocks (from ``>>>`` to the next blank line), shown verbatim."""
    out: list[str] = []
    literal_indent: int | None = None  # indentation of the line that opened a literal block
    doctest = False
    for ln in lines:
        indent = len(ln) - len(ln.lstrip())
        if literal_indent is not None and ln.strip() and indent <= literal_indent:
            literal_indent = None
        doctest = (doctest and bool(ln.strip())) or ln.lstrip().startswith(">>>")
        out.append(ln if literal_indent is not None or doctest else escape_bars(ln))
        if literal_indent is None and ln.rstrip().endswith("::"):
            literal_indent = indent
    return out


def _escape_docstring(_app, _what, _name, _obj, _options, lines: list[str]) -> None:
    lines[:] = escape_docstring(lines)


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:  # unchanged: keeps its mtime, no rebuild
        path.write_text(text, encoding="utf-8")


def generate(_app: object = None, *, out: Path = GENERATED) -> list[Path]:
    """Write the generated pages into ``out`` and remove pages of names no longer public; return the pages."""
    names = public_names()
    pages = {out / "api" / f"{n}.md": api_page(n) for n in names}
    pages[out / "api.md"] = api_index(names)
    pages[out / "schema.md"] = schema_page()
    for path, text in pages.items():
        _write(path, text)
    for stale in (out / "api").glob("*.md"):
        if stale not in pages:
            stale.unlink()
    return sorted(pages)


def setup(app):  # noqa: ANN001, ANN201 (Sphinx's extension entry point)
    app.connect("builder-inited", generate)
    app.connect("autodoc-process-docstring", _escape_docstring, priority=600)  # after numpydoc's (500)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
