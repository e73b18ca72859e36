"""Absurd magnitudes, non-finite arrays, the memory estimate, the lock-step batch's MuJoCo warnings, the --out probe
and a full disk mid-sweep (docs/faults.md, "Bounds"; mjilc.limits, mjilc.batch_warnings, mjilc.disk)."""

import copy
import errno
import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from mjilc import config, limits
from mjilc.errors import ConfigError
from mjilc.io.schema import SCHEMA

ROOT = Path(__file__).resolve().parents[1]
JOINT = {"experiment": {"iterations": 3}, "plant": {"kind": "analytic"}, "approach": [{"kind": "conventional"}]}
ARM = {"experiment": {"iterations": 2}, "plant": {"robot": "two_link", "kind": "analytic"},
       "reference": {"kind": "paper", "duration": 1.0}, "approach": [{"kind": "conventional"}]}


def _with(base: dict, **keys) -> dict:
    """`base` with table keys set: plant__drift__kind="thermal" sets raw["plant"]["drift"]["kind"]."""
    d = copy.deepcopy(base)
    for path, value in keys.items():
        t = d
        *tables, key = path.split("__")
        for name in tables:
            t = t.setdefault(name, {})
        t[key] = value
    return d


def _refused(raw: dict) -> str:
    with pytest.raises(ConfigError) as info:
        config.build(raw)
    message = str(info.value)
    assert "\n" not in message
    return message


# --- 1. absurd magnitudes ------------------------------------------------------------------------------------

@pytest.mark.parametrize("theta", [-273.16, -300.0, -1e6])
def test_a_thermal_ambient_below_0_kelvin_is_refused_naming_the_key(theta):
    msg = _refused(_with(JOINT, plant__drift__kind="thermal", plant__drift__theta_amb=theta))
    assert "plant.drift.theta_amb" in msg and "absolute zero" in msg


def test_absolute_zero_itself_and_a_hot_joint_are_accepted_but_not_a_star():
    config.build(_with(JOINT, plant__drift__kind="thermal", plant__drift__theta_amb=-273.15))  # 0 K: the bound
    config.build(_with(JOINT, plant__drift__kind="thermal", plant__drift__theta_amb=150.0))
    assert "plant.drift.theta_amb" in _refused(_with(JOINT, plant__drift__kind="thermal",
                                                     plant__drift__theta_amb=5e6))


@pytest.mark.parametrize("key", ["alpha_c", "alpha_v"])
def test_a_thermal_coefficient_above_its_bound_is_refused_and_the_bound_itself_runs(key):
    # 1e25 1/K once ran (the friction gone after trial 0); 1 1/K is the bound (model/limits.py, BOUNDS)
    msg = _refused(_with(JOINT, plant__drift__kind="thermal", **{f"plant__drift__{key}": 1e25}))
    assert f"plant.drift.{key}" in msg and "1/K" in msg
    config.build(_with(JOINT, plant__drift__kind="thermal", **{f"plant__drift__{key}": 1.0}))


@pytest.mark.parametrize("key", ["fc_end", "fv_end"])
def test_a_negative_ramp_end_is_refused_naming_the_key_written(key):
    msg = _refused(_with(JOINT, plant__drift__kind="schedule", **{f"plant__drift__{key}": -0.1}))
    assert f"plant.drift.{key} = -0.1" in msg and "[" not in msg.split("=")[0]


@pytest.mark.parametrize("keys, named", [
    ({"plant__drift__fc": [0.2, 1e12]}, "plant.drift.fc[1]"),
    ({"plant__drift__fc_end": 1e12}, "plant.drift.fc_end"),
    ({"plant__drift__fv": [1e12]}, "plant.drift.fv[0]"),
    ({"plant__drift__fv_end": 1e12}, "plant.drift.fv_end"),
])
def test_a_scheduled_friction_above_the_torque_bound_is_refused(keys, named):
    msg = _refused(_with(JOINT, plant__drift__kind="schedule", **keys))
    assert named in msg and "above the bound" in msg


def test_the_schedule_at_the_bound_is_accepted():
    exp = config.build(_with(JOINT, plant__drift__kind="schedule", plant__drift__fc=[0.2, limits.MAX_TORQUE]))
    assert exp.drift.fc == (0.2, limits.MAX_TORQUE)


