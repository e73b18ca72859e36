"""Lock-step batches of episodes: B closed-loop trials advancing together, sample by sample, in one process.

`run_episodes(plants, references, ...)` gives the episodes `mjilc.loop.run_episode` gives member by member
(same equations, same noise), computed together: at each sample n the feedback of all B members is one set of
NumPy operations over B (the PD of eq. 31 and the PID, gains per member), then every plant is stepped through
the sample:

* `MujocoJoint` (Coulomb, asymmetric Coulomb, LuGre): one `mujoco.rollout.Rollout` call per sample over the
  members' models and states, the control held for the sample's substeps, on `threads` threads in MuJoCo's C
  thread pool (the GIL released). Members whose models differ in size or timestep go in separate calls.
  Warm start: `Rollout` starts every call from a zero warm start, and so does `MujocoJoint.step` (its solver
  warm start is cleared before each sample), so the serial and batched paths run the same policy and agree
  to rounding (not bit for bit: docs/batch.md gives the measured differences).
* `AnalyticJoint` (the exact eq. 28-29): a vectorised closed-form step over B, masks for the stick, slip and
  reversal branches; at most three passes per sample (stop, then reverse), as in `AnalyticJoint.step`.
* Everything else runs serially inside the batch, member by member through `run_episode` (exactly the serial
  result): `MujocoJoint` with Stribeck friction (its per-substep frictionloss update), the scipy-integrated
  `IntegratedJoint` and `LuGreJoint`, multi-joint plants, users' own plants, and any controller that is not
  `ControllerParams`, `PD` or `PID` with one gain per joint.

A member that fails (a non-finite state or torque, which `run_episode` raises as an error) gets its exception
in place of its episode; the others go on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .controllers import PD, PID, InertiaFeedForward, resolve
from .errors import ConfigError, finite, require
from .loop import INJECTIONS, PAPER_NOISE_VARIANCE, Episode, measurement_noise, run_episode, signal
from .params import ControllerParams
from .reference import Reference

__all__ = ["AnalyticBatch", "MujocoBatch", "default_threads", "run_episodes", "run_trials"]


def default_threads() -> int:
    """The cores this process may use (`os.sched_getaffinity`, else `os.cpu_count`)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _threads(threads: Any) -> int:
    if threads is None:
        return default_threads()
    require(isinstance(threads, (int, np.integer)) and not isinstance(threads, bool) and threads >= 1,
            f"threads must be an integer >= 1, got {threads!r}; e.g. threads=2")
    return int(threads)


def _per_member(name: str, value: Any, B: int) -> list:
    """A list of B values is one per member; anything else is one value for all."""
    if isinstance(value, list):
        require(len(value) == B, f"{name} has {len(value)} values for {B} plants; give one per plant or one for all")
        return value
    return [value] * B


