"""Experiment files: every bad input is one line naming the key, exit status 2, no traceback; good files run;
outputs are never lost."""

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjilc import ConfigError, config
from mjilc.cli import main
from support import DEADLINE_S, spawned, wait_until

ROOT = Path(__file__).resolve().parents[1]
SMALL = '[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n[outputs]\nfigures = false\nrerun = false\n'


def write(tmp_path, text, name="exp.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BAD = [
    ("[experiment\niterations = 2", "malformed TOML", "line 1"),
    ("[experiment]\niterations = \nseed = 1", "malformed TOML", "line 2"),
    ("[experimnt]\n", "unknown table [experimnt]", "did you mean 'experiment'"),
    ("[plant]\nJJ = 1.0", "unknown key plant.JJ", "did you mean 'J'"),
    ("[controller]\nKp = 1.0", "unknown key controller.Kp", "did you mean 'kp'"),
    ("[[approach]]\nkind = \"conventional\"\ngama = 0.5", "unknown key approach[0].gama", "did you mean 'gamma'"),
    ("[plant]\nJ = 0.0", "plant.J = 0.0 kg m^2 is out of range", "must be > 0"),
    ("[plant]\nJ = -1", "plant.J = -1", "must be > 0"),
    ("[plant]\nfc = -0.1", "plant.fc = -0.1 N m is out of range", ">= 0"),
    ("[plant]\nfv = -0.01", "plant.fv = -0.01", ">= 0"),
    ("[plant]\nJ = nan", "plant.J = nan", "must be finite"),
    ("[plant]\nfc = inf", "plant.fc = inf", "must be finite"),
    ("[plant]\nJ = \"heavy\"", "plant.J = \"heavy\"", "must be a number"),
    ("[plant]\nkind = \"bullet\"", "plant.kind = \"bullet\"", "must be one of mujoco, analytic"),
    ("[plant]\nkind = \"mujoc\"", "plant.kind", "did you mean 'mujoco'"),
    ("[noise]\nvariance = -1e-5", "noise.variance = -1e-05", ">= 0"),
    ("[controller]\nT = 0.0", "controller.T = 0.0 s is out of range", "must be > 0"),
    ("[controller]\nT = -0.01", "controller.T = -0.01", "must be > 0"),
    ("[plant.mujoco]\ntimestep = 0.003", "plant.mujoco.timestep = 0.003 s does not divide controller.T = 0.01 s",
     "e.g. 0.00333333"),
    ("[plant.mujoco]\ntimestep = 0.0", "plant.mujoco.timestep = 0.0 s is out of range", "> 0"),
    ("[plant.mujoco]\nintegrator = \"verlet\"", "plant.mujoco.integrator = \"verlet\"", "must be one of"),
    ("[plant.mujoco]\nsolimp_friction = [0.9, 0.9]", "plant.mujoco.solimp_friction", "must have 5 numbers"),
    ("[plant.mujoco]\nsolimp_friction = [1.5, 0.9, 0.001, 0.5, 2]", "plant.mujoco.solimp_friction", "0 < d0"),
    ("[plant.mujoco]\nnoslip_iterations = -1", "plant.mujoco.noslip_iterations = -1", ">= 0"),
    ("[experiment]\niterations = 0", "experiment.iterations = 0 is out of range", ">= 1"),
    ("[experiment]\niterations = 2.5", "experiment.iterations = 2.5", "must be an integer"),
    ("[experiment]\nseed = -3", "experiment.seed = -3", ">= 0"),
    ("[experiment]\nseed = true", "experiment.seed = True", "must be an integer"),
    ("[[approach]]\nkind = \"conventional\"\ndelta = 400", "approach[0].delta = 400 must be < N = 400", ""),
    ("[[approach]]\nkind = \"conventional\"\ncutoff = 400.0", "approach[0].cutoff = 400.0 rad/s", "Nyquist"),
    ("[[approach]]\nkind = \"conventional\"\ncutoff = \"off\"", "approach[0].cutoff = \"off\"", "\"none\""),
    ("[[approach]]\nkind = \"magic\"", "approach[0].kind = \"magic\"", "must be one of"),
    ("[[approach]]\nkind = \"parametric\"\nestimations = 0", "approach[0].estimations = 0", ">= 1"),
    ("[[approach]]\nkind = \"parametric\"\nbasis = \"bspline\"\nbreakpoints = [0.0, -1.0, 1.0]",
     "approach[0].breakpoints = [0.0, -1.0, 1.0] rad/s", "strictly increasing"),
    ("[[approach]]\nkind = \"parametric\"\nbasis = \"bspline\"\nn_breakpoints = 10",
     "approach[0].n_breakpoints = 10", "must be odd"),
    ("[[approach]]\nkind = \"parametric\"\nW2 = -1.0", "approach[0].W2 = -1.0", ">= 0"),
    ("[[approach]]\nkind = \"conventional\"\ninjection = \"velocity\"", "approach[0].injection", "must be one of"),
    ("[[approach]]\nname = \"a\"\nkind = \"conventional\"\n[[approach]]\nname = \"a\"\nkind = \"parametric\"",
     "approach names must be unique", "'a'"),
    ("[reference]\nkind = \"csv\"", "reference.file is required", "columns t, r"),
    ("[reference]\nkind = \"csv\"\nfile = \"missing.csv\"", "reference file", "cannot be read"),
    ("[reference]\nkind = \"paper\"\nduration = 4.005", "duration = 4.005 s is not a whole number", "multiple of T"),
    ("[reference]\nkind = \"csv\"\nfile = \"bad.csv\"", "bad.csv' line 3: r = 'x' is not a number", ""),
    ("[plant]\nmjcf = \"nothere.xml\"", "plant.mjcf = \"nothere.xml\": no such file", ""),
    ("[plant]\nmjcf = \"broken.xml\"", "does not load", ""),
    ("[plant]\nmjcf = \"nomotor.xml\"", "needs a motor actuator", ""),
    ("[outputs]\nrerun = \"yes\"", "outputs.rerun = \"yes\"", "true or false"),
    ("plant = 3", "plant must be a table", ""),
]


