"""Learning on the arm per axis: each joint's loop model against an exact simulation, twin experiments that
recover the drive table's friction (and the bias of the whole controller output), the lifted LTV model's two
checks, the paper's ordering on joints 1-3 over seeds, determinism and bad input (docs/arm-learning.md)."""

import json

import mujoco
import numpy as np
import pytest

from mjilc import ConfigError, config
from mjilc import reference as refs
from mjilc.learning.approach import Approach, FrictionLearner, LearningContext
from mjilc.analysis.linearised import LinearisedLoop, linearise
from mjilc.learning.per_axis import (AsymmetricViscousBasis, PerAxisNormOptimal, axis_loop_model, learned_friction,
                                true_friction_parameters)
from mjilc.control.feedforward import PID, NoFeedForward
from mjilc.learning.ilc import NormOptimalILC
from mjilc.experiments.ablation import AblationCase, friction_bias
from mjilc.experiments.runner import approach_summary, simulate
from mjilc.analysis.lifted import lifted_matrix, loop_model, plant_zoh
from mjilc.control.loop import run_episode
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.arm import MujocoArm, mjcf_text
from mjilc.model.robot import arm_params

PUMA = arm_params("puma560")


def _raw(approaches, *, iterations=2, seed=0, variance=0.0, duration=2.0, period=2.0, **controller):
    return {"experiment": {"name": "t", "iterations": iterations, "seed": seed},
            "plant": {"robot": "puma560", "kind": "mujoco"},
            "controller": {"T": 0.01, **controller}, "noise": {"variance": variance},
            "reference": {"kind": "paper", "period": period, "duration": duration, "start_pose": "qn"},
            "approach": approaches}


# --- the per-axis model -----------------------------------------------------------------------------------

def test_axis_model_without_integral_is_the_single_joints_pd_loop():
    p, c = JointParams(J=0.3, fc=0.0, fv=0.2), ControllerParams(kp=40.0, kd=2.0, T=0.01)
    a, b = axis_loop_model(p.J, p.fv, c.kp, c.kd, 0.0, c.T), loop_model(p, c)
    assert np.allclose(a.markov(300), b.markov(300), rtol=0, atol=1e-12 * np.abs(b.markov(300)).max())  # rounding


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_axis_model_is_exact_for_a_linear_joint_under_the_pid(injection):
    """Independent computation: the linear joint J x'' = u - fv x' stepped by its exact ZOH map under
    controllers.PID (the controller the loop runs), the response to an ILC input against T_u u."""
    J, fv, kp, kd, ki, T, N = 0.7, 0.3, 60.0, 4.0, 150.0, 0.01, 150
    Ap, Bp = plant_zoh(JointParams(J=J, fc=0.0, fv=fv), T)
    u = np.sin(np.arange(N) * 0.07) + 0.3 * np.cos(np.arange(N) * 0.31)
    pid = PID(kp, kd, ki, T)
    pid.reset(1, None)
    s, x = np.zeros(2), np.empty(N)
    for n in range(N):
        x[n] = s[0]
        fb, _ = pid.step((u[n] if injection == "reference" else 0.0) - s[0])
        s = Ap @ s + Bp * (fb + (u[n] if injection == "torque" else 0.0))
    m = axis_loop_model(J, fv, kp, kd, ki, T, injection)
    pred = lifted_matrix(m.A, m.B, m.C, N) @ u
    assert np.max(np.abs(pred - x)) <= 1e-12 * np.max(np.abs(x))  # both exact: rounding only


def test_norm_optimal_on_the_arm_is_built_per_axis_from_each_joints_model():
    exp = config.build(_raw([{"kind": "norm-optimal"}]))
    ilc = exp.approaches[0].build_ilc(LearningContext(T=0.01, N=exp.reference.N, n_joints=6, model=exp.arm.nominal,
                                                      controller=exp.arm.controller(), injection="reference",
                                                      start=exp.reference.r[0]))
    assert isinstance(ilc, NormOptimalILC) and len(ilc.axes) == 6 and ilc.describe()["kind"] == "norm-optimal per axis"
    d = exp.arm.design
    for j, m in enumerate(ilc.models):  # each joint's own inertia, damping and gains
        ref = axis_loop_model(d.inertia[j], PUMA.damping[j], d.kp[j], d.kd[j], d.ki[j], 0.01)
        assert np.array_equal(m.A, ref.A) and np.array_equal(m.B, ref.B)
    u = ilc.update(np.zeros((exp.reference.N, 6)), np.ones((exp.reference.N, 6)))
    for j in range(6):  # column j is joint j's own update
        assert np.array_equal(u[:, j], ilc.axes[j].update(np.zeros(exp.reference.N), np.ones(exp.reference.N)))


