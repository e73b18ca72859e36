"""The repository stands on its own: no file in mjilc/ or tests/ cites a file outside it.

Facts the code relies on live in docs/*.md and are cited there; a citation of a notes file, a sibling
folder or an issue thread would send a reader somewhere the repository does not go.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE = re.compile(
    r"NOTES(?:\.md|\s*§)"  # a notes file kept beside the repository
    r"|\.\./shared|/work/|\.\./\.\./"  # paths out of the repository
    r"|\bthe issue\b|\bissue\s*#?\d+|\bthe (?:foundation|lead's) issue\b|\bdone-when\b",  # an issue as the reason
    re.IGNORECASE,
)
DOC_CITATION = re.compile(r"docs/([\w.-]+\.md)")


def sources():
    files = sorted(p for folder in ("mjilc", "tests") for p in (ROOT / folder).rglob("*")
                   if p.suffix in (".py", ".md", ".toml", ".xml", ".txt") and "__pycache__" not in p.parts)
    assert len(files) > 20, files  # the walk found the package and its tests
    return files


def test_pattern_catches_what_it_must():
    for bad in ("(NOTES §2)", "see NOTES.md", "../shared/NOTES.md", "/work/shared/paper", "the issue's bound",
                "issue 8", "issue #14", "the foundation issue", "the done-when bound"):
        assert OUTSIDE.search(bad), bad
    for fine in ("docs/tolerances.md M1", "the largest matrix product `_BlockLTI` issues", "tissue"):
        assert not OUTSIDE.search(fine), fine


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_citation_outside_the_repository(path):
    if path == Path(__file__).resolve():
        return  # this file spells the patterns out
    hits = [f"{path.relative_to(ROOT)}:{i}: {line.strip()}" for i, line in
            enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if OUTSIDE.search(line)]
    assert not hits, "\n".join(hits)


def test_cited_docs_exist():
    missing = set()
    for path in sources():
        for name in DOC_CITATION.findall(path.read_text(encoding="utf-8")):
            if not (ROOT / "docs" / name).is_file():
                missing.add(f"{path.relative_to(ROOT)} cites docs/{name}")
    assert not missing, sorted(missing)
