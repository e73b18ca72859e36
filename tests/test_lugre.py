"""LuGre friction on both plants: the exact side (`LuGreJoint`) and MuJoCo's native LuGre element.

Strongest reference first: closed forms (steady sliding g(v) + sigma2 v; the quasi-static pre-sliding curve
x(u) = -(f_s/sigma0) ln(1 - u/f_s); the rate-independent hysteresis branches), then an independent fixed-step
integration (classical RK4) and a second stiff method (Radau) for the exact side, then limits (sigma0 -> large
gives the Stribeck plant) and properties (the unforced joint's energy never grows), then MuJoCo against the
exact side. docs/lugre.md has the model, the parameters and the measurements quoted here.
"""

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjilc import ConfigError, JointParams, run_episode
from mjilc.cli import main
from mjilc.io.config import build, load
from mjilc.experiments.crosscheck import breakaway, hysteresis, loop_work
from mjilc.plants import IntegratedJoint, LuGre, LuGreJoint, MujocoJoint, Stribeck, analytic_plant, plant_friction
from mjilc.plants.lugre import lugre_rhs, lugre_torque
from mjilc.plants.mujoco import LUGRE_SETTINGS, MujocoSettings
from mjilc.io.plots import lugre_figure
from mjilc.control.reference import paper

ROOT = Path(__file__).resolve().parents[1]
FR = LuGre()  # fc 0.2, fs 0.3, vs 0.1 N m, rad/s; sigma0 2000, sigma1 8.66, sigma2 0.01
J = 0.0094
T = 0.01


def plants(friction=FR):
    return [LuGreJoint(JointParams(), friction), MujocoJoint(JointParams(), friction=friction)]


# --- the friction description ----------------------------------------------------------------------------------

def test_description_closed_forms_and_derived_parameters():
    v = np.array([-1.2, -0.05, 0.0, 0.05, 1.2])
    g = 0.2 + 0.1 * np.exp(-(v / 0.1) ** 2)  # the same closed form: equal to rounding (rtol 1e-15)
    assert np.allclose(FR.torque(v), g * np.sign(v) + 0.01 * v, rtol=1e-15, atol=0)
    assert np.allclose(FR.steady_z(v), g * np.sign(v) / 2000.0, rtol=1e-15, atol=0)
    assert FR.fv == FR.sigma2 == 0.01 and FR.breakaway(1) == FR.breakaway(-1) == 0.3
    assert FR.joint_params(J) == JointParams(J, 0.2, 0.01)
    # the derivation of docs/lugre.md: 1e-4 rad of steady deflection at f_c, critically damped near rest
    d = LuGre.for_joint(J)
    assert d.sigma0 == pytest.approx(2000.0, rel=1e-15)
    assert d.sigma1 + d.sigma2 == pytest.approx(2 * math.sqrt(J * 2000.0), rel=1e-15)
    assert d.damping_ratio(J) == pytest.approx(1.0, rel=1e-15)
    assert FR.damping_ratio(J) == pytest.approx(0.9998, abs=1e-4)  # the rounded default 8.66
    # the sufficient passivity condition sigma2 > sigma1 (f_s - f_c)/f_c: the defaults violate it
    assert not FR.passive() and LuGre(sigma1=0.019).passive()
    assert plant_friction("lugre", fc=0.2, fs=0.3, vs=0.1, sigma0=2000.0, sigma1=8.66, sigma2=0.01) == FR
    assert FR.describe() == {"kind": "lugre", "fc": 0.2, "fs": 0.3, "vs": 0.1, "sigma0": 2000.0, "sigma1": 8.66,
                             "sigma2": 0.01}