def _axis_models(n=3, T=0.01):
    rng = np.random.default_rng(3)
    return [axis_loop_model(rng.uniform(0.5, 3.0), rng.uniform(0.1, 2.0), rng.uniform(200, 800), rng.uniform(5, 30),
                            rng.uniform(0, 50), T) for _ in range(n)]


def test_per_axis_norm_optimal_is_one_class_and_the_former_name_gives_the_same_bits():
    models, N = _axis_models(), 120
    rng = np.random.default_rng(4)
    u, e = rng.normal(size=(N, 3)), rng.normal(size=(N, 3))
    new = NormOptimalILC.per_axis(models, N, Q=1.0, R1=0.0, R2=10.0)
    old = PerAxisNormOptimal(models, N, q=1.0, r1=0.0, r2=10.0)  # the former name and keywords
    # the former implementation, written out: one single-axis update per column
    before = np.column_stack([NormOptimalILC.from_state_space(m.A, m.B, m.C, N, Q=1.0, R1=0.0, R2=10.0)
                              .update(u[:, j], e[:, j]) for j, m in enumerate(models)])
    assert np.array_equal(new.update(u, e), before) and np.array_equal(old.update(u, e), before)  # bit for bit
    assert isinstance(old, NormOptimalILC) and (old.q, old.r1, old.r2) == (1.0, 0.0, 10.0)
    assert old.describe() == new.describe() == {"kind": "norm-optimal per axis", "N": N, "Q": 1.0, "R1": 0.0,
                                                "R2": 10.0, "solver": ["riccati"] * 3}
    # each axis against its own dense solve: the two solvers agree to rounding (~1e-12 relative, ilc.py)
    dense = [NormOptimalILC.from_state_space(m.A, m.B, m.C, N, R2=10.0, solver="dense") for m in models]
    want = np.column_stack([d.update(u[:, j], e[:, j]) for j, d in enumerate(dense)])
    assert np.max(np.abs(new.update(u, e) - want)) <= 1e-10 * np.max(np.abs(want))
    # G v per axis is each joint's own G
    assert np.allclose(new.apply_G(e), np.column_stack([d.G @ e[:, j] for j, d in enumerate(dense)]),
                       rtol=0, atol=1e-12 * np.max(np.abs(e)) * max(np.abs(d.G).sum(1).max() for d in dense))


def test_per_axis_norm_optimal_refuses_wrong_shapes_and_matrix_weights():
    models, N = _axis_models(), 50
    ilc = NormOptimalILC.per_axis(models, N)
    with pytest.raises(ConfigError, match=r"shape \(N, 3\)"):
        ilc.update(np.zeros((N, 2)), np.zeros((N, 2)))
    with pytest.raises(ConfigError, match="one G per joint"):
        ilc.G
    with pytest.raises(ConfigError, match="R2 must be a scalar"):
        NormOptimalILC.per_axis(models, N, R2=np.eye(N))
    with pytest.raises(ConfigError, match="one loop model per joint"):
        NormOptimalILC.per_axis([], N)


# --- twin experiments: the friction measurement ---------------------------------------------------------------

def test_friction_from_u_p_recovers_the_table_with_a_slow_integral_part():
    """Joints 1-3's Coulomb levels within 5 % of |G| Tc+- (measured: at most 2.9 %, after 3 estimations without
    noise, gravity in the feed-forward, ki = 0.01 m w^3)."""
    out = friction_bias(AblationCase("u_p", True, 0.0, 0.01), estimations=3)
    assert np.all(np.abs(out["relative"][:3, :2]) < 0.05), out["relative"][:3, :2]


