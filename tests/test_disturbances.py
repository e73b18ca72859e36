"""Cogging and actuator delay as plant options (docs/disturbances.md), the drive limit, and the
constrained, gradient and model-free approach kinds through the driver and the CLI (docs/constrained.md)."""

import numpy as np
import pytest
import scipy.signal as sps

from mjilc.learning.approach import Approach
from mjilc.cli import main
from mjilc.learning.driver import Learner, learn
from mjilc.learning.gradient import ModelFreeILC, run_model_free
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.analytic import AnalyticJoint
from mjilc.plants.disturbances import Cogging, DelayedDrive
from mjilc.plants.drive import ClippedDrive
from mjilc.plants.integrated import IntegratedJoint
from mjilc.plants.mujoco import MujocoJoint, MujocoSettings
from mjilc.control.reference import paper
from mjilc.analysis.stability import largest_stable_delay, loop_poles

T = ControllerParams().T


def test_mujoco_cogging_is_the_formula():
    # the dcmotor's cogging on the joint at rest is G A sin(p G q + phi); both sides are the same few float
    # operations (MuJoCo: sin of p (G q) + phi, times A, times the gear), so a few ulp of 0.1 N m bound them
    c = Cogging(0.05, 6.0, 0.3, gear=2.0)
    plant = MujocoJoint(JointParams(fc=0.0), cogging=c)
    assert plant.model.nu == 1  # input="none": no control added
    for q in np.linspace(-3.0, 3.0, 13):
        plant.reset(float(q), 0.0)
        assert plant.data.qfrc_actuator[0] == pytest.approx(2.0 * 0.05 * np.sin(6.0 * 2.0 * q + 0.3), abs=1e-15)


def _drive(plant, u):
    plant.reset(0.0, 0.0)
    return np.array([plant.step(float(x), T) for x in u])


@pytest.mark.parametrize("d", [1, 2, 3])
def test_mujoco_delay_is_a_shift(d):
    # a delayed actuator's response is the undelayed one driven by the torques d samples late (zeros first):
    # the same substeps with the same controls, so bit for bit
    u = np.random.default_rng(d).normal(scale=0.3, size=400)
    delayed = _drive(MujocoJoint(JointParams(), delay=d, T=T), u)
    shifted = _drive(MujocoJoint(JointParams()), np.r_[np.zeros(d), u[:-d]])
    np.testing.assert_array_equal(delayed, shifted)


def test_delayed_drive_is_a_shift_and_resets():
    u = np.random.default_rng(7).normal(scale=0.3, size=200)
    plant = DelayedDrive(AnalyticJoint(JointParams()), 2)
    first = _drive(plant, u)
    again = _drive(plant, u)  # reset empties the queue
    shifted = _drive(AnalyticJoint(JointParams()), np.r_[0.0, 0.0, u[:-2]])
    np.testing.assert_array_equal(first, shifted)
    np.testing.assert_array_equal(again, shifted)


def test_cogging_mujoco_against_integrated():
    # frictionless joint with cogging (f_c = 0, so MuJoCo's soft frictionloss plays no part), MuJoCo's RK4 at
    # 1e-4 s against DOP853 at rtol 1e-12: measured 2.7e-14 rad over 2 s (2.2 rad of travel); the bound 1e-10 rad
    # leaves DOP853's per-step tolerance accumulated over 200 samples (~1e-11) room. (implicitfast, the paper's
    # integrator, is first order: 9.9e-5 rad at 1e-4 s, 9.9e-6 at 1e-5, the same as without cogging, 9.2e-5.)
    c = Cogging(0.02, 6.0, 0.4)
    u = 0.05 * np.sin(np.arange(200) * T * 3.0)
    mj = _drive(MujocoJoint(JointParams(fc=0.0), settings=MujocoSettings(1e-4, "rk4"), cogging=c), u)
    ex = _drive(IntegratedJoint(JointParams(fc=0.0), cogging=c), u)
    assert np.max(np.abs(mj[:, 0] - ex[:, 0])) < 1e-10
    # and the cogging is felt: without it the trajectory differs by far more
    free = _drive(IntegratedJoint(JointParams(fc=0.0)), u)
    assert np.max(np.abs(free[:, 0] - ex[:, 0])) > 1e-2