@pytest.mark.parametrize("text, key, fix", BAD)
def test_bad_experiment_file(tmp_path, capsys, text, key, fix):
    (tmp_path / "bad.csv").write_text("t,r\n0,0\n0.01,x\n")
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody>")
    (tmp_path / "nomotor.xml").write_text("<mujoco><worldbody><body><joint name='j' type='hinge'/>"
                                          "<inertial pos='0 0 0' mass='1' diaginertia='1 1 1'/></body></worldbody></mujoco>")
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: "), err
    assert key in err and fix in err, err
    assert "Traceback" not in err
    assert not out.exists()  # rejected before anything is simulated or written


def test_debug_shows_traceback(tmp_path):
    path = write(tmp_path, "[plant]\nJ = 0.0\n")
    p = subprocess.run([sys.executable, "-m", "mjilc.cli", "run", str(path), "--debug"], capture_output=True, text=True)
    assert p.returncode != 0 and "Traceback" in p.stderr and "ConfigError" in p.stderr


def test_missing_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.toml")]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_good_file_runs_and_refuses_to_overwrite(tmp_path, capsys):
    path = write(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"error_norms.csv", "summary.json"}
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    assert "is not empty; choose another --out or pass --force" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # untouched
    assert main(["run", str(path), "--out", str(out), "--quiet", "--force"]) == 0


@pytest.mark.parametrize("plant", ["analytic", "mujoco"])
def test_deterministic(tmp_path, plant):
    path = write(tmp_path, SMALL.replace('"analytic"', f'"{plant}"'))
    runs = []
    for name in ("a", "b"):
        assert main(["run", str(path), "--out", str(tmp_path / name), "--quiet"]) == 0
        s = json.loads((tmp_path / name / "summary.json").read_text())
        s.pop("wall_time_s"), s.pop("versions")
        runs.append(((tmp_path / name / "error_norms.csv").read_bytes(), s))
    assert runs[0] == runs[1]


def test_paper_toml_equals_mjilc_paper(tmp_path):
    # the full 50 iterations on MuJoCo take ~30 s: the resolved configurations are equal, and 3 iterations of both
    # write the same bytes
    exp_file = config.load(ROOT / "examples" / "paper.toml").with_overrides(iterations=3)
    exp_cli = config.paper_experiment(iterations=3)
    assert exp_file.config == exp_cli.config
    from mjilc.experiments.runner import run_experiment

    run_experiment(exp_file.with_overrides(outputs={**exp_file.outputs, "figures": False, "rerun": False}),
                   tmp_path / "file", quiet=True)
    assert main(["paper", "--iterations", "3", "--out", str(tmp_path / "cli"), "--quiet", "--no-rerun"]) == 0
    assert (tmp_path / "file" / "error_norms.csv").read_bytes() == (tmp_path / "cli" / "error_norms.csv").read_bytes()