def test_friction_from_u_p_is_biased_low_when_the_integral_part_carries_friction():
    """Why u_p is not within 5 % under the design rule's ki = m w^3: the integral part is as fast as the loop and
    takes a share of the friction, which u_p = u_fb - u_I + u_fric leaves out (measured after one estimation:
    fc_pos -50 %, -51 %, -57 % on joints 1-3; the bound: below -25 %)."""
    out = friction_bias(AblationCase("u_p", True), estimations=1)
    assert np.all(out["relative"][:3, 0] < -0.25), out["relative"][:3, 0]


def test_whole_controller_output_puts_gravity_into_the_coulomb_levels_of_joint_2():
    """u_c = u_fb + u_fric with gravity left to u_I: joint 2's levels absorb gravity (measured +197 % / -365 % after
    one estimation, slow ki); with gravity in the feed-forward they do not (measured at most 2.9 % on joints 1-3
    after 3 estimations, slow ki)."""
    biased = friction_bias(AblationCase("u_c", False, 0.0, 0.01), estimations=1)["relative"]
    assert abs(biased[1, 0]) > 0.5 and abs(biased[1, 1]) > 0.5, biased[1]
    fine = friction_bias(AblationCase("u_c", True, 0.0, 0.01), estimations=3)["relative"]
    assert np.all(np.abs(fine[:3, :2]) < 0.05), fine[:3, :2]  # measured at most 3 %


# --- the lifted LTV model -----------------------------------------------------------------------------------

def _loop(duration=1.0):
    exp = config.build(_raw([{"kind": "conventional"}], duration=duration, gravity_in_feedforward=True,
                            integral_scale=0.01))
    return exp, MujocoArm("puma560", friction="none")


def test_ltv_model_is_first_order_halving_du_quarters_the_gap():
    exp, arm = _loop()
    ctl, ff = exp.arm.controller(), exp.arm.feedforward()
    lin = linearise(arm, exp.reference, controller=ctl, feedforward=ff)
    N = exp.reference.N
    t = np.arange(N)[:, None] * 0.01
    du = np.sin(2 * np.pi * t * (1 + np.arange(6)) / 2.0)  # smooth, every joint
    gaps = []
    for s in (4e-3, 2e-3, 1e-3):
        ep = run_episode(arm, exp.reference, controller=ctl, feedforward=ff, noise_variance=0.0, ilc_input=s * du)
        gaps.append(np.linalg.norm(ep.x - lin.x0 - lin.apply(s * du)))
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert np.all(np.abs(ratios - 4) < 0.2), ratios  # measured 3.99: second order; 0.2 leaves the O(|du|^3) term


class _OneJoint:
    """Joint 1 of the PUMA 560 alone (joints 2-6 removed: locked at zero), no friction: a linear plant."""

    n_joints = 1

    def __init__(self):
        spec = mujoco.MjSpec.from_string(mjcf_text(PUMA))
        for a in list(spec.actuators)[1:]:
            spec.delete(a)
        for j in list(spec.joints)[1:]:
            spec.delete(j)
        spec.joints[0].frictionloss = 0.0
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)

    def reset(self, q, qd):
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:], self.data.qvel[:] = q, qd
        mujoco.mj_forward(self.model, self.data)

    def substeps(self, T):
        return round(T / self.model.opt.timestep)

    def step(self, tau, T):
        self.data.ctrl[:] = tau
        mujoco.mj_step(self.model, self.data, self.substeps(T))
        return float(self.data.qpos[0]), float(self.data.qvel[0])

    def state(self):
        return np.r_[self.data.qpos, self.data.qvel]


def test_ltv_model_is_exact_for_joint_1_alone():
    plant = _OneJoint()
    ref = refs.paper(0.01, amplitude=0.5, period=2.0, duration=1.0)
    ctl = PID(kp=4395.8, kd=219.8, ki=293.0, T=0.01)
    lin = linearise(plant, ref, controller=ctl, feedforward=NoFeedForward())
    du = np.sin(np.linspace(0, 6, ref.N))
    for s in (1e-2, 1.0):  # linear: the same relative gap at any size
        ep = run_episode(plant, ref, controller=ctl, feedforward=NoFeedForward(), noise_variance=0.0, ilc_input=s * du)
        pred = lin.apply(s * du[:, None])[:, 0]
        assert np.linalg.norm(ep.x - lin.x0[:, 0] - pred) <= 1e-9 * np.linalg.norm(pred)  # measured 1.5e-10 (FD)