def test_integrated_cogging_sticks_in_the_band():
    # at rest with u + tau_cog(x) inside +-f_c the joint stays put; outside it breaks away
    c = Cogging(0.1, 6.0, np.pi / 2)  # tau_cog(0) = 0.1 N m
    plant = IntegratedJoint(JointParams(fc=0.2), cogging=c)
    plant.reset(0.0, 0.0)
    assert plant.step(0.05, T) == (0.0, 0.0)  # 0.15 N m < 0.2
    plant.reset(0.0, 0.0)
    assert plant.step(0.15, T)[1] > 0  # 0.25 N m > 0.2


def test_delay_poles_match_the_transfer_function():
    # independent computation: ZOH of 1/(s (J s + f_v)) by scipy, the PD (g0 z - g1)/z, the delay z^-d;
    # closed-loop characteristic polynomial den(z) z^(d+1) + num(z) (g0 z - g1); its roots' largest modulus
    p, c = JointParams(), ControllerParams()
    num, den, _ = sps.cont2discrete(([1.0], [p.J, p.fv, 0.0]), c.T, method="zoh")
    num = np.trim_zeros(np.ravel(num), "f")
    g0, g1 = c.kp + c.kd / c.T, c.kd / c.T
    for d in range(5):
        char = np.polyadd(np.polymul(den, np.r_[1.0, np.zeros(d + 1)]), np.polymul(num, [g0, -g1]))
        radius = np.max(np.abs(np.roots(char)))
        # rounding of the eigen- and root solvers on a well-conditioned degree <= 7 polynomial: 1e-9
        assert loop_poles(p, c, delay=d).radius == pytest.approx(radius, rel=1e-9)
    assert loop_poles(p, c, delay=2).radius == pytest.approx(1.10, abs=0.005)  # 1.10, as docs/disturbances.md states
    assert largest_stable_delay(p, c) == 1


SMALL = '[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n{plant}\n[outputs]\nfigures = false\nrerun = false\n'


@pytest.mark.parametrize("plant, approach, fragment", [
    ("delay = 2", "", "the largest stable delay is 1 samples (10 ms)"),
    ("delay_time = 15.0", "", "plant.delay_time = 15.0 ms is 1.5 samples"),
    ("u_max = 0.2", "", "plant.u_max = 0.2 N m excludes the 0.249434 N m"),
    ("u_max = 0.3\nu_min = 0.4", "", "plant.u_min = 0.4 N m is not below plant.u_max = 0.3 N m"),
    ("u_max = nan", "", "plant.u_max = nan"),
    ("u_max = inf", "", "plant.u_max = inf"),
    ("", '[[approach]]\nkind = "constrained"\nu_max = 0.2\n', "approach[0].u_max = 0.2 N m excludes"),
    ("", '[[approach]]\nkind = "constrained"\nu_min = 0.3\nu_max = 0.25\n', "u_min = 0.3 N m is not below"),
    ("", '[[approach]]\nkind = "gradient"\nbeta = 1.0\n', "beta sigma^2 = 3.09"),
    ("cogging = [0.1, 0.0, 0.0]", "", "cogging p must be > 0"),
    ("cogging = [0.1, 6.0]", "", "plant.cogging"),
    # the amplitude against 10 x the reference's peak need (0.249434 N m) and against the drive's limit
    ("cogging = [1e308, 6.0, 0.0]", "", "cogging G A = 1e+308 N m exceeds 10 x the 0.249434 N m"),
    ("cogging = [1e6, 6.0, 0.0]", "", "lower cogging A to at most 2.49434 N m"),
    ("cogging = [1.3, 6.0, 0.0]\ncogging_gear = 2.0", "", "cogging G A = 2.6 N m exceeds 10 x"),
    ("cogging = [0.3, 6.0, 0.0]\nu_max = 0.28", "", "cogging G A = 0.3 N m exceeds the drive limit 0.28 N m"),
])
def test_bad_limits_and_disturbances_are_one_line(tmp_path, capsys, plant, approach, fragment):
    path = tmp_path / "exp.toml"
    path.write_text(SMALL.format(plant=plant) + approach)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: "), err
    assert fragment in err, err
    assert not out.exists()


