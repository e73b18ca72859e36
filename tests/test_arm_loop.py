"""The arm in closed loop: the reference arm as a plant, the PID design rule against an independent sampled-loop
computation, the inverse-dynamics feed-forward against Pinocchio's RNEA, the arm references and the tool path
error by hand, MuJoCo against the reference arm in closed loop, determinism and bad input."""

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from mjilc import ConfigError
from mjilc.control.design import (InverseDynamicsFeedForward, cosine_reference, design_pid, quintic_reference,
                               sampled_spectral_radius, start_pose, tool_path_error)
from mjilc.control.loop import run_episode
from mjilc.plants import MujocoArm, ReferenceArm
from mjilc.plants.pinocchio import PinocchioArm
from mjilc.model.robot import TwoLinkParams, arm_params

PUMA = arm_params("puma560")
TWO = arm_params("two_link")


# --- the reference arm as a plant -------------------------------------------------------------------------

def test_reference_arm_is_a_plant_with_the_tables_friction():
    arm = ReferenceArm("puma560")
    assert arm.n_joints == 6 and arm.params is not None and arm.params.name == "puma560"
    assert arm.friction.fc_pos == tuple(PUMA.fc_pos) and arm.friction.fv == tuple(PUMA.damping)
    q0 = PUMA.pose("qn")
    arm.reset(q0)
    s = arm.state()
    assert np.array_equal(s, np.r_[q0, np.zeros(6)])
    # the gravity torque at rest holds the arm exactly: every joint stays stuck, nothing is integrated
    q, qd = arm.step(arm.gravity_torque(q0), 0.01)
    assert np.array_equal(q, q0) and np.array_equal(qd, np.zeros(6))
    arm.set_state(s)
    assert np.array_equal(arm.state(), s)
    assert ReferenceArm("two_link", friction="none").friction.fc_pos == (0.0, 0.0)


def test_reference_arm_without_pinocchio_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)  # makes `import pinocchio` raise ImportError
    with pytest.raises(ConfigError, match=r"pip install 'mjilc\[reference\]'") as info:
        ReferenceArm("puma560")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("bad, match", [({"robot": "puma"}, "unknown robot 'puma'"),
                                        ({"friction": "stribeck"}, "friction must be"),
                                        ({"params": TWO}, "params must be an ArmParams of puma560")])
def test_reference_arm_bad_input_is_one_line(bad, match):
    kwargs = {"robot": "puma560", **bad}
    with pytest.raises(ConfigError, match=match) as info:
        ReferenceArm(kwargs.pop("robot"), **kwargs)
    assert "\n" not in str(info.value)


# --- the PID design rule ------------------------------------------------------------------------------------

def test_design_rule_places_a_triple_pole_on_each_joints_inertia():
    q0 = start_pose(PUMA)
    d = design_pid(PUMA, q0, bandwidth=20.0, damping_ratio=1.0)
    m = np.diag(MujocoArm("puma560", friction="none").mass_matrix(q0))
    # (s + w)^3 = s^3 + 3w s^2 + 3w^2 s + w^3 times m_j; to rounding (products of three doubles)
    np.testing.assert_allclose(d.kd, 3 * m * 20.0, rtol=1e-14)
    np.testing.assert_allclose(d.kp, 3 * m * 400.0, rtol=1e-14)
    np.testing.assert_allclose(d.ki, m * 8000.0, rtol=1e-14)
    # armature included: joint 1's inertia at qn is its armature plus the links' inertia about z0
    assert d.inertia[0] > PUMA.armature[0] and 0 < d.spectral_radius < 1