# --- the paper's ordering, determinism, outputs ---------------------------------------------------------------

def test_paper_ordering_on_joints_1_to_3_over_three_seeds():
    """II and III far below I after one iteration, III below I at the end, on joints 1-3, mean of 3 seeds.
    Noise 1/100 of the paper's: at the paper's level the noise-driven floor (~0.04 rad per joint here) hides the
    difference on joint 2 (measured I, II at k=1: 0.056/0.045, 0.044/0.041, 0.063/0.053; README). Measured at
    1/100: k=1 I 0.040, 0.019, 0.045 vs II, III 0.007, 0.005, 0.007; k=4 I 0.024, 0.010, 0.025 vs III 0.006,
    0.005, 0.007."""
    approaches = [{"name": "I", "kind": "conventional"},
                  {"name": "II", "kind": "parametric", "basis": "asymmetric_viscous"},
                  {"name": "III", "kind": "combined", "basis": "asymmetric_viscous"}]
    norms = {}
    for seed in (0, 1, 2):
        res = simulate(config.build(_raw(approaches, iterations=5, seed=seed, variance=2.5e-7, duration=1.0,
                                         period=1.0, gravity_in_feedforward=True, integral_scale=0.01)))
        for name, r in res.items():
            norms.setdefault(name, []).append(r.error_norms_per_joint[:, :3])
    m = {k: np.mean(v, axis=0) for k, v in norms.items()}
    assert np.all(m["II"][1] < 0.4 * m["I"][1]) and np.all(m["III"][1] < 0.4 * m["I"][1])  # measured ratio <= 0.26
    assert np.all(m["III"][-1] < m["I"][-1])  # measured ratio <= 0.47 (joint 2)


def test_learning_on_the_arm_is_deterministic_and_reports_learned_friction():
    raw = _raw([{"kind": "two-step", "basis": "asymmetric_viscous", "estimations": 1}], iterations=2,
               variance=2.5e-5, duration=1.0, period=1.0)
    a, b = (simulate(config.build(raw))["two-step-1"] for _ in range(2))
    assert np.array_equal(a.error_norms, b.error_norms) and np.array_equal(a.episodes[-1].x, b.episodes[-1].x)
    s = approach_summary(a)
    entries = json.loads(json.dumps(s["learned_friction"]))
    assert [e["joint"] for e in entries] == [1, 2, 3, 4, 5, 6]
    assert all(list(e["parameters"]) == ["fc_pos", "fc_neg", "fv"] for e in entries)
    assert entries[0]["parameters"]["fc_pos"] == [float(a.estimates[0][0][0])]


def test_learned_friction_names_bspline_weights_and_the_truth_is_the_table():
    fl = FrictionLearner(basis=AsymmetricViscousBasis())
    assert learned_friction(fl, ()) == []
    t = true_friction_parameters(PUMA)
    assert t[1] == {"fc_pos": PUMA.fc_pos[1], "fc_neg": PUMA.fc_neg[1], "fv": PUMA.damping[1]}
    assert np.array_equal(AsymmetricViscousBasis().regressors([-2.0, 0.0, 3.0]),
                          [[0, -1, -2.0], [0, 0, 0.0], [1, 0, 3.0]])


def test_bad_measurement_is_refused():
    with pytest.raises(ConfigError, match="measurement must be"):
        FrictionLearner(measurement="u_fb")
    with pytest.raises(ConfigError, match="measurement"):
        config.build(_raw([{"kind": "parametric", "measurement": "u"}]))
    with pytest.raises(ConfigError, match="integral_scale"):
        config.build(_raw([{"kind": "conventional"}], integral_scale=0.0))
    assert Approach("parametric", measurement="u_c").friction.measurement == "u_c"


