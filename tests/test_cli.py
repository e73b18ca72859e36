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
        (["crosscheck", "--timestep", "0.003"], "does not divide duration = 0.01 s"),
        (["nosuch"], "invalid choice: 'nosuch'"),
        ([], "the following arguments are required: command"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(args, needle, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: ") and needle in err
    assert "Traceback" not in err


@pytest.mark.parametrize("injection, expected", [("reference", 0.50), ("torque", 0.96)])
def test_analyze_writes_convergence_files(tmp_path, capsys, injection, expected):
    import json

    out = tmp_path / injection
    assert main(["analyze", "--injection", injection, "--out", str(out)]) == 0
    r = json.loads((out / "convergence.json").read_text())
    for key in ("frequency_criterion_max", "spectral_radius", "max_singular_value", "predicted_rate"):
        assert key in r
    assert r["frequency_criterion_max"] == pytest.approx(expected, abs=0.005)
    # friction-free, noise-free measurement equals the lifted prediction
    assert r["measured_rate_friction_free"] == pytest.approx(r["predicted_rate"], rel=1e-9)
    assert (out / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    assert "frequency criterion" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, needle",
    [
        (["analyze", "--injection", "velocity"], "invalid choice: 'velocity'"),
        (["analyze", "--T", "0"], "--T: expected a finite number > 0, got '0'"),
        (["analyze", "--gamma", "nan"], "--gamma: expected a finite number, got 'nan'"),
        (["analyze", "--delta", "-1"], "--delta: expected an integer >= 0, got '-1'"),
        (["analyze", "--cutoff", "400"], "cutoff = 400.0 rad/s must be below the Nyquist frequency pi/T = 314.159"),
        (["analyze", "--cutoff", "abc"], "--cutoff: expected a number, got 'abc'"),
        (["analyze", "--delta", "400"], "delta = 400 must be < N = 400"),
        (["run"], "the following arguments are required: experiment"),
    ],
)
def test_analyze_bad_arguments(tmp_path, capsys, args, needle):
    assert main([*args, "--out", str(tmp_path / "o")] if args[0] == "analyze" else args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "o").exists()  # rejected before anything is written


def test_sweep_cli_quick(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "sweep.toml"
    out = tmp_path / "s"
    assert main(["sweep", str(example), "--quick", "--workers", "1", "--out", str(out)]) == 0
    assert (out / "sweep.csv").is_file() and (out / "sweep_summary.csv").is_file()
    assert "grid point 0" in capsys.readouterr().out
    assert main(["sweep", str(example), "--quick", "--out", str(out)]) == 2  # not empty, no --force
    assert main(["run", str(example)]) == 2
    assert "run it with: mjilc sweep" in capsys.readouterr().err


def test_bench_out_must_be_a_file_in_an_existing_folder(tmp_path, capsys):
    assert main(["bench", "--quick", "--out", str(tmp_path)]) == 2
    assert main(["bench", "--quick", "--out", str(tmp_path / "no" / "b.json")]) == 2
    assert "must be a file in an existing folder" in capsys.readouterr().err
