"""Writing results so that nothing is ever half-written or silently overwritten.

Every file goes to a temporary name in its folder (`.NAME.XXXXXXXX.tmp`) and is renamed into place
(`os.replace` is atomic on one file system), so a reader sees the old file or the new one, never a mix.
The temporary file is removed on every exit Python sees (an exception, Ctrl-C, SIGTERM turned into an
exception); after a kill -9 it may stay behind, and `prepare_output_dir` removes such leftovers when the
folder is reused. An output folder that exists and is not empty is refused unless the caller forces it;
it is checked to be writable, with `MIN_FREE_BYTES` free, before anything is simulated.

Paths stay inside the output folder: `check_name` accepts a file-name component only (names are
validated, never silently rewritten) and `output_path` resolves a name inside a folder and refuses
anything that lands elsewhere. `check_output_file` guards a single output file (`mjilc bench --out`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError


__all__ = ["MAX_NAME_LENGTH", "MIN_FREE_BYTES", "atomic_write", "check_existing_file", "check_name", "check_output_dir",
           "check_output_file", "free_sibling", "not_empty_message",
           "OUTPUT_SUFFIXES", "check_collisions", "check_path_length", "check_writable", "csv_text", "output_path", "prepare_output_dir", "reconcile_outputs",
           "remove_stale_temporaries", "stale_outputs",
           "write_csv", "write_json", "write_text"]

MAX_NAME_LENGTH = 100  # bytes of UTF-8; leaves room for suffixes and the temporary prefix under NAME_MAX = 255 bytes
MIN_FREE_BYTES = 1 << 20  # the small outputs (CSV, JSON, one figure) fit in 1 MiB (docs/faults.md, measured)
_TEMPORARY = re.compile(r"^\..+\.[A-Za-z0-9_]{8}\.tmp$")  # what atomic_write's mkstemp names look like


def check_name(name: str, key: str = "experiment.name") -> str:
    """`name` if it is a safe file-name component, else `ConfigError` naming `key`.

    Safe: not empty, at most MAX_NAME_LENGTH bytes of UTF-8, no '/', '\\' or control characters, not '.' or
    '..', and not hidden (no leading '.'), so `folder / (name + suffix)` stays in `folder` and is visible."""
    if not isinstance(name, str):
        raise ConfigError(f"{key} = {name!r} must be a string")
    problem = None
    if not name.strip():
        problem = "is empty"
    elif len(name.encode("utf-8", "surrogatepass")) > MAX_NAME_LENGTH:
        problem = f"has {len(name.encode('utf-8', 'surrogatepass'))} bytes in UTF-8 (at most {MAX_NAME_LENGTH})"
    elif "/" in name or "\\" in name:
        problem = "contains a path separator"
    elif any(ord(c) < 32 or ord(c) == 127 for c in name):
        problem = "contains a control character"
    elif name.startswith("."):
        problem = "starts with '.' (a hidden file, or a parent folder)"
    elif name != name.strip():
        problem = "starts or ends with a space"
    if problem:
        shown = name if len(name) <= 40 else name[:37] + "..."
        raise ConfigError(f"{key} = {shown!r} {problem}; it names output files, so use letters, digits, '-', "
                          "'_' and '.', e.g. \"paper\"")
    return name


def output_path(folder: str | Path, name: str) -> Path:
    """`folder / name`, resolved, if it lies directly inside `folder` (symlinks followed), else `ConfigError`."""
    base = Path(folder).resolve()
    target = (base / name).resolve()
    if target.parent != base:
        raise ConfigError(f"output {name!r} resolves to {str(target)!r}, outside the output folder {str(base)!r}; "
                          "use a plain file name")
    return target


def check_output_file(path: str | Path, key: str = "--out") -> Path:
    """A path that one output file may be written to: a regular file or a new name in an existing, writable
    folder; never a directory, a device, a FIFO or socket, or a symlink (it would be replaced, not followed)."""
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise ConfigError(f"{key} {str(p)!r} cannot be inspected: {exc.strerror}; choose another path") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise ConfigError(f"{key} {str(p)!r} is a symlink (to {os.readlink(p)!r}); give the real file's path")
        if stat.S_ISDIR(st.st_mode):
            raise ConfigError(f"{key} {str(p)!r} is a folder; it must be a file in an existing folder, e.g. bench.json")
        if not stat.S_ISREG(st.st_mode):
            raise ConfigError(f"{key} {str(p)!r} is not a regular file (a device, FIFO or socket); "
                              "choose a file in an existing folder, e.g. bench.json")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{key} {str(p)!r} must be a file in an existing folder, e.g. bench.json")
    check_writable(parent, key=key)
    return p


def check_writable(folder: str | Path, *, need_bytes: int = MIN_FREE_BYTES, key: str = "--out") -> None:
    """`ConfigError` unless a file can be created in `folder` and `need_bytes` are free there.

    A probe file is created and removed (this catches a read-only folder or file system, and permissions
    that root would bypass only with CAP_DAC_OVERRIDE); the free space is `statvfs`'s f_bavail blocks."""
    folder = Path(folder)
    try:
        fd, probe = tempfile.mkstemp(prefix=".mjilc-probe.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise ConfigError(f"output folder {str(folder)!r} is not writable: {exc.strerror}; "
                          f"choose another {key} or fix its permissions") from None
    try:
        try:
            os.write(fd, b"\0" * 4096)
            os.fsync(fd)
        except OSError as exc:
            raise ConfigError(f"output folder {str(folder)!r} cannot be written: {exc.strerror}; "
                              f"free space or choose another {key}") from None
    finally:
        os.close(fd)
        os.unlink(probe)
    try:
        vfs = os.statvfs(folder)
    except OSError:
        return
    free = vfs.f_bavail * vfs.f_frsize
    if free < need_bytes:
        raise ConfigError(f"output folder {str(folder)!r} has {free / 1024:.0f} KiB free, outputs need at least "
                          f"{need_bytes / 1024:.0f} KiB; free space or choose another {key}")


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Remove the `.NAME.XXXXXXXX.tmp` files a killed writer left in `folder`; return what was removed."""
    removed = []
    for entry in Path(folder).iterdir():
        if _TEMPORARY.match(entry.name) and entry.is_file() and not entry.is_symlink():
            try:
                entry.unlink()
                removed.append(entry)
            except FileNotFoundError:
                pass
    return removed


def check_path_length(path: str | Path, key: str = "--out") -> Path:
    """Refuse (ConfigError) a path with a component longer than the file system's NAME_MAX bytes (pathconf of
    the nearest existing folder; 255 on ext4, tmpfs, xfs) or longer than PATH_MAX = 4096 bytes in all; before
    the check `Path.exists()` raised ENAMETOOLONG as a traceback. Returns the path."""
    out = Path(path)
    base = out.absolute()
    while not os.path.isdir(base) and base != base.parent:  # os.path.isdir never raises
        base = base.parent
    try:
        name_max = os.pathconf(base, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    for part in out.parts:
        size = len(os.fsencode(part))
        if size > name_max:
            raise ConfigError(f"{key} {str(out)[:60]!r}...: the name {part[:40]!r}... is {size} bytes, longer than "
                              f"the file system's {name_max}; choose a shorter name")
    size = len(os.fsencode(str(out.absolute())))
    if size >= 4096:
        raise ConfigError(f"{key} is {size} bytes long, beyond the 4096 bytes of PATH_MAX; choose a shorter path")
    return out


OUTPUT_SUFFIXES = (".csv", ".json", ".png", ".rrd", ".npz", ".toml")  # what mjilc writes into a folder


def check_collisions(folder: str | Path, key: str = "--out") -> None:
    """Refuse (ConfigError) a reused folder in which an output could not be written or would land elsewhere,
    found before the first trial (before, after the run): an entry named like an output
    (`OUTPUT_SUFFIXES`) that is a folder or another non-regular file, or a symlink (an output would replace it,
    and one pointing out of `folder` says the folder is not what it seems)."""
    root = Path(folder).resolve()
    for entry in sorted(Path(folder).iterdir()):
        if _TEMPORARY.match(entry.name):
            continue
        if entry.is_symlink():
            target = entry.resolve()
            where = "out of the folder" if root not in target.parents and target != root else "inside the folder"
            raise ConfigError(f"{key} {str(folder)!r}: {entry.name!r} is a symlink ({where}, to {str(target)!r}); an "
                              "output there would replace it: remove it or choose another --out")
        if entry.suffix in OUTPUT_SUFFIXES and not entry.is_file():
            raise ConfigError(f"{key} {str(folder)!r}: {entry.name!r} is a folder or a special file where an output "
                              "may be written; remove it or choose another --out")


def free_sibling(path: str | Path, *, limit: int = 1000) -> Path | None:
    """The first of `path`-2, `path`-3, ... that does not exist (a folder --out may name instead), or None."""
    path = Path(path)
    for i in range(2, limit):
        candidate = path.with_name(f"{path.name}-{i}")
        if not os.path.lexists(candidate):
            return candidate
    return None


def not_empty_message(folder: str | Path, entries: Sequence[Path], *, key: str = "--out") -> str:
    """The one line that refuses a non-empty output folder: the folder, what is in it, and both fixes (--force
    to overwrite its files, or another `key`, naming a free sibling folder)."""
    names = sorted(e.name for e in entries)
    held = f"it holds {len(names)} entr{'y' if len(names) == 1 else 'ies'}, e.g. {names[0]!r}" if names else "it holds files"
    free = free_sibling(folder)
    other = f"; {key} {free} is free" if free is not None else ""
    return (f"output folder {str(folder)!r} is not empty; choose another {key} or pass --force to overwrite its "
            f"files ({held}{other})")


def check_existing_file(path: str | Path, *, force: bool = False, key: str = "--out") -> None:
    """The file form of the folder rule: an existing output file is refused (ConfigError, one line naming it and
    both fixes) unless `force`; a new name is fine."""
    p = Path(path)
    if not force and os.path.lexists(p):
        free = p.with_name(f"{p.stem}-2{p.suffix}")
        raise ConfigError(f"{key} {str(p)!r} exists; pass --force to overwrite it, or choose another {key}, e.g. "
                          f"{key} {free}")


def check_output_dir(path: str | Path, *, force: bool = False, need_bytes: int = MIN_FREE_BYTES) -> None:
    """Everything `prepare_output_dir` checks, creating nothing: `path` is a folder (or can be made in its
    nearest existing parent), empty unless `force` (leftover temporaries do not count), writable with
    `need_bytes` free, its names within the file system's bounds (`check_path_length`). The CLI calls it
    before any costly check, so a bad --out is refused first."""
    out = check_path_length(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output {str(out)!r} exists and is not a folder; choose another --out")
    if out.is_dir():
        try:
            leftovers = [e for e in out.iterdir() if not _TEMPORARY.match(e.name)]
        except OSError as exc:
            raise ConfigError(f"output folder {str(out)!r} cannot be listed: {exc.strerror}; choose another --out") \
                from None
        if leftovers and not force:
            raise ConfigError(not_empty_message(out, leftovers))
        check_collisions(out)
        check_writable(out, need_bytes=need_bytes)
        return
    parent = out.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"cannot create output folder {str(out)!r}: {str(parent)!r} is not a folder; "
                          "choose another --out")
    from .disk import probe_new_folder  # the probe inside --out (made, probed, removed), never in its parent

    probe_new_folder(out, check=lambda folder: check_writable(folder, need_bytes=need_bytes))


def prepare_output_dir(path: str | Path, *, force: bool = False, need_bytes: int = MIN_FREE_BYTES) -> Path:
    """Create `path` (and parents) and check that it is writable with `need_bytes` free (`check_writable`),
    so a bad folder is refused before anything is simulated. Refuse an existing non-empty folder unless
    `force` (files are then replaced one by one as they are rewritten; nothing else in it is touched). The
    temporary files a killed run left behind are removed."""
    out = check_path_length(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output {str(out)!r} exists and is not a folder; choose another --out")
    if out.is_dir():
        check_output_dir(out, force=force, need_bytes=0)
        try:
            remove_stale_temporaries(out)
        except OSError as exc:
            raise ConfigError(f"output folder {str(out)!r}: cannot remove a leftover temporary file: "
                              f"{exc.strerror}; choose another --out") from None
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output folder {str(out)!r}: {exc.strerror}; choose another --out") from None
    check_writable(out, need_bytes=need_bytes)
    return out


def stale_outputs(folder: str | Path, written: Sequence[str]) -> list[str]:
    """The entries of `folder` this run did not write (`written`, summary.json aside): the outputs of an earlier
    run kept by --force (e.g. figures a run without figures does not rewrite). summary.json lists them as
    "stale", so it never passes them off as this run's (docs/faults.md); temporaries are not listed."""
    try:
        names = sorted(e.name for e in Path(folder).iterdir())
    except OSError:
        return []
    keep = set(written) | {"summary.json"}
    return [n for n in names if n not in keep and not _TEMPORARY.match(n)]


