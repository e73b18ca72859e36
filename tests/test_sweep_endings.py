""""endings": a sweep's worker processes die with their parent, also after kill -9 of it
(`mjilc.experiments.sweep_exec.die_with_parent`; docs/faults.md, "Endings")."""

import os
import re
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from support import StreamReader, spawned, wait_until

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")


def _children(pid: int) -> list[int]:
    """The processes whose parent is `pid` (from /proc/PID/stat: the field after the command's parenthesis)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
        except OSError:  # it ended while we looked
            continue
        if int(stat.rpartition(")")[2].split()[1]) == pid and b"resource_tracker" not in cmdline:
            out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended (it waits for its new parent, init, to reap it)


def test_workers_die_with_their_parent_after_kill_9(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent("""
        [experiment]
        iterations = 50
        [plant]
        kind = "analytic"
        [sweep]
        seed_count = 400
        """))
    code = ("from mjilc.experiments.sweep import run_sweep; "
            f"run_sweep({str(path)!r}, {str(tmp_path / 'out')!r}, workers=2, progress=True)")
    with spawned([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as proc:
        err = StreamReader(proc.stderr)
        # a finished task means the pool's workers are up and working
        wait_until(lambda: max(map(int, re.findall(r"(\d+)/400", err.text())), default=0) >= 1,
                   "a finished task in the sweep's progress line", proc=proc)
        workers = _children(proc.pid)
        assert len(workers) == 2, workers
        os.kill(proc.pid, signal.SIGKILL)  # the parent only, not its group: the workers must end by themselves
        proc.wait()
        # PR_SET_PDEATHSIG sends SIGKILL as the parent ends; the deadline only turns a hang into a failure
        wait_until(lambda: not any(_alive(w) for w in workers), "the workers to end after their parent",
                   timeout=120)
