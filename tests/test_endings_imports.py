"""Endings while a command imports, two signals at once, and counts given on the command line (docs/faults.md,
"Endings while a command imports, and two signals at once"): the SIGTERM handler and the ending's line import
nothing, a second signal that came with the first is ignored without a word, a handled interrupt ends with 130
(never by the signal), and `--iterations` is held to the bounds of the file's count."""

import signal
import subprocess
import sys
import textwrap

import pytest

from mjilc.cli import main


def test_the_sigterm_handler_and_the_ending_line_import_nothing():
    # a SIGTERM while a command imports scipy ran a handler that imported the learning driver, i.e. scipy again
    # from its half-made modules: an ImportError or NameError traceback and exit 1 where 130 and one line are
    # promised (scripts/probe_faults.py, endings class: every SIGTERM "while importing")
    code = textwrap.dedent("""
        import sys
        import mjilc.cli as cli
        import mjilc.io.endings as endings
        from mjilc.startup import Terminated
        before = set(sys.modules)
        try:
            cli._terminate(15, None)
        except Terminated as exc:
            line = endings.interrupted_line(exc, ["run"])
        print(sorted(set(sys.modules) - before))
        print(line)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         timeout=300).stdout.splitlines()
    assert out == ["[]", "mjilc: interrupted: mjilc run ended by SIGTERM before it finished; its outputs are not "
                         "complete"], out
    from mjilc.learning import driver
    from mjilc import startup

    assert driver.Terminated is startup.Terminated  # one class: the runs' and the handler's


def test_a_second_signal_that_came_with_the_first_is_ignored_without_a_word(capsys):
    # SIGINT and SIGTERM sent together: the first handler sets both to SIG_IGN, and Python reports the second
    # one, caught before that, as "Signal 15 ignored due to race condition" (an unraisable OSError printed as a
    # traceback beside the one line); the program's hook drops exactly that note
    import types

    from mjilc import cli

    cli._redeliver(types.SimpleNamespace(exc_value=OSError("Signal 15 ignored due to race condition"),
                                         exc_type=OSError))
    assert capsys.readouterr().err == ""


def test_a_handled_interrupt_ends_with_130_not_by_the_signal(tmp_path):
    # CPython marks a KeyboardInterrupt raised in code a C extension ran with PyRun_String as unhandled even
    # when it was caught, and at exit kills the process with SIGINT (-2): seen for crosscheck interrupted while
    # importing. Here the mark is set that way, then cleared as cli.main does when it returns 130; run with -m,
    # as the program is (`python -c` exits before CPython looks at the mark).
    (tmp_path / "marked.py").write_text(textwrap.dedent("""
        import ctypes, sys
        from mjilc import cli
        # prints its traceback and sets the mark (the next PyRun_String call would clear it: so last)
        ctypes.pythonapi.PyRun_SimpleString(b"raise KeyboardInterrupt")
        if sys.argv[1] == "clear":
            cli._interrupt_was_handled()
        sys.exit(130)
    """))
    for arg, wanted in (("keep", -signal.SIGINT), ("clear", 130)):
        proc = subprocess.run([sys.executable, "-m", "marked", arg], cwd=tmp_path, capture_output=True, timeout=300,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        assert proc.returncode == wanted, (arg, proc.returncode, proc.stderr)



@pytest.mark.parametrize("n, needle", [
    (1000000000, "experiment.iterations (--iterations) = 1000000000 is above the bound of 1000000 trials"),
    (200000, "this run would keep about"),
])
def test_iterations_from_the_command_line_are_bounded_as_the_files_are(tmp_path, capsys, n, needle):
    # `run --iterations 1000000000` passed the file's bounds (only the schema's >= 1 was checked) and ran until the
    # kernel killed it (found by scripts/probe_faults.py, cli class)
    (tmp_path / "e.toml").write_text('[experiment]\niterations = 3\n[plant]\nkind = "analytic"\n')
    assert main(["run", str(tmp_path / "e.toml"), "--out", str(tmp_path / "out"), "--iterations", str(n)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("exc, name", [(KeyboardInterrupt, "SIGINT"), ("Terminated", "SIGTERM")])
def test_a_signal_turned_into_an_import_error_by_an_extension_ends_with_130(monkeypatch, capsys, exc, name):
    # a SIGTERM while MuJoCo's pybind11 module initialises came back as "ImportError: initialization failed"
    # chained to the Terminated: a traceback and exit 1 (tests/test_cli_signals.py, paper at start-up)
    from mjilc import cli
    from mjilc.startup import Terminated

    signal_exc = Terminated() if exc == "Terminated" else exc()

    def importing(*args, **kwargs):
        try:
            raise signal_exc
        except KeyboardInterrupt as inner:
            raise ImportError("initialization failed") from inner

    monkeypatch.setattr(cli, "build_parser", importing)
    assert cli.main(["paper"]) == 130
    assert capsys.readouterr().err.strip() == (f"mjilc: interrupted: mjilc paper ended by {name} before it "
                                               "finished; its outputs are not complete")
    monkeypatch.undo()

    def broken(*args, **kwargs):
        raise ImportError("no module named x")

    monkeypatch.setattr(cli, "build_parser", broken)
    with pytest.raises(ImportError):  # an ImportError of its own stays one
        cli.main(["paper"])