@pytest.mark.parametrize("keys, named", [
    ({"plant__drift__trials": 10**9, "plant__drift__fc_end": 0.1}, "plant.drift.trials"),
    ({"experiment__iterations": 10**9, "plant__drift__fc_end": 0.1}, "experiment.iterations"),
])
def test_a_billion_trial_ramp_is_refused_before_its_list_is_made(keys, named):
    # before: the ramp's list of 1e9 floats took 24 GB until the kernel killed the process
    msg = _refused(_with(JOINT, plant__drift__kind="schedule", **keys))
    assert named in msg and str(limits.MAX_TRIALS) in msg


@pytest.mark.parametrize("key", ["fv", "sigma1", "sigma2"])
def test_a_viscous_coefficient_of_1e25_is_refused(key):
    raw = _with(JOINT, plant__friction="lugre" if key != "fv" else "coulomb", **{f"plant__{key}": 1e25})
    assert f"plant.{key}" in _refused(raw)


def _arm_mjcf(tmp_path: Path, pos: str) -> Path:
    from mjilc.plants.arm import asset_path

    src = asset_path("two_link").read_text()
    site = re.search(r'<site name="tool" pos="[^"]*"', src).group(0)
    path = tmp_path / "arm.xml"
    path.write_text(src.replace(site, f'<site name="tool" pos="{pos}"'))
    return path


@pytest.mark.parametrize("kind", ["mujoco", "analytic"])
@pytest.mark.parametrize("pos, says", [("1e30 0 0", "above the bound of 1000 m"), ("nan 0 0", "is not finite"),
                                       ("0 inf 0", "is not finite"), ("2000 0 0", "above the bound of 1000 m")])
def test_an_arm_tool_site_far_away_or_not_finite_is_refused(tmp_path, kind, pos, says):
    raw = _with(ARM, plant__kind=kind, plant__mjcf=str(_arm_mjcf(tmp_path, pos)))
    msg = _refused(raw)
    assert "plant.mjcf" in msg and says in msg and "tool" in msg or "<site>" in msg


def test_the_bundled_models_pass_the_model_check():
    from mjilc.plants.arm import MujocoArm
    from mjilc.plants.mujoco import MujocoJoint

    for robot in ("two_link", "puma560"):
        MujocoArm(robot)
    MujocoJoint()


def test_the_model_check_reads_the_compiled_model_too(tmp_path):
    # a NaN the text check cannot see (written by a program, not in the file) is found in the compiled arrays
    import mujoco

    from mjilc.plants.mujoco import asset_path

    model = mujoco.MjModel.from_xml_path(str(asset_path()))
    limits.check_model(model, "bundled")
    model.body_pos[1, 0] = math.nan
    with pytest.raises(ConfigError, match="non-finite body_pos"):
        limits.check_model(model, "bundled")
    model.body_pos[1, 0] = 1e30
    with pytest.raises(ConfigError, match="above the bound of 1000 m"):
        limits.check_model(model, "bundled")


