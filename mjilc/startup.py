"""The `mjilc` program handles SIGINT and SIGTERM from its first instruction (docs/faults.md,
"Endings").

`import mjilc` used to load numpy, scipy and MuJoCo (2-3 s on a loaded machine) before `mjilc.cli.main` could
run; a signal in that time killed the program by the signal (exit -15, no message). The package's namespace is
now lazy (`import mjilc.cli` imports no numerical library, docs/architecture.md, "Import time"), and this module
is still the first thing `mjilc/__init__.py` imports, so the window is covered from the first instruction. When the process is the `mjilc` program (the console script, or
`python -m mjilc.cli`; never a library user, a test importing mjilc or a pool worker), it installs a handler
for SIGINT and SIGTERM that prints one line and ends with exit 130: nothing has been written yet, so there is
nothing to clean up (`os._exit`, no traceback from half-done imports). `mjilc.cli.main` replaces it with the
run-time handling (KeyboardInterrupt / `mjilc.learning.driver.Terminated`, which write the summary). An inherited
SIG_IGN (a job started with `&` or nohup) is kept.
"""

from __future__ import annotations

import os
import signal
import sys


def is_program(argv0: str | None = None, orig_argv: list[str] | None = None) -> bool:
    """Whether this process is the `mjilc` program: argv[0] is the console script `mjilc`, or the interpreter
    was started as `python [options] -m mjilc.cli` (`sys.orig_argv`, Python >= 3.10)."""
    argv0 = (sys.argv[0] if sys.argv else "") if argv0 is None else argv0
    orig = list(getattr(sys, "orig_argv", [])) if orig_argv is None else orig_argv
    if os.path.basename(argv0) == "mjilc":
        return True
    i = 1
    while i < len(orig):
        arg = orig[i]
        if arg == "-m":
            return i + 1 < len(orig) and orig[i + 1] == "mjilc.cli"
        if arg.startswith("-m"):
            return arg[2:] == "mjilc.cli"
        if arg.startswith("-c") or not arg.startswith("-"):  # -c or a script: not the program
            return False
        i += 2 if arg in ("-X", "-W", "--check-hash-based-pycs") else 1  # options that take the next argument
    return False


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (`mjilc.learning.driver.Terminated` is this class). It lives here, in a module
    that imports nothing heavy, so that a SIGTERM handler can raise it while the program is still importing
    numpy, scipy or MuJoCo: a handler that imported the learning driver there ran in the middle of scipy's own
    import and ended in an ImportError traceback ("partially initialized module 'scipy.signal'")."""


def during_startup(signum: int, frame: object) -> None:
    """The start-up handler: one line, exit 130 (module docstring)."""
    name = "SIGTERM" if signum == signal.SIGTERM else "SIGINT"
    os.write(2, f"mjilc: interrupted by {name} during start-up; nothing was written\n".encode())
    os._exit(130)


def install() -> bool:
    """Install `during_startup` for SIGINT and SIGTERM if this is the program and they are at their defaults;
    returns whether it did."""
    if not is_program():
        return False
    done = False
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) in (signal.SIG_DFL, signal.default_int_handler):
            signal.signal(sig, during_startup)
            done = True
    return done


install()

__all__ = ["Terminated", "during_startup", "install", "is_program"]
