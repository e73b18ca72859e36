"""Lock-step batches (`mjilc.control.batch`) against the serial loop: each member's episode is `run_episode`'s, on the exact
plant and on MuJoCo, whatever B and the thread count; the batched driver gives the serial driver's learning curves;
a member that diverges stops alone; an interrupt keeps every member's completed iterations."""

import numpy as np
import pytest

from mjilc import AnalyticJoint, Approach, ConfigError, ControllerParams, JointParams, MujocoJoint
from mjilc import reference as refs
from mjilc.control.batch import AnalyticBatch, run_episodes, run_trials
from mjilc.control.feedforward import PID
from mjilc.learning.driver import Learner, drive
from mjilc.control.loop import run_episode
from mjilc.plants import AsymmetricCoulomb, LuGre, Stribeck

REF = refs.paper()
C = ControllerParams()
# Tolerances on the error norms (relative), derived in docs/batch.md. The exact plant: the batch runs the serial
# operations except in the samples with a stop (g, h by expm1 instead of the series; NumPy's log1p) and with the
# constants of the interval folded: measured <= 6e-16 relative on the norms, 3.3e-16 rad on x, so 1e-12 leaves
# three decades. MuJoCo: `mujoco.batch.Batch` runs `mj_step` as `MujocoJoint.step` / `MujocoArm.step` do (the same
# warm-start policy); only the vectorised controller's rounding differs (e_c = (r_c - v) - x): measured <= 3e-15
# rad on x, 2e-15 relative on the norms; bounded at 1e-9 (docs/batch.md).
RTOL_EXACT = 1e-12
RTOL_MUJOCO = 1e-9


def inputs(B, seed=1, scale=2e-3):
    rng = np.random.default_rng(seed)
    return [scale * rng.standard_normal(REF.N) for _ in range(B)]


def assert_same(serial, batched, rtol):
    for a, b in zip(serial, batched):
        assert not isinstance(b, Exception), b
        assert abs(a.error_norm - b.error_norm) <= rtol * a.error_norm
        np.testing.assert_allclose(b.x, a.x, rtol=0, atol=rtol)  # x ~ 1 rad: rtol as an absolute bound
        np.testing.assert_allclose(b.u_fb, a.u_fb, rtol=0, atol=rtol * 1e3)  # u_fb = kp e + ...: kp ~ 1e3 gain
        np.testing.assert_array_equal(b.u_ff, a.u_ff)  # computed before the trial by the same function


@pytest.mark.parametrize("B", [1, 3, 8])
def test_exact_plant_batch_equals_serial_pd_and_pid(B):
    # different plants, both injections, PD and PID members, fv = 0 for one: every branch of the closed form
    params = [JointParams(J=0.0094 * (1 + 0.1 * b), fc=0.2 + 0.05 * (b % 3), fv=0.0 if b == 1 else 0.01)
              for b in range(B)]
    ctls = [C if b % 2 == 0 else PID(kp=C.kp, kd=C.kd, ki=20.0, T=C.T) for b in range(B)]
    injs = ["reference" if b % 3 else "torque" for b in range(B)]
    u = [x * (1.0 if injs[b] == "reference" else 50.0) for b, x in enumerate(inputs(B))]
    fric = [0.2 * np.sign(REF.velocity) if b % 2 else None for b in range(B)]
    seeds = [(7, b) for b in range(B)]
    serial_plants = [AnalyticJoint(p) for p in params]
    serial = [run_episode(serial_plants[b], REF, controller=ctls[b], ilc_input=u[b], injection=injs[b],
                          friction_feedforward=fric[b], seed=seeds[b]) for b in range(B)]
    plants = [AnalyticJoint(p) for p in params]
    batched = run_episodes(plants, REF, controllers=ctls, ilc_inputs=u, injections=injs,
                           friction_feedforwards=fric, seeds=seeds)
    assert_same(serial, batched, RTOL_EXACT)
    for p, q in zip(plants, serial_plants):  # the plants are left in their final state
        np.testing.assert_allclose(p.state(), q.state(), rtol=0, atol=RTOL_EXACT)
    assert all(np.all(ep.u_I == 0.0) for ep, c in zip(batched, ctls) if c is C)


