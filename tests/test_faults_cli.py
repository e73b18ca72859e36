"""Counts and options on the command line state the bounds they enforce, and non-finite numbers in parameter
arrays are refused naming the key: one line, exit 2, nothing written (docs/faults.md, "Dask and CLI bounds";
the cli class of scripts/probe_faults.py)."""

import os

import pytest

from mjilc.cli import main

JOINT = '[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n[outputs]\nrerun = false\nfigures = false\n'
ARM = ('[experiment]\niterations = 2\n[plant]\nrobot = "two_link"\nkind = "analytic"\n[outputs]\nrerun = false\n'
       'figures = false\n[reference]\nkind = "paper"\nduration = 1.0\n')
SWEEP = JOINT + "[sweep]\nseed_count = 2\n"


def _refused(tmp_path, capsys, text: str, *args: str, command: str = "run") -> str:
    (tmp_path / "e.toml").write_text(text)
    assert main([command, str(tmp_path / "e.toml"), "--out", str(tmp_path / "out"), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and not (tmp_path / "out").exists(), err
    return err


@pytest.mark.parametrize("command", ["run", "sweep"])
@pytest.mark.parametrize("value", ["-1", "0"])
def test_threads_below_one_are_told_the_real_bound(tmp_path, capsys, command, value):
    # before: -1 was told ">= 0" while 0 was refused too
    extra = ["--workers", "1"] if command == "sweep" else []
    err = _refused(tmp_path, capsys, SWEEP if command == "sweep" else JOINT, "--threads", value, *extra,
                   command=command)
    assert "--threads" in err and ">= 1" in err


def test_threads_past_the_cores_of_a_sweep_name_the_cores_and_the_count_that_fits(tmp_path, capsys):
    cores = len(os.sched_getaffinity(0))
    err = _refused(tmp_path, capsys, SWEEP, "--threads", str(cores + 1), "--workers", "1", command="sweep")
    assert f"exceeds the {cores} cores; use --threads {cores}" in err


@pytest.mark.parametrize("value, needle", [("0", "> 0"), ("-1", "> 0"), ("nan", "finite"), ("inf", "finite")])
def test_scheduler_timeout_must_be_a_finite_positive_number(tmp_path, capsys, value, needle):
    err = _refused(tmp_path, capsys, SWEEP, "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", value,
                   command="sweep")
    assert "--scheduler-timeout" in err and needle in err


@pytest.mark.parametrize("text, key", [
    (JOINT + '[plant.drift]\nkind = "schedule"\nfc = [0.2, nan]\n', "fc"),
    (JOINT.replace('kind = "analytic"\n', 'kind = "analytic"\ncogging = [nan, 4.0, 0.0]\n'), "cogging"),
    (JOINT + '[[approach]]\nkind = "parametric"\nbasis = "bspline"\nbreakpoints = [-1.0, nan, 1.0]\n', "breakpoints"),
    (ARM + "amplitudes = [nan, 0.5]\n", "amplitudes"),
    (ARM + "[controller]\nbandwidth = [inf]\n", "bandwidth"),
    (ARM + "[noise]\nper_joint = [inf, 0.0]\n", "per_joint"),
])
def test_non_finite_numbers_in_parameter_arrays_name_the_key(tmp_path, capsys, text, key):
    err = _refused(tmp_path, capsys, text)
    assert key in err and "unknown key" not in err