def test_an_arm_learning_run_writes_its_figures_and_shows_selected_trials_in_3d(tmp_path):
    from mjilc.cli import main
    from recordings import read_blueprint, read_entity_paths, view_entities

    raw = _raw([{"kind": "combined", "basis": "asymmetric_viscous", "estimations": 1}], iterations=7,
               variance=2.5e-5, duration=0.5, period=0.5)
    lines = []
    for table, body in raw.items():
        if table == "approach":
            for a in body:
                lines += ["[[approach]]", *(f"{k} = {json.dumps(v)}" for k, v in a.items())]
        else:
            lines += [f"[{table}]", *(f"{k} = {json.dumps(v)}" for k, v in body.items())]
    path = tmp_path / "arm.toml"
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    for name in ("fig4_joints.png", "tool_path_norms.png", "friction_joints.png", "t.rrd"):
        assert (out / name).is_file(), name
    paths = read_entity_paths(out / "t.rrd")
    for k in (0, 1, 5):  # the last (6) is the main 3D view's
        assert any(p.startswith(f"arm_iterations/k{k}/geoms/") for p in paths), k
    assert not any(p.startswith("arm_iterations/k6/") for p in paths)
    assert {f"iteration_errors/combined-1/e{j}/k{k}" for j in (1, 6) for k in range(7)} <= paths
    views = read_blueprint(out / "t.rrd")["views"]
    # 3D: the last trial and 0, 1, 5; errors, tool path, norms, the chosen iterations per joint (6), config
    assert len(views) == 4 + 1 + 1 + 1 + 6 + 1  # one view per joint, <= record.MAX_SERIES series
    for view in views:  # every view shows data on open
        assert view_entities(view, paths), view["name"]


def test_the_lifted_models_share_one_interface_apply_and_apply_transpose():
    # LoopModel (one axis, O(N) filters) and LinearisedLoop (coupled, dense): apply_transpose is the adjoint,
    # <T_u u, v> = <u, T_u' v>, and equals the dense transpose; the former LinearisedLoop.apply_t is the same
    rng = np.random.default_rng(5)
    N, n = 40, 3
    m = loop_model(JointParams(), ControllerParams())
    Tu = lifted_matrix(m.A, m.B, m.C, N)
    v = rng.normal(size=(N, 2))
    np.testing.assert_allclose(m.apply_transpose(v), Tu.T @ v, rtol=0, atol=1e-12 * np.abs(Tu).sum(1).max() * 3)
    tu = np.tril(rng.normal(size=(N * n, N * n)), -n)
    loop = LinearisedLoop(np.zeros((N, 4 * n, 4 * n)), np.zeros((N, 4 * n, n)), tu, np.zeros((N, n)), "reference")
    u, w = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    assert np.array_equal(loop.apply_transpose(w).reshape(-1), tu.T @ w.reshape(-1))
    assert np.array_equal(loop.apply_t(w), loop.apply_transpose(w))
    assert np.isclose(np.vdot(loop.apply(u), w), np.vdot(u, loop.apply_transpose(w)), rtol=1e-12)
    for model in (m, loop):
        assert callable(model.apply) and callable(model.apply_transpose)


def test_arm_theory_lives_in_the_one_theory_module_and_its_former_path_still_works():
    from mjilc.experiments import analyze, arm_theory

    assert arm_theory.theory is analyze.coupled_theory and arm_theory.main is analyze.theory_main
    assert arm_theory.MIMONormOptimal is analyze.MIMONormOptimal
    out = analyze.coupled_theory(duration=0.3, iterations=3)
    assert (out["N"], out["n"]) == (30, 6)
    # the friction-free arm under small ILC inputs is first-order linear along the trial: predicted and measured
    # ||e_k|| agree to the finite-difference linearisation (eps = 1e-4: O(eps^2) ~ 1e-8); measured 4.4e-10
    assert out["conventional_friction_free"]["max_relative_gap"] <= 1e-6
    # Coulomb friction is not linear: the prediction is off by more (measured 1.4e-2 here)
    assert out["conventional_friction"]["max_relative_gap"] > 10 * out["conventional_friction_free"]["max_relative_gap"]
    for key in ("norm_optimal_per_axis", "norm_optimal_mimo"):
        assert len(out[key]["measured"]) == 3 and out[key]["measured"][-1] < out[key]["measured"][0]