def test_exact_plant_events_are_exercised():
    # stick-slip episodes: the joint stops and sticks many times (the batch's event path) and reverses
    B = 16
    u = inputs(B, seed=3, scale=2e-2)
    serial = [run_episode(AnalyticJoint(), REF, ilc_input=u[b], seed=b) for b in range(B)]
    batched = run_episodes([AnalyticJoint() for _ in range(B)], REF, ilc_inputs=u, seeds=list(range(B)))
    stops = sum(int(np.sum((ep.velocity[1:] == 0.0) & (ep.velocity[:-1] != 0.0))) for ep in serial)
    assert stops > 50  # measured 72 stop-then-stick events: the branch runs
    assert_same(serial, batched, RTOL_EXACT)


@pytest.mark.parametrize("B", [3, 64])
def test_exact_plant_step_equals_the_serial_step(B):
    # AnalyticBatch.step alone against AnalyticJoint.step from random states: at rest (stuck or breaking away),
    # moving, stopping then sticking or reversing, f_v = 0 for some; B = 3 takes the event members in math
    # floats one by one, B = 64 by the array pass; then with every stop time >= T, the array pass's serial fallback
    rng = np.random.default_rng(11)
    params = [JointParams(J=0.0094 * (1 + rng.random()), fc=0.3 * rng.random(),
                          fv=0.0 if b % 5 == 1 else 0.005 + 0.015 * rng.random()) for b in range(B)]
    for fallback in (False, True):
        for _ in range(50):
            x, v, u = rng.standard_normal(B), 0.3 * rng.standard_normal(B), 0.4 * rng.standard_normal(B)
            v[rng.random(B) < 0.3] = 0.0
            batch = AnalyticBatch([AnalyticJoint(p) for p in params], REF.T)
            if fallback:
                batch._T[:] = 1e-12
            with np.errstate(all="raise"):  # the public step is correct outside _lockstep's errstate
                xb, vb = batch.step(x, v, u)
            for b, p in enumerate(params):
                q = AnalyticJoint(p)
                q._x, q._v = float(x[b]), float(v[b])
                xs, vs = q.step(float(u[b]), REF.T)
                # measured <= 4.4e-16 (rad, rad/s): the rounding of folded constants, log1p and expm1
                assert abs(xb[b] - xs) <= 1e-14 and abs(vb[b] - vs) <= 1e-14 * max(1.0, abs(vs))
                assert (vb[b] == 0.0) == (vs == 0.0)  # stuck exactly when the serial step sticks


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("B", [1, 4])
def test_mujoco_batch_equals_serial(B, threads):
    u = inputs(B)
    seeds = [(0, b) for b in range(B)]
    serial = [run_episode(MujocoJoint(), REF, ilc_input=u[b], seed=seeds[b]) for b in range(B)]
    batched = run_episodes([MujocoJoint() for _ in range(B)], REF, ilc_inputs=u, seeds=seeds, threads=threads)
    assert_same(serial, batched, RTOL_MUJOCO)


def test_mixed_batch_groups_and_serial_members():
    # Coulomb, asymmetric (the offset torque in qfrc_applied of the state row), LuGre (a bigger state: its own group),
    # Stribeck (serial inside the batch), the exact plant and a user plant, all in one batch
    short = refs.paper(duration=1.0)
    makers = [lambda: MujocoJoint(), lambda: MujocoJoint(friction=AsymmetricCoulomb()),
              lambda: MujocoJoint(friction=LuGre()), lambda: MujocoJoint(friction=Stribeck()),
              lambda: AnalyticJoint(), lambda: UserJoint()]
    u = [x[:short.N] for x in inputs(len(makers))]
    serial = [run_episode(m(), short, ilc_input=u[b], seed=b) for b, m in enumerate(makers)]
    batched = run_episodes([m() for m in makers], short, ilc_inputs=u, seeds=list(range(len(makers))), threads=2)
    assert_same(serial, batched, RTOL_MUJOCO)


class UserJoint(AnalyticJoint):
    """A user's plant (a subclass is not the exact plant as far as the batch knows: it runs serially)."""


def arm_trial(robot, b, short, **extra):
    """A design-rule arm trial as `mjilc.io.config` builds one: the PID on the nominal model (gains per joint), the
    inverse-dynamics feed-forward with its gravity preload, a small ILC input and a noise seed per member."""
    from mjilc.io.config import build

    exp = build({"plant": {"robot": robot}, "reference": {"duration": 1.0 if short else 4.0}})
    n, N = exp.reference.n_joints, exp.reference.N
    u = 1e-3 * np.random.default_rng(b).standard_normal((N, n))
    return {"reference": exp.reference, "controller": exp.arm.controller(), "feedforward": exp.arm.feedforward(),
            "ilc_input": u, "seed": (3, b), **extra}


