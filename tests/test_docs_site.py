"""The documentation site (docs/install.md): every public name has a page, every page is a chapter, the schema page
is the schema, the gallery shows every example, the README is a front door that links into the site, and the site
builds with warnings as errors when Sphinx is installed (skipped otherwise)."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

import mjilc
from mjilc.io.schema import SCHEMA, schema_markdown

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
import mjilc_docs  # noqa: E402  (docs/_ext/mjilc_docs.py: the generator the build runs)

__all__: list[str] = []


def _toctree_entries(text: str) -> list[str]:
    entries = []
    for body in re.findall(r"```\{toctree\}\n(.*?)```", text, flags=re.S):
        entries += [ln.strip() for ln in body.splitlines() if ln.strip() and not ln.startswith(":")]
    return entries


def _links(text: str) -> list[str]:
    """Relative link and image targets of a Markdown text outside fenced blocks (no URLs, no anchors alone)."""
    prose = re.sub(r"```.*?```", "", text, flags=re.S)
    return [t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", prose)
            if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


def test_every_public_name_has_a_page(tmp_path):
    pages = mjilc_docs.generate(out=tmp_path)
    names = [n for n in mjilc.__all__ if not n.startswith("__")]
    assert len(names) >= 20  # the public API as exported today; an empty list would make this vacuous
    index = (tmp_path / "api.md").read_text(encoding="utf-8")
    assert sorted(_toctree_entries(index)) == sorted(f"api/{n}" for n in names)
    for n in names:
        page = tmp_path / "api" / f"{n}.md"
        assert page in pages, n
        text = page.read_text(encoding="utf-8")
        obj = getattr(mjilc, n)
        target = obj.__name__ if isinstance(obj, type(mjilc)) else f"mjilc.{n}"
        assert re.search(rf"^\.\. auto(module|class|function):: {re.escape(target)}$", text, flags=re.M), (n, text)
    # a name that leaves __all__ loses its page on the next build
    (tmp_path / "api" / "Gone.md").write_text("# gone\n")
    mjilc_docs.generate(out=tmp_path)
    assert not (tmp_path / "api" / "Gone.md").exists()


def test_schema_page_is_the_schema():
    # was the README's schema section and its test: the page is generated at build time, so it cannot go stale;
    # this holds that it carries the whole schema, every key of every table
    page = mjilc_docs.schema_page()
    assert schema_markdown() in page
    keys = [key for table in SCHEMA.values() for key in (table if isinstance(table, dict) else {})]
    assert len(keys) > 50
    for key in keys:
        assert f"| `{key}` |" in page, key


def test_escape_bars_prints_the_formula_as_written():
    docutils_core = pytest.importorskip("docutils.core")
    from docutils.writers.html5_polyglot import Writer
    cases = ["stuck while |u| <= f_c", "argmin ||Y - Phi theta||_V^2 + ||theta||_W1^2", "|Q||1 - L T_u| < 1"]
    for text in cases:
        escaped = mjilc_docs.escape_bars(text)
        assert escaped.count("\\|") == text.count("|")
        html = docutils_core.publish_parts(escaped, writer=Writer(),
                                           settings_overrides={"report_level": 1, "halt_level": 2})["body"]
        # docutils reads the escaped text back as the original, with no substitution reference and no message
        assert text.replace("<", "&lt;").replace(">", "&gt;") in html and "system-message" not in html, html
    # literal and interpreted spans, literal blocks and doctests are left alone
    assert mjilc_docs.escape_bars("``a|b`` and :math:`|x|` and `c|d`") == "``a|b`` and :math:`|x|` and `c|d`"
    assert mjilc_docs.escape_docstring(["Shown::", "", "    |y| = 1", "|z|", ">>> 1 | 2", "3", "", "|w|"]) == [
        "Shown::", "", "    |y| = 1", "\\|z\\|", ">>> 1 | 2", "3", "", "\\|w\\|"]


def test_every_page_is_a_chapter_and_every_chapter_a_page():
    entries = _toctree_entries((DOCS / "index.md").read_text(encoding="utf-8"))
    pages = sorted(p.stem for p in DOCS.glob("*.md") if p.stem != "index")
    missing = sorted(set(pages) - set(entries))
    assert not missing, f"docs pages in no toctree of docs/index.md (add them): {missing}"
    assert len(entries) == len(set(entries)), "a page is listed twice"
    for e in entries:
        assert e.startswith("_generated/") or (DOCS / f"{e}.md").is_file(), e


@pytest.mark.parametrize("page", sorted(p.name for p in DOCS.glob("*.md")))
def test_links_of_a_page_resolve(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    for target in _links(text):
        if target.startswith("_generated/"):
            assert target in ("_generated/api.md", "_generated/schema.md"), target
        else:
            assert (DOCS / target).exists(), f"docs/{page} links {target}, which does not exist"


def test_gallery_shows_every_example_with_its_command_and_figure():
    text = (DOCS / "gallery.md").read_text(encoding="utf-8")
    examples = sorted(p.name for p in (ROOT / "examples").iterdir() if p.suffix in (".toml", ".py"))
    assert len(examples) >= 15
    sections = re.split(r"^## ", text, flags=re.M)[1:]
    by_example = {}
    for s in sections:
        names = re.findall(r"`examples/([\w.-]+)`", s.splitlines()[0])
        for n in names:
            by_example[n] = s
    assert sorted(by_example) == examples, sorted(set(examples) ^ set(by_example))
    for name, s in by_example.items():
        commands = [ln for lang, body in re.findall(r"```(\w*)\n(.*?)```", s, flags=re.S)
                    for ln in body.splitlines() if re.match(r"(mjilc|python) ", ln)]
        # a Python file is a plug-in, run through the experiment file of its section
        runs = [c for c in commands if f"examples/{name}" in c or (name.endswith(".py") and "examples/" in c)]
        assert runs, f"{name}: no command that runs it"
        if name.endswith(".toml"):
            figures = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", s)
            assert figures, f"{name}: no figure"
            for f in figures:
                assert (DOCS / f).is_file(), f"{name}: {f} missing"


def test_readme_is_a_front_door():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    quick = text[text.index("## Quick start"):]
    block = re.search(r"```\n(.*?)```", quick, flags=re.S).group(1)
    assert block.strip().splitlines() == ["pip install . && mjilc paper", "pip install '.[test]' && python -m pytest"]
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert figures and all((ROOT / f).is_file() for f in figures), figures
    links = [t for t in _links(text) if not t.endswith(".png")]
    assert len([t for t in links if t.startswith("docs/")]) >= 15  # links into the site
    for t in links:
        assert (ROOT / t).exists(), t
    # the one command that builds the site, as docs/install.md and .ci/run say
    command = "sphinx-build -W -b html docs docs/_build/html"
    assert command in text and command in (DOCS / "install.md").read_text(encoding="utf-8")
    assert "sphinx-build -W" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("sphinx") is None or importlib.util.find_spec("myst_parser") is None,
                    reason="the docs extra is not installed: pip install '.[docs]'")
def test_site_builds_with_warnings_as_errors(tmp_path):
    out = tmp_path / "html"
    p = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", "-d", str(tmp_path / "doctrees"),
                        str(DOCS), str(out)], capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-4000:]
    for n in (n for n in mjilc.__all__ if not n.startswith("__")):
        html = (out / "_generated" / "api" / f"{n}.html").read_text(encoding="utf-8")
        assert f"mjilc.{n}" in html or getattr(mjilc, n).__name__ in html, n
    # autodoc filled the pages: a class's docstring and a member, a function's signature
    episode = (out / "_generated" / "api" / "Episode.html").read_text(encoding="utf-8")
    assert "error_norm" in episode
    assert "noise_variance" in (out / "_generated" / "api" / "learn.html").read_text(encoding="utf-8")
    schema = (out / "_generated" / "schema.html").read_text(encoding="utf-8")
    # defaults as a TOML file spells them: straight quotes, not typographic ones (smartquotes is off)
    assert "solimp_friction" in schema and "&quot;experiment&quot;" in schema
    # primes and transposes of the plain-text maths stay apostrophes
    assert "z' = v - sigma0" in (out / "_generated" / "api" / "LuGre.html").read_text(encoding="utf-8")
    # a docstring's |u| reaches the page as written (the extension's escape), not as a substitution
    assert "|u|" in (out / "_generated" / "api" / "Coulomb.html").read_text(encoding="utf-8")
    gallery = (out / "gallery.html").read_text(encoding="utf-8")
    assert gallery.count("<img") >= 15
    for name in re.findall(r'<img[^>]+src="([^"]+)"', gallery):
        assert (out / name).is_file(), name