@pytest.mark.parametrize("m, fv, w", [(0.5, 0.0, 20.0), (2.0, 1.0, 35.0), (0.1, 0.05, 80.0)])
def test_sampled_spectral_radius_matches_the_transfer_function_poles(m, fv, w):
    """One joint: the roots of 1 + C(z) G(z) = 0 with G the zero-order-hold discretisation of 1/(m s^2 + fv s)
    and C the backward-difference PID, computed by polynomials (no state space)."""
    T = 0.01
    kp, kd, ki = 3 * m * w * w, 3 * m * w, m * w ** 3
    if fv == 0:  # G(z) = T^2 (z + 1) / (2 m (z - 1)^2)
        num, den = np.array([T * T, T * T]) / (2 * m), np.polymul([1, -1], [1, -1])
    else:  # G(s) = 1/(s (m s + fv)): a = fv/m, G(z) = (b1 z + b0) / ((z - 1)(z - e^{-aT}))
        a = fv / m
        E = math.exp(-a * T)
        k = 1 / fv
        b1 = k * (T - (1 - E) / a)
        b0 = k * ((1 - E) / a - T * E)
        num, den = np.array([b1, b0]), np.polymul([1, -1], [1, -E])
    # C(z) = kp + (kd/T)(z - 1)/z + ki T z/(z - 1) = [(kp z + (kd/T)(z - 1))(z - 1) + ki T z^2] / (z (z - 1))
    c_num = np.polyadd(np.polymul([kp + kd / T, -kd / T], [1, -1]), [ki * T, 0, 0])
    c_den = np.polymul([1, 0], [1, -1])
    char = np.polyadd(np.polymul(c_den, den), np.polymul(c_num, num))
    rho_tf = float(np.max(np.abs(np.roots(char))))
    rho = sampled_spectral_radius(np.array([[m]]), np.array([fv]), kp, kd, ki, T)
    # eigenvalues of a 4x4 matrix against polynomial roots: both backward stable, ~1e-12 measured
    assert rho == pytest.approx(rho_tf, rel=1e-9)


def test_gains_that_make_the_loop_unstable_are_one_line():
    with pytest.raises(ConfigError, match=r"unstable \(spectral radius .* >= 1\); lower controller.bandwidth") as info:
        design_pid(PUMA, start_pose(PUMA), bandwidth=60.0)
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="unstable"):
        design_pid(TWO, start_pose(TWO), kd=[0.0, 0.0], ki=[1e5, 1e5])
    with pytest.raises(ConfigError, match="bandwidth has 2 values for 6 joints"):
        design_pid(PUMA, start_pose(PUMA), bandwidth=[10.0, 20.0])


# --- the inverse-dynamics feed-forward ------------------------------------------------------------------------

@pytest.mark.parametrize("gravity", [False, True])
@pytest.mark.parametrize("error", [(1.0, 0.0), ((1.2, 0.8, 1.1, 1.0, 0.9, 1.3), 0.5)])
def test_feedforward_is_pinocchios_rnea_of_the_nominal_model(gravity, error):
    nominal = PUMA.with_model_error(*error)
    ref = cosine_reference(PUMA, start_pose(PUMA), duration=1.0)
    ff = InverseDynamicsFeedForward(nominal, gravity_in_feedforward=gravity)
    u = ff.torque(ref)
    pin = PinocchioArm(params=nominal)
    want = np.array([pin.inverse_dynamics(q, v, a, damping=False) - (0.0 if gravity else pin.gravity_torque(q))
                     for q, v, a in zip(ref.r, ref.velocity, ref.acceleration)])
    # two independent rigid-body codes: relative gap ~1e-15 measured (the crosscheck's 1e-9 bound)
    assert np.abs(u - want).max() <= 1e-9 * np.abs(want).max()
    preload = ff.integral_preload(ref, None)
    if gravity:
        assert preload is None
    else:
        np.testing.assert_allclose(preload, pin.gravity_torque(ref.r[0]), rtol=1e-9, atol=1e-12)


def test_model_error_out_of_range_is_one_line():
    with pytest.raises(ConfigError, match=r"mass_scale\[0\] = 0.0 is outside") as info:
        InverseDynamicsFeedForward(PUMA.with_model_error(0.0))
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="payload"):
        PUMA.with_model_error(1.0, payload=-1.0)


# --- references and the tool path -------------------------------------------------------------------------