def run_arm(plants, trials, **kw):
    keys = ("controller", "feedforward", "ilc_input", "seed")
    return run_episodes(plants, [t["reference"] for t in trials], **{f"{k}s": [t[k] for t in trials] for k in keys},
                        **kw)


@pytest.mark.parametrize("threads", [1, 2])
def test_arm_batch_equals_serial(threads):
    # three PUMA 560 members (PID per joint with the gravity preload; one with its ILC input as torque) on MuJoCo
    from mjilc.plants import MujocoArm

    trials = [arm_trial("puma560", b, short=True) for b in range(3)]
    serial = [run_episode(MujocoArm("puma560"), t["reference"], controller=t["controller"],
                          feedforward=t["feedforward"], ilc_input=t["ilc_input"], seed=t["seed"]) for t in trials]
    fresh = [arm_trial("puma560", b, short=True) for b in range(3)]  # fresh PIDs (a PID keeps its memory)
    batched = run_arm([MujocoArm("puma560") for _ in fresh], fresh, threads=threads)
    for a, b in zip(serial, batched):
        assert not isinstance(b, Exception), b
        assert b.x.shape == a.x.shape == (trials[0]["reference"].N, 6)
        assert abs(a.error_norm - b.error_norm) <= RTOL_MUJOCO * a.error_norm
        np.testing.assert_allclose(b.x, a.x, rtol=0, atol=RTOL_MUJOCO)
        np.testing.assert_allclose(b.u_I, a.u_I, rtol=0, atol=RTOL_MUJOCO * 1e3)  # the integral holds gravity
        assert abs(a.u_I[0, 1]) > 10.0  # the gravity preload is in it (joint 2: 31.6 N m preload, 36.1 at k = 0)
        np.testing.assert_array_equal(b.u_ff, a.u_ff)
        np.testing.assert_allclose(b.u_p, a.u_p, rtol=0, atol=RTOL_MUJOCO * 1e3)


def test_arms_joints_and_serial_arms_in_one_batch():
    # a PUMA 560, a two-link arm (another layout: its own group), a single joint and a Pinocchio reference arm
    # (serial inside the batch) in one call: each member gets its own serial episode
    from mjilc.plants import MujocoArm, ReferenceArm

    short = refs.paper(duration=1.0)
    trials = [arm_trial("puma560", 0, short=True), arm_trial("two_link", 1, short=True),
              {"reference": short, "controller": C, "feedforward": None, "ilc_input": inputs(1)[0][:short.N],
               "seed": 5}, arm_trial("two_link", 2, short=True)]
    makers = [lambda: MujocoArm("puma560"), lambda: MujocoArm("two_link"), lambda: MujocoJoint(),
              lambda: ReferenceArm("two_link")]
    serial = [run_episode(m(), t["reference"], controller=t["controller"], feedforward=t["feedforward"],
                          ilc_input=t["ilc_input"], seed=t["seed"]) for m, t in zip(makers, trials)]
    trials = [arm_trial("puma560", 0, short=True), arm_trial("two_link", 1, short=True), trials[2],
              arm_trial("two_link", 2, short=True)]  # fresh controllers (a PID keeps its memory)
    batched = run_arm([m() for m in makers], trials, threads=2)
    for a, b in zip(serial, batched):
        assert not isinstance(b, Exception), b
        assert b.x.shape == a.x.shape
        assert abs(a.error_norm - b.error_norm) <= RTOL_MUJOCO * a.error_norm
        np.testing.assert_allclose(b.x, a.x, rtol=0, atol=RTOL_MUJOCO)


def test_arm_experiment_batched_gives_the_serial_curves():
    # `simulate` of a PUMA 560 experiment with every approach: the batched driver gives the serial curves
    from mjilc.io.config import build
    from mjilc.experiments.runner import simulate

    exp = build({"experiment": {"iterations": 2}, "plant": {"robot": "puma560"}, "reference": {"duration": 1.0},
                 "approach": [{"kind": "conventional"}, {"kind": "two-step"}, {"kind": "norm-optimal"}]})
    serial = simulate(exp, "mujoco", batch=False)
    batched = simulate(exp, "mujoco", batch=True, threads=2)
    for name, a in serial.items():
        b = batched[name]
        assert b.status == a.status == "completed" and b.iterations_done == a.iterations_done == 2
        np.testing.assert_allclose(b.error_norms, a.error_norms, rtol=RTOL_MUJOCO, atol=0)
        np.testing.assert_allclose(b.u_ilc, a.u_ilc, rtol=0, atol=RTOL_MUJOCO)


