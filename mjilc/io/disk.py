"""The disk under --out: the write-probe of a new folder inside it, and a full disk during a sweep (docs/faults.md,
"Outputs").

- `probe_new_folder(out, parent)`: a --out that does not exist yet is probed inside itself, not in its parent:
  its missing folders are made, `check_writable` writes its 4 KiB probe in `out`, and the folders made are
  removed again, so the check still leaves nothing behind (the CLI refuses bad input before anything is
  created) and no temporary file ever lands beside the user's other files (a probe in the parent was one, before).
- `sweep_failed(folder, exc)`: a sweep whose writes hit a full disk (or any `OSError`) mid-run ends "failed":
  sweep.json, written "running" before the first task, is rewritten with status "failed" and the error, so it
  never stays "running". The rewrite goes through `mjilc.io.outputs.write_json` (a temporary file renamed into
  place); when even that finds no space it overwrites sweep.json in place with compact JSON, shorter than the
  indented text it replaces, so it fits in the blocks that file already holds.
"""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path
from typing import Any, Callable

from ..errors import ConfigError

__all__ = ["probe_new_folder", "sweep_failed", "write_in_place"]


def probe_new_folder(out: str | Path, *, check: Callable[[Path], None], key: str = "--out") -> None:
    """Make `out` (and its missing parents), run `check(out)` (`mjilc.io.outputs.check_writable`) inside it, then
    remove the folders made. `ConfigError` (one line naming `out`) when a folder cannot be made or the probe
    fails."""
    out = Path(out).absolute()
    made: list[Path] = []
    try:
        missing = []
        p = out
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        for folder in reversed(missing):
            try:
                folder.mkdir()
            except FileExistsError:  # made meanwhile by someone else: not ours to remove
                continue
            except OSError as exc:
                raise ConfigError(f"cannot create output folder {str(out)!r}: {exc.strerror} at {str(folder)!r}; "
                                  f"choose another {key} or fix its permissions") from None
            made.append(folder)
        try:
            check(out)
        except ConfigError as exc:
            raise ConfigError(f"cannot create output folder {str(out)!r}: {exc}") from None
    finally:
        for folder in reversed(made):
            try:
                folder.rmdir()
            except OSError:  # not empty (someone wrote into it) or gone: leave it
                pass


def write_in_place(path: str | Path, text: str) -> None:
    """Overwrite `path` (an existing regular file) with `text` without a temporary file: written over the old
    bytes from offset 0, then cut to its length, so a text no longer than the old one needs no new block."""
    fd = os.open(path, os.O_WRONLY)
    try:
        data = text.encode()
        size = len(data)
        while data:
            data = data[os.write(fd, data):]
        os.ftruncate(fd, size)
        os.fsync(fd)
    finally:
        os.close(fd)


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        where = f" writing {exc.filename!r}" if exc.filename else ""
        return f"{exc.strerror}{where} ({errno.errorcode.get(exc.errno or 0, 'OSError')})"
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def sweep_failed(folder: str | Path, exc: BaseException, *, write_json: Callable[[Path, Any], None]) -> str:
    """Mark the sweep in `folder` "failed" after `exc` (an `OSError` of its writes) and return the one-line
    message. sweep.json keeps what it said ("running", the plan, the execution) with status, message and error
    replaced; if it does not exist (the sweep failed before its first write) nothing is written. `write_json`:
    `mjilc.io.outputs.write_json` (a temporary file renamed into place)."""
    path = Path(folder) / "sweep.json"
    reason = _one_line(exc)
    full = isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT)
    message = (f"the sweep's outputs could not be written: {reason}"
               + ("; free space on the disk of --out or choose another --out" if full else "")
               + f"; sweep.json in {str(folder)!r} says \"failed\"")
    try:
        summary: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return message.rsplit(";", 1)[0]
    summary.update(status="failed", message=message, failure={"task": None, "error": reason})
    try:
        write_json(path, summary)
    except OSError:
        try:  # compact: shorter than the indented "running" text it replaces, so it fits in that file's blocks
            write_in_place(path, json.dumps(summary, separators=(",", ":")) + "\n")
        except OSError:
            return message.rsplit(";", 1)[0] + "; sweep.json could not be rewritten either"
    return message