@pytest.mark.parametrize("build_it, message", [
    (lambda: LuGre(sigma0=-1.0), "sigma0 must be > 0, got -1.0 N m/rad"),
    (lambda: LuGre(sigma0=0.0), "sigma0 must be > 0, got 0.0 N m/rad"),
    (lambda: LuGre(sigma1=-8.66), "sigma1 must be >= 0, got -8.66 N m s/rad"),
    (lambda: LuGre(sigma2=-0.01), "sigma2 must be >= 0, got -0.01 N m s/rad"),
    (lambda: LuGre(sigma0=math.inf), "sigma0 must be finite, got inf N m/rad"),
    (lambda: LuGre(fs=0.1), "fs must be >= fc = 0.2 N m, got 0.1 N m"),
    (lambda: LuGre(vs=0.0), "vs must be > 0, got 0.0 rad/s"),
    (lambda: LuGre(fc=0.0, fs=0.1), "fc must be > 0 for LuGre friction, got 0.0 N m"),
    (lambda: plant_friction("lugre", fc=0.2), "lugre friction needs fs, vs, sigma0, sigma1, sigma2"),
    (lambda: LuGre.for_joint(J, presliding=0.0), "presliding must be > 0, got 0.0 rad"),
    (lambda: LuGreJoint(JointParams(), Stribeck()), "friction must be a LuGre, got Stribeck"),
    (lambda: IntegratedJoint(JointParams(), FR), "IntegratedJoint has no bristle state; LuGre friction needs"),
    (lambda: LuGreJoint().set_state([0.0, 0.0]), "state must be 3 finite numbers (x, velocity, z)"),
    (lambda: MujocoJoint().reset(0.0, 0.0, 1e-4), "bristle = 0.0001 rad needs LuGre friction"),
    (lambda: MujocoJoint(friction=FR).set_state([0.0, math.nan, 0.0]), "state must be 3 finite numbers"),
])
def test_bad_parameters_are_one_line_config_errors(build_it, message):
    with pytest.raises(ConfigError, match=f"^{re.escape(message)}") as err:
        build_it()
    assert "\n" not in str(err.value)