class AnalyticBatch:
    """B `AnalyticJoint`s stepped together: the closed form of `mjilc.plants.analytic` over arrays, with the
    operations in the order of `AnalyticJoint.step`, so that each member gets the serial result."""

    def __init__(self, plants: Sequence[Any], T: float) -> None:
        from .plants.analytic import _g_h

        self.plants = list(plants)
        self.T = float(T)
        self.J = np.array([p.params.J for p in self.plants])
        self.fc = np.array([p.params.fc for p in self.plants])
        self.fv = np.array([p.params.fv for p in self.plants])
        self.fv0 = self.fv == 0.0
        self.J_fv = np.where(self.fv0, 1.0, self.J / np.where(self.fv0, 1.0, self.fv))
        # the whole-interval factors (no event): g, h at a = T f_v / J, and the velocity decay 1 - a g
        a = [self.T * fv / J for J, fv in zip(self.J.tolist(), self.fv.tolist())]
        gh = [_g_h(ai) for ai in a]
        self.g_full = np.array([g for g, _ in gh])
        self.h_full = np.array([h for _, h in gh])
        self.decay_full = 1.0 - np.array(a) * self.g_full
        self.cx = self.T * self.g_full  # x(T) = x + v T g + (net / J) T^2 h, v(T) = v (1 - a g) + (net / J) T g
        self.cxn = self.T * self.T * self.h_full / self.J
        self.cvn = self.T * self.g_full / self.J

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([p._x for p in self.plants], dtype=float), np.array([p._v for p in self.plants], dtype=float))

    def step(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hold u (B,) for T from (x, v); return the new (x, v) (new arrays).

        First every member takes the one-interval closed form (as if nothing happened within the sample);
        the stuck ones (at rest, |u| <= f_c: eq. 29) keep their state; a moving member whose velocity would
        reach zero (the closed form's v changes sign) has an event and is redone by `_step_events`. The
        interval's constants are folded (x += v T g + net T^2 h / J): the serial value to rounding (docs/batch.md)."""
        fc = self.fc
        at_rest = v == 0.0
        s = np.sign(np.where(at_rest, u, v))  # the direction of motion (of breakaway, at rest)
        net = u - s * fc
        x_new = x + v * self.cx + net * self.cxn
        v_new = v * self.decay_full + net * self.cvn
        events = (v * v_new <= 0.0) & ~at_rest
        if np.count_nonzero(events):  # (count_nonzero: a C call; ndarray.any goes through Python)
            self._step_events(x, v, u, net, events, x_new, v_new)
        if np.count_nonzero(at_rest):
            stuck = at_rest & (np.abs(u) <= fc)
            return np.where(stuck, x, x_new), np.where(stuck, v, v_new)
        return x_new, v_new

    def _step_events(self, x, v, u, net, events, x_new, v_new) -> None:
        """Redo, in x_new and v_new, the members with an event in the sample, over arrays: the closed form up
        to the stop time t*, then at rest (stuck, |u| <= f_c) or, reversing, the closed form from rest in the
        direction of u for T - t* (it cannot stop again: AnalyticJoint's at most two events). A member whose
        t* comes out >= T (no stop after all, within rounding) takes the serial step, `AnalyticJoint.step`."""
        ev = np.flatnonzero(events)
        J, fc, fv = self.J[ev], self.fc[ev], self.fv[ev]
        ve, ue, ne = v[ev], u[ev], net[ev]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(self.fv0[ev], -ve * J / ne, self.J_fv[ev] * np.log1p(-ve * fv / ne))
        ok = t < self.T
        if np.count_nonzero(ok):
            i = ev[ok]
            t, J, fc, fv, ve, ue, ne = t[ok], J[ok], fc[ok], fv[ok], ve[ok], ue[ok], ne[ok]
            r = self.T - t
            n = t.size
            g, hh = _g_h_array(np.concatenate((t * fv / J, r * fv / J)))
            b = ne / J
            x1 = x[i] + ve * t * g[:n] + b * t * t * hh[:n]  # at the stop
            b2 = (ue - np.sign(ue) * fc) / J  # reversing: from rest in the direction of u
            stick = np.abs(ue) <= fc
            x_new[i] = np.where(stick, x1, x1 + b2 * r * r * hh[n:])
            v_new[i] = np.where(stick, 0.0, b2 * r * g[n:])
        for k in ev[~ok].tolist() if np.count_nonzero(ok) < ev.size else ():
            p = self.plants[k]
            p._x, p._v = float(x[k]), float(v[k])
            x_new[k], v_new[k] = p.step(float(u[k]), self.T)

    def finish(self, x: np.ndarray, v: np.ndarray) -> None:
        """Leave every plant in its final state."""
        for p, xi, vi in zip(self.plants, x.tolist(), v.tolist()):
            p._x, p._v = xi, vi


def _g_h_array(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g(a) = (1 - e^{-a})/a and h(a) = (a - 1 + e^{-a})/a^2 of `mjilc.plants.analytic` over an array, a >= 0:
    g = -expm1(-a)/a (no cancellation), h = (1 - g)/a, g(0) = 1, h(0) = 1/2. h loses ~eps/a relative to
    cancellation, but it multiplies b t^2 with t = a J / f_v, so its absolute error in x is ~ b t J/f_v eps,
    below 1e-16 rad for the paper's joint (docs/batch.md); four operations instead of a 10-term series."""
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = a > 0.0
        g = np.where(pos, -np.expm1(-a) / a, 1.0)
        h = np.where(pos, (1.0 - g) / a, 0.5)
    return g, h


class MujocoBatch:
    """B `MujocoJoint`s (not Stribeck) stepped together by `mujoco.rollout.Rollout`: one call per sample and per
    group of compatible models (same state size, control size and substeps)."""

    def __init__(self, plants: Sequence[Any], T: float, threads: int) -> None:
        import mujoco
        import mujoco.rollout

        self.mujoco = mujoco
        self.plants = list(plants)
        self.threads = threads
        self.full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.spec = int(mujoco.mjtState.mjSTATE_CTRL) | int(mujoco.mjtState.mjSTATE_QFRC_APPLIED)
        groups: dict[tuple, list[int]] = {}
        for j, p in enumerate(self.plants):
            m = p.model
            key = (mujoco.mj_stateSize(m, self.full), mujoco.mj_stateSize(m, self.spec), m.nv, m.nu,
                   p.substeps(T), m.nsensordata)
            groups.setdefault(key, []).append(j)
        self.groups = []
        for (nstate, nctrl, nv, nu, nstep, nsens), members in groups.items():
            ps = [self.plants[j] for j in members]
            models = [p.model for p in ps]
            nthread = min(threads, len(ps))
            roll = mujoco.rollout.Rollout(nthread=nthread if nthread > 1 else 0)
            scratch = [mujoco.MjData(models[0]) for _ in range(max(1, nthread))]
            Bg = len(ps)
            state0 = np.empty((Bg, nstate))
            for i, p in enumerate(ps):
                mujoco.mj_getState(p.model, p.data, state0[i], self.full)
            control = np.zeros((Bg, nstep, nctrl))
            ctrl_idx = np.array([p._act for p in ps])
            qfrc_idx = np.array([nu + p._dadr for p in ps])
            control[np.arange(Bg), :, qfrc_idx] = np.array([p._offset for p in ps])[:, None]
            qpos_i = 1 + np.array([p._qadr for p in ps])  # FULLPHYSICS: time, qpos, qvel, act, ...
            qvel_i = 1 + models[0].nq + np.array([p._dadr for p in ps])
            self.groups.append({
                "members": np.array(members), "plants": ps, "models": models, "rollout": roll, "data": scratch,
                "state0": state0, "control": control, "ctrl_idx": ctrl_idx, "rows": np.arange(Bg), "nstep": nstep,
                "out": np.empty((Bg, nstep, nstate)), "sens": np.empty((Bg, nstep, nsens)),
                "qpos_i": qpos_i, "qvel_i": qvel_i})
        self.B = len(self.plants)

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        x, v = np.empty(self.B), np.empty(self.B)
        for g in self.groups:
            x[g["members"]] = g["state0"][g["rows"], g["qpos_i"]]
            v[g["members"]] = g["state0"][g["rows"], g["qvel_i"]]
        return x, v

    def step(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hold u (B,) for one sample from the stored states (x, v are not read); return the new (x, v)."""
        x_new, v_new = np.empty(self.B), np.empty(self.B)
        for g in self.groups:
            rows, ctrl = g["rows"], g["control"]
            ctrl[rows, :, g["ctrl_idx"]] = u[g["members"]][:, None]
            g["rollout"].rollout(g["models"], g["data"], g["state0"], ctrl, control_spec=self.spec,
                                 skip_checks=True, nstep=g["nstep"], state=g["out"], sensordata=g["sens"])
            s = g["state0"]
            s[:] = g["out"][:, -1, :]
            x_new[g["members"]] = s[rows, g["qpos_i"]]
            v_new[g["members"]] = s[rows, g["qvel_i"]]
        return x_new, v_new

    def finish(self, x: np.ndarray, v: np.ndarray) -> None:
        """Leave every plant's MjData in its final state (time, qpos, qvel, act; then mj_forward)."""
        mj = self.mujoco
        for g in self.groups:
            for i, p in enumerate(g["plants"]):
                mj.mj_setState(p.model, p.data, g["state0"][i], self.full)
                p.data.qacc_warmstart[:] = 0.0
                mj.mj_forward(p.model, p.data)

    def close(self) -> None:
        for g in self.groups:
            g["rollout"].close()


def _vector_controller(ctl: Any) -> tuple[float, float, float] | None:
    """(kp, kd/T, ki T) of a PD or PID with one gain per joint, else None (the controller runs serially)."""
    if type(ctl) not in (PD, PID):
        return None
    gains = [ctl.kp, ctl.kd, getattr(ctl, "ki", 0.0)]
    if any(isinstance(g, tuple) for g in gains):
        return None
    return float(ctl.kp), float(ctl.kd) / ctl.T, float(getattr(ctl, "ki", 0.0)) * ctl.T


def _kind(plant: Any) -> str:
    from .plants.analytic import AnalyticJoint
    from .plants.mujoco import MujocoJoint

    if int(getattr(plant, "n_joints", 1)) != 1:
        return "serial"
    if type(plant) is AnalyticJoint:
        return "analytic"
    if type(plant) is MujocoJoint and plant._stribeck is None:
        return "mujoco"
    return "serial"


def run_episodes(
    plants: Sequence[Any],
    references: Reference | list[Reference],
    *,
    controllers: Any = ControllerParams(),
    feedforwards: Any = None,
    ilc_inputs: Any = None,
    injections: Any = "reference",
    friction_feedforwards: Any = None,
    noise_variances: Any = PAPER_NOISE_VARIANCE,
    seeds: Any = 0,
    threads: int | None = None,
) -> list[Episode | Exception]:
    """One trial on each of the B `plants`, in lock-step (module docstring): member j is
    `run_episode(plants[j], references[j], controller=controllers[j], ...)`.

    Every keyword takes one value for all members or a `list` of B values (a tuple is one value, e.g. the seed
    (seed, k)). `threads`: MuJoCo's threads (default: the cores). Returns B entries in order, each the member's
    `Episode` or, if that member failed (a non-finite state or torque), the exception `run_episode` would have
    raised. Bad arguments raise `ConfigError` before anything runs.
    """
    plants = list(plants)
    B = len(plants)
    require(B >= 1, "run_episodes needs at least one plant")
    threads = _threads(threads)
    refs = _per_member("references", references, B)
    ctls = _per_member("controllers", controllers, B)
    ffs = _per_member("feedforwards", feedforwards, B)
    ilcs = _per_member("ilc_inputs", ilc_inputs, B)
    injs = _per_member("injections", injections, B)
    frics = _per_member("friction_feedforwards", friction_feedforwards, B)
    noises = _per_member("noise_variances", noise_variances, B)
    seeds_ = _per_member("seeds", seeds, B)
    require(len({id(p) for p in plants}) == B, "run_episodes needs B distinct plant objects (each holds its state)")

    out: list[Episode | Exception | None] = [None] * B
    fast: list[dict] = []
    ff_cache: dict[tuple, np.ndarray] = {}
    for j, plant in enumerate(plants):
        ref, inj = refs[j], injs[j]
        if not isinstance(ref, Reference):
            raise ConfigError(f"references[{j}] must be an mjilc.reference.Reference, got {type(ref).__name__}")
        require(inj in INJECTIONS, f"injections[{j}] must be one of {INJECTIONS}, got {inj!r}")
        kind = _kind(plant)
        ctl = ff = gains = None
        if kind != "serial" and isinstance(ctls[j], ControllerParams):  # the paper's PD / PID, as `resolve` builds it
            c = ctls[j]
            ctl = c
            ff = ffs[j] if ffs[j] is not None else InertiaFeedForward(c.J_ff)
            gains = (float(c.kp), float(c.kd) / c.T, float(c.ki) * c.T)
        elif kind != "serial":
            ctl, ff = resolve(ctls[j], ffs[j], 1)
            gains = _vector_controller(ctl)
            if gains is None:
                kind = "serial"
        if kind == "serial":
            fast.append({"j": j, "kind": "serial"})
            continue
        T = finite("controller T", ctl.T, "s")
        require(abs(ref.T - T) <= 1e-12 * T,
                f"reference sample time {ref.T!r} s differs from controller T = {T!r} s; build the reference at T")
        require(ref.n_joints == 1, f"references[{j}] has {ref.n_joints} joints, the plant 1")
        N = ref.N
        u_ilc = signal("ilc_input", ilcs[j], N)
        u_fric = signal("friction_feedforward", frics[j], N)
        v = measurement_noise(N, noises[j], seeds_[j])
        if type(ff) is InertiaFeedForward:  # eq. 32 depends only on the reference and J*: computed once per pair
            key = (id(ref), ff.J if ff.J is not None else plant.params.J)
            if key not in ff_cache:
                ff_cache[key] = signal("feed-forward torque", ff.torque(ref, plant), N)
            u_ff = ff_cache[key]
        else:
            u_ff = signal("feed-forward torque", ff.torque(ref, plant), N)
        preload = ff.integral_preload(ref, plant)
        if isinstance(ctl, ControllerParams) and preload is None:  # the integral (if any) starts at 0
            I0 = 0.0
        else:
            if isinstance(ctl, ControllerParams):
                ctl = PD(ctl.kp, ctl.kd, ctl.T) if ctl.ki == 0 else PID(ctl.kp, ctl.kd, ctl.ki, ctl.T)
            ctl.reset(1, preload)  # validates the preload as run_episode does (a PD refuses one)
            I0 = float(getattr(ctl, "_I", 0.0))
        r = ref.r
        r_c = r + u_ilc if inj == "reference" else r
        u_open = u_ff + u_fric + (u_ilc if inj == "torque" else 0.0)
        fast.append({"j": j, "kind": kind, "ref": ref, "T": T, "N": N, "r_c": r_c, "v": v, "u_open": u_open,
                     "u_ff": u_ff, "u_fric": u_fric, "u_ilc": u_ilc, "gains": gains, "I0": I0, "inj": inj})

    for item in fast:  # the members that cannot be batched: serially, exactly run_episode
        if item["kind"] == "serial":
            j = item["j"]
            try:
                out[j] = run_episode(plants[j], refs[j], controller=ctls[j], feedforward=ffs[j],
                                     ilc_input=ilcs[j], injection=injs[j], friction_feedforward=frics[j],
                                     noise_variance=noises[j], seed=seeds_[j])
            except (FloatingPointError, ConfigError) as exc:
                out[j] = exc
    # the batched members, grouped by (T, N): one lock-step loop per group
    groups: dict[tuple[float, int], list[dict]] = {}
    for item in fast:
        if item["kind"] != "serial":
            groups.setdefault((item["T"], item["N"]), []).append(item)
    for (T, N), items in groups.items():
        for item, ep in zip(items, _lockstep([plants[it["j"]] for it in items], items, T, N, threads)):
            out[item["j"]] = ep
    return out  # type: ignore[return-value]


def _lockstep(plants: list, items: list[dict], T: float, N: int, threads: int) -> list[Episode | Exception]:
    B = len(items)
    kinds = [it["kind"] for it in items]
    ia = np.array([b for b in range(B) if kinds[b] == "analytic"], dtype=int)
    im = np.array([b for b in range(B) if kinds[b] == "mujoco"], dtype=int)
    for it, p in zip(items, plants):
        p.reset(float(it["ref"].r[0]), 0.0)
    ana = AnalyticBatch([plants[b] for b in ia], T) if ia.size else None
    muj = MujocoBatch([plants[b] for b in im], T, threads) if im.size else None
    rc = np.ascontiguousarray(np.stack([it["r_c"] for it in items], axis=1))  # (N, B): row i is sample i
    vn = np.ascontiguousarray(np.stack([it["v"] for it in items], axis=1))
    rcv = rc - vn  # e_c = (r_c - v) - x: run_episode's r_c - (x + v) to rounding
    uo = np.ascontiguousarray(np.stack([it["u_open"] for it in items], axis=1))
    kp = np.array([it["gains"][0] for it in items])
    kdT = np.array([it["gains"][1] for it in items])
    kiT = np.array([it["gains"][2] for it in items])
    xs, xds, fbs, uis = [], [], [], []  # one new (B,) array per sample each: stacked at the end
    pos, vel = np.empty(B), np.empty(B)
    if ana is not None:
        pos[ia], vel[ia] = ana.positions()
    if muj is not None:
        pos[im], vel[im] = muj.positions()
    prev = np.zeros(B)
    integ = np.array([it["I0"] for it in items])
    failed = np.zeros(B, dtype=bool)
    fail_msg: list[str | None] = [None] * B
    pd_only = not np.any(kiT)
    zero = np.zeros(B)
    # a non-finite torque must not reach MuJoCo (it would reset the data): checked every sample when MuJoCo
    # members run; the exact plant just carries inf/nan, and the first non-finite torque is found at the end
    check = muj is not None
    errstate = np.errstate(all="ignore")
    errstate.__enter__()
    try:
        for rcv_i, uo_i in zip(rcv, uo):
            xs.append(pos)
            xds.append(vel)
            e = rcv_i - pos
            if pd_only:  # the PD: no integral part (run_episode's PD adds none either)
                fb = kp * e + kdT * (e - prev)
                uis.append(zero)
            else:
                integ = integ + kiT * e
                fb = kp * e + kdT * (e - prev) + integ
                uis.append(integ)
            prev = e
            fbs.append(fb)
            u = fb + uo_i
            if check and not math.isfinite(u.sum()):
                bad = ~np.isfinite(u)
                for b in np.flatnonzero(bad & ~failed).tolist():
                    fail_msg[b] = f"torque must be finite, got {float(u[b])!r} N m"
                failed |= bad
                if bad.any():
                    u = np.where(failed, 0.0, u)
            if muj is None:
                pos, vel = ana.step(pos, vel, u)
            elif ana is None:
                pos, vel = muj.step(pos, vel, u)
            else:
                pos, vel = np.empty(B), np.empty(B)
                pos[ia], vel[ia] = ana.step(xs[-1][ia], xds[-1][ia], u[ia])
                pos[im], vel[im] = muj.step(xs[-1][im], xds[-1][im], u[im])
    finally:
        errstate.__exit__(None, None, None)
        if ana is not None:
            ana.finish(pos[ia], vel[ia])
        if muj is not None:
            muj.finish(pos[im], vel[im])
            muj.close()
    X, XD, UFB, UI = (np.array(a).reshape(N, B) for a in (xs, xds, fbs, uis))
    if not check:
        U = UFB + uo
        for b in np.flatnonzero(~np.all(np.isfinite(U), axis=0)).tolist():
            failed[b] = True
            fail_msg[b] = f"torque must be finite, got {float(U[np.argmin(np.isfinite(U[:, b])), b])!r} N m"
    finite_x = np.all(np.isfinite(X), axis=0) & np.isfinite(pos)
    result: list[Episode | Exception] = []
    for b, it in enumerate(items):
        if failed[b]:
            result.append(ConfigError(fail_msg[b]))
            continue
        if not finite_x[b]:
            result.append(FloatingPointError("the closed loop produced a non-finite state; check gains and sample time"))
            continue
        r, x, v = it["ref"].r, X[:, b].copy(), it["v"]
        u_fb, u_I = UFB[:, b].copy(), UI[:, b].copy()
        y = x + v
        arrays = {"t": it["ref"].t, "r": r, "x": x, "y": y, "e": r - y, "velocity": XD[:, b].copy(),
                  "u": u_fb + it["u_open"], "u_fb": u_fb, "u_ff": it["u_ff"], "u_fric": it["u_fric"],
                  "u_ilc": it["u_ilc"], "u_I": u_I, "u_p": u_fb - u_I + it["u_fric"]}
        for a in arrays.values():
            a.setflags(write=False)
        result.append(Episode(**arrays, injection=it["inj"]))
    return result


def run_trials(trials: Sequence[dict[str, Any]], *, threads: int | None = None) -> list[Episode | Exception]:
    """`run_episodes` over a list of `run_episode` keyword dictionaries (each with "plant" and "reference"), e.g.
    `[L.trial() for L in learners]` (`mjilc.driver.Learner.trial`)."""
    keys = ("controller", "feedforward", "ilc_input", "injection", "friction_feedforward", "noise_variance", "seed")
    defaults = {"controller": ControllerParams(), "feedforward": None, "ilc_input": None, "injection": "reference",
                "friction_feedforward": None, "noise_variance": PAPER_NOISE_VARIANCE, "seed": 0}
    per = {k: [t.get(k, defaults[k]) for t in trials] for k in keys}
    return run_episodes([t["plant"] for t in trials], [t["reference"] for t in trials],
                        controllers=per["controller"], feedforwards=per["feedforward"], ilc_inputs=per["ilc_input"],
                        injections=per["injection"], friction_feedforwards=per["friction_feedforward"],
                        noise_variances=per["noise_variance"], seeds=per["seed"], threads=threads)
