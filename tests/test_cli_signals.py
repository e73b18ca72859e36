""""endings for every command": SIGTERM and SIGINT from the program's first instruction (mjilc.startup,
installed by `import mjilc` before numpy, scipy and MuJoCo load) end with exit 130 and one line, never by the
signal (-15) or with a traceback (docs/faults.md, "Endings")."""

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from mjilc.startup import is_program
from support import spawned, wait_until

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc (Linux)")


def _catches(pid: int, sig: int) -> bool:
    """Whether process `pid` has a handler for `sig` (its SigCgt mask in /proc/PID/status)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        return False
    return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("command", [["crosscheck"], ["paper", "--plant", "analytic", "--iterations", "2", "--quiet"]])
def test_a_signal_as_soon_as_the_program_handles_it_ends_with_130_and_one_line(tmp_path, command, sig):
    args = [sys.executable, "-m", "mjilc.cli", *command]
    if command[0] == "paper":
        args += ["--out", str(tmp_path / "out")]
    with spawned(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as proc:
        # the handler is installed before the heavy imports: signal as soon as it is there (the interpreter's
        # own start-up, before any mjilc code runs, is outside any program's reach)
        # SIGTERM's is the mark: Python itself catches SIGINT from its start, and mjilc.startup installs SIGINT's
        # handler just before SIGTERM's
        wait_until(lambda: _catches(proc.pid, signal.SIGTERM), "mjilc's signal handlers", proc=proc, poll=0.001)
        proc.send_signal(sig)
        err = proc.stderr.read()
        proc.wait()
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 130, err
    assert len(lines) == 1 and "Traceback" not in err and "interrupted" in lines[0].lower() + " " + err, err


def test_is_program_knows_the_program_from_a_library_user():
    assert is_program("/usr/local/bin/mjilc", [])
    assert is_program("-m", ["python", "-X", "dev", "-m", "mjilc.cli", "run"])
    assert not is_program("-c", ["python", "-c", "import mjilc"])
    assert not is_program("/x/pytest", ["python", "-m", "pytest"])
    assert not is_program("t.py", ["python", "t.py"])


def test_a_signal_exception_swallowed_by_a_finalizer_is_delivered_again():
    # a SIGTERM whose Terminated was raised inside a weakref callback is "ignored" by Python; the program's
    # unraisable hook puts the handler back (the handler had set SIG_IGN, its "once") and raises the signal again,
    # so the exception arrives in ordinary code (docs/faults.md, "Endings")
    import signal as _signal
    import types

    from mjilc import cli
    from mjilc.learning.driver import Terminated

    before = _signal.getsignal(_signal.SIGTERM)
    try:
        _signal.signal(_signal.SIGTERM, _signal.SIG_IGN)
        with pytest.raises(Terminated):
            cli._redeliver(types.SimpleNamespace(exc_value=Terminated(), exc_type=Terminated))
            for _ in range(1000):  # the Python-level handler runs at the next bytecode boundaries
                pass
        assert _signal.getsignal(_signal.SIGTERM) == _signal.SIG_IGN  # the handler ran (and spent its once)
    finally:
        _signal.signal(_signal.SIGTERM, before)