def test_examples_parse():
    for f in sorted((ROOT / "examples").glob("*.toml")):
        text = f.read_text()
        if "[sweep]" in text:
            continue  # a sweep file: mjilc sweep's own schema on top (tested in test_sweep.py)
        config.load(f)


# the schema page is generated from config.schema_markdown() at build time: tests/test_docs_site.py


@settings(max_examples=40)
@given(st.fixed_dictionaries({
    "J": st.one_of(st.floats(-1, 1), st.just(math.nan), st.integers(-2, 2)),
    "fc": st.one_of(st.floats(-0.5, 1.0), st.just(math.nan), st.just(math.inf)),
    "variance": st.floats(-1e-4, 1e-3),
    "T": st.sampled_from([0.01, 0.02, 0.005, 0.0, -0.01, 0.0125]),
    "gamma": st.floats(-1, 2),
    "delta": st.integers(-1, 500),
    "iterations": st.integers(-1, 3),
    "cutoff": st.one_of(st.floats(-10, 400), st.just("none"), st.just("x")),
}))
def test_generated_configs_run_or_raise_config_error(tmp_path_factory, v):
    raw = {"experiment": {"iterations": v["iterations"]}, "plant": {"kind": "analytic", "J": v["J"], "fc": v["fc"]},
           "noise": {"variance": v["variance"]}, "controller": {"T": v["T"]},
           "reference": {"duration": 1.0},
           "approach": [{"kind": "combined", "gamma": v["gamma"], "delta": v["delta"], "cutoff": v["cutoff"]}],
           "outputs": {"figures": False, "rerun": False}}
    try:
        exp = config.build(raw)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        return
    from mjilc.experiments.runner import run_experiment

    summary = run_experiment(exp, tmp_path_factory.mktemp("gen"), quiet=True)
    assert summary["status"] in ("completed", "diverged")


def test_sigint_leaves_consistent_outputs(tmp_path):
    path = write(tmp_path, SMALL.replace("iterations = 2", "iterations = 400").replace('"analytic"', '"mujoco"'))
    out = tmp_path / "out"
    csv = out / "error_norms.csv"
    with spawned([sys.executable, "-m", "mjilc.cli", "run", str(path), "--out", str(out), "--quiet"],
                 stderr=subprocess.PIPE, text=True) as proc:
        wait_until(lambda: csv.exists() and len(csv.read_text().splitlines()) >= 3,
                   "two iterations in error_norms.csv", proc=proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 130, err
    s = json.loads((out / "summary.json").read_text())
    rows = csv.read_text().splitlines()
    assert s["status"] == "interrupted" and s["iterations_done"] >= 2
    assert len(rows) == 1 + s["iterations_done"]  # exactly the completed iterations
    assert all(len(r.split(",")) == 6 for r in rows)
    assert not [p for p in os.listdir(out) if p.startswith(".")]  # no temporary files left


def test_sigterm_is_handled_like_sigint(tmp_path):
    path = write(tmp_path, SMALL.replace("iterations = 2", "iterations = 400").replace('"analytic"', '"mujoco"'))
    out = tmp_path / "out"
    with spawned([sys.executable, "-m", "mjilc.cli", "run", str(path), "--out", str(out), "--quiet"],
                 stderr=subprocess.PIPE, text=True) as proc:
        wait_until(lambda: (out / "error_norms.csv").exists(), "error_norms.csv", proc=proc)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 130 and "SIGTERM" in err
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"


def test_divergence_stop_is_recorded(tmp_path, capsys):
    text = SMALL.replace("iterations = 2", "iterations = 40") + \
        '[noise]\nvariance = 0.0\n[[approach]]\nkind = "conventional"\ngamma = 3.0\ncutoff = "none"\n'
    path = write(tmp_path, text)
    assert main(["run", str(path), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "predicts divergence" in capsys.readouterr().err
    assert main(["run", str(path), "--out", str(tmp_path / "y"), "--quiet", "--allow-divergent"]) == 1
    s = json.loads((tmp_path / "y" / "summary.json").read_text())
    rows = (tmp_path / "y" / "error_norms.csv").read_text().splitlines()
    assert s["status"] == "diverged" and len(rows) == 1 + s["iterations_done"] < 41