def test_a_single_joint_mjcf_with_nan_is_one_line_and_mujoco_prints_nothing(tmp_path):
    from mjilc.plants.mujoco import asset_path

    path = tmp_path / "joint.xml"
    src = asset_path().read_text()
    assert '<body name="arm">' in src
    path.write_text(src.replace('<body name="arm">', '<body name="arm" pos="0 NaN 0">'))
    exp = tmp_path / "e.toml"
    exp.write_text(f'[experiment]\niterations = 2\n[plant]\nmjcf = "{path}"\n')
    proc = subprocess.run([sys.executable, "-m", "mjilc.cli", "run", str(exp), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "plant.mjcf" in lines[0] and "not finite" in lines[0] and not (tmp_path / "out").exists()


@pytest.mark.parametrize("q, qd, named", [([1e25, 0.0], None, "q[0]"), ([0.0, 0.0], [0.0, 1e25], "qd[1]")])
def test_an_arm_pose_or_velocity_of_1e25_is_refused_before_mujoco_resets_it(q, qd, named):
    from mjilc.plants.arm import MujocoArm

    arm = MujocoArm("two_link")
    with pytest.raises(ConfigError, match=re.escape(named)):
        arm.reset(q=q, qd=qd)


@pytest.mark.parametrize("key", ["kp", "kd", "ki"])
def test_arm_gains_of_1e25_are_refused_up_front(key):
    assert "unstable" in _refused(_with(ARM, **{f"controller__{key}": 1e25}))


def test_the_bounds_table_agrees_with_the_config_constants():
    assert limits.MAX_TORQUE == config.MAX_TORQUE and limits.MAX_ANGLE == config.MAX_ANGLE
    assert limits.MAX_RUN_BYTES == config.MAX_RUN_BYTES
    for name, bound in limits.BOUNDS.items():
        assert bound.reason and bound.unit, name


# --- 2. NaN and inf in every number of a file ------------------------------------------------------------------

def _float_keys():
    for table, keys in SCHEMA.items():
        if table.startswith("servo") or table in ("plant.bench",):
            continue
        for name, key in keys.items():
            if key.type in ("float", "floats"):
                yield table, name, key


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_nan_and_inf_in_any_number_of_an_experiment_file_are_refused(value):
    # every float key of the schema, in the single joint's and the arm's file: one ConfigError, never a traceback
    for table, name, key in _float_keys():
        for base in (JOINT, ARM):
            raw = copy.deepcopy(base)
            v = [value] * (key.length or 1) if key.type == "floats" else value
            if table == "approach":
                raw["approach"][0][name] = v
            else:
                t = raw
                for part in table.split("."):
                    t = t.setdefault(part, {})
                t[name] = v
            with pytest.raises(ConfigError):
                config.build(raw)


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf"])
def test_a_reference_csv_with_nan_or_inf_ends_in_one_line_exit_2(tmp_path, cell):
    (tmp_path / "r.csv").write_text(f"t,r\n0,0\n0.01,{cell}\n0.02,0\n")
    exp = tmp_path / "e.toml"
    exp.write_text('[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n'
                   '[reference]\nkind = "csv"\nfile = "r.csv"\n')
    proc = subprocess.run([sys.executable, "-m", "mjilc.cli", "run", str(exp), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "non-finite" in lines[0] and "reference.file" in lines[0]


# --- 3. the memory estimate counts what an Episode holds --------------------------------------------------------

@pytest.mark.parametrize("robot", ["", "two_link"])
def test_the_estimate_per_trial_is_the_bytes_a_real_episode_holds(robot):
    from mjilc.learning.driver import drive
    from mjilc.experiments.runner import learners_for

    exp = config.build(_with(ARM if robot else JOINT, experiment__iterations=1))
    learners = learners_for(exp, "analytic")
    drive(learners, 1)
    ep = learners[0].result().episodes[0]
    held = sum(a.nbytes for a in ep.arrays().values())
    est = limits.episode_bytes(exp.reference.N, exp.reference.n_joints, config.episode_arrays())
    assert est == held  # exact: t (N,) and 12 arrays (N, n) of float64


def test_the_arm_estimate_scales_with_its_joints():
    approaches = config.build(JOINT).approaches  # conventional: no regressors, the trials only
    one = config.check_resources(1000, 10, approaches, n_joints=1)
    six = config.check_resources(1000, 10, approaches, n_joints=6)
    # 1 + 12 n arrays: 13 for one joint, 73 for six (the old estimate, 13 for any arm, was 5.6 x low on the PUMA 560: docs/faults.md)
    assert six / one == pytest.approx(73 / 13)


def test_a_billion_trials_on_the_arm_are_refused_naming_the_estimate():
    msg = _refused(_with(ARM, experiment__iterations=10**9))
    assert "GiB in memory" in msg and "experiment.iterations" in msg


# --- 4. MuJoCo's warning counters on the lock-step batch path ---------------------------------------------------

def test_the_batch_carries_mujocos_instability_counters_back_to_each_plant():
    from mjilc.control.batch import MujocoBatch
    from mjilc.plants.mujoco import MujocoJoint
    from mjilc.sanity import mujoco_warnings

    plants = [MujocoJoint(), MujocoJoint()]
    for p in plants:
        p.reset()
    batch = MujocoBatch(plants, 0.01, threads=1)
    x, v = batch.positions()
    batch.step(x, v, np.array([1e30, 0.0]))  # member 0: a control past mjMAXVAL, MuJoCo resets it
    for _ in range(5):  # then ordinary samples: the reset member's state is finite again
        x, v = batch.step(x, v, np.zeros(2))
    assert np.all(np.isfinite(x))
    batch.finish(x, v)
    assert "mjWARN_BADCTRL" in mujoco_warnings(plants[0])
    assert mujoco_warnings(plants[1]) == {}


def test_a_lockstep_member_flagged_unstable_fails_the_run_naming_it():
    import mjilc
    from mjilc import reference
    from mjilc.learning.driver import Learner, drive
    from mjilc.control.feedback import ControllerParams

    learners = [Learner(kind, plant=mjilc.MujocoJoint(), reference=reference.paper(duration=1.0), seed=0,
                        controller=ControllerParams(kp=kp, kd=kd))
                for kind, kp, kd in (("conventional", 1e7, 0.0), ("parametric", 12.7, 0.4))]
    drive(learners, 2, batch=True, threads=1, stop="member")
    bad = learners[0].result()  # a failure ends the run (every approach), naming the approach that failed
    assert bad.status == "failed" and "MuJoCo flagged the simulation unstable" in bad.message
    assert "'conventional', trial 0" in bad.message


# --- 5. the --out probe inside --out, and a full disk mid-sweep -------------------------------------------------

def test_the_probe_of_a_new_out_is_made_inside_it_and_nothing_stays(tmp_path, monkeypatch):
    import tempfile

    from mjilc import outputs

    seen = []
    real = tempfile.mkstemp

    def spy(*args, **kwargs):
        seen.append(Path(kwargs["dir"]))
        return real(*args, **kwargs)

    monkeypatch.setattr(outputs.tempfile, "mkstemp", spy)
    out = tmp_path / "a" / "b" / "out"
    outputs.check_output_dir(out)
    assert seen == [out]  # not tmp_path, the nearest existing parent
    assert list(tmp_path.iterdir()) == []  # the folders made for the probe are gone again


def test_a_new_out_that_cannot_be_made_is_one_line(tmp_path):
    from mjilc import outputs

    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="not a folder"):
        outputs.check_output_dir(tmp_path / "file" / "out")


SWEEP = textwrap.dedent("""
    [experiment]
    iterations = 2
    [plant]
    kind = "analytic"
    [outputs]
    figures = false
    [sweep]
    seed_count = 2
    """)


def test_a_full_disk_mid_sweep_ends_failed_and_sweep_json_says_so(tmp_path, monkeypatch, capsys):
    from mjilc import cli
    from mjilc.experiments import sweep

    path = tmp_path / "s.toml"
    path.write_text(SWEEP)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "sweep.csv"))

    monkeypatch.setattr(sweep, "write_sweep_csv", full)  # the writer after the tasks: the disk is full
    status = cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert status == 1 and len(err) == 1 and "No space left on device" in err[0], err
    summary = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert summary["status"] == "failed" and "ENOSPC" in summary["message"]  # before: "running"


def test_sweep_failed_rewrites_in_place_when_even_the_temporary_file_finds_no_space(tmp_path):
    from mjilc import disk

    (tmp_path / "sweep.json").write_text(json.dumps({"status": "running", "message": "x" * 400}))

    def no_space(path, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    msg = disk.sweep_failed(tmp_path, OSError(errno.ENOSPC, "No space left on device"), write_json=no_space)
    assert json.loads((tmp_path / "sweep.json").read_text())["status"] == "failed" and "free space" in msg


def test_a_real_full_disk_mid_sweep_ends_failed_and_sweep_json_says_so(tmp_path):
    # a private 4 MiB tmpfs (root, a mount namespace of its own): the sweep starts (sweep.json "running"), then
    # `dd` fills the file system to its last block while the tasks run, so the sweep's next write finds ENOSPC
    import shutil

    if shutil.which("unshare") is None:
        pytest.skip("no unshare here")
    disk, err = tmp_path / "disk", tmp_path / "err.txt"
    disk.mkdir()
    (tmp_path / "s.toml").write_text(SWEEP.replace("iterations = 2", "iterations = 40").replace("seed_count = 2",
                                                                                              "seed_count = 6"))
    script = (f"mount -t tmpfs -o size=4m tmpfs {disk} || exit 99; "
              f"{sys.executable} -m mjilc.cli sweep {tmp_path / 's.toml'} --out {disk / 'out'} --workers 1 --quiet "
              f"2> {err} & pid=$!; "
              f"while [ ! -s {disk / 'out' / 'sweep.json'} ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; "
              f"dd if=/dev/zero of={disk / 'fill'} bs=4k 2>/dev/null; "
              f"wait $pid; echo \"exit=$?\"; cat {disk / 'out' / 'sweep.json'}")
    r = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=600,
                       cwd=ROOT)
    if r.returncode == 99 or "exit=" not in r.stdout:
        pytest.skip(f"no private tmpfs here: {r.stderr.strip()[:200]}")
    head, _, body = r.stdout.partition("\n")
    lines = [line for line in err.read_text().splitlines() if line.strip()]
    assert head == "exit=1" and len(lines) == 1 and "No space left on device" in lines[0], (head, lines)
    summary = json.loads(body)
    assert summary["status"] == "failed" and "ENOSPC" in summary["message"]


@pytest.mark.parametrize("table, needle", [
    ("seed_count = 1000000000", "sweep.seed_count = 1000000000 is above the bound of 1000000 tasks"),
    # 1000 x 1000 values: 10^6 grid points, each built before the first task (minutes per 10^4 of them)
    ('seed_count = 2\n[sweep.grid]\n"noise.variance" = [' + ", ".join(f"{1e-6 * (k + 1):.6g}" for k in range(1000))
     + ']\n"plant.fc" = [' + ", ".join(f"{1e-3 * (k + 1):.6g}" for k in range(1000)) + "]",
     "sweep.grid has 1000000 points (1000 (noise.variance) x 1000 (plant.fc)), above the bound of 10000"),
    ('seed_count = 200\n[sweep.grid]\n"plant.fc" = [' + ", ".join(f"{1e-4 * (k + 1):.6g}" for k in range(6000)) + "]",
     "this sweep has 1200000 tasks (6000 grid points x 200 seeds), above the bound of 1000000 tasks"),
])
def test_a_sweep_past_its_size_bounds_is_refused_before_any_list_is_made(tmp_path, table, needle):
    # seed_count = 1e9 made a list of 10^9 seeds (the kernel killed the process: found by scripts/probe_faults.py)
    from mjilc.experiments.sweep_plan import MAX_GRID_POINTS, MAX_TASKS, load_sweep

    assert (MAX_TASKS, MAX_GRID_POINTS) == (limits.MAX_TRIALS, 10**4)  # a task is at least one trial
    path = tmp_path / "s.toml"
    path.write_text('[experiment]\niterations = 3\n[plant]\nkind = "analytic"\n[sweep]\n' + table + "\n")
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_both_plants_are_bounded_together(tmp_path):
    # the file is bounded for one plant; `--plant both` keeps both plants' trials, so run_experiment checks the
    # estimate again for two: iterations chosen so that one plant's trials are ~3/4 of the bound (accepted by
    # build) and two plants' ~3/2 (refused, naming --plant both, before the output folder exists)
    from mjilc.experiments.runner import run_experiment

    raw = {"plant": {"kind": "analytic"}, "outputs": {"rerun": False, "figures": False},
           "approach": [{"name": "I", "kind": "conventional"}]}
    probe = config.build({**raw, "experiment": {"iterations": 1}})
    per_trial = limits.episode_bytes(probe.reference.N, 1, config.episode_arrays())
    iterations = int(0.75 * config.MAX_RUN_BYTES / per_trial)
    assert iterations <= limits.MAX_TRIALS  # the trial count's own bound does not decide it
    exp = config.build({**raw, "experiment": {"iterations": iterations}})  # one plant: within the bound
    out = tmp_path / "out"  # a file: were the bound not checked first, the folder's own refusal would answer
    out.write_text("kept")  # (a different message) instead of a run of some 10^5 trials
    with pytest.raises(ConfigError, match=r"x 2 plants \(--plant both\)\), above the bound of 4 GiB"):
        run_experiment(exp, out, plants=("mujoco", "analytic"), quiet=True)
    assert out.read_text() == "kept"