def test_cosine_reference_reverses_every_joint_within_the_limits():
    q0 = start_pose(PUMA)
    ref = cosine_reference(PUMA, q0)
    assert ref.r.shape == (400, 6) and ref.N * 6 <= 3000 and ref.T == 0.01
    np.testing.assert_array_equal(ref.r[0], q0)
    lim = PUMA.limits
    assert np.all(ref.r >= lim[:, 0]) and np.all(ref.r <= lim[:, 1])
    # every joint's velocity changes sign (reversals at t = 1, 2, 3 s)
    assert all(np.any(np.diff(np.sign(ref.velocity[1:, j])) != 0) for j in range(6))
    # velocity and acceleration are the derivatives: a central difference errs by at most T^2/6 times the
    # next derivative's peak, max(A) w^3 / 2 and max(A) w^4 / 2 (w = pi rad/s), plus 1 % for rounding
    w, A = math.pi, 1.0
    bound = 1.01 * ref.T ** 2 / 6 * A / 2
    np.testing.assert_allclose(np.gradient(ref.r, ref.T, axis=0)[1:-1], ref.velocity[1:-1], rtol=0, atol=bound * w ** 3)
    np.testing.assert_allclose(np.gradient(ref.velocity, ref.T, axis=0)[1:-1], ref.acceleration[1:-1], rtol=0,
                               atol=bound * w ** 4)
    with pytest.raises(ConfigError, match="joint 2 spans .* outside its limits") as info:
        cosine_reference(PUMA, q0, amplitude=(0.5, 3.5, 0.4, 0.8, 0.6, 1.0))
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="N \\* n = 3600 > 3000"):
        cosine_reference(PUMA, q0, duration=6.0)


def test_quintic_reference_rests_at_both_ends_and_moves_by_the_amplitude():
    q0 = start_pose(PUMA)
    A = np.array([0.3, -0.2, 0.2, 0.5, -0.4, 0.6])
    ref = quintic_reference(PUMA, q0, amplitude=A, move_time=1.0, dwell=0.5)
    assert ref.N == 350
    np.testing.assert_array_equal(ref.r[0], q0)
    np.testing.assert_allclose(ref.r[150], q0 + A, atol=1e-15)  # t = 1.5 s: in the middle dwell
    assert np.all(ref.velocity[:50] == 0) and np.all(ref.acceleration[-50:] == 0)
    # central difference of the velocity: error <= T^2/6 max|s''''| max|A| / tm^3, s'''' = 60 (12 x - 6) <= 360
    bound = 1.01 * ref.T ** 2 / 6 * 360 * 0.6
    np.testing.assert_allclose(np.gradient(ref.velocity, ref.T, axis=0)[51:149], ref.acceleration[51:149], rtol=0,
                               atol=bound)


def test_tool_path_error_by_hand_on_the_two_link_arm():
    """Joint 1 off by delta: the tip turns rigidly about the base, by 2 L sin(delta/2) with L the base-to-tip
    distance, and the tool frame by delta."""
    closed = TwoLinkParams()
    r = np.array([[0.3, 0.5], [-0.2, 1.0], [1.0, -0.7]])
    delta = 0.01
    err = tool_path_error(TWO, r, r + [delta, 0.0])
    L = np.array([np.linalg.norm(closed.tool_position(q)) for q in r])
    np.testing.assert_allclose(err.position, 2 * L * math.sin(delta / 2), rtol=1e-10)
    np.testing.assert_allclose(err.angle, delta, rtol=1e-10)
    zero = tool_path_error(PUMA, np.tile(start_pose(PUMA), (3, 1)), np.tile(start_pose(PUMA), (3, 1)))
    assert zero.max_position == 0.0 and zero.max_angle == 0.0


# --- the closed loop ---------------------------------------------------------------------------------------

def _episode(plant, params, duration=2.0, noise=0.0, seed=0):
    q0 = start_pose(params)
    ref = cosine_reference(params, q0, duration=duration)
    return run_episode(plant, ref, controller=design_pid(params, q0).controller(),
                       feedforward=InverseDynamicsFeedForward(params), noise_variance=noise, seed=seed)


