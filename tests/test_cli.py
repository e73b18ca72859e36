"""The command line: crosscheck end to end, and bad arguments as one line with exit status 2."""

import subprocess
import sys

import pytest

from mjilc.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "mjilc.cli", *args], capture_output=True, text=True)


def test_crosscheck_passes_and_prints_table():
    p = run("crosscheck")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "closed loop, paper episode, paper noise" in p.stdout
    assert "observed order" in p.stdout
    assert p.stdout.strip().splitlines()[-1].endswith("passed, 0 failed")


@pytest.mark.parametrize(
    "args, needle",
    [
        (["crosscheck", "--timestep", "abc"], "--timestep: expected a number, got 'abc'"),
        (["crosscheck", "--timestep", "-1"], "expected a finite number > 0, got '-1'"),
        (["crosscheck", "--timestep", "0.003"], "not a whole number of MuJoCo timesteps"),
        (["nosuch"], "invalid choice: 'nosuch'"),
        ([], "the following arguments are required: command"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(args, needle, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: ") and needle in err
    assert "Traceback" not in err
