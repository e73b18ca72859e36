"""Fault injection on the input side: bad input refused up front in one line naming the key, outputs kept
inside their folder, unwritable folders found before anything is simulated, complete files after kill -9.

Faults are injected as the machine allows (docs/faults.md): a read-only folder under setpriv without
CAP_DAC_OVERRIDE (root ignores chmod), a full disk as a tiny tmpfs in a private mount namespace, a device
file from os.mknod. Each test skips, saying why, where the machine refuses the injection.
"""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.signal import cont2discrete

from mjilc import ConfigError
from mjilc.cli import main
from mjilc.io.config import build, load
from mjilc.io.outputs import (
    atomic_write, check_name, check_output_file, check_writable, output_path, prepare_output_dir, write_json,
)
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.mjcf_checks import check_spec, load_spec
from mjilc.plants.mujoco import asset_path
from mjilc.analysis.stability import check_loop, closed_loop_matrix, loop_poles
from support import DEADLINE_S, spawned, wait_until

WT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(WT)}
SMALL = ('[experiment]\nname = "small"\niterations = 2\n[plant]\nkind = "analytic"\n'
         '[[approach]]\nkind = "conventional"\n[outputs]\nfigures = false\nrerun = false\n')


def cli(*args, cwd=None, prefix=()):
    return subprocess.run([*prefix, sys.executable, "-m", "mjilc.cli", *args], capture_output=True, text=True,
                          env=ENV, cwd=cwd, timeout=300)