def reconcile_outputs(folder: str | Path, outputs: dict[str, Any]) -> dict[str, Any]:
    """Make a summary's {"written": [...], "missing": [...]} the disk's truth, in place: a name listed as
    written that is not a file in `folder` moves to "missing" (summary.json itself, written last, stays),
    and "stale" lists what an earlier run left (`stale_outputs`). Returns `outputs`."""
    folder = Path(folder)
    listed = list(outputs.get("written", []))
    outputs["written"] = [n for n in listed if n == "summary.json" or (folder / n).is_file()]
    outputs["missing"] = [*outputs.get("missing", []), *(n for n in listed if n not in outputs["written"])]
    outputs["stale"] = stale_outputs(folder, outputs["written"])
    return outputs


def atomic_write(path: str | Path, write: Callable[[str], None], *, suffix: str = "") -> None:
    """Call `write(tmp_path)` on a temporary file beside `path`, then rename it to `path`.

    If `write` raises (or Ctrl-C arrives), the temporary file is removed and `path` is untouched. A `path`
    that exists and is not a regular file or a symlink (a folder, a device) is refused, never replaced."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise ConfigError(f"output {str(path)!r} exists and is not a regular file; it is not replaced")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or ".tmp", dir=path.parent)
    try:  # from right after mkstemp: a Ctrl-C between the two would otherwise leave the temporary behind
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the mode open() would
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> None:
    def _write(tmp: str) -> None:
        with open(tmp, "w", newline="") as fh:
            fh.write(text)

    atomic_write(path, _write)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)  # repr: shortest string that round-trips exactly
    return str(value)


def csv_text(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_cell(v) for v in row])
    return buf.getvalue()


def write_csv(path: str | Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    write_text(path, csv_text(header, rows))


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | Path, data: Any) -> None:
    write_text(path, json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")