def test_driver_model_free_is_run_model_free():
    # the driver's two lock-step rounds per iteration are run_model_free's, with the same noise seeds: bit for bit
    ref = paper(T)
    got = learn("model-free", plant=AnalyticJoint(JointParams()), reference=ref, iterations=3, seed=4)
    ilc = ModelFreeILC(T, ref.N, 1, JointParams(), controller=ControllerParams())
    run = run_model_free(ilc, [AnalyticJoint(JointParams()), AnalyticJoint(JointParams())], ref, iterations=3,
                         seed=4)
    np.testing.assert_array_equal(got.error_norms, run.error_norms)
    np.testing.assert_array_equal(got.u_ilc, run.inputs[-1])


def test_driver_model_free_equals_gradient_on_the_linear_plant():
    # f_c = 0, no noise: the exact plant is the learner's linear loop, so the measured gradient is T^T e and
    # model-free ILC is gradient ILC with the true T (module docstring of mjilc.learning.gradient); the two differ
    # by the rounding of three simulated trials against one filter pass: 1e-10 relative
    ref, p = paper(T), JointParams(fc=0.0)
    mf = learn("model-free", plant=AnalyticJoint(p), reference=ref, iterations=5, noise_variance=0.0)
    gr = learn("gradient", plant=AnalyticJoint(p), reference=ref, iterations=5, noise_variance=0.0)
    np.testing.assert_allclose(mf.error_norms, gr.error_norms, rtol=1e-10)
    np.testing.assert_allclose(mf.u_ilc, gr.u_ilc, rtol=1e-10, atol=1e-10 * np.max(np.abs(gr.u_ilc)))
    assert gr.error_norms[-1] < 0.3 * gr.error_norms[0]  # and it learns


def test_driver_passes_the_total_input_to_constrained():
    # the driver calls update(u_k, e_k, u_total=episode.u): the QP's predicted total input of the next trial
    # stays within u_max to the solver's tolerance (1e-10 on residuals, times the input's scale ~1 N m: 1e-8)
    ref = paper(T)
    learner = Learner(Approach("constrained", u_max=0.3), plant=ClippedDrive(AnalyticJoint(JointParams()), None, 0.3),
                      reference=ref, noise_variance=0.0)
    for _ in range(4):
        learner.run_iteration()
        pred = learner.ilc.predicted_total_input
        assert pred is not None and np.max(np.abs(pred)) <= 0.3 + 1e-8
        assert learner.ilc.last["status"] == "PIQP_SOLVED"
    assert learner.result().error_norms[-1] < learner.result().error_norms[0]


def test_cogging_scale_is_the_reference_need_times_ten():
    """`Cogging.check_scale` on its own: G A at exactly 10 x the need passes, a hair above is refused; the drive's
    limit is the larger of |u_min|, |u_max|."""
    from mjilc import ConfigError
    from mjilc.plants.disturbances import COGGING_SCALE

    Cogging(0.5, 6.0, gear=2.0).check_scale(1.0 / COGGING_SCALE)
    with pytest.raises(ConfigError, match="exceeds 10 x"):
        Cogging(0.5 * (1 + 1e-12), 6.0, gear=2.0).check_scale(1.0 / COGGING_SCALE)
    Cogging(0.2, 6.0).check_scale(1.0, (-0.3, 0.1))
    with pytest.raises(ConfigError, match="exceeds the drive limit 0.3 N m"):
        Cogging(0.31, 6.0).check_scale(1.0, (-0.3, 0.1))


