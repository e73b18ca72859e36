"""The site's "Python API" page (docs/python-api.md) runs exactly as written: each ```python block without a
"# file:" line is executed in a fresh namespace, blocks with "# file: NAME" (Python or TOML) are written to NAME
first, and each ```bash line is run through mjilc's CLI, all in one temporary folder, in the page's order."""

from __future__ import annotations

import re
import runpy
import shlex
import sys
from pathlib import Path


from mjilc.cli import main

PAGE = Path(__file__).resolve().parents[1] / "docs" / "python-api.md"


def _blocks() -> list[tuple[str, str]]:
    return re.findall(r"```(\w+)\n(.*?)```", PAGE.read_text(encoding="utf-8"), flags=re.S)


def test_page_has_the_three_examples():
    langs = [lang for lang, _ in _blocks()]
    assert langs.count("python") >= 4 and "toml" in langs and "bash" in langs


def test_python_api_examples_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    for i, (lang, code) in enumerate(_blocks()):
        first = code.splitlines()[0]
        if first.startswith("# file:"):
            (tmp_path / first.split(":", 1)[1].strip()).write_text(code)
            continue
        if lang == "python":
            script = tmp_path / f"block{i}.py"
            script.write_text(code)
            runpy.run_path(str(script), run_name="__main__")
        elif lang == "bash":
            for line in code.strip().splitlines():
                argv = shlex.split(line)
                assert argv[0] == "mjilc"
                assert main(argv[1:]) == 0, line
    out = capsys.readouterr().out
    assert "learned f_c" in out and "max gap" in out
    assert (tmp_path / "results" / "custom" / "error_norms.csv").is_file()
    sys.modules.pop("my_ilc", None)


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    # the README's one Python block (its tour's plug-in paragraph) runs as written and prints 10 norms
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(tmp_path)
    script = tmp_path / "readme.py"
    script.write_text(blocks[0])
    runpy.run_path(str(script), run_name="__main__")
    norms = re.findall(r"0\.\d+", capsys.readouterr().out)
    assert len(norms) == 10 and float(norms[0]) > float(norms[-1]), norms