def paper_learners(plant, names=("conventional", "parametric", "combined"), **kw):
    return [Learner(Approach(n), plant=plant(), reference=REF, seed=0, controller=C, **kw) for n in names]


@pytest.mark.parametrize("plant,rtol", [(AnalyticJoint, RTOL_EXACT), (MujocoJoint, RTOL_MUJOCO)])
def test_batched_driver_gives_the_serial_curves(plant, rtol):
    iterations = 4 if plant is AnalyticJoint else 2
    serial, batched = paper_learners(plant), paper_learners(plant)
    a = drive(serial, iterations)
    b = drive(batched, iterations, batch=True, threads=2)
    assert a == b
    for L, M in zip(serial, batched):
        np.testing.assert_allclose(M.norms, L.norms, rtol=rtol, atol=0)
        np.testing.assert_allclose(M.u_ilc, L.u_ilc, rtol=0, atol=rtol)


def test_a_diverging_member_stops_alone():
    # gamma = 40: the conventional ILC's lifted map has spectral radius > 1 (it blows up within a few trials)
    def make():
        return [Learner(Approach("conventional", name="bad", gamma=40.0), plant=AnalyticJoint(), reference=REF),
                Learner(Approach("conventional", name="good"), plant=AnalyticJoint(), reference=REF)]

    serial, batched = make(), make()
    a = drive(serial, 8, stop="member")
    b = drive(batched, 8, stop="member", batch=True)
    assert a.status == b.status == "diverged" and serial[0].k < 8
    assert [L.k for L in batched] == [L.k for L in serial] and batched[1].k == 8
    assert batched[0].status == "diverged" and batched[1].status == "running"
    for L, M in zip(serial, batched):
        np.testing.assert_allclose(M.norms, L.norms, rtol=RTOL_EXACT, atol=0)


class ExplodingJoint(AnalyticJoint):
    """A user plant whose state becomes non-finite from trial `at` on (a failure inside a batch)."""

    def __init__(self, at):
        super().__init__()
        self.at, self.trials = at, 0

    def reset(self, position=0.0, velocity=0.0):
        super().reset(position, velocity)
        self.trials += 1

    def step(self, torque, duration):
        x, v = super().step(torque, duration)
        return (np.inf, v) if self.trials > self.at else (x, v)


def test_a_failing_member_in_a_batch():
    # run_episodes: the failing member gets its error, the others their episodes
    plants = [AnalyticJoint(), ExplodingJoint(at=0), AnalyticJoint()]
    out = run_episodes(plants, REF, seeds=[0, 1, 2])
    assert isinstance(out[1], ConfigError) and "torque must be finite" in str(out[1])
    assert_same([run_episode(AnalyticJoint(), REF, seed=s) for s in (0, 2)], [out[0], out[2]], RTOL_EXACT)
    # the batched driver raises it after the batch, as the serial driver does, with no learner past the last round
    learners = [Learner(Approach("conventional"), plant=ExplodingJoint(at=2), reference=REF),
                Learner(Approach("conventional"), plant=AnalyticJoint(), reference=REF)]
    with pytest.raises(ConfigError, match="torque must be finite"):
        drive(learners, 5, stop="member", batch=True)
    assert [L.k for L in learners] == [2, 2]


def test_a_mujoco_error_in_one_simulation_fails_that_member_alone(monkeypatch):
    # `Batch.step` raises SimulationError for the simulations MuJoCo raised in (they keep their state, the others
    # ran): made to happen to simulation 1 of the 3 MuJoCo members at the 10th sample; an exact-plant member comes
    # first, so that simulation is member 2. It gets mujoco.FatalError with the message (what mj_step raises
    # serially); the others their serial episodes.
    import mujoco
    import mujoco.batch

    original, calls = mujoco.batch.Batch.step, []

    def step(self, ids=None, nstep=1, stage=0):
        original(self, ids, nstep, stage)
        calls.append(1)
        if len(calls) == 10:
            raise mujoco.batch.SimulationError(np.array([1]), "mj_stackAlloc: out of memory")

    monkeypatch.setattr(mujoco.batch.Batch, "step", step)
    monkeypatch.setattr(mujoco.batch.Batch, "error", lambda self, sim: "mj_stackAlloc: out of memory")
    out = run_episodes([AnalyticJoint(), MujocoJoint(), MujocoJoint(), MujocoJoint()], REF, seeds=[0, 1, 2, 3],
                       threads=2)
    assert isinstance(out[2], mujoco.FatalError) and "out of memory" in str(out[2])
    monkeypatch.undo()
    assert_same([run_episode(AnalyticJoint(), REF, seed=0)], [out[0]], RTOL_EXACT)
    assert_same([run_episode(MujocoJoint(), REF, seed=s) for s in (1, 3)], [out[1], out[3]], RTOL_MUJOCO)