def test_integrated_event_overflow_is_a_simulation_error(monkeypatch):
    """The exact plant's stick/slip event overflow is a one-line `SimulationError` (the driver ends the run
    "failed"), not a RuntimeError asking to report it. The budget is lowered to 2 events per sample (monkeypatch)
    and the joint released on a cogging well's slope (1e6 N m: it swings through the wells, reversing many times
    in one 10 ms sample)."""
    from mjilc.errors import SimulationError
    from mjilc.plants import integrated

    monkeypatch.setattr(integrated, "MAX_COGGING_EVENTS", 2)
    plant = IntegratedJoint(JointParams(), cogging=Cogging(1e6, 6.0))
    plant.reset(0.2, 0.0)
    with pytest.raises(SimulationError, match="stick/slip events in one sample") as info:
        plant.step(0.5, T)
    assert "\n" not in str(info.value) and "please report" not in str(info.value)


def test_clipped_drive_clips_per_joint():
    """On an arm the clip is per joint, one number for every joint or one per joint; what reaches the arm is
    np.clip of the request (the same arm stepped with the clipped torques gives the same state, bit for bit)."""
    from mjilc.plants.reference import ReferenceArm

    q0 = np.zeros(6)
    lo, hi = -np.array([5.0, 60, 20, 3, 3, 3]), np.array([5.0, 60, 20, 3, 3, 2])
    clipped, plain = ClippedDrive(ReferenceArm("puma560"), lo, hi), ReferenceArm("puma560")
    request = np.array([[10.0, -80, 15, 4, -4, 1], [-10.0, 80, -25, 0, 0, 5]])
    for p in (clipped, plain):
        p.reset(q0, np.zeros(6))
    for u in request:
        a, b = clipped.step(u, T), plain.step(np.clip(u, lo, hi), T)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    np.testing.assert_array_equal(ClippedDrive(ReferenceArm("puma560"), None, 4.0).clip(request[0]),
                                  np.clip(request[0], -4.0, 4.0))
    with pytest.raises(Exception, match="one number or 6"):
        ClippedDrive(ReferenceArm("puma560"), None, [1.0, 2.0])


def test_clipped_drive_clips():
    plant = ClippedDrive(AnalyticJoint(JointParams(fc=0.0)), -0.1, 0.2)
    np.testing.assert_array_equal(_drive(plant, [1.0, -1.0, 0.15]),
                                  _drive(AnalyticJoint(JointParams(fc=0.0)), [0.2, -0.1, 0.15]))


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_delayed_loop_model_is_the_delayed_loop(injection):
    # the guard's model under delay (mjilc.analysis.lifted.delayed_loop_model) against the simulated loop: on the
    # friction-free exact plant behind a one-sample DelayedDrive, the response to an ILC input is linear and
    # equals the model's T_u a; rounding of 400 samples of the loop and of the filter, ~1e-15 rad (bound 1e-12)
    from mjilc.analysis.lifted import delayed_loop_model
    from mjilc.control.loop import run_episode

    ref, p = paper(T), JointParams(fc=0.0)
    a = np.random.default_rng(0).normal(scale=1e-2, size=ref.N)
    plant = DelayedDrive(AnalyticJoint(p), 1)
    y0 = run_episode(plant, ref, noise_variance=0.0, injection=injection).y
    y1 = run_episode(plant, ref, noise_variance=0.0, ilc_input=a, injection=injection).y
    model = delayed_loop_model(p, ControllerParams(), injection, 1)
    assert np.max(np.abs((y1 - y0) - model.apply(a))) < 1e-12


def test_mujoco_deepcopy_is_an_independent_twin():
    # the model-free learner's twin plant: a deep copy steps as the original does, and on its own MjData
    import copy

    plant = MujocoJoint(JointParams(), cogging=Cogging(0.02, 6.0, 0.0), delay=1, T=T)
    twin = copy.deepcopy(plant)
    assert twin.data is not plant.data
    u = np.random.default_rng(3).normal(scale=0.3, size=50)
    np.testing.assert_array_equal(_drive(twin, u), _drive(plant, u))
