"""The regression records of the one-robot refactoring (docs/architecture.md): what `paper`, `run` and `sweep`
print into their output folders, kept in tests/data/regression/ so that a refactoring can be held bit for bit
(rtol = 0) against the code before it.

    python scripts/make_regression_records.py                    # write the records (run on the reference commit)
    python scripts/make_regression_records.py --check            # rerun every case and compare, exit 1 on a change
    python scripts/make_regression_records.py --check paper run-lugre   # only these cases

The cases (docs/architecture.md, "Regression records"):

* `paper`: `mjilc paper --plant both --iterations 10 --seed 0`;
* `run-NAME`: `mjilc run examples/NAME.toml` for every example without a [sweep] table, on a copy of the file with
  its `iterations = ...` line replaced by `iterations = 3` (the copy sits in a copy of examples/, so files the
  example names relative to itself, such as my_ilc.py, are found);
* `sweep-NAME`: `mjilc sweep examples/NAME.toml --quick` for every example with a [sweep] table.

Kept are the numbers only: every CSV as written, and the JSON summaries without the entries that change from run
to run (wall times, versions, the list of files written). PNG and .rrd are not kept (their bytes depend on
matplotlib and rerun, not on the simulation).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
RECORDS = ROOT / "tests" / "data" / "regression"
#: JSON entries that are not results: they differ between two runs of the same code, or between machines
VOLATILE = ("wall_time_s", "versions", "worker_versions", "outputs", "execution", "elapsed_s", "wall_time", "workers",
            "threads", "scheduler")
ITERATIONS = 3  # the example runs' iterations: short, but every approach learns (estimates) at least once


def _is_sweep(path: Path) -> bool:
    return re.search(r"^\[sweep\]", path.read_text(), flags=re.M) is not None


def cases() -> dict[str, tuple[str, Path | None]]:
    """Case name -> (command, example file or None), in a fixed order."""
    out: dict[str, tuple[str, Path | None]] = {"paper": ("paper", None)}
    for path in sorted(EXAMPLES.glob("*.toml")):
        if _is_sweep(path):
            out[f"sweep-{path.stem}"] = ("sweep", path)
        else:
            out[f"run-{path.stem}"] = ("run", path)
    return out


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _collect(folder: Path, paths: dict[str, str]) -> dict[str, str]:
    """The numeric files of an output folder, as text: CSV verbatim, JSON without the volatile entries; each
    folder in `paths` (where the run happened to be) replaced by its placeholder."""
    files: dict[str, str] = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if path.suffix == ".csv":
            text = path.read_text()
        elif path.suffix == ".json":
            text = json.dumps(_strip(json.loads(path.read_text())), indent=1, sort_keys=True) + "\n"
        else:
            continue
        for where, placeholder in paths.items():
            text = text.replace(where, placeholder)
        files[rel] = text
    return files


def run_case(name: str, *, workers: int | None = None) -> dict[str, str]:
    """Run one case in a temporary folder; its numeric files by relative path."""
    from mjilc.cli import main

    command, example = cases()[name]
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        out = tmp_path / "out"
        if command == "paper":
            argv = ["paper", "--plant", "both", "--iterations", "10", "--seed", "0", "--no-rerun", "--quiet",
                    "--out", str(out)]
        elif command == "run":
            copy = tmp_path / "examples"
            shutil.copytree(EXAMPLES, copy)
            (tmp_path / "mjilc").symlink_to(ROOT / "mjilc")  # examples that name ../mjilc/data (the servo's logs)
            target = copy / example.name
            text, count = re.subn(r"^iterations\s*=\s*\d+", f"iterations = {ITERATIONS}", target.read_text(),
                                  count=1, flags=re.M)
            if count != 1:
                raise SystemExit(f"{example}: no 'iterations = ...' line to replace")
            target.write_text(text)
            argv = ["run", str(target), "--no-rerun", "--quiet", "--out", str(out)]
        else:
            argv = ["sweep", str(example), "--quick", "--quiet", "--out", str(out)]
            if workers is not None:
                argv += ["--workers", str(workers)]
        with contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
        if code != 0:
            raise RuntimeError(f"case {name}: mjilc {' '.join(argv)} exited {code}")
        return _collect(out, {str(tmp_path.resolve()): "<tmp>", str(tmp_path): "<tmp>", str(ROOT): "<root>"})


def write(name: str, files: dict[str, str]) -> None:
    folder = RECORDS / name
    if folder.exists():
        shutil.rmtree(folder)
    for rel, text in files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def read(name: str) -> dict[str, str]:
    folder = RECORDS / name
    return {p.relative_to(folder).as_posix(): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


def differences(name: str, *, workers: int | None = None) -> list[str]:
    """Rerun a case and list how it differs from its record (empty: bit-identical)."""
    old, new = read(name), run_case(name, workers=workers)
    diffs = [f"{name}: {rel} missing from the new run" for rel in old if rel not in new]
    diffs += [f"{name}: {rel} new (not in the record)" for rel in new if rel not in old]
    diffs += [f"{name}: {rel} differs" for rel in old if rel in new and old[rel] != new[rel]]
    return diffs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="cases (default: all): " + ", ".join(cases()))
    parser.add_argument("--check", action="store_true", help="compare against the records instead of writing")
    args = parser.parse_args(argv)
    names = args.names or list(cases())
    unknown = [n for n in names if n not in cases()]
    if unknown:
        parser.error(f"unknown case(s) {unknown}; choose from {list(cases())}")
    failed = False
    for name in names:
        if args.check:
            diffs = differences(name)
            failed |= bool(diffs)
            print("\n".join(diffs) if diffs else f"{name}: identical")
        else:
            write(name, run_case(name))
            print(f"{name}: recorded")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
