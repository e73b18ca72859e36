"""`mjilc run` on the XL330 twin (`mjilc.servo.experiment`, docs/servo.md "Learning on the twin"): the servo's
experiment file through `mjilc.io.config.load`, the run through the CLI with its usual outputs, and the one-line
refusals of bad values."""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from mjilc import config
from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.io.schema import SERVO_NOISE, SERVO_SCHEMA, schema_markdown
from mjilc.servo.logs import data_dir, read_log, resample
from mjilc.servo.model import ERROR_GAIN, read_params
from mjilc.servo.twin import DriveMujocoServo

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "xl330.toml"
DATA = data_dir().as_posix()
SIN_SIN = f"{DATA}/processed/2026-01-15_10h29m14.json"  # kp 400
CHIRP = f"{DATA}/processed/2026-01-15_10h29m37.json"  # kp 400
DROP = f"{DATA}/processed/2026-01-15_10h29m21.json"  # lift_and_drop kp 400: torque off at 2 s


def servo_file(tmp_path: Path, *, logs: list[str] = (SIN_SIN,), kind: str = '"mujoco"', duration: str = "1.5",
               extra: str = "", approaches: str | None = None, plant_extra: str = "") -> Path:
    """A short servo experiment: 1.5 s of each log (300 samples), with absolute paths."""
    approaches = approaches if approaches is not None else '''
[[approach]]
name = "I"
kind = "conventional"
cutoff = 15.0
gamma = 0.5
delta = 2

[[approach]]
name = "III-1"
kind = "combined"
estimations = 1
'''
    p = tmp_path / "servo.toml"
    p.write_text(f'''
[experiment]
name = "servo"
iterations = 4
[plant]
robot = "xl330"
kind = {kind}
params = "{DATA}/identified.toml"
bench = {{ mass = 0.49, length = 0.1, kp = 400, vin = 7.4 }}
{plant_extra}
[controller]
kind = "firmware"
T = 0.005
[reference]
kind = "log-goals"
logs = {json.dumps(list(logs))}
{f"duration = {duration}" if duration else ""}
{extra}
{approaches}''')
    return p


def test_the_example_loads_with_its_logs_gain_and_model():
    exp = config.load(EXAMPLE)
    s = exp.servo
    assert [r.name for r in s.references] == ["sin_sin", "sin_time_square"] and s.kinds == ("mujoco", "analytic")
    params = read_params(data_dir() / "identified.toml")
    assert s.params.values() == params.values() and s.params.model == "ours"
    # the firmware gain in N m/rad: kp g vin k_t / R(30 deg C) (ours' r_temp is stated at 30 deg C: R(30) = R)
    assert exp.controller.kp == pytest.approx(400 * ERROR_GAIN * 7.4 * params.kt / params.R, rel=1e-12)
    assert exp.controller.kd == 0.0 and exp.controller.T == 0.005
    # the learner's model: the servo's linear part, J = m l^2 + armature, f_v + the back-EMF k_t^2 / R
    assert exp.joint.J == pytest.approx(0.49 * 0.1**2 + params.armature, rel=1e-15)
    assert exp.joint.fv == pytest.approx(params.friction_viscous + params.kt**2 / params.R, rel=1e-15)
    assert exp.model == exp.joint and exp.noise_variance == pytest.approx(SERVO_NOISE, rel=1e-3)  # 3 digits in the file
    goal = resample(read_log(data_dir() / "processed" / "2026-01-15_10h29m14.json"), 0.005).goal
    np.testing.assert_array_equal(exp.reference.r, goal)
    assert isinstance(exp.servo.plant("mujoco"), DriveMujocoServo)


