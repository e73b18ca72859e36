"""The public API's docstrings: numpydoc sections present and every Examples section runs (docs/index.md).

The objects are found from `mjilc.__all__` (plus `mjilc.batch.run_episodes` and `mjilc.reference.paper`), never
from a module path, so the test follows the names wherever their modules live. Each object's examples are
collected by `doctest.DocTestFinder` on the object itself (a class with its own methods) and run with empty
globals: an example imports what it uses.
"""

from __future__ import annotations

import doctest
import inspect
import re

import numpy as np
import pytest

import mjilc
import mjilc.control.batch
import mjilc.control.reference

__all__: list[str] = []


def _public() -> dict[str, object]:
    objs = {f"mjilc.{n}": getattr(mjilc, n) for n in mjilc.__all__
            if not n.startswith("__") and not inspect.ismodule(getattr(mjilc, n))}
    objs["mjilc.batch.run_episodes"] = mjilc.batch.run_episodes
    objs["mjilc.reference.paper"] = mjilc.reference.paper
    return objs


PUBLIC = _public()


def _sections(doc: str) -> set[str]:
    """The numpydoc section headings of `doc`: a title line underlined by dashes of at least its length."""
    lines = doc.splitlines()
    return {a.strip() for a, b in zip(lines, lines[1:])
            if a.strip() and re.fullmatch(r"-{3,}", b.strip()) and len(b.strip()) >= len(a.strip())}


def test_the_list_is_the_public_api():
    # every non-module public name is a class or a function, whose docstring the tests below can check; a
    # public constant or instance would need a check of its own here
    others = {n: type(o).__name__ for n, o in PUBLIC.items() if not (inspect.isclass(o) or inspect.isfunction(o))}
    assert not others, f"public names that are neither a class nor a function: {others}"
    assert {"mjilc.batch.run_episodes", "mjilc.reference.paper"} <= set(PUBLIC)


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_numpydoc_sections(name):
    obj = PUBLIC[name]
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{name} has no docstring"
    found = _sections(doc)
    missing = []
    takes_none = re.search(r"takes no parameters", doc, re.IGNORECASE) is not None
    if "Parameters" not in found and not takes_none:
        missing.append("a Parameters section (or 'Takes no parameters.')")
    if inspect.isfunction(obj) and "Returns" not in found:
        missing.append("a Returns section")
    if "Examples" not in found:
        missing.append("an Examples section")
    lines = doc.splitlines()
    if len(lines) > 1 and lines[1].strip():
        missing.append("a one-line summary followed by a blank line")
    assert not missing, f"{name}'s docstring lacks {', '.join(missing)}"


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_examples_run(name):
    obj = PUBLIC[name]
    # module=False: the object's own docstring and those of its own members, wherever its module lives
    tests = [t for t in doctest.DocTestFinder(recurse=True).find(obj, name, module=False, globs={}) if t.examples]
    assert tests, f"{name} has no runnable example (no '>>>' in its docstring)"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    np_print = np.get_printoptions()
    try:
        for t in tests:
            runner.run(t, out=report.append)
    finally:
        np.set_printoptions(**np_print)  # an example that sets print options leaves no trace
    assert runner.failures == 0, f"{name}: {runner.failures} of {runner.tries} examples failed:\n" + "".join(report)