def test_a_failing_member_at_rest_does_not_hide_anothers_event():
    # member A stuck on a flat reference gets a 1e308 ILC input at a sample where member B stops or reverses:
    # A's v v(T) is nan there (0 x inf), which must not mask B's event (B stays the serial episode)
    ref, flat = refs.paper(duration=2.0), refs.paper(duration=2.0, amplitude=0.0)
    serial = run_episode(AnalyticJoint(), ref, seed=1)
    vel = serial.velocity
    events = [i for i in range(len(vel) - 1) if vel[i] != 0 and vel[i] * vel[i + 1] <= 0]
    assert len(events) >= 3
    for k in events[:3]:
        u = np.zeros(flat.N)
        u[k] = 1e308
        a, b = run_episodes([AnalyticJoint(), AnalyticJoint()], [flat, ref], ilc_inputs=[u, None], seeds=[0, 1])
        assert isinstance(a, (ConfigError, FloatingPointError)), a
        assert_same([serial], [b], RTOL_EXACT)


def test_a_mujoco_error_in_a_serial_member_is_that_members(monkeypatch):
    # a Stribeck joint runs serially inside the batch; a MuJoCo error there fails it alone, as in a batched member
    import mujoco

    short = refs.paper(duration=0.5)

    def boom(self, n):
        raise mujoco.FatalError("mj_stackAlloc: out of memory")

    monkeypatch.setattr(MujocoJoint, "_step_stribeck", boom)
    out = run_episodes([MujocoJoint(), MujocoJoint(friction=Stribeck()), AnalyticJoint()], short, seeds=[0, 1, 2])
    assert isinstance(out[1], mujoco.FatalError)
    assert_same([run_episode(MujocoJoint(), short, seed=0)], [out[0]], RTOL_MUJOCO)
    assert_same([run_episode(AnalyticJoint(), short, seed=2)], [out[2]], RTOL_EXACT)


def test_a_timestep_that_does_not_divide_T_fails_that_member_alone():
    short = refs.paper(duration=0.5)
    serial_error = None
    try:
        run_episode(MujocoJoint(timestep=3e-4), short)
    except ConfigError as exc:
        serial_error = str(exc)
    assert serial_error and "does not divide" in serial_error
    out = run_episodes([MujocoJoint(), MujocoJoint(timestep=3e-4)], short, seeds=[0, 1])
    assert isinstance(out[1], ConfigError) and str(out[1]) == serial_error
    assert_same([run_episode(MujocoJoint(), short, seed=0)], [out[0]], RTOL_MUJOCO)


def test_an_arm_that_fails_names_its_torque_vector_as_serially():
    # a huge ILC input on joint 2 at sample 20: the arm's torque becomes non-finite there; the batched
    # message names the torque vector as MujocoArm.step's does, and the other arm goes on
    from mjilc.plants import MujocoArm

    trials = [arm_trial("puma560", b, short=True) for b in range(2)]
    u = trials[0]["ilc_input"].copy()
    u[20, 1] = 1e308  # finite (an ILC input must be), but kp x 1e308 overflows to inf
    with pytest.raises(ConfigError) as serial, np.errstate(over="ignore", invalid="ignore"):  # (the PID overflows)
        run_episode(MujocoArm("puma560"), trials[0]["reference"], controller=trials[0]["controller"],
                    feedforward=trials[0]["feedforward"], ilc_input=u, seed=trials[0]["seed"])
    fresh = [arm_trial("puma560", b, short=True) for b in range(2)]
    fresh[0]["ilc_input"] = u
    out = run_arm([MujocoArm("puma560") for _ in fresh], fresh, threads=2)
    assert isinstance(out[0], ConfigError) and not isinstance(out[1], Exception)

    def vector(message):  # "torque must be finite, got [a, inf, ...] N m" -> the six values
        assert message.startswith("torque must be finite, got [") and message.endswith("] N m"), message
        return np.array([float(x) for x in message[message.index("[") + 1:message.index("]")].split(",")])

    got, want = vector(str(out[0])), vector(str(serial.value))
    assert got.shape == (6,) and np.isinf(got[1]) and np.isinf(want[1])
    np.testing.assert_allclose(np.delete(got, 1), np.delete(want, 1), rtol=RTOL_MUJOCO)  # the same to rounding