def test_mjilc_run_writes_the_usual_outputs_and_ilc_lowers_the_error(tmp_path):
    out = tmp_path / "out"
    path = servo_file(tmp_path, logs=[SIN_SIN, CHIRP])
    assert main(["run", str(path), "--out", str(out), "--quiet", "--iterations", "3", "--plant", "both"]) == 0
    top = json.loads((out / "summary.json").read_text())
    assert top["status"] == "completed" and top["iterations_done"] == 3 and top["plants"] == ["mujoco", "analytic"]
    for ref in ("sin_sin", "sin_time_square"):
        folder = out / ref
        for name in ("error_norms.csv", "error_norms_analytic.csv", "summary.json", "fig3.png", "fig4.png",
                     "fig5.png", "friction.png", f"servo-{ref}.rrd"):
            assert (folder / name).is_file(), name
        s = json.loads((folder / "summary.json").read_text())
        assert s["servo"]["references"][0]["samples"] == 300 and s["servo"]["model"] == "ours"
        for kind in ("mujoco", "analytic"):
            for approach in ("I", "III-1"):
                a = s["results"][kind][approach]
                assert a == top["results"][kind][f"{approach} {ref}"]
                share = a["duty_limited_share"]
                assert len(share) == 3 and all(0.0 <= x <= 1.0 for x in share)
                # ILC by reference injection, gamma 0.5: the error norm falls from trial 0 to trial 2 (measured
                # 0.5-0.8 x on these 1.5 s; 0.9 leaves room and still fails a learner that does nothing)
                assert a["norm_0"] > 0 and a["status"] == "completed"
                rms = a["rms_error"]
                assert rms[2] < 0.9 * rms[0]
        rows = list(csv.DictReader((folder / "error_norms.csv").open()))
        assert [int(r["iteration"]) for r in rows] == [0, 1, 2]
        # the norm is ||r - x||_2 [rad]: RMS times sqrt(N)
        assert float(rows[0]["I"]) == pytest.approx(s["results"]["mujoco"]["I"]["rms_error"][0] * math.sqrt(300),
                                                    rel=1e-9)
        # MuJoCo and the scipy reference integrate one model (docs/servo.md, 0.8 mrad at H = 1e-4 s): their
        # curves agree to well within the runner's 2 % plant agreement
        assert s["plant_agreement"]["max_relative_difference"] < 0.02


def test_one_log_writes_into_the_folder_itself(tmp_path):
    out = tmp_path / "one"
    path = servo_file(tmp_path, duration="0.5", approaches='[[approach]]\nname = "I"\nkind = "conventional"\n')
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-rerun", "--iterations", "2"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["plants"] == ["mujoco"] and (out / "error_norms.csv").is_file() and not (out / "sin_sin").exists()
    assert len(s["results"]["mujoco"]["I"]["duty_limited_share"]) == 2


BAD = [
    ({"plant_extra": ""}, 'robot = "xl330"', 'robot = "xl33"', "plant.robot"),
    ({}, f'params = "{DATA}/identified.toml"', 'params = "nope.toml"', "plant.params"),
    ({}, "kp = 400", "kp = -1", "plant.bench.kp"),
    ({}, "vin = 7.4 ", 'vin = "x" ', "plant.bench.vin"),
    ({}, "mass = 0.49, ", "", "plant.bench.mass is missing"),
    ({}, 'kind = "firmware"', 'kind = "pd"', "controller.kind"),
    ({}, 'kind = "log-goals"', 'kind = "paper"', "reference.kind"),
    ({"logs": [f"{DATA}/bam-params/m1.json"]}, None, None, "reference.logs[0]"),
    ({"logs": [DROP], "duration": "3.0"}, None, None, "turns the torque off at t = 2"),
    ({"duration": "100.0"}, None, None, "reference.duration"),
    ({"duration": "1.5025"}, None, None, "whole number"),
    ({"kind": '"mujocoo"'}, None, None, "plant.kind"),
    ({"plant_extra": "[plant.mujoco]\ntimestep = 3e-4"}, None, None, "does not divide"),
    ({"extra": "wrong = 1"}, None, None, "reference.wrong"),
    ({"approaches": '[[approach]]\nkind = "conventional"\ninjection = "torque"\n'}, None, None, "injection"),
]


@pytest.mark.parametrize("options, old, new, match", BAD, ids=[b[3] for b in BAD])
def test_bad_values_are_one_line_and_exit_2(tmp_path, capsys, options, old, new, match):
    path = servo_file(tmp_path, **options)
    if old is not None:
        text = path.read_text()
        assert old in text
        path.write_text(text.replace(old, new))
    with pytest.raises(ConfigError, match=re.escape(match)):
        config.load(path)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mjilc: error: ") and match in err[0]
    assert not (tmp_path / "o").exists()  # refused before anything ran


def test_the_servo_schema_is_documented_in_docs_servo_md():
    assert schema_markdown(SERVO_SCHEMA) in (ROOT / "docs" / "servo.md").read_text(), \
        "regenerate: python -c 'from mjilc.io.schema import *; print(schema_markdown(SERVO_SCHEMA))' into docs/servo.md"
