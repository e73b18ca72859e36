"""Every name, `python -m` module, script and command the README and the site's guide pages mention keeps working.

The guide pages (`GUIDE`) are the chapters that used to be the README's sections, plus the gallery; the list is
read from README.md and those pages themselves, so it cannot go stale:

* inline code spans: `mjilc.a.b` (a module or an attribute, calls stripped) is imported and resolved;
  a CapWords name (`Episode`, `Learner.trial()`) or a call `name(...)` must be a public name of some mjilc
  module (for a call, or a method of one of the contracts in `mjilc.core`), unless it is in `EXTERNAL`
  (names of other libraries, each still in the README);
* command lines (inline spans and every fenced block that is not Python or TOML): `mjilc SUB ...` parses with
  the real parser (a synopsis with `[...]` or placeholders: each `--option` is one `SUB` knows), `python -m
  mjilc.X` and `python scripts/X.py` run with `--help` and exit 0;
* the Layout block: every `x.py` it names is a module of the package, and every name it lists beside a module
  (CamelCase, or `name()`) is an attribute of that module.

The Python examples of docs/python-api.md themselves run in tests/test_docs_python_api.py.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import pkgutil
import re
import shlex
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import mjilc
from mjilc._aliases import ALIASES
from mjilc.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
# The pages that hold what the README held before it became a front door (and the gallery's commands)
GUIDE = ["install", "terminology", "paper", "analysis", "experiments", "python-api", "beyond", "living-friction",
         "industrial-arm", "sweeps", "crosscheck", "real-joint", "promises", "performance", "layout", "gallery"]
README = "\n\n".join((ROOT / f).read_text(encoding="utf-8")
                       for f in ["README.md", *(f"docs/{g}.md" for g in GUIDE)])

# Spans that name other libraries' things (or are prose), each with where it comes from (README or a guide page).
EXTERNAL = {
    "Batch": "mujoco.batch.Batch",
    "Rollout": "mujoco.rollout.Rollout",
    "LocalCluster": "dask.distributed",
    "MjData.qM": "mujoco",
    "VmHWM": "Linux /proc/self/status",
    "OSError(ENOSPC)": "Python",
    "PlainILC(**options, T=, N=, n_joints=, model=)": "the README's own example class (examples/my_ilc.py)",
    "mj_step(m, d, 1)": "mujoco", "mj_step(m, d, 100)": "mujoco", "mj_step(m, d, nstep)": "mujoco",
    "mj_fullM(m, d, M)": "mujoco",
}
# Upper-case words of the Layout block that are prose, not names.
LAYOUT_PROSE = {"PUMA", "CSV", "JSON", "PNG", "MJCF", "ILC", "FF", "I", "II", "III", "B", "T_u", "T_r"}


def _inline_spans() -> list[str]:
    prose = re.sub(r"```.*?```", "", README, flags=re.S)
    # a span may wrap onto the next line of the paragraph: its whitespace is normalised
    return sorted({re.sub(r"\s+", " ", s) for s in re.findall(r"`([^`]+)`", prose)})


def _fenced(kinds_excluded=("python", "toml")) -> list[tuple[str, str]]:
    return [(lang, body) for lang, body in re.findall(r"```(\w*)\n(.*?)```", README, flags=re.S)
            if lang not in kinds_excluded]


def _command_lines(*, fenced: bool | None = None) -> list[str]:
    """Command lines: inline spans (mentions, maybe partial) and lines of fenced blocks (complete commands
    or usage synopses); `fenced` selects one kind, None both."""
    lines = []
    if fenced is not True:
        lines += [s for s in _inline_spans() if re.match(r"(mjilc|python -m|python scripts/)(\s|$)", s)]
    if fenced is not False:
        for _, body in _fenced():
            lines += [ln.strip() for ln in body.splitlines() if re.match(r"\s*(mjilc|python -m|python scripts/)\s", ln)]
    out = []
    for ln in lines:
        ln = re.sub(r"\s+#.*$", "", ln).strip()
        if ln not in out:
            out.append(ln)
    return out


@cache
def _modules() -> dict[str, object]:
    mods = {"mjilc": mjilc}
    for info in pkgutil.walk_packages(mjilc.__path__, "mjilc."):
        mods[info.name] = importlib.import_module(info.name)
    return mods


@cache
def _public() -> dict[str, list[object]]:
    """Every public module-level name of every mjilc module -> the objects it names."""
    names: dict[str, list[object]] = {}
    for mod in _modules().values():
        for k, v in vars(mod).items():
            if not k.startswith("_"):
                names.setdefault(k, []).append(v)
    return names


def _resolve_dotted(path: str):
    """Import the longest module prefix of `path`, then getattr the rest."""
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for a in parts[i:]:
            obj = getattr(obj, a)
        return obj
    raise ModuleNotFoundError(path)


def _strip_call(span: str) -> str:
    return re.match(r"[\w.]+", span).group(0)


DOTTED = [s for s in _inline_spans() if re.match(r"mjilc\.[\w.]+(\(.*\))?$", s)]
NAMES = [s for s in _inline_spans() if s not in EXTERNAL
         and re.match(r"[A-Z][A-Za-z0-9]*[a-z][A-Za-z0-9]*(\.\w+)*(\(.*\))?$", s)]
CALLS = [s for s in _inline_spans() if s not in EXTERNAL and re.match(r"[a-z_]\w*\(", s)]


def test_the_readme_lists_are_not_empty():
    # the parsing above found what the README is known to hold; an empty list would make the tests vacuous
    assert "mjilc.control.batch.run_episodes" in {_strip_call(s) for s in DOTTED}
    assert {"Episode", "MujocoArm", "NormOptimalILC.from_loop"} <= set(NAMES)
    assert any(c.startswith("drive(") for c in CALLS)
    assert any(c.startswith("python -m mjilc.experiments.theory") for c in _command_lines())
    assert len({c.split()[1] for c in _command_lines() if c.startswith("mjilc ")}) >= 6


def test_external_names_are_still_in_the_readme():
    spans = set(_inline_spans())
    assert set(EXTERNAL) <= spans, sorted(set(EXTERNAL) - spans)


@pytest.mark.parametrize("span", DOTTED)
def test_dotted_name_resolves(span):
    _resolve_dotted(_strip_call(span))


@pytest.mark.parametrize("span", NAMES)
def test_readme_name_is_a_public_mjilc_name(span):
    head, *attrs = _strip_call(span).split(".")
    assert head in _public(), f"`{span}`: no mjilc module has a public {head!r}"
    if attrs:
        assert any(_has_path(obj, attrs) for obj in _public()[head]), f"`{span}`: {head} has no {'.'.join(attrs)}"


def _has_path(obj, attrs) -> bool:
    for a in attrs:
        if not hasattr(obj, a):
            return False
        obj = getattr(obj, a)
    return True


@pytest.mark.parametrize("span", CALLS)
def test_readme_call_is_a_function_or_a_contract_method(span):
    from mjilc import core

    name = _strip_call(span)
    contracts = [v for v in vars(core).values() if isinstance(v, type) and v.__module__ == core.__name__]
    # an optional hook is documented in its contract's docstring instead of declared on it
    assert name in _public() or any(hasattr(c, name) or f"`{name}(" in (c.__doc__ or "") for c in contracts), (
        f"`{span}`: neither a public mjilc name nor a method (or documented hook) of a contract in mjilc.core")


def _synopsis(argv: list[str]) -> bool:
    return any(("[" in a) or ("|" in a) or re.fullmatch(r"[A-Z][A-Z_]*(\.\w+)?", a) for a in argv)


def _help(argv: list[str]) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return buf.getvalue()


@pytest.mark.parametrize("line", [c for c in _command_lines() if c.startswith("mjilc ")])
def test_readme_mjilc_command_exists_with_its_options(line):
    # mentions and usage lines: the subcommand exists and knows every option named (or mjilc itself does)
    argv = shlex.split(line)[1:]
    text = _help(argv[:1]) + _help([])
    for opt in re.findall(r"(?<![\w-])--[\w-]+", line):
        assert opt in text, f"{line!r}: `mjilc {argv[0]}` has no {opt}"


@pytest.mark.parametrize("line", [c for c in _command_lines(fenced=True)
                                  if c.startswith("mjilc ") and not _synopsis(shlex.split(c))])
def test_readme_mjilc_command_parses(line):
    # a complete command (a usage synopsis has only its options checked, above)
    argv = shlex.split(line)[1:]
    build_parser().parse_args(argv)  # a usage error raises and fails the test; nothing runs
    for a in argv:
        if a.startswith(("examples/", "assets/")):
            assert (ROOT / a).exists(), f"{line!r}: {a} does not exist"


@pytest.mark.parametrize("line", [c for c in _command_lines() if c.startswith("python ")
                                  and not (c.startswith("python -m ") and not c.startswith("python -m mjilc"))])
def test_readme_python_module_or_script_runs(line):
    # `python -m pytest` and the like are other tools' and not run
    argv = shlex.split(line)[1:]
    target = argv[:2] if argv[0] == "-m" else argv[:1]
    p = subprocess.run([sys.executable, *target, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"{line!r}: exit {p.returncode}\n{p.stderr[-2000:]}"
    assert p.stdout.strip(), f"{line!r} printed nothing"


@pytest.mark.parametrize("span", [s for s in _inline_spans() if re.fullmatch(r"scripts/\w+\.py", s)])
def test_readme_script_exists_and_runs(span):
    p = subprocess.run([sys.executable, span, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"{span}: exit {p.returncode}\n{p.stderr[-2000:]}"


def _layout_entries() -> list[tuple[list[str], list[str]]]:
    """(modules, names) per line of the Layout block: the `x.py` files on the line (in the package of the folder
    the block is in), and the CamelCase names and `name()` calls listed there."""
    block = next(body for _, body in _fenced() if body.startswith("mjilc/\n"))
    folder = ""
    out = []
    for line in block.splitlines()[1:]:
        m = re.match(r"  (\w+)/\s", line)
        if m:
            folder = m.group(1)
        elif re.match(r"  \w+\.py\s", line):
            folder = ""
        elif not line.startswith("  ") or line.startswith(("docs/", "scripts/")):
            break
        files = re.findall(r"\b(\w+)\.py\b", line)
        mods = [f"mjilc.{folder}.{f}" if folder and importlib.util.find_spec(f"mjilc.{folder}.{f}") else f"mjilc.{f}"
                for f in files]
        names = [w for w in re.findall(r"\b[A-Z][A-Za-z0-9_]*\b", line)
                 if w not in LAYOUT_PROSE and (sum(ch.isupper() for ch in w) >= 2)]
        names += re.findall(r"\b([a-z_]\w*)\(\)", line)
        names += [w for w in re.findall(r"\b[A-Z][a-z]+[A-Za-z]*\b", line) if w in {"Episode", "Learner", "Approach",
                                                                                   "Plant", "Controller"}]
        out.append((mods, names))
    return out


def test_layout_modules_and_names_exist():
    entries = _layout_entries()
    assert sum(len(m) for m, _ in entries) >= 15 and sum(len(n) for _, n in entries) >= 20
    for mods, names in entries:
        for m in mods:
            importlib.import_module(m)
        for n in names:
            assert any(hasattr(importlib.import_module(m), n) for m in mods), f"Layout: {n} is in none of {mods}"


@pytest.mark.parametrize("old, new", sorted(ALIASES.items()))
def test_former_module_path_is_the_new_module(old, new):
    # the alias finder binds the SAME module object under the old name (not a copy: state, monkeypatching and
    # isinstance agree), and the module keeps its own name and spec
    module = importlib.import_module(old)
    assert module is importlib.import_module(new)
    assert module.__name__ == new and module.__spec__.name == new
    for name in getattr(module, "__all__", []):  # `from OLD import name` works for each public name
        assert getattr(importlib.import_module(old), name) is getattr(module, name)


def test_the_alias_table_names_only_modules_that_moved():
    # an old name that is a file again would be shadowed by the file (the finder comes last on sys.meta_path)
    for old, new in ALIASES.items():
        assert importlib.util.find_spec(new).origin.endswith(".py"), new
        assert not (ROOT / (old.replace(".", "/") + ".py")).exists(), old


@pytest.mark.parametrize("old", ["mjilc.experiments.arm_ablation", "mjilc.experiments.arm_theory"])
def test_former_python_m_name_runs_the_new_module(old):
    new = ALIASES[old]
    runs = [subprocess.run([sys.executable, "-m", m, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=300)
            for m in (old, new)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr[-2000:] + runs[1].stderr[-2000:]
    assert runs[0].stdout == runs[1].stdout and "usage" in runs[0].stdout


def _imported_at_start(code: str) -> set[str]:
    """The modules `python -X importtime -c code` imports (its stderr lists one per line, the name last)."""
    p = subprocess.run([sys.executable, "-X", "importtime", "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return {ln.rsplit("|", 1)[1].strip() for ln in p.stderr.splitlines() if ln.startswith("import time:")
            and "|" in ln}


HEAVY = {"numpy", "scipy", "mujoco", "matplotlib", "rerun", "tqdm", "pinocchio"}


@pytest.mark.parametrize("code", ["import mjilc", "import mjilc.cli"])
def test_starting_the_program_imports_no_numerical_library(code):
    # the CLI installs its signal handlers before anything heavy is loaded (docs/architecture.md, "Import time")
    names = _imported_at_start(code)
    assert "mjilc" in names and ("mjilc.cli" in names or code == "import mjilc")  # the parse is not vacuous
    assert not {n.split(".")[0] for n in names} & HEAVY, sorted(n for n in names if n.split(".")[0] in HEAVY)


def test_the_import_check_sees_numpy():
    assert "numpy" in _imported_at_start("import mjilc.control.loop")


@pytest.mark.parametrize("package", sorted({"mjilc", *(m.rpartition(".")[0] for m in ALIASES.values()),
                                            "mjilc.model", "mjilc.servo"}))
def test_every_lazy_name_resolves(package):
    module = importlib.import_module(package)
    for name in module.__all__:
        assert getattr(module, name) is not None, f"{package}.{name}"
        assert name in dir(module)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        module.not_a_name


def test_every_module_imports():
    # the Layout and the names above assume each module imports on its own (also the `python -m` ones)
    assert "mjilc.experiments.theory" in _modules() and "mjilc.control.batch" in _modules()


__all__: list[str] = []