@pytest.mark.parametrize("robot", ["puma560", "two_link"])
def test_closed_loop_mujoco_matches_the_reference_arm_with_friction(robot):
    """PID + inverse-dynamics feed-forward, the table's friction, every joint reversing: MuJoCo at its default
    timestep against the exact stick-slip reference arm."""
    p = arm_params(robot)
    mj = _episode(MujocoArm(robot), p)
    ref = _episode(ReferenceArm(robot), p)
    # measured 5.6e-6 (PUMA) and 4.0e-6 rad (two-link) at dt = 1e-4 s; first order in dt (docs/arm.md);
    # the goal of the single joint, 1e-4 rad, with the margin of the measured value
    assert np.abs(mj.x - ref.x).max() <= 1e-4
    # the reference arm starts exactly at rest: the preloaded integral holds it against gravity at r[0]
    np.testing.assert_array_equal(ref.x[0], ref.r[0])


def test_closed_loop_is_deterministic():
    a = _episode(MujocoArm("puma560"), PUMA, duration=1.0, noise=2.5e-5, seed=3)
    b = _episode(MujocoArm("puma560"), PUMA, duration=1.0, noise=2.5e-5, seed=3)
    for k, v in a.arrays().items():
        assert np.array_equal(v, getattr(b, k)), k


# --- the command line -------------------------------------------------------------------------------------

def test_crosscheck_two_link_passes_end_to_end(capsys):
    from mjilc.cli import main

    assert main(["crosscheck", "--robot", "two_link"]) == 0
    out = capsys.readouterr().out
    assert "closed loop PID + FF, table friction" in out and "at rest against gravity" in out
    assert out.strip().splitlines()[-1].endswith("passed, 0 failed")


@pytest.mark.parametrize("args, needle", [(["crosscheck", "--robot", "puma"], "unknown robot 'puma'"),
                                          (["crosscheck", "--robot", "two_link", "--timestep", "0.003"],
                                           "not a whole number of MuJoCo timesteps")])