def test_bad_toml_value_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[plant]\nfriction = "lugre"\nsigma1 = -1.0\n')
    assert main(["run", str(bad), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "plant.sigma1" in err and "-1.0" in err and "\n" not in err


# --- the plants' setup ---------------------------------------------------------------------------------------------

def test_mujoco_element_equals_the_xml_dcmotor():
    """`add_lugre` writes through MjSpec what the XML compiler makes of the documented dcmotor element."""
    xml = """<mujoco><worldbody><body><inertial pos="0 0 0" mass="1" diaginertia="0.0094 0.0094 0.0094"/>
      <joint name="joint" type="hinge" axis="0 0 1"/></body></worldbody>
      <actuator><motor name="motor" joint="joint" gear="1"/>
      <dcmotor name="lugre" joint="joint" input="none" resistance="1" motorconst="0 0"
               lugre="2000 8.66 0.2 0.3 0.1" damping="0.01"/></actuator></mujoco>"""
    ref = mujoco.MjModel.from_xml_string(xml)
    m = MujocoJoint(friction=FR).model
    assert (m.nu, m.na, ref.nu, ref.na) == (1, 1, 1, 1)  # one bristle state, no control
    for name in (n for n in dir(ref) if n.startswith("actuator_")):
        assert np.array_equal(getattr(m, name), getattr(ref, name)), name  # the motor and the element
    assert m.dof_frictionloss[0] == 0.0 and m.dof_damping[0] == 0.0  # the element carries all the friction


@pytest.mark.parametrize("v, z", [(0.3, 5e-5), (-0.02, 1.4e-4), (0.0, -1e-4), (1.5, -1e-4)])
def test_mujoco_element_semantics(v, z):
    """docs/lugre.md: act_dot = z' = v - sigma0 |v| z/g(v); actuator force -(sigma0 z + sigma1 z'); the
    actuator damping is the passive force -sigma2 v. Together -tau_F of `lugre_torque`."""
    p = MujocoJoint(friction=FR)
    p.reset(0.0, v, z)  # mj_forward: the forces at this state
    d = p.data
    zd = v - FR.sigma0 * abs(v) * z / float(FR.level(v))
    # the same formulas in the engine's operation order: equal to a few ulps of the ~1 N m forces
    assert d.act_dot[0] == pytest.approx(zd, rel=1e-13, abs=1e-16)
    assert d.actuator_force[1] == pytest.approx(-(FR.sigma0 * z + FR.sigma1 * zd), rel=1e-13, abs=1e-15)
    assert d.qfrc_passive[0] == pytest.approx(-FR.sigma2 * v, rel=1e-15, abs=1e-18)
    assert d.qfrc_actuator[0] + d.qfrc_passive[0] == pytest.approx(-lugre_torque(FR, v, z), rel=1e-13, abs=1e-15)


def test_analytic_jacobian_matches_finite_differences():
    f, jac = lugre_rhs(FR, J)
    for s in ([0.0, 0.3, 5e-5], [0.1, -0.05, 1.4e-4], [0.0, 1.2, -8e-5]):
        s = np.array(s)
        h = np.array([1e-6, 1e-7, 1e-10])  # per state: small against each entry's scale
        fd = np.column_stack([(f(0, s + h[i] * e, 0.1) - f(0, s - h[i] * e, 0.1)) / (2 * h[i])
                              for i, e in enumerate(np.eye(3))])
        # central differences: error ~h^2 f''' plus rounding ~1e-16 |f|/h; the entries reach 1e6 (sigma0/J)
        np.testing.assert_allclose(jac(0, s, 0.1), fd, rtol=1e-6, atol=1e-6)


def test_plants_state_and_defaults():
    assert isinstance(analytic_plant(JointParams(), FR), LuGreJoint)
    mj = MujocoJoint(friction=FR)
    assert mj.settings == LUGRE_SETTINGS and mj.settings.integrator == "euler"
    assert MujocoJoint(friction=FR, timestep=2.5e-5).settings.timestep == 2.5e-5
    assert MujocoJoint().state().shape == (2,)
    for p in plants():
        p.reset(0.1, 0.2, 1e-5)
        assert np.array_equal(p.state(), [0.1, 0.2, 1e-5])
        p.step(0.3, T)
        s = p.state()
        p.step(0.1, T)
        after = p.state()
        p.set_state(s)
        p.step(0.1, T)
        assert np.array_equal(p.state(), after)  # set_state restores everything the next step depends on


def test_config_lugre_keys_and_mujoco_defaults(tmp_path):
    exp = build({"plant": {"friction": "lugre", "sigma0": 3000.0}})
    assert exp.friction == LuGre(sigma0=3000.0)
    assert (exp.mujoco.timestep, exp.mujoco.integrator) == (LUGRE_SETTINGS.timestep, "euler")
    exp = build({"plant": {"friction": "lugre", "mujoco": {"integrator": "rk4"}}})
    assert (exp.mujoco.timestep, exp.mujoco.integrator) == (LUGRE_SETTINGS.timestep, "rk4")
    assert build({"plant": {"friction": "stribeck"}}).mujoco.integrator == "implicitfast"
    with pytest.raises(ConfigError, match=r"^plant\.sigma0 .*-2"):
        build({"plant": {"friction": "lugre", "sigma0": -2.0}})


@pytest.mark.parametrize("kind", ["analytic", "mujoco"])
def test_example_runs_end_to_end(kind, tmp_path):
    text = (ROOT / "examples" / "lugre.toml").read_text()
    text = text.replace("iterations = 20", "iterations = 2").replace('kind = "mujoco"', f'kind = "{kind}"')
    f = tmp_path / "lugre.toml"
    f.write_text(text + "\n[outputs]\nfigures = false\n")  # the figures have their own tests
    assert load(f).plant_kind == kind
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet", "--no-rerun"]) == 0
    assert (tmp_path / "out" / "summary.json").is_file()


# --- closed forms ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("v_star", [0.3, 0.6, 1.2, -0.6])
def test_steady_sliding_friction_is_g_plus_sigma2_v(v_star):
    """Under u = g(v*) + sigma2 v* the joint settles at v* with tau_F = u and z = g(v*) sign(v*)/sigma0.
    sigma2 = 0.5 makes the settling fast (J/sigma2 = 19 ms; g' is negligible at |v| >= 0.3 = 3 v_s)."""
    fr = LuGre(sigma2=0.5)
    u = float(fr.torque(v_star))
    for p in plants(fr):
        p.reset()
        for _ in range(50):
            p.step(u, T)
        x, v, z = p.state()
        # after 0.5 s = 26 J/sigma2 the transient is e^-26 ~ 5e-12 of v*: measured 1.5e-12 .. 3.7e-12 rad/s
        assert abs(v - v_star) <= 1e-10
        assert abs(lugre_torque(fr, v, z) - u) <= 1e-10
        assert abs(z - fr.steady_z(v_star)) <= 1e-15  # z settles at its own rate, sigma0 |v|/g ~ 3e3 1/s


def test_quasi_static_presliding_curve_under_a_slow_ramp():
    """Before breakaway v << v_s, so g = f_s and dz/dx = 1 - sigma0 z/f_s; with the ramp slow against the
    bristle mode, sigma0 z = u and x = z: x(u) = -(f_s/sigma0) ln(1 - u/f_s)."""
    for p in plants():
        tr, u_b, x_b = breakaway(p)
        ok = tr.u <= 0.8 * FR.fs
        x_qs = -(FR.fs / FR.sigma0) * np.log1p(-tr.u[ok] / FR.fs)
        # the lag of a critically damped bristle mode behind a ramp is ~2 sqrt(J/sigma0) (J/sigma0 = 4.7e-6 s^2)
        # of the ramp: dx ~ 2 sqrt(J/sigma0) * rate * dx/du <= 4.3e-3 * 0.2 * 5e-3 ~ 4e-6 rad at 0.8 f_s
        assert np.max(np.abs(tr.x[ok] - x_qs)) <= 5e-6  # measured 2.7e-6 on both plants
        # breakaway near f_s (measured 0.2716 N m = 0.905 f_s, 0.348 mrad), after pre-sliding displacement
        assert 0.8 * FR.fs <= u_b <= FR.fs
        assert FR.fs / FR.sigma0 < x_b < 3 * FR.fs / FR.sigma0
        assert np.max(np.abs(tr.z)) <= FR.fs / FR.sigma0  # |z| <= f_s/sigma0 is invariant


def test_hysteresis_branches_follow_the_rate_independent_closed_form():
    """Under u = 0.25 sin(2 pi t) (below f_s) the joint stays in pre-sliding (|v| << v_s, so g = f_s to
    1e-4): along each monotone branch from a reversal (x_r, z_r), z = s f_s/sigma0 - (s f_s/sigma0 - z_r)
    exp(-sigma0 s (x - x_r)/f_s), s the direction of motion; friction against displacement is a closed loop."""
    loops = []
    for p in plants():
        tr = hysteresis(p)
        assert np.max(np.abs(tr.v)) < 0.02 * FR.vs  # g(v) = f_s (1 - (v/v_s)^2 / 2 + ...), within 4e-4 of f_s
        s = np.sign(np.diff(tr.x))
        start = 0
        worst = 0.0
        for end in [*np.flatnonzero(s[1:] != s[:-1]) + 1, s.size]:
            d = s[start]
            a = start + 1 if start > 0 else 0  # the sample interval [start - 1, start] holds the reversal
            xr, zr = tr.x[a], tr.z[a]
            xs, zs = tr.x[a:end + 1], tr.z[a:end + 1]
            closed = d * FR.fs / FR.sigma0 - (d * FR.fs / FR.sigma0 - zr) * np.exp(-FR.sigma0 * d * (xs - xr) / FR.fs)
            worst = max(worst, float(np.max(np.abs(zs - closed))))
            start = end
        # g = f_s (1 - (f_s - f_c)/f_s (v/v_s)^2 + ...) is within 2e-4 of f_s at |v| <= 0.02 v_s: z within
        # ~2e-4 f_s/sigma0 = 3e-8 rad of the closed form (measured 4.2e-9 on the exact side). MuJoCo's Euler
        # moves x with the new velocity and z with the old one: a shift of <= dt max|v| = 7e-8 rad between
        # them (measured 3.8e-8 rad in z)
        shift = p.timestep * float(np.max(np.abs(tr.v))) if isinstance(p, MujocoJoint) else 0.0
        assert worst <= 2e-4 * FR.fs / FR.sigma0 + shift, worst
        last = slice(2 * tr.x.size // 3, None)
        loops.append(loop_work(tr.x[last], tr.friction[last]))
    # friction dissipates around the loop; the two plants agree to 5e-4 (measured), allow 1 %
    assert loops[0] > 0 and abs(loops[1] - loops[0]) <= 0.01 * loops[0]


# --- the exact side ----------------------------------------------------------------------------------------------

def rk4_reference(torques, h):
    """Classical RK4 at a fixed step h [s] on (x, v, z), written out independently of `lugre_rhs`."""
    s0, s1, s2, fc, dfs, vs = FR.sigma0, FR.sigma1, FR.sigma2, FR.fc, FR.fs - FR.fc, FR.vs

    def f(v, z, u):
        zd = v - s0 * abs(v) * z / (fc + dfs * math.exp(-(v / vs) ** 2))
        return (u - s0 * z - s1 * zd - s2 * v) / J, zd

    x = v = z = 0.0
    out = []
    for u in torques:
        for _ in range(round(T / h)):
            a1, b1 = f(v, z, u)
            v2 = v + 0.5 * h * a1
            a2, b2 = f(v2, z + 0.5 * h * b1, u)
            v3 = v + 0.5 * h * a2
            a3, b3 = f(v3, z + 0.5 * h * b2, u)
            v4 = v + h * a3
            a4, b4 = f(v4, z + h * b3, u)
            x += h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            z += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
        out.append((x, v, z))
    return np.array(out)


def test_exact_side_against_fine_step_rk4_and_radau():
    """Sticking, breakaway, sliding at up to 0.8 rad/s and reversals: u = 0.45 sin(2 pi t/0.15 s), 0.2 s."""
    torques = (0.45 * np.sin(2 * np.pi * np.arange(20) * T / 0.15)).tolist()
    ref, coarse = rk4_reference(torques, 2e-6), rk4_reference(torques, 4e-6)
    # the reference's own error: h against 2h differ by ~8e-11 rad (measured), so h is good to ~1e-10
    assert np.max(np.abs(ref[:, 0] - coarse[:, 0])) <= 1e-9
    for p in (LuGreJoint(JointParams(), FR), LuGreJoint(JointParams(), FR, method="Radau", rtol=1e-12)):
        p.reset()
        got = np.array([(p.step(u, T), p.state())[1] for u in torques])
        # the goal for the exact side is 1e-9 rad; measured 1.6e-12 (LSODA) and 1.5e-12 (Radau) at h = 1e-6
        assert np.max(np.abs(got[:, 0] - ref[:, 0])) <= 1e-9
        assert np.max(np.abs(got[:, 2] - ref[:, 2])) <= 1e-12  # z ~ 1e-4 rad; measured 3e-14


def test_large_sigma0_tends_to_the_stribeck_plant():
    """sigma0 -> large with sigma1 scaled to keep the damping ratio (critical): the pre-sliding vanishes and
    LuGre becomes the static Stribeck plant (IntegratedJoint) in the closed-loop paper episode."""
    st = Stribeck(fc=0.2, fs=0.3, vs=0.1, fv=0.01)
    ref = paper()
    x_st = run_episode(IntegratedJoint(JointParams(), st), ref, seed=0).x
    gaps = []
    for sigma0 in (2e3, 2e4, 2e5):
        fr = LuGre.for_joint(J, presliding=0.2 / sigma0)
        assert fr.damping_ratio(J) == pytest.approx(1.0, rel=1e-15)
        gaps.append(float(np.max(np.abs(run_episode(LuGreJoint(JointParams(), fr), ref, seed=0).x - x_st))))
    rates = -np.diff(np.log10(gaps))  # per decade of sigma0; measured 0.43, 0.49 (2.2e-3, 8.4e-4, 2.7e-4 rad)
    assert gaps[0] > gaps[1] > gaps[2]
    # the gap falls like the bristle time scale sqrt(J/sigma0): order 1/2 per decade, allow [0.35, 0.65]
    assert np.all((0.35 <= rates) & (rates <= 0.65)), gaps


def energy(s):
    """Kinetic plus bristle potential energy [J] of state (x, v, z)."""
    return 0.5 * J * s[1] ** 2 + 0.5 * FR.sigma0 * s[2] ** 2


def test_unforced_energy_never_grows():
    """With u = 0, dE/dt = -sigma0^2 |v| z^2/g - sigma1 z' v - sigma2 v^2, and z' v >= 0 whenever
    z sign(v) <= g(v)/sigma0 (bristles loaded at most to their sliding level): the energy cannot grow from such
    states, which unforced motion never leaves (docs/lugre.md), although the defaults violate the sufficient
    passivity condition. Outside that set (bristles at f_s/sigma0 while sliding fast, a state only a torque
    creates) it can grow briefly unless the condition holds."""
    rng = np.random.default_rng(18)
    for _ in range(12):
        v0 = rng.uniform(-2.0, 2.0)
        z0 = np.sign(v0) * rng.uniform(-FR.fs, float(FR.level(v0))) / FR.sigma0
        p = LuGreJoint(JointParams(), FR)
        p.reset(0.0, v0, z0)
        e = [energy(p.state())]
        for _ in range(100):
            p.step(0.0, 0.002)
            e.append(energy(p.state()))
        # solver error at rtol 1e-12 relative to E(0); measured: strictly decreasing
        assert np.max(np.diff(e)) <= 1e-12 * e[0]
    for fr, grows in ((FR, True), (LuGre(sigma1=0.019), False)):  # the second is passive: sigma2 > sigma1/2
        p = LuGreJoint(JointParams(), fr)
        p.reset(0.0, 0.2, fr.fs / fr.sigma0)
        e0 = 0.5 * J * 0.04 + 0.5 * fr.sigma0 * (fr.fs / fr.sigma0) ** 2
        peak = e0
        for _ in range(50):
            x, v, z = p.step(0.0, 2e-5) + (p.bristle,)
            peak = max(peak, 0.5 * J * v * v + 0.5 * fr.sigma0 * z * z)
        # measured: +10 % with the defaults (z relaxes from f_s/sigma0 towards f_c/sigma0 and sigma1 z' pushes)
        assert (peak > 1.01 * e0) is grows


# --- MuJoCo against the exact side ----------------------------------------------------------------------------------

def test_mujoco_closed_loop_within_goal_and_first_order():
    """The closed-loop paper episode with the paper's noise: MuJoCo's element (Euler) within 1e-4 rad of the
    exact side at T/200, and the gap first order in the timestep."""
    ref = paper()
    x = run_episode(LuGreJoint(JointParams(), FR), ref, seed=0).x
    gaps = []
    for dt in (5e-5, 2.5e-5):
        mj = MujocoJoint(friction=FR, settings=MujocoSettings(timestep=dt, integrator="euler"))
        gaps.append(float(np.max(np.abs(run_episode(mj, ref, seed=0).x - x))))
    # measured 3.9e-5 and 1.9e-5 rad (docs/lugre.md); the goal is 1e-4 rad
    assert gaps[0] <= 1e-4
    assert 0.8 <= math.log2(gaps[0] / gaps[1]) <= 1.2  # first order: the ZOH bristle update and Euler


def test_figure_of_both_plants(tmp_path):
    traces = {"exact": LuGreJoint(JointParams(), FR), "MuJoCo": MujocoJoint(friction=FR)}
    ramps = {k: breakaway(p, duration=1.6)[0] for k, p in traces.items()}
    loops = {k: hysteresis(p, periods=1) for k, p in traces.items()}
    out = lugre_figure(ramps, loops, FR, tmp_path / "lugre.png")
    assert out.stat().st_size > 40_000  # two empty panels of this size are 19 kB; docs/lugre.png is 98 kB