def one_line_exit_2(argv, capsys, *needles):
    """main(argv) exits 2 with one stderr line holding every needle; returns that line."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for needle in needles:
        assert needle in err, err
    return err


def experiment(tmp_path, text, name="e.toml"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


# --- undecodable and pathological files -------------------------------------------------------------------

@pytest.mark.parametrize("text, needles", [
    (b'[experiment]\nname = "caf\xe9"\n', ("not UTF-8", "line 2", "0xe9")),
    (b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n", ("nested too deeply",)),
    (b"a = " + b"{b=" * 5000 + b"1" + b"}" * 5000 + b"\n", ("nested too deeply",)),
    (b"[experiment]\nname = 'x\n", ("malformed TOML",)),
])
def test_undecodable_or_deep_toml_is_one_line_and_creates_nothing(tmp_path, capsys, text, needles):
    out = tmp_path / "out"
    one_line_exit_2(["run", str(experiment(tmp_path, text)), "--out", str(out)], capsys, *needles)
    assert not out.exists()


def test_experiment_file_that_is_a_device_is_refused_without_reading(capsys):
    one_line_exit_2(["run", "/dev/zero"], capsys, "not a regular file")


@pytest.mark.parametrize("csv_bytes, needles", [
    (b"t,r\n0,0\n0.01,\xff\n", ("not UTF-8", "line 3", "0xff")),
    (b"t,r\n0,0\n0.01," + b"7" * 200_000 + b"\n", ("line 3", "not CSV")),
    (b"t,r\n0,0\n0.01,nan\n", ("non-finite",)),
    (b"", ("needs columns",)),
])
def test_bad_reference_csv_names_reference_file(tmp_path, capsys, csv_bytes, needles):
    (tmp_path / "r.csv").write_bytes(csv_bytes)
    p = experiment(tmp_path, '[reference]\nkind = "csv"\nfile = "r.csv"\n')
    one_line_exit_2(["run", str(p), "--out", str(tmp_path / "out")], capsys, 'reference.file = "r.csv"', *needles)
    assert not (tmp_path / "out").exists()


# --- experiment.name and output paths ---------------------------------------------------------------------

@pytest.mark.parametrize("name, needle", [
    ("../escaped", "path separator"), ("sub/dir", "path separator"), ("", "is empty"), ("x" * 300, "300 bytes"),
    (".hidden", "starts with '.'"), ("..", "starts with '.'"), ("a\nb", "control character"), (" a", "space"),
    ("é" * 60, "120 bytes"),
])
def test_experiment_name_must_be_a_file_name_component(tmp_path, capsys, name, needle):
    p = experiment(tmp_path, f"[experiment]\nname = {json.dumps(name)}\n")
    out = tmp_path / "out"
    one_line_exit_2(["run", str(p), "--out", str(out)], capsys, "experiment.name", needle)
    assert not out.exists() and not (tmp_path / "escaped.rrd").exists()


def test_safe_names_pass_unchanged():
    for name in ("paper", "run 2", "III-1_seed.3", "é" * 50):
        assert check_name(name) == name


def test_output_path_stays_inside_the_folder(tmp_path):
    assert output_path(tmp_path, "a.rrd") == (tmp_path / "a.rrd").resolve()
    (tmp_path / "link.json").symlink_to("/etc/passwd")
    for bad in ("../a.rrd", "sub/" + "../" * 2 + "a", "/etc/passwd", "link.json"):
        with pytest.raises(ConfigError, match="outside the output folder"):
            output_path(tmp_path, bad)


def test_bench_out_refuses_device_folder_and_symlink(tmp_path, capsys):
    dev = tmp_path / "fakenull"
    try:
        os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("mknod needs CAP_MKNOD here")
    one_line_exit_2(["bench", "--quick", "--out", str(dev)], capsys, "not a regular file")
    assert stat.S_ISCHR(os.lstat(dev).st_mode)  # the device is still a device
    one_line_exit_2(["bench", "--quick", "--out", str(tmp_path)], capsys, "is a folder")
    target = tmp_path / "elsewhere.json"
    target.write_text("keep")
    (tmp_path / "link.json").symlink_to(target)
    one_line_exit_2(["bench", "--quick", "--out", str(tmp_path / "link.json")], capsys, "is a symlink")
    assert target.read_text() == "keep"
    assert check_output_file(tmp_path / "new.json") == tmp_path / "new.json"


def test_atomic_write_never_replaces_a_device_and_cleans_up_on_every_exception(tmp_path):
    dev = tmp_path / "fakenull"
    try:
        os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("mknod needs CAP_MKNOD here")
    with pytest.raises(ConfigError, match="not a regular file"):
        write_json(dev, {"a": 1})
    assert stat.S_ISCHR(os.lstat(dev).st_mode)
    target = tmp_path / "a.json"
    write_json(target, {"old": True})
    for exc in (OSError(28, "No space left on device"), KeyboardInterrupt()):
        def failing(tmp, exc=exc):
            Path(tmp).write_text("half")
            raise exc
        with pytest.raises(type(exc)):
            atomic_write(target, failing)
        assert json.loads(target.read_text()) == {"old": True}
        assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "fakenull"]


# --- unwritable and full output folders, found before simulating -----------------------------------------

NO_DAC = ("setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner",
          "--inh-caps", "-dac_override,-dac_read_search,-fowner")


def _setpriv_works(tmp_path) -> bool:
    ro = tmp_path / "probe_ro"
    ro.mkdir()
    ro.chmod(0o555)
    if shutil.which("setpriv") is None or subprocess.run([*NO_DAC, "true"], capture_output=True).returncode != 0:
        return False  # setpriv missing, or not allowed to change the capability sets (not root)
    r = subprocess.run([*NO_DAC, "sh", "-c", f"touch {ro}/x"], capture_output=True)
    ro.chmod(0o755)
    return r.returncode != 0


def _cli_lines(cases) -> str:
    """A Python command running `main(argv)` for each argv in one interpreter, printing 'status|stderr' per case."""
    body = "; ".join(f"print(run({list(map(str, argv))!r}))" for argv in cases)
    return (f"{sys.executable} -c \"import contextlib, io\nfrom mjilc.cli import main\n"
            f"def run(a):\n    e = io.StringIO()\n    with contextlib.redirect_stderr(e):\n        s = main(a)\n"
            f"    return f'{{s}}|{{e.getvalue().strip()}}'\n{body}\"")


def _results(stdout: str) -> list[tuple[int, str]]:
    return [(int(line.split("|", 1)[0]), line.split("|", 1)[1]) for line in stdout.strip().splitlines()]


def test_read_only_folder_is_refused_before_simulating(tmp_path):
    if not _setpriv_works(tmp_path):
        pytest.skip("setpriv cannot drop CAP_DAC_OVERRIDE here")
    exp = experiment(tmp_path, SMALL)
    ro = tmp_path / "ro"
    (ro / "existing").mkdir(parents=True)
    (ro / "existing").chmod(0o555)
    ro.chmod(0o555)
    try:
        cases = [("run", exp, "--out", ro / "new"), ("run", exp, "--out", ro / "existing")]
        r = subprocess.run([*NO_DAC, "sh", "-c", _cli_lines(cases)], capture_output=True, text=True, env=ENV,
                           timeout=300)
        (s1, e1), (s2, e2) = _results(r.stdout)
        assert s1 == 2 and "cannot create output folder" in e1 and "Permission denied" in e1, e1
        assert s2 == 2 and "is not writable: Permission denied" in e2, e2
        assert not (ro / "new").exists() and list((ro / "existing").iterdir()) == []  # nothing simulated or written
    finally:
        (ro / "existing").chmod(0o755)
        ro.chmod(0o755)


def test_full_disk_is_refused_before_simulating(tmp_path):
    exp = experiment(tmp_path, SMALL)
    small, full = tmp_path / "small", tmp_path / "full"
    small.mkdir()
    full.mkdir()
    # a 150 KiB file system (below MIN_FREE_BYTES = 1 MiB), and one filled to the last block (the probe's write fails)
    script = (f"mount -t tmpfs -o size=150k tmpfs {small} && mount -t tmpfs -o size=150k tmpfs {full} && "
              f"mkdir {full}/o && (dd if=/dev/zero of={full}/fill bs=4k 2>/dev/null; true) && "
              + _cli_lines([("run", exp, "--out", small / "o"), ("run", exp, "--out", full / "o")]))
    r = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, env=ENV, timeout=300)
    if r.returncode != 0 or not r.stdout.strip():
        pytest.skip(f"no private tmpfs here: {r.stderr.strip()[:200]}")
    (s1, e1), (s2, e2) = _results(r.stdout)
    assert s1 == 2 and "KiB free" in e1, e1
    assert s2 == 2 and "No space left on device" in e2, e2


def test_check_writable_turns_enospc_at_the_file_layer_into_one_line(tmp_path, monkeypatch):
    def no_space(fd, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "write", no_space)
    with pytest.raises(ConfigError, match="cannot be written: No space left on device"):
        check_writable(tmp_path)
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []  # the probe is gone


# --- kill -9: every file on disk is complete, leftovers are cleaned on reuse ------------------------------

def _complete(path: Path) -> bool:
    data = path.read_bytes()
    if path.suffix == ".json":
        json.loads(data)
        return True
    if path.suffix == ".csv":
        rows = [line.split(",") for line in data.decode().splitlines()]
        return len(rows) >= 2 and rows[0][0] == "iteration" and all(len(r) == len(rows[0]) for r in rows)
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")
    if path.suffix == ".rrd":
        return data.startswith(b"RRF2") and b"RRF2FOOT" in data[-64:]
    raise AssertionError(f"unexpected output {path.name}")


@pytest.mark.parametrize("kill_after", ["error_norms.csv", "fig3.png"])  # while learning; while writing outputs
def test_kill_9_leaves_only_complete_files(tmp_path, kill_after):
    out = tmp_path / "out"
    with spawned([sys.executable, "-m", "mjilc.cli", "paper", "--plant", "analytic", "--out", str(out), "--quiet"],
                 env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as proc:
        wait_until((out / kill_after).exists, kill_after, proc=proc)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=DEADLINE_S)
    for p in out.iterdir():
        if p.name.startswith("."):
            assert p.name.endswith(".tmp")  # a temporary a writer was killed in; cleaned below
        else:
            assert _complete(p), p.name
    (out / ".summary.json.abcd1234.tmp").write_text("{")  # a leftover as a killed atomic_write leaves it
    kept = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    prepare_output_dir(out, force=True)
    assert sorted(p.name for p in out.iterdir()) == kept


def test_leftover_temporaries_alone_do_not_make_a_folder_non_empty(tmp_path):
    (tmp_path / ".fig3.png.x1y2z3w4.tmp").write_bytes(b"\x89PNG")
    prepare_output_dir(tmp_path)
    assert list(tmp_path.iterdir()) == []


# --- the loop's stability ---------------------------------------------------------------------------------

def _characteristic_roots(J, fv, kp, kd, T, ki=0.0):
    """Closed-loop poles from transfer functions, independently of the state space: 1 + C(z) P(z) = 0 with
    P the ZOH of 1/(J s^2 + fv s) (scipy) and C(z) = kp + (kd/T)(1 - 1/z) + ki T z/(z - 1)."""
    num, den, _ = cont2discrete(([1.0], [J, fv, 0.0]), T, method="zoh")
    num_p, den_p = np.trim_zeros(np.ravel(num), "f"), np.ravel(den)
    # C(z) = [ (kp + kd/T) z^2 - (kp + 2 kd/T) z + kd/T + ki T z^2 ] / (z (z - 1))  (PD: times (z - 1)/(z - 1))
    num_c = np.array([kp + kd / T + ki * T, -(kp + 2 * kd / T), kd / T])
    den_c = np.array([1.0, -1.0, 0.0])
    if ki == 0.0:  # the PD alone: C(z) = ((kp + kd/T) z - kd/T) / z
        num_c, den_c = np.array([kp + kd / T, -kd / T]), np.array([1.0, 0.0])
    return np.roots(np.polyadd(np.polymul(den_p, den_c), np.polymul(num_p, num_c)))


@pytest.mark.parametrize("J, fv, kp, kd, T, ki", [
    (0.0094, 0.01, 12.7, 0.4, 0.01, 0.0), (0.0094, 0.01, 12.7, 0.4, 0.025, 0.0), (0.0094, 0.0, 1e6, 0.4, 0.01, 0.0),
    (0.05, 0.3, 3.0, 0.05, 0.002, 0.0), (0.0094, 0.01, 12.7, 0.4, 0.01, 5.0), (0.0094, 0.01, 12.7, 0.4, 0.01, 400.0),
])
def test_poles_match_the_characteristic_polynomial(J, fv, kp, kd, T, ki):
    poles = loop_poles(JointParams(J=J, fv=fv), ControllerParams(kp=kp, kd=kd, T=T), ki).poles
    roots = _characteristic_roots(J, fv, kp, kd, T, ki)
    assert poles.size == roots.size  # 3 for the PD (x, x', q), 4 with the integral state
    # measured: the two computations agree to <= 4.3e-14 relative over these cases (the kp = 1e6 loop is the
    # worst); 1e-9 is rounding of two different cubic/quartic solvers with margin, and far below any pole gap here
    for z in poles:
        assert np.min(np.abs(roots - z)) <= 1e-9 * max(1.0, abs(z)), (z, roots)


def test_unstable_gain_diverges_in_the_simulated_loop_and_stable_one_does_not():
    from mjilc.control.loop import run_episode
    from mjilc.plants import AnalyticJoint
    from mjilc.control.reference import from_samples

    joint = JointParams(fc=0.0)  # the friction-free loop of the check
    r = np.full(300, 0.01)
    r[0] = 0.0
    ref = from_samples(r, 0.01, velocity=np.zeros(300))
    # the check's own boundary, ~53.46 N m/rad at the paper's K_D and T
    with pytest.raises(ConfigError) as info:
        check_loop(joint, ControllerParams(kp=1e6))
    bound = float(str(info.value).split("stable up to about ")[1].split(" ")[0])
    # 10 % either side of the boundary: largest poles |z| = 0.977 and 1.022 (loop_poles), so the 200 samples
    # between the windows shrink the error ~100-fold or grow it ~70-fold, far beyond the step's own transient
    for kp, grows in ((0.9 * bound, False), (1.1 * bound, True)):
        ep = run_episode(AnalyticJoint(joint), ref, controller=ControllerParams(kp=kp), noise_variance=0.0)
        early, late = np.max(np.abs(ep.e[50:100])), np.max(np.abs(ep.e[250:]))
        assert (late > early) == grows, (kp, early, late)
    assert check_loop(joint, ControllerParams(kp=0.9 * bound)).stable


@pytest.mark.parametrize("toml, needles", [
    ("[controller]\nkp = 1e6\n", ("controller.kp", "unstable", "stable up to about")),
    ("[controller]\nkp = -1.0\n", ("controller.kp", "unstable")),
    ("[controller]\nT = 0.025\n", ("controller.T", "unstable")),
    ("[plant]\nJ = 1e-300\n", ("plant.J", "degenerate")),
    ("[controller]\nki = 1e5\n", ("controller.ki = 100000.0", "unstable")),  # the PID's integral state
    ("[controller]\nJ_ff = 1e306\n", ("controller.J_ff = 1e+306", "feed-forward")),  # overflowed mid-run before
    ("[reference]\namplitude = 1e307\n", ("reference.amplitude", "|r| = 1e+307")),  # gave ||r - x|| = inf
    ("[noise]\nvariance = 1e300\n", ("noise.variance", "5 standard deviations")),  # MuJoCo reset, exit 0 before
    ("[plant]\nfc = 1e300\n", ("plant.fc", "1e+09 N m")),
    ("[plant.mujoco]\ntimestep = 1e-9\n", ("plant.mujoco.timestep", "1e+07 MuJoCo steps")),  # ran for hours before
])
def test_unstable_degenerate_or_overflowing_input_refused_naming_the_keys(tmp_path, capsys, toml, needles):
    out = tmp_path / "out"
    one_line_exit_2(["run", str(experiment(tmp_path, toml)), "--out", str(out)], capsys, *needles)
    assert not out.exists()


def test_closed_loop_matrix_without_ki_is_the_lifted_loop_model():
    from mjilc.analysis.lifted import loop_model

    assert np.array_equal(closed_loop_matrix(JointParams(), ControllerParams()), loop_model().A)


# --- MJCF overrides ---------------------------------------------------------------------------------------

ASSET = asset_path().read_text()


@pytest.mark.parametrize("edit, needle", [
    (('gear="1"', 'gear="2"'), "gear 2"),
    (('gear="1"', 'gear="-1"'), "gear -1"),
    (('axis="0 0 1"', 'axis="0 0 1" range="-1 1"'), "joint limit"),
    (('axis="0 0 1"', 'axis="0 0 1" limited="true" range="-1 1"'), "joint limit"),
    (('axis="0 0 1"', 'axis="0 0 1" stiffness="3"'), "stiffness"),
    (('axis="0 0 1"', 'axis="0 0 1" actuatorfrcrange="-1 1"'), "actuator force"),
    (('</actuator>', '<position joint="joint" kp="5"/></actuator>'), "2 actuators"),
    (('<motor name="motor" joint="joint" gear="1"', '<general name="motor" joint="joint" gear="1" dyntype="filter"'),
     "activation dynamics"),
    (('</body>', '</body><body pos="1 0 0"><joint name="j2"/><geom size="0.1"/></body>'), "2 joint(s)"),
    (('<flag contact="disable"/>', '<flag frictionloss="disable" contact="disable"/>'), 'frictionloss="disable"'),
    (('<flag contact="disable"/>', ''), None),  # contacts on, but no geoms collide: still eq. 28-29
    ("floor", "collide"),  # contacts on, a floor in the world and a geom on the arm that can touch it
])
def test_mjcf_that_changes_the_physics_is_refused_naming_plant_mjcf(tmp_path, capsys, edit, needle):
    if edit == "floor":
        xml = ASSET.replace('<flag contact="disable"/>', "").replace(
            "<worldbody>", '<worldbody><geom type="plane" size="1 1 0.1"/>').replace(
            "<inertial", '<geom size="0.05" pos="0 0 0.02"/><inertial')
    else:
        assert edit[0] in ASSET
        xml = ASSET.replace(*edit)
    (tmp_path / "j.xml").write_text(xml)
    p = experiment(tmp_path, '[plant]\nmjcf = "j.xml"\n[experiment]\niterations = 1\n[[approach]]\nkind = "conventional"\n')
    if needle is None:
        build({"plant": {"mjcf": "j.xml"}}, base=tmp_path)  # accepted
        return
    one_line_exit_2(["run", str(p), "--out", str(tmp_path / "out")], capsys, 'plant.mjcf = "j.xml"', needle)
    assert not (tmp_path / "out").exists()


def test_malformed_mjcf_names_the_file_the_key_and_the_line(tmp_path, capsys):
    (tmp_path / "bad.xml").write_text("<mujoco>\n<worldbody>\n<body>\n</worldbody>\n</mujoco>\n")
    p = experiment(tmp_path, '[plant]\nmjcf = "bad.xml"\n')
    one_line_exit_2(["run", str(p), "--out", str(tmp_path / "out")], capsys, 'plant.mjcf = "bad.xml"',
                    str(tmp_path / "bad.xml"), "XML parse error", "Line number")


def test_bundled_asset_passes_the_checks():
    check_spec(load_spec(asset_path()), asset_path())
    assert mujoco.MjSpec.from_file(str(asset_path())) is not None


# --- keys named for options that fail only once run; resource bounds --------------------------------------

def test_velocity_window_too_short_names_the_key(tmp_path, capsys):
    p = experiment(tmp_path, '[[approach]]\nkind = "parametric"\nvelocity_window = 1e-6\n')
    one_line_exit_2(["run", str(p), "--out", str(tmp_path / "out")], capsys, "approach[0].velocity_window = 1e-06 s")


@pytest.mark.parametrize("toml, needles", [
    ("[reference]\nduration = 1e6\n", ("reference.duration", "MAX_SAMPLES")),
    ("[reference]\nduration = 1e300\n[controller]\nT = 1e-300\n", ("controller.T",)),  # not an overflow traceback
    ("[reference]\nduration = 20000\n[experiment]\niterations = 50\n", ("GiB", "reference.duration",
                                                                        "experiment.iterations")),
    ('[reference]\nduration = 400\n[[approach]]\nkind = "parametric"\nbasis = "bspline"\nn_breakpoints = 20001\n',
     ("approach[0].n_breakpoints", "at most 1000")),
])
def test_resource_requests_past_the_bound_are_refused_up_front(tmp_path, capsys, toml, needles):
    one_line_exit_2(["run", str(experiment(tmp_path, toml)), "--out", str(tmp_path / "out")], capsys, *needles)
    assert not (tmp_path / "out").exists()


def test_analyze_refuses_a_lifted_model_past_the_bound(capsys, tmp_path):
    one_line_exit_2(["analyze", "--T", "1e-5", "--out", str(tmp_path / "a")], capsys, "--T", "N = 400000", "4096")
    assert not (tmp_path / "a").exists()


def test_long_reference_runs_in_memory_linear_in_n():
    from mjilc.io.config import check_resources, episode_arrays
    from mjilc.learning.approach import Approach

    exp = build({})  # the paper's five approaches
    approaches = (*exp.approaches, Approach("norm-optimal"))  # r2 = 10: the O(N) Riccati solver, never dense
    est = [check_resources(n, 3, approaches, controller=exp.controller, joint=exp.joint)
           for n in (100_000, 200_000, 300_000)]
    assert est[2] - 2 * est[1] + est[0] == 0  # affine in N: no N^2 term (integers, exact)
    assert est[0] >= 3 * len(approaches) * episode_arrays() * 8 * 100_000