def test_crosscheck_bad_robot_is_one_line_exit_2(args, needle, capsys):
    from mjilc.cli import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_crosscheck_without_pinocchio_names_the_extra(monkeypatch, capsys):
    from mjilc.cli import main

    monkeypatch.setitem(sys.modules, "pinocchio", None)
    assert main(["crosscheck", "--robot", "puma560"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'mjilc[reference]'" in err


# --- experiment files ----------------------------------------------------------------------------------------

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "puma560-pid.toml"


def test_example_runs_and_writes_its_outputs(tmp_path):
    from mjilc.cli import main
    from recordings import read_blueprint, read_entity_paths, read_scalars, view_entities

    out = tmp_path / "run"
    assert main(["run", str(EXAMPLE), "--out", str(out), "--quiet"]) == 0
    for name in ("error_norms.csv", "error_norms_per_joint.csv", "tool_path_error.csv", "summary.json",
                 "joint_errors.png", "tool_path.png", "puma560-pid.rrd"):
        assert (out / name).is_file(), name
    # one trial: Fig. 4 (the norm per iteration) would be a single dot, so it is not drawn (docs/recordings.md)
    assert not (out / "fig4.png").exists() and not (out / "tool_path_norms.png").exists()
    rows = list(csv.DictReader(open(out / "error_norms_per_joint.csv")))
    assert [r["joint"] for r in rows] == [str(j) for j in range(1, 7)] and {r["approach"] for r in rows} == {"pid"}
    summary = json.loads((out / "summary.json").read_text())
    norms = np.array([float(r["error_norm"]) for r in rows])
    # the per-joint norms make up the Frobenius norm of error_norms.csv (to rounding)
    assert math.hypot(*norms) == pytest.approx(summary["results"]["mujoco"]["pid"]["norm_0"], rel=1e-12)
    assert summary["arm"]["pid"]["kp"][0] == pytest.approx(3 * 20.0 ** 2 * summary["arm"]["pid"]["inertia"][0])
    tool = summary["results"]["mujoco"]["pid"]["tool_path_error_last"]
    assert 0 < tool["rms_position_m"] <= tool["max_position_m"] < 0.05  # 11 mm with the paper's noise, measured
    tool_rows = list(csv.DictReader(open(out / "tool_path_error.csv")))
    assert float(tool_rows[0]["max_position_m"]) == pytest.approx(tool["max_position_m"], rel=1e-15)
    paths = read_entity_paths(out / "puma560-pid.rrd")
    assert {"arm/tool_path/reference", "arm/tool_path/pid", "arm/tool", "joint_errors/pid/e6",
            "tool_path_error/pid"} <= paths
    assert sum(p.startswith("arm/geoms/") for p in paths) >= 8  # base, six links' capsules and spheres
    t = read_scalars(out / "puma560-pid.rrd")["joint_errors/pid/e1"]["time"]
    assert t.size == 400 and t[-1] == pytest.approx(3.99)
    # every view of the default blueprint has data on the active timeline, the only one in the file
    bp = read_blueprint(out / "puma560-pid.rrd")
    assert bp["timeline"] == "time" and len(bp["views"]) == 5
    for view in bp["views"]:
        assert view_entities(view, paths), view["name"]
    assert {"error_norms_per_joint.csv", "tool_path_error.csv", "joint_errors.png", "tool_path.png",
            "puma560-pid.rrd"} <= set(summary["outputs"]["written"]) and summary["outputs"]["missing"] == []


def test_an_arm_file_runs_on_both_plants(tmp_path):
    """`--plant both`: MuJoCo, then the reference arm, with the same (here zero) noise; the per-plant files."""
    from mjilc.cli import main

    path = _write(tmp_path, '[experiment]\nname = "two"\niterations = 1\n[plant]\nrobot = "two_link"\n'
                            '[noise]\nvariance = 0.0\n[reference]\nduration = 2.0\n[[approach]]\nkind = "none"\n')
    out = tmp_path / "run"
    assert main(["run", path, "--out", str(out), "--plant", "both", "--quiet", "--no-rerun"]) == 0
    for name in ("error_norms_per_joint_analytic.csv", "tool_path_error_analytic.csv", "error_norms_analytic.csv"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    # the closed-loop gap (4e-6 rad on a trajectory error of ~0.1 rad, measured) as a relative norm difference
    assert summary["plant_agreement"]["max_relative_difference"] <= 1e-3
    assert summary["plant_settings"]["mujoco"]["mjcf"] == "bundled:assets/two_link.xml"


def _write(tmp_path, text):
    p = tmp_path / "arm.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text, needle", [
    ('[plant]\nrobot = "puma"\n', 'plant.robot = "puma" must be one of puma560, two_link, or "" (the default)'),
    ('[plant]\nrobot = "puma560"\nJ = 0.01\n', "plant.J is for the single joint"),
    ('[controller]\nbandwidth = [10.0]\n', "controller.bandwidth is for an arm"),
    ('[plant]\nrobot = "puma560"\n[controller]\nmass_scale = [20.0]\n', "mass_scale[0] = 20.0 is outside (0, 10]"),
    ('[plant]\nrobot = "puma560"\n[controller]\nbandwidth = [60.0]\n', "unstable (spectral radius"),
    ('[plant]\nrobot = "two_link"\n[controller]\nkp = 1e4\n', "unstable (spectral radius"),
    ('[plant]\nrobot = "puma560"\n[reference]\namplitudes = [0.5, 3.5, 0.4, 0.8, 0.6, 1.0]\n', "outside its limits"),
    ('[plant]\nrobot = "puma560"\n[reference]\nkind = "csv"\n', 'reference.kind = "csv" is for the single joint'),
    ('[plant]\nrobot = "two_link"\n[[approach]]\nkind = "none"\ngamma = 1.0\n', "not used by a 'none' approach"),
])
def test_bad_arm_experiment_files_are_one_line_exit_2(tmp_path, capsys, text, needle):
    from mjilc.cli import main

    assert main(["run", _write(tmp_path, text), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err


def test_arm_experiment_with_an_mjcf_without_the_joints_is_one_line(tmp_path, capsys):
    from mjilc.cli import main

    (tmp_path / "one.xml").write_text('<mujoco><worldbody><body><joint name="hinge" type="hinge"/>'
                                      '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>')
    assert main(["run", _write(tmp_path, '[plant]\nrobot = "two_link"\nmjcf = "one.xml"\n'), "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "must have exactly the hinge joints ['joint1', 'joint2']" in err


def test_bench_arm_section_reports_positive_figures():
    from mjilc.experiments.bench import bench_puma560, settings as bench_settings

    settings = {**bench_settings(quick=True), "repeats": 1}
    out = bench_puma560(settings)
    assert {"arm_mujoco_raw_episode", "arm_mujoco_replay_episode", "arm_mujoco_closed_episode",
            "arm_mujoco_closed_loop_ratio", "arm_reference_closed_episode"} <= set(out)
    for name, f in out.items():  # machine facts: only their form is asserted, never a timing
        assert f["min"] <= f["median"] <= f["max"] and f["min"] > 0 and f["unit"] in ("s", "", "samples/s"), name


def test_learning_approaches_run_on_an_arm_from_a_file(tmp_path):
    """The presets are n-joint: conventional ILC and the friction learner on the two-link arm, 3 trials."""
    from mjilc.io.config import load
    from mjilc.experiments.runner import run_experiment

    path = _write(tmp_path, '[experiment]\niterations = 3\n[plant]\nrobot = "two_link"\n[noise]\nvariance = 0.0\n'
                            '[[approach]]\nkind = "conventional"\n[[approach]]\nkind = "combined"\n')
    summary = run_experiment(load(path), tmp_path / "out", quiet=True)
    res = summary["results"]["mujoco"]
    # measured 0.529 -> 0.266 rad after one ILC update (noise-free); any learning at all must lower it
    assert res["conventional"]["norm_1"] < 0.8 * res["conventional"]["norm_0"]
    assert len(res["combined-1"]["fc_per_estimation"][0]) == 2  # one Coulomb level per joint


def test_arm_file_options_reach_the_loop(tmp_path):
    """Per-joint noise, a quintic reference and a model error with gravity in the feed-forward, from a file."""
    from mjilc.io.config import load
    from mjilc.experiments.runner import learners_for

    exp = load(_write(tmp_path, '[plant]\nrobot = "two_link"\n[noise]\nper_joint = [1e-6, 0.0]\n'
                                '[controller]\nmass_scale = [1.2, 0.9]\npayload = 0.3\ngravity_in_feedforward = true\n'
                                'bandwidth = [8.0, 6.0]\n'
                                '[reference]\nkind = "point_to_point"\namplitudes = [0.3, -0.2]\nmove_time = 0.5\n'
                                'dwell = 0.25\n[[approach]]\nkind = "none"\n'))
    assert exp.noise_variance == (1e-6, 0.0) and exp.reference.name == "arm_quintic" and exp.reference.N == 175
    assert exp.arm.design.bandwidth == (8.0, 6.0)
    assert exp.arm.nominal.links[0].mass == pytest.approx(1.2 * TWO.links[0].mass)
    learner = learners_for(exp, "mujoco")[0]
    ep = learner.run_iteration()
    assert np.all(ep.y[:, 1] == ep.x[:, 1]) and np.any(ep.y[:, 0] != ep.x[:, 0])  # joint 2 has no noise
    assert learner.feedforward.integral_preload(exp.reference, None) is None  # gravity is in the feed-forward
    with pytest.raises(ConfigError, match=r"noise.per_joint = \[1e-06\] rad\^2 must be 2 variances"):
        load(_write(tmp_path, '[plant]\nrobot = "two_link"\n[noise]\nper_joint = [1e-6]\n'))


def test_analytic_arm_run_without_pinocchio_names_the_extra(tmp_path, monkeypatch, capsys):
    from mjilc.cli import main

    monkeypatch.setitem(sys.modules, "pinocchio", None)
    path = _write(tmp_path, '[plant]\nrobot = "two_link"\nkind = "analytic"\n[[approach]]\nkind = "none"\n')
    assert main(["run", path, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'mjilc[reference]'" in err