class InterruptingJoint(AnalyticJoint):
    """Raises KeyboardInterrupt (as Ctrl-C would) in the middle of trial `at`."""

    def __init__(self, at):
        super().__init__()
        self.at, self.trials, self.n = at, 0, 0

    def reset(self, position=0.0, velocity=0.0):
        super().reset(position, velocity)
        self.trials, self.n = self.trials + 1, 0

    def step(self, torque, duration):
        self.n += 1
        if self.trials == self.at + 1 and self.n == 100:
            raise KeyboardInterrupt
        return super().step(torque, duration)


def test_an_interrupt_keeps_every_members_completed_iterations():
    plants = [AnalyticJoint(), InterruptingJoint(at=3), AnalyticJoint()]
    learners = [Learner(Approach("conventional"), plant=p, reference=REF) for p in plants]
    reference = [Learner(Approach("conventional"), plant=AnalyticJoint(), reference=REF) for _ in plants]
    drive(reference, 3)
    out = drive(learners, 10, batch=True)
    assert out.status == "interrupted" and out.done == 3 and out.signal == "SIGINT"
    assert [L.k for L in learners] == [3, 3, 3] and all(L.status == "interrupted" for L in learners)
    for L, R in zip(learners, reference):
        np.testing.assert_allclose(L.norms, R.norms, rtol=RTOL_EXACT, atol=0)
        assert L.result().iterations_done == 3


def test_run_trials_takes_learner_trials():
    learners = paper_learners(AnalyticJoint, names=("conventional",))
    ep = run_trials([L.trial() for L in learners])[0]
    ref = run_episode(AnalyticJoint(), REF, seed=(0, 0))
    assert ep.error_norm == pytest.approx(ref.error_norm, rel=RTOL_EXACT)


@pytest.mark.parametrize("kwargs,match", [
    ({"threads": 0}, "threads must be an integer >= 1"),
    ({"seeds": [1, 2, 3]}, "seeds has 3 values for 2 plants"),
    ({"injections": "sideways"}, "injections\\[0\\] must be one of"),
    ({"ilc_inputs": np.zeros(3)}, "ilc_input must have shape"),
])
def test_bad_input_raises_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        run_episodes([AnalyticJoint(), AnalyticJoint()], REF, **kwargs)


def test_the_same_plant_twice_is_refused():
    p = AnalyticJoint()
    with pytest.raises(ConfigError, match="distinct plant objects"):
        run_episodes([p, p], REF)


def test_sweep_tasks_in_one_batch_equal_one_at_a_time(tmp_path):
    from mjilc.experiments.sweep import load_sweep, run_task, run_tasks

    path = tmp_path / "s.toml"
    path.write_text('[experiment]\niterations = 3\n[plant]\nkind = "analytic"\n[sweep]\nseed_count = 3\n'
                    '[sweep.grid]\n"controller.kp" = [12.7, 20.0]\n')  # (a failing task: tests/test_sweep.py)
    tasks = load_sweep(path).tasks
    batched = run_tasks(tasks, threads=1)
    for task, b in zip(tasks, batched):
        try:
            a = run_task(task)
        except ConfigError as exc:
            assert isinstance(b, ConfigError) and str(b) == str(exc)
            continue
        assert b["status"] == a["status"] and b["norms"].keys() == a["norms"].keys()
        for name in a["norms"]:
            np.testing.assert_allclose(b["norms"][name], a["norms"][name], rtol=RTOL_EXACT, atol=0)
    assert not any(isinstance(b, Exception) for b in batched)


def test_sweep_threads_times_workers_must_fit_the_cores(tmp_path):
    from mjilc.experiments.sweep import _cpu_count, run_sweep

    path = tmp_path / "s.toml"
    path.write_text('[experiment]\niterations = 1\n[plant]\nkind = "analytic"\n[sweep]\nseed_count = 2\n')
    cores = _cpu_count()
    with pytest.raises(ConfigError, match="exceeds the .* cores"):
        run_sweep(path, tmp_path / "out", workers=1, threads=cores + 1, progress=False)
