"""Lock-step batches of episodes: B closed-loop trials advancing together, sample by sample, in one process.

`run_episodes(plants, references, ...)` gives the episodes `mjilc.control.loop.run_episode` gives member by member
(same equations, same noise), computed together: at each sample n the feedback of all B members is one set of
NumPy operations over B (the PD of eq. 31 and the PID, gains per member), then every plant is stepped through
the sample:

* `MujocoJoint` (Coulomb, asymmetric Coulomb, LuGre): one `mujoco.batch.Batch.step` call per sample over the
  members' states (each on its own MjModel), the control held for the sample's substeps, on `threads`
  threads in MuJoCo's C thread pool. Members whose models differ in layout or timestep go in separate
  batches. Warm start: every sample starts from a zero solver warm start on both paths (`MujocoJoint.step`
  clears it, the batch writes zeros into its rows), and `Batch` runs exactly `mj_step`; the two paths agree
  to the rounding of the vectorised controller (docs/batch.md; `mujoco.rollout`, measured slower here, is
  not used).
* `MujocoArm` (PUMA 560, two-link): the same, each arm one row; its n joints are n "lanes" of the batch's
  PD / PID (gains per joint, the gravity preload of the integral part).
* `AnalyticJoint` (the exact eq. 28-29): a vectorised closed-form step over B (`AnalyticBatch`): a stuck
  member's net torque is exactly 0; members whose velocity reaches zero within the sample are redone
  (stop-then-stick and reversal in one expression), as in `AnalyticJoint.step`.
* Everything else runs serially inside the batch, member by member through `run_episode` (exactly the serial
  result): `MujocoJoint` with Stribeck friction (its per-substep frictionloss update), the scipy-integrated
  `IntegratedJoint` and `LuGreJoint`, the exact arms (`ReferenceArm`, `PinocchioArm`, `StickSlipArm`),
  `DriftingPlant`, users' own plants, and any controller that is not `ControllerParams`, `PD` or `PID`.

Which stepper a member takes is the plant's own offer, `Plant.lockstep()` (`mjilc.core`): `MujocoLanes` (the
MuJoCo plants: motor, qpos and qvel addresses, the asymmetric offset, the warm-start policy) or `ExactJointLanes`
(`AnalyticJoint`: J, f_c, f_v), None or no method for one at a time; a controller's vectorised gains are its
`lockstep_gains()` (PD, PID). Nothing is recognised by its type or read through private attributes, and a
subclass that overrides `step` is offered nothing (`lockstep_kind`).

A member that fails (a non-finite state or torque, which `run_episode` raises as an error; a MuJoCo error; a
sample time that is not a whole number of its MuJoCo timesteps) gets its exception in place of its episode;
the others go on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .feedforward import InertiaFeedForward, resolve
from ..core import ExactJointLanes, MujocoLanes
from ..errors import ConfigError, finite, require
from .episode import INJECTIONS, PAPER_NOISE_VARIANCE, Episode, measurement_noise, serial_episode, signal
from .feedback import ControllerParams
from .reference import Reference
from ..model.sensors import check_sensor, measure
from ..model.edge import joint_value

__all__ = ["AnalyticBatch", "MujocoBatch", "default_threads", "lockstep_kind", "run_episodes", "run_trials"]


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


def _place(plant: Any, x: float, v: float) -> bool:
    """Put an exact joint at (x, v) through its public `reset`, if both are finite; False otherwise."""
    if math.isfinite(x) and math.isfinite(v):
        plant.reset(x, v)
        return True
    return False


class AnalyticBatch:
    """B `AnalyticJoint`s stepped together: the closed form of `mjilc.plants.analytic` over arrays, with the
    operations in the order of `AnalyticJoint.step`, so that each member gets the serial result to rounding
    (docs/batch.md, "The exact plant")."""

    def __init__(self, plants: Sequence[Any], T: float) -> None:
        from ..plants.analytic import interval_factors as _g_h

        self.plants = list(plants)
        self.T = float(T)
        B = len(self.plants)
        self.J = np.array([p.params.J for p in self.plants], dtype=float)
        self.fc = np.array([p.params.fc for p in self.plants], dtype=float)
        self.fv = np.array([p.params.fv for p in self.plants], dtype=float)
        self.fv0 = self.fv == 0.0
        self.any_fv0 = bool(np.any(self.fv0))
        self.J_fv = np.where(self.fv0, 1.0, self.J / np.where(self.fv0, 1.0, self.fv))
        # the whole-interval factors (no event): g, h at a = T f_v / J, and the velocity decay 1 - a g
        a = [self.T * fv / J for J, fv in zip(self.J.tolist(), self.fv.tolist())]
        gh_of = {ai: _g_h(ai) for ai in set(a)}  # once per distinct joint
        gh = [gh_of[ai] for ai in a]
        self.g_full = np.array([g for g, _ in gh])
        self.h_full = np.array([h for _, h in gh])
        self.decay_full = 1.0 - np.array(a) * self.g_full
        self.cx = self.T * self.g_full  # x(T) = x + v T g + (net / J) T^2 h, v(T) = v (1 - a g) + (net / J) T g
        self.cxn = self.T * self.T * self.h_full / self.J
        self.cvn = self.T * self.g_full / self.J
        # per-member constants of the event pass, one row each, gathered for the event members in one `take`:
        # f_c, -f_c, J, tau = J / f_v, -f_v, then twice each -f_v / J, -tau, tau^2 (tau = 1 for f_v = 0)
        self._mfc = -self.fc
        mfv_J, tau2 = -self.fv / self.J, self.J_fv * self.J_fv
        self._P = np.ascontiguousarray(np.stack((self.fc, -self.fc, self.J, self.J_fv, -self.fv, mfv_J, mfv_J,
                                                 -self.J_fv, -self.J_fv, tau2, tau2)))
        self._zero = np.zeros(B)  # comparisons against an array: a Python scalar operand costs a conversion per call
        self._T = np.full(B, self.T)
        self._rest = np.empty(B, dtype=bool)
        self._le = np.empty(B, dtype=bool)
        # the interval as (x' - x, v') = C (v, net) per member: C[0] = (T g, T^2 h / J), C[1] = (1 - a g, T g / J),
        # one product over (2, 2, B) and one sum of its two (2, B) halves (elementwise: a member's result does
        # not depend on the other members of the batch; a matmul's would, through BLAS's blocking)
        self._C = np.ascontiguousarray(np.stack((np.stack((self.cx, self.cxn)), np.stack((self.decay_full, self.cvn)))))
        self._CA = np.empty((2, 2, B))
        self._CA0, self._CA1 = self._CA[:, 0], self._CA[:, 1]
        self._tmp = np.empty(B)
        # the same constants as floats for `_events_scalar`, which repeats the array pass's operations in their
        # order, so that a member's result does not depend on how many others have an event (bit for bit)
        self._Jl, self._fcl, self._fvl = self.J.tolist(), self.fc.tolist(), self.fv.tolist()
        self._taul, self._mfv_Jl = self.J_fv.tolist(), mfv_J.tolist()
        # measured (B = 64, the paper episode): with up to 8 event members by `_events_scalar` a run takes 9.6 ms,
        # with every event by the array pass 10.0 ms; the two give the same bits (docs/batch.md)
        self.scalar_events = 8

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([p.position for p in self.plants], dtype=float),
                np.array([p.velocity for p in self.plants], dtype=float))

    def step(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hold u (B,) for T from (x, v); return the new (x, v) (new arrays).

        First every member takes the one-interval closed form (as if nothing happened within the sample);
        the stuck ones (at rest, |u| <= f_c: eq. 29) keep their state; a moving member whose velocity would
        reach zero (the closed form's v changes sign) has an event and is redone by `_step_events`. The
        interval's constants are folded (x += v T g + net T^2 h / J): the serial value to rounding (docs/batch.md)."""
        B = len(self.plants)
        Z, Zn = np.empty((3, B)), np.empty((2, B))
        Z[0], Z[1] = x, v
        with np.errstate(all="ignore"):  # the event pass takes log1p and 0/0 where it discards the result
            self.step_rows(Z[0], Z[1], Z[2], Z[1:], np.asarray(u, dtype=float), Zn[0], Zn[1], Zn)
        return Zn[0], Zn[1]

    def scalar_step(self) -> Any:
        """For a batch of one member: `step(x, v, u) -> (x_new, v_new)` on Python floats, `step_rows`'s
        operations in its order (the closed form over the interval, the friction torque s f_c or clip(u, -f_c,
        f_c) at rest, an event redone by `_events_scalar`), so that it gives the array pass's bits."""
        require(len(self.plants) == 1, "scalar_step is the stepper of a batch of one member")
        fc, mfc = float(self.fc[0]), float(self._mfc[0])
        cx, cxn, decay, cvn = float(self.cx[0]), float(self.cxn[0]), float(self.decay_full[0]), float(self.cvn[0])
        copysign, isfinite, events = math.copysign, math.isfinite, self._events_scalar
        xa, va, na, xn, vn = np.empty(1), np.empty(1), np.empty(1), np.empty(1), np.empty(1)

        def step(x: float, v: float, u: float) -> tuple[float, float]:
            if v == 0.0:
                net = u - min(max(u, mfc), fc)  # at rest: exactly 0 when stuck (eq. 29)
            else:
                net = u - copysign(fc, v)
            x_new = x + (cx * v + cxn * net)
            v_new = decay * v + cvn * net
            if v != 0.0 and v * v_new <= 0.0:  # an event: the velocity reaches zero within the sample
                if not isfinite(u):
                    return math.nan, math.nan  # (a non-finite torque fails the member)
                xa[0], va[0], na[0] = x, v, net
                events([0], [u], xa, va, na, xn, vn)
                return float(xn[0]), float(vn[0])
            return x_new, v_new

        return step

    def step_rows(self, x, v, net, A, u, x_new, v_new, Zn) -> None:
        """`step` on rows, under the caller's `np.errstate(all="ignore")`: from x, v (rows 0 and 1 of a (3, B)
        block whose row 2, `net`, receives the net torque; A = rows 1 and 2) into Zn = (x_new, v_new), (2, B)
        C-contiguous (views made once for all samples by `_lockstep`).

        The friction torque is s f_c with s = sign(v) for a moving member and clip(u, -f_c, f_c) for one at
        rest: then net = u - that is u - sign(u) f_c at breakaway (|u| > f_c) and exactly 0 when stuck (eq. 29),
        so that the closed form leaves a stuck member where it is (x + 0 v + 0 net = x, v = 0)."""
        zero, tmp = self._zero, self._tmp
        np.copysign(self.fc, v, out=net)  # sign(v) f_c while moving
        n_rest = v.size - np.count_nonzero(v)  # (count_nonzero: a C call; ndarray.any goes through Python)
        if n_rest:
            at_rest = np.equal(v, zero, out=self._rest)
            np.maximum(u, self._mfc, out=tmp)
            np.minimum(tmp, self.fc, out=tmp)
            np.copyto(net, tmp, where=at_rest)
        np.subtract(u, net, out=net)
        np.multiply(self._C, A, out=self._CA)  # A = (v, net)
        np.add(self._CA0, self._CA1, out=Zn)  # (T g v + T^2 h net / J, (1 - a g) v + T g net / J)
        np.add(x, x_new, out=x_new)
        # an event: a moving member whose velocity reaches zero (v v(T) <= 0; the members at rest have
        # v v(T) = 0 too and are taken out). Not a count against n_rest: a member at rest with a non-finite
        # torque has v v(T) = nan, which is not <= 0, and would hide another member's event
        np.multiply(v, v_new, out=tmp)
        le = np.less_equal(tmp, zero, out=self._le)
        if n_rest:
            np.greater(le, at_rest, out=le)  # le and not at rest
        if np.count_nonzero(le):
            self._step_events(x, v, u, net, le, x_new, v_new)

    def _step_events(self, x, v, u, net, events, x_new, v_new) -> None:
        """Redo, in x_new and v_new, the members with an event in the sample: the closed form up to the stop
        time t*, then at rest (stuck, |u| <= f_c) or, reversing, the closed form from rest in the direction of
        u for r = T - t* (it cannot stop again: AnalyticJoint's at most two events). A member whose t* comes
        out >= T (no stop after all, within rounding) takes the serial step, `AnalyticJoint.step`. At most
        `scalar_events` members go one by one in `math` floats (`_events_scalar`, measured cheaper).

        Over arrays, with tau = J / f_v and a = t / tau: t g(a) = -tau expm1(-a) and t^2 h(a) = tau^2 (expm1(-a)
        + a), for t = t* and t = r in one (2, n) pass (no division by a, so no 0/0 at a = 0; f_v = 0 members
        take the limits t, t^2 / 2). Both branches after the stop are one expression: with c = clip(u, -f_c,
        f_c), the acceleration from rest is b2 = (u - c) / J, exactly 0 when stuck (c = u), else
        (u - sign(u) f_c) / J; x = x* + b2 r^2 h(a_r), v = b2 r g(a_r) give x* and 0 when stuck."""
        ev = events.nonzero()[0]
        n = ev.size
        if n <= self.scalar_events:
            us = u[ev].tolist()
            if math.isfinite(sum(us)):  # (`AnalyticJoint.step` refuses a non-finite torque)
                self._events_scalar(ev.tolist(), us, x, v, net, x_new, v_new)
                return
        P = self._P.take(ev, axis=1)  # (rows by index: iterating over an array costs more)
        fc, mfc, J, J_fv, mfv = P[0], P[1], P[2], P[3], P[4]
        ve, ne, ue = v[ev], net[ev], u[ev]
        tr = np.empty((2, n))  # (t*, r)
        t, r = tr[0], tr[1]
        q = ve / ne
        q *= mfv
        np.log1p(q, out=t)
        t *= J_fv  # t* = tau log1p(-v f_v / net)
        if self.any_fv0:
            fv0 = self.fv0[ev]
            np.copyto(t, -ve * J / ne, where=fv0)  # f_v = 0: t* = -v J / net
        Tn = self._T[:n]
        ok = t < Tn
        n_ok = np.count_nonzero(ok)
        np.subtract(Tn, t, out=r)
        an = tr * P[5:7]  # -a (the constants' rows doubled: a broadcast costs more than the larger array)
        em = np.expm1(an)
        tg = em * P[7:9]  # t g(a) = -tau expm1(-a)
        em -= an
        em *= P[9:11]  # t^2 h(a) = tau^2 (expm1(-a) + a)
        if self.any_fv0:
            np.copyto(tg, tr, where=fv0)
            tr *= tr
            tr *= 0.5
            np.copyto(em, tr, where=fv0)
        x1 = ve * tg[0]
        x1 += x[ev]
        b = ne / J
        b *= em[0]
        x1 += b  # x* = x + v t g + (net / J) t^2 h: at the stop
        c = np.maximum(ue, mfc)
        np.minimum(c, fc, out=c)
        b2 = ue - c
        b2 /= J
        g2, h2 = tg[1], em[1]
        g2 *= b2
        v_new[ev] = g2
        h2 *= b2
        x1 += h2
        x_new[ev] = x1
        if n_ok < n:
            for k in ev[~ok].tolist():
                p = self.plants[k]
                if _place(p, float(x[k]), float(v[k])):
                    x_new[k], v_new[k] = p.step(float(u[k]), self.T)
                else:  # a failed member (non-finite state) stays non-finite, as its serial step would give
                    x_new[k] = v_new[k] = math.nan

    def _events_scalar(self, ks, us, x, v, net, x_new, v_new) -> None:
        """The array pass of `_step_events` for a few members in Python floats, the same operations in the same
        order and NumPy's own log1p and expm1 (one call each on a short list), so that a member's result does
        not depend on how many others have an event in the sample (bit for bit); a member that would not stop
        within T takes the serial step."""
        T, Jl, fcl, fvl, taul, mfv_Jl = self.T, self._Jl, self._fcl, self._fvl, self._taul, self._mfv_Jl
        vs, ns = [float(v[k]) for k in ks], [float(net[k]) for k in ks]
        logs = np.log1p([vk / nk * -fvl[k] for k, vk, nk in zip(ks, vs, ns)]).tolist()
        done, a = [], []
        for k, uk, vk, nk, lg in zip(ks, us, vs, ns, logs):
            fv = fvl[k]
            t = -vk * Jl[k] / nk if fv == 0.0 else lg * taul[k]
            if not t < T:
                p = self.plants[k]
                if _place(p, float(x[k]), vk):
                    x_new[k], v_new[k] = p.step(uk, T)
                else:
                    x_new[k] = v_new[k] = math.nan
                continue
            r = T - t
            done.append((k, uk, vk, nk, t, r))
            a += (t * mfv_Jl[k], r * mfv_Jl[k])  # -a for t* and r
        em = np.expm1(a).tolist() if a else a
        for j, (k, uk, vk, nk, t, r) in enumerate(done):
            J, fc = Jl[k], fcl[k]
            if fvl[k] == 0.0:
                tg1, th1, tg2, th2 = t, t * t * 0.5, r, r * r * 0.5
            else:  # t g(a) = -tau expm1(-a), t^2 h(a) = tau^2 (expm1(-a) + a)
                tau = taul[k]
                a1, a2, e1, e2 = a[2 * j], a[2 * j + 1], em[2 * j], em[2 * j + 1]
                tg1, th1, tg2, th2 = e1 * -tau, (e1 - a1) * (tau * tau), e2 * -tau, (e2 - a2) * (tau * tau)
            b2 = (uk - min(max(uk, -fc), fc)) / J  # 0 when stuck (|u| <= f_c)
            v_new[k] = tg2 * b2
            x_new[k] = vk * tg1 + float(x[k]) + nk / J * th1 + th2 * b2

    def finish(self, x: np.ndarray, v: np.ndarray) -> None:
        """Leave every plant in its final state (a failed member's plant, whose state is not finite, is left
        where its episode started: its episode is the exception)."""
        for p, xi, vi in zip(self.plants, x.tolist(), v.tolist()):
            _place(p, xi, vi)


class MujocoBatch:
    """MuJoCo members stepped together by `mujoco.batch.Batch` (MuJoCo >= 4.1): `MujocoJoint`s (not Stribeck)
    and `MujocoArm`s. One `step` call per sample and per group of members with the same plant class, MjData
    layout and substeps, on `threads` threads (the caller's included) in MuJoCo's C thread pool.

    Each member is one row of its group's mjSTATE_INTEGRATION state, loaded from its plant's MjData at the
    start and run on the plant's own MjModel (`Batch.set_models`). Torques and positions are "lanes", one per
    joint, members in order (a joint 1 lane, an arm n). Per sample the lanes' torques are written into the
    bound `ctrl` rows, a `MujocoJoint` row's solver warm start is zeroed (as `MujocoJoint.step` does; a
    `MujocoArm` carries it, as `mj_step` does), and `step(nstep=substeps)` runs the sample's substeps in C,
    which MuJoCo documents as bit-identical to a loop over one MjData per simulation, i.e. to the serial
    plant's `step` (docs/batch.md). A member whose simulation raises a MuJoCo error is recorded in `errors`
    and keeps its state; the others go on."""

    def __init__(self, plants: Sequence[Any], T: float, threads: int) -> None:
        import mujoco
        import mujoco.batch

        self.mujoco = mujoco
        self.plants = list(plants)
        self.threads = threads
        self.spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        lanes: list[np.ndarray] = []
        offset = 0
        groups: dict[tuple, list[int]] = {}
        for j, p in enumerate(self.plants):
            m = p.model
            n = int(getattr(p, "n_joints", 1))
            lanes.append(np.arange(offset, offset + n))
            offset += n
            key = (type(p).__name__, p.lockstep().zero_warmstart, m.nq, m.nv, m.nu, m.na, m.nbody, m.njnt, m.nsensordata, m.narena, m.nbuffer,
                   p.substeps(T))
            groups.setdefault(key, []).append(j)
        self.n_lanes = offset
        self.groups = []
        for key, members in groups.items():
            ps = [self.plants[j] for j in members]
            Bg = len(ps)
            batch = mujoco.batch.Batch(ps[0].model, Bg, nthread=min(threads, Bg))
            batch.set_models([p.model for p in ps])
            for i, p in enumerate(ps):
                mujoco.mj_getState(p.model, p.data, batch.state[i], self.spec)
            # asymmetric Coulomb: the constant offset torque, rewritten every sample as `MujocoJoint.step` does
            # (a MuJoCo reset after a bad acceleration zeroes it)
            offered = [p.lockstep() for p in ps]  # each plant's lanes (`mjilc.core.MujocoLanes`)
            offsets = [(i, dof, value) for i, o in enumerate(offered) for dof, value in o.offsets]
            rows, ctrl_i, qpos_i, qvel_i = [], [], [], []
            for i, o in enumerate(offered):
                rows.append([i] * len(o.ctrl))
                ctrl_i.append(list(o.ctrl))
                qpos_i.append(list(o.qpos))
                qvel_i.append(list(o.qvel))
            self.groups.append({
                "members": members, "plants": ps, "batch": batch, "nstep": key[-1],
                "lanes": np.concatenate([lanes[j] for j in members]), "rows": np.concatenate(rows),
                "ctrl_i": np.concatenate(ctrl_i), "qpos_i": np.concatenate(qpos_i), "qvel_i": np.concatenate(qvel_i),
                "ctrl": batch.bind("ctrl"), "qpos": batch.bind("qpos"), "qvel": batch.bind("qvel"),
                "warm": batch.bind("qacc_warmstart") if offered[0].zero_warmstart else None,
                "offsets": offsets, "qfrc": batch.bind("qfrc_applied") if offsets else None})
        self.B = len(self.plants)
        self.errors: dict[int, str] = {}  # member -> the MuJoCo error its simulation raised

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities) of every lane."""
        x, v = np.empty(self.n_lanes), np.empty(self.n_lanes)
        for g in self.groups:
            x[g["lanes"]] = g["qpos"][g["rows"], g["qpos_i"]]
            v[g["lanes"]] = g["qvel"][g["rows"], g["qvel_i"]]
        return x, v

    def step(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hold the lanes' torques u for one sample from the stored states (x, v are not read); return the
        lanes' new (positions, velocities)."""
        x_new, v_new = np.empty(self.n_lanes), np.empty(self.n_lanes)
        for g in self.groups:
            rows, lanes = g["rows"], g["lanes"]
            g["ctrl"][rows, g["ctrl_i"]] = u[lanes]
            if g["warm"] is not None:
                g["warm"].fill(0.0)  # every sample from a zero solver warm start, as `MujocoJoint.step`
            if g["qfrc"] is not None:
                for i, dof, offset in g["offsets"]:
                    g["qfrc"][i, dof] = offset
            try:
                g["batch"].step(nstep=g["nstep"])
            except self.mujoco.batch.SimulationError as exc:  # those members keep their state; the rest ran
                for i in exc.ids.tolist():
                    self.errors.setdefault(g["members"][int(i)], g["batch"].error(int(i)))
            x_new[lanes] = g["qpos"][rows, g["qpos_i"]]
            v_new[lanes] = g["qvel"][rows, g["qvel_i"]]
        return x_new, v_new

    def finish(self, x: np.ndarray, v: np.ndarray) -> None:
        """Leave every plant's MjData in its final state (the batch's row; then mj_forward)."""
        mj = self.mujoco
        for g in self.groups:
            for i, p in enumerate(g["plants"]):
                mj.mj_setState(p.model, p.data, g["batch"].state[i], self.spec)
                mj.mj_forward(p.model, p.data)
            from .batch_warnings import carry_back  # MuJoCo's instability counters (docs/faults.md)
            carry_back(g["batch"], g["plants"])

    def close(self) -> None:
        self.groups = []


def _gains(ctl: Any, n: int, preload: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(kp, kd/T, ki T, u_I[-1]) per joint of a controller that offers `lockstep_gains` (PD, PID), after
    `reset(n, preload)` (which validates the preload as run_episode does)."""
    ctl.reset(n, preload)
    kp, kd_T, ki_T, integral = ctl.lockstep_gains()
    one = np.ones(n)
    return (one * kp, one * kd_T, one * ki_T, one * integral)


def _offers_gains(ctl: Any, n: int) -> bool:
    """True when the controller's `lockstep_gains()` (after a reset) describes its `step`: it runs vectorised."""
    offer = getattr(ctl, "lockstep_gains", None)
    if not callable(offer):
        return False
    ctl.reset(n)
    return offer() is not None


def _mujoco_error() -> type:
    """`mujoco.FatalError` (what `mj_step` raises on a MuJoCo error), imported when a batch runs."""
    import mujoco

    return mujoco.FatalError


def lockstep_kind(plant: Any) -> str:
    """How a member is stepped: by the lanes its `lockstep()` offers (`mjilc.core.Plant`), "mujoco" for
    `MujocoLanes`, "analytic" for `ExactJointLanes`, else "serial" (one at a time, through `step`)."""
    offer = getattr(plant, "lockstep", None)
    lanes = offer() if callable(offer) else None
    if isinstance(lanes, MujocoLanes):
        return "mujoco"
    if isinstance(lanes, ExactJointLanes):
        return "analytic"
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
    noises: Any = None,
    sensors: Any = None,
    threads: int | None = None,
) -> list[Episode | Exception]:
    """One trial on each of the B `plants`, in lock-step (module docstring).

    Member j is `run_episode(plants[j], references[j], controller=controllers[j], ...)`. Every keyword takes one
    value for all members or a `list` of B values (a tuple is one value, e.g. the seed (seed, k)). A group of one
    single-joint member whose plant offers a scalar stepper (`MujocoLanes.scalar`) runs the batch's operations
    in Python floats (`_scalar_episode`).

    Parameters
    ----------
    plants : sequence of mjilc.core.Plant
        B >= 1 distinct plant objects (each holds its state).
    references : mjilc.control.reference.Reference or list of them
        One for all, or one per member; r [rad] at the controller's T.
    controllers : ControllerParams, mjilc.core.Controller or list, default ControllerParams()
        As `controller` of `run_episode`.
    feedforwards : mjilc.core.FeedForward, None or list, default None
        As `feedforward` of `run_episode`.
    ilc_inputs : numpy.ndarray, None or list, default None
        u_ilc per member ([rad] or [N m] by the injection).
    injections : {"reference", "torque"} or list, default "reference"
        Where u_ilc enters.
    friction_feedforwards : numpy.ndarray, None or list, default None
        u_fric per member [N m].
    noise_variances : float or list, default the paper's (eq. 30)
        Variance of the measurement noise [rad^2].
    seeds : int, tuple or list, default 0
        The noise's seed per member.
    noises : numpy.ndarray, None or list, default None
        Explicit measurement noise per member [rad] (None: eq. 30 from the variance and the seed).
    sensors : mjilc.model.sensors sensor, None or list, default None
        A sensor per member (None: `GaussianNoise(noise_variance)`); it replaces the member's noise variance,
        and an encoder's reading q round((x + v)/q) is formed inside every stepper alike.
    threads : int or None, default None
        MuJoCo's threads, >= 1 (None: the cores).

    Returns
    -------
    list of Episode or Exception
        B entries in order, each the member's `Episode` or, if that member failed (a non-finite state or torque),
        the exception `run_episode` would have raised.

    Raises
    ------
    mjilc.ConfigError
        If an argument is invalid (a list of the wrong length, a plant given twice, a reference at another sample
        time, ...), before anything runs.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import AnalyticJoint, run_episode
    >>> from mjilc.control.batch import run_episodes
    >>> from mjilc.control.reference import paper
    >>> ref = paper(0.01, duration=0.5)
    >>> eps = run_episodes([AnalyticJoint(), AnalyticJoint()], ref, seeds=[0, 1])  # one noise seed each
    >>> [round(ep.error_norm, 4) for ep in eps]
    [0.1115, 0.1052]
    >>> bool(np.array_equal(eps[0].u, run_episode(AnalyticJoint(), ref, seed=0).u))  # member 0 is run_episode
    True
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
    variances = _per_member("noise_variances", noise_variances, B)
    seeds_ = _per_member("seeds", seeds, B)
    explicit = _per_member("noises", noises, B)
    sens = [None if s_ is None else check_sensor(s_, _arg("sensors", j, B))
            for j, s_ in enumerate(_per_member("sensors", sensors, B))]
    require(len({id(p) for p in plants}) == B, "run_episodes needs B distinct plant objects (each holds its state)")

    out: list[Episode | Exception | None] = [None] * B
    fast: list[dict] = []
    ff_cache: dict[tuple, np.ndarray] = {}
    for j, plant in enumerate(plants):
        ref, inj = refs[j], injs[j]
        if not isinstance(ref, Reference):
            raise ConfigError(f"{_arg('references', j, B)} must be an mjilc.control.reference.Reference, got "
                              f"{type(ref).__name__}")
        require(inj in INJECTIONS, f"{_arg('injections', j, B)} must be one of {INJECTIONS}, got {inj!r}")
        kind = lockstep_kind(plant)
        n = int(getattr(plant, "n_joints", 1))
        ctl = ff = gains = None
        if kind != "serial" and isinstance(ctls[j], ControllerParams):  # the paper's PD / PID, one gain per lane
            ctl = ctls[j]  # (resolve's feed-forward, without building the controller: its gains are read below)
            ff = ffs[j] if ffs[j] is not None else InertiaFeedForward(ctl.J_ff)
        elif kind != "serial":
            ctl, ff = resolve(ctls[j], ffs[j], plant)
            if not _offers_gains(ctl, n):
                kind = "serial"
        if kind == "serial":
            fast.append({"j": j, "kind": "serial"})
            continue
        T = finite("controller T", ctl.T, "s")
        require(abs(ref.T - T) <= 1e-12 * T,
                f"reference sample time {ref.T!r} s differs from controller T = {T!r} s; build the reference at T")
        require(ref.n_joints == n, f"{_arg('references', j, B)} has {ref.n_joints} joint(s), the plant {n}; build "
                                   "the reference with one column per joint")
        N = ref.N
        u_ilc = signal("ilc_input", ilcs[j], N, n)
        u_fric = signal("friction_feedforward", frics[j], N, n)
        var, quantum = variances[j], None
        if sens[j] is not None:
            var, quantum = sens[j].noise_variance(n), sens[j].quanta(n)
        v = measurement_noise(N, var, seeds_[j], n) if explicit[j] is None else signal("noise", explicit[j], N, n)
        if type(ff) is InertiaFeedForward:  # eq. 32 depends only on the reference and J*: once per pair
            J = ff.J if ff.J is not None else getattr(getattr(plant, "params", None), "J", None)
            key = (id(ref), J) if isinstance(J, (int, float)) else None  # (an array J: computed, not cached)
            u_ff = ff_cache.get(key) if key is not None else None
            if u_ff is None:
                u_ff = signal("feed-forward torque", ff.torque(ref, plant), N, n)
                if key is not None:
                    ff_cache[key] = u_ff
        else:
            u_ff = signal("feed-forward torque", ff.torque(ref, plant), N, n)
        preload = ff.integral_preload(ref, plant)
        if isinstance(ctl, ControllerParams) and not ctl.per_joint and preload is None:  # the integral starts at 0
            one = np.ones(n)  # the PD's reset to the bit: np.full(n, kd) / T is 1.0 * (kd / T) per lane
            gains = (one * ctl.kp, one * (float(ctl.kd) / ctl.T), one * (float(ctl.ki) * ctl.T), one * 0.0)
        else:
            if isinstance(ctl, ControllerParams):
                ctl = ctl.controller()
            gains = _gains(ctl, n, preload)
        r = ref.r
        r_c = r + u_ilc if inj == "reference" else r
        u_open = u_ff + u_fric + (u_ilc if inj == "torque" else 0.0)
        if kind == "mujoco":
            try:  # the error `plant.step` raises serially at the first sample (after the checks above): this
                plant.substeps(T)  # member's alone
            except ConfigError as exc:
                out[j] = exc
                continue
        scalar = kind == "mujoco" and bool(getattr(plant.lockstep(), "scalar", False))  # (one joint: MujocoLanes)
        fast.append({"j": j, "kind": kind, "n": n, "ref": ref, "T": T, "N": N, "r_c": r_c, "v": v, "scalar": scalar,
                     "q": quantum, "sensor": sens[j],
                     "u_open": u_open, "u_ff": u_ff, "u_fric": u_fric, "u_ilc": u_ilc, "gains": gains, "inj": inj})

    for item in fast:  # the members that cannot be batched: one at a time through their own `step`
        if item["kind"] == "serial":
            j = item["j"]
            try:
                out[j] = serial_episode(plants[j], refs[j], controller=ctls[j], feedforward=ffs[j],
                                        ilc_input=ilcs[j], injection=injs[j], friction_feedforward=frics[j],
                                        noise_variance=variances[j], seed=seeds_[j], noise=explicit[j],
                                        sensor=sens[j])
            except (FloatingPointError, ConfigError, _mujoco_error()) as exc:  # what fails this member alone
                out[j] = exc
    # the batched members, grouped by (T, N): one lock-step loop per group
    groups: dict[tuple[float, int], list[dict]] = {}
    for item in fast:
        if item["kind"] != "serial":
            groups.setdefault((item["T"], item["N"]), []).append(item)
    for (T, N), items in groups.items():
        if len(items) == 1 and (items[0]["scalar"] or items[0]["kind"] == "analytic"):  # one single joint:
            out[items[0]["j"]] = _scalar_episode(plants[items[0]["j"]], items[0])  # the scalar stepper, same bits
            continue
        for item, ep in zip(items, _lockstep([plants[it["j"]] for it in items], items, T, N, threads)):
            out[item["j"]] = ep
    return out  # type: ignore[return-value]


def _arg(plural: str, j: int, B: int) -> str:
    """How a message names member j's argument: "reference" for one member (run_episode), "references[j]"."""
    return plural[:-1] if B == 1 else f"{plural}[{j}]"


def _scalar_episode(plant: Any, it: dict) -> Episode | Exception:
    """`_lockstep` for one single-joint member in Python floats: the same operations in the same order
    (e_c = (r_c - v) - x; the PD as (-(kd/T)) e_prev + (kp + kd/T) e; the PID's u_I += ki T e, then u_fb += u_I;
    u = u_fb + u_open; a non-finite torque fails the member and zero is held instead), each sample stepped by
    the plant's own `step`, which runs what `MujocoBatch.step` runs for its lanes (`MujocoLanes`: the zero warm
    start, the offsets). So the episode is the batch's bit for bit, at the speed of a scalar loop."""
    N, T = it["N"], it["T"]
    kp, kdT, kiT, integ = (float(g[0]) for g in it["gains"])
    K0, K1 = -kdT, kp + kdT
    pd_only = kiT == 0.0 and integ == 0.0
    rcv = (it["r_c"] - it["v"]).tolist()
    q = None if it["q"] is None else float(it["q"][0])
    if q is not None:  # an encoder: e = r_c - q round((x + v) / q), as `mjilc.model.sensors.measure`
        rcs, vs = it["r_c"].tolist(), it["v"].tolist()
    uo = it["u_open"].tolist()
    x, xd, u_fb, u_I = np.empty(N), np.empty(N), np.empty(N), np.zeros(N)
    plant.reset(float(it["ref"].r[0]), 0.0)
    pos, vel = float(plant.position), float(plant.velocity)
    isfinite, error = math.isfinite, _mujoco_error()
    exact = it["kind"] == "analytic"
    if exact:  # the vectorised closed form's operations on floats; the plant's state written back at the end
        exact_step = AnalyticBatch([plant], T).scalar_step()

        def step(u: float, T: float) -> tuple[float, float]:
            return exact_step(pos, vel, u)
    else:
        step = plant.step
    failed: str | None = None
    mj_error: Exception | None = None
    e_prev = 0.0
    for i in range(N):
        x[i] = pos
        xd[i] = vel
        e = rcv[i] - pos if q is None else rcs[i] - q * round((pos + vs[i]) / q)
        fb = K0 * e_prev + K1 * e
        if not pd_only:
            integ = integ + kiT * e
            u_I[i] = integ
            fb = fb + integ
        u_fb[i] = fb
        u = fb + uo[i]
        if failed is not None or not isfinite(u):
            if failed is None:
                failed = f"torque must be finite, got {u!r} N m"
            if exact:  # the exact batch carries the non-finite torque on (the member has failed)
                pos, vel = math.nan, math.nan
                continue
            u = 0.0
        if mj_error is None:
            try:
                pos, vel = step(u, T)
            except error as exc:  # the member keeps its state, as in the batch
                mj_error = exc
        e_prev = e
    if exact:
        _place(plant, pos, vel)  # the final state (a failed member's plant stays where it started)
    if failed is not None:
        return ConfigError(failed)
    if mj_error is not None:
        return mj_error
    if not (np.all(np.isfinite(x)) and isfinite(pos)):
        return FloatingPointError("the closed loop produced a non-finite state; check gains and sample time")
    return Episode.assemble(it["ref"], x=x, velocity=xd, noise=it["v"], u_fb=u_fb, u_I=u_I, u_open=it["u_open"],
                            u_ff=it["u_ff"], u_fric=it["u_fric"], u_ilc=it["u_ilc"], injection=it["inj"],
                            y=_reading(it, x))


def _reading(it: dict, x: np.ndarray) -> np.ndarray | None:
    """An encoder member's readings y = q round((x + v) / q) (the operations the loop used); None: y = x + v."""
    return None if it["q"] is None else measure(it["sensor"], x, it["v"])


def _lockstep(plants: list, items: list[dict], T: float, N: int, threads: int) -> list[Episode | Exception]:
    """The lock-step loop over "lanes", one per joint (a single joint 1 lane, an arm n): the PD / PID of every
    lane is one set of NumPy operations (its gains per lane), then the exact members' lanes take
    `AnalyticBatch.step` and the MuJoCo members' lanes `MujocoBatch.step`."""
    B = len(items)
    ns = [it["n"] for it in items]
    offsets = np.cumsum([0] + ns)
    L = int(offsets[-1])
    lanes = [np.arange(offsets[b], offsets[b + 1]) for b in range(B)]
    lane_member = np.repeat(np.arange(B), ns)
    ana_members = [b for b in range(B) if items[b]["kind"] == "analytic"]
    muj_members = [b for b in range(B) if items[b]["kind"] == "mujoco"]
    ia = np.array([int(offsets[b]) for b in ana_members], dtype=int)  # one lane each
    im = np.concatenate([lanes[b] for b in muj_members]) if muj_members else np.zeros(0, dtype=int)
    for it, p, n in zip(items, plants, ns):
        p.reset(joint_value(it["ref"].r[0], n), joint_value(np.zeros(n), n))  # floats for one joint (the edge)
    ana = AnalyticBatch([plants[b] for b in ana_members], T) if ana_members else None
    muj = MujocoBatch([plants[b] for b in muj_members], T, threads) if muj_members else None

    def lanes_of(key: str) -> np.ndarray:  # (N, L): row i is sample i, member b's joints in its lanes
        return np.ascontiguousarray(np.concatenate([it[key].reshape(N, -1) for it in items], axis=1))

    rcv = lanes_of("r_c") - lanes_of("v")  # e_c = (r_c - v) - x: run_episode's r_c - (x + v) to rounding
    uo = lanes_of("u_open")
    # the encoders' lanes: e_c = r_c - q round((x + v) / q) (`mjilc.model.sensors.measure`), written over those lanes
    iq = np.concatenate([lanes[b] for b in range(B) if items[b]["q"] is not None] or [np.zeros(0, dtype=int)])
    if iq.size:
        Qq = np.concatenate([np.broadcast_to(it["q"], (it["n"],)) for it in items if it["q"] is not None])
        RCq, Vq = lanes_of("r_c")[:, iq], lanes_of("v")[:, iq]
    kp, kdT, kiT, integ = (np.concatenate([it["gains"][g] for it in items]) for g in range(4))
    # the records, written in place sample by sample: W[i] = (x, v, the exact plant's net torque) at sample i,
    # (3, L) as `AnalyticBatch.step_rows` takes it (W[N]: the final state); ES[i + 1] the control error of sample i
    # (ES[0] = e_c[-1] = 0)
    W, ES = np.empty((N + 1, 3, L)), np.zeros((N + 1, L))
    XS, VS = W[:, 0], W[:, 1]
    UFB, UI = np.empty((N, L)), np.zeros((N, L))
    if ana is not None:
        XS[0, ia], VS[0, ia] = ana.positions()
    if muj is not None:
        XS[0, im], VS[0, im] = muj.positions()
    failed = np.zeros(L, dtype=bool)
    fail_msg: list[str | None] = [None] * L
    pd_only = not np.any(kiT) and not np.any(integ)
    d, u = np.empty(L), np.empty(L)
    # the PD as K (e_prev, e) summed over its two rows, K = (-kd/T, kp + kd/T) per lane: 2 calls, not 4
    K, KE = np.stack((-kdT, kp + kdT)), np.empty((2, L))
    KE0, KE1 = KE[0], KE[1]
    # a non-finite torque must not reach MuJoCo (it would reset the data): checked every sample when MuJoCo
    # members run; the exact plant just carries inf/nan, and the first non-finite torque is found at the end
    check = muj is not None
    errstate = np.errstate(all="ignore")
    errstate.__enter__()
    i = 0
    try:
        if muj is None:  # exact members only: the loop over lists of row views made once (an array index per
            # sample costs ~0.06 us, ~14 of them a sample); E2[i] is the (2, L) block (e_prev, e) of sample i
            X0, V0, NT, WA, W2 = list(XS), list(VS), list(W[:, 2]), list(W[:, 1:]), list(W[:, :2])
            s0, s1 = ES.strides
            E2 = list(np.lib.stride_tricks.as_strided(ES, shape=(N, 2, L), strides=(s0, s0, s1), writeable=False))
            rows = zip(list(ES[1:]), E2, list(UFB), list(UI), list(rcv), list(uo),
                       X0, V0, NT, WA, X0[1:], V0[1:], W2[1:])
            step = ana.step_rows
            for i, (e, e2, fb, ui, rc, uoi, x, v, nt, A, xn, vn, Zn) in enumerate(rows):
                np.subtract(rc, x, out=e)
                if iq.size:
                    e[iq] = RCq[i] - Qq * np.round((x[iq] + Vq[i]) / Qq)
                np.multiply(K, e2, out=KE)
                np.add(KE0, KE1, out=fb)  # the PD: (kp + kd/T) e - (kd/T) e_prev
                if not pd_only:  # the PID: + the integral, u_I[n] = u_I[n - 1] + ki T e (the PD adds none)
                    np.multiply(kiT, e, out=d)
                    integ = np.add(integ, d, out=ui)
                    fb += integ
                np.add(fb, uoi, out=u)
                step(x, v, nt, A, u, xn, vn, Zn)
        else:  # MuJoCo members (and exact ones, if any)
            for i in range(N):
                pos, e, fb = XS[i], ES[i + 1], UFB[i]
                np.subtract(rcv[i], pos, out=e)
                if iq.size:
                    e[iq] = RCq[i] - Qq * np.round((pos[iq] + Vq[i]) / Qq)
                np.multiply(K, ES[i:i + 2], out=KE)
                np.add(KE0, KE1, out=fb)
                if not pd_only:
                    np.multiply(kiT, e, out=d)
                    integ = np.add(integ, d, out=UI[i])
                    fb += integ
                np.add(fb, uo[i], out=u)
                if check and not math.isfinite(u.sum()):
                    bad = ~np.isfinite(u)
                    for b in np.flatnonzero(bad & ~failed).tolist():
                        m = int(lane_member[b])  # an arm's message names its torque vector, as `MujocoArm.step`'s
                        got = np.asarray(joint_value(u[offsets[m]:offsets[m + 1]], ns[m])).tolist()
                        fail_msg[b] = f"torque must be finite, got {got!r} N m"
                    failed |= bad
                    if bad.any():
                        np.copyto(u, 0.0, where=failed)
                if ana is None:
                    XS[i + 1], VS[i + 1] = muj.step(pos, VS[i], u)
                else:
                    XS[i + 1, ia], VS[i + 1, ia] = ana.step(pos[ia], VS[i, ia], u[ia])
                    XS[i + 1, im], VS[i + 1, im] = muj.step(pos[im], VS[i, im], u[im])
        i = N
    finally:
        errstate.__exit__(None, None, None)
        pos, vel = XS[i], VS[i]  # the last complete state: the final one (row N) once the loop has ended
        if ana is not None:
            ana.finish(pos[ia], vel[ia])
        if muj is not None:
            muj.finish(pos[im], vel[im])
            muj.close()
    X, XD = XS[:N], VS[:N]
    if not check:
        U = UFB + uo
        for b in np.flatnonzero(~np.all(np.isfinite(U), axis=0)).tolist():
            failed[b] = True
            fail_msg[b] = f"torque must be finite, got {float(U[np.argmin(np.isfinite(U[:, b])), b])!r} N m"
    finite_x = np.all(np.isfinite(X), axis=0) & np.isfinite(pos)
    mujoco_errors = {} if muj is None else {muj_members[i]: msg for i, msg in muj.errors.items()}
    result: list[Episode | Exception] = []
    for b, it in enumerate(items):
        lb = lanes[b]
        bad = np.flatnonzero(failed[lb])
        if b in mujoco_errors and not bad.size:  # what mujoco.mj_step raises on the serial path
            result.append(_mujoco_error()(mujoco_errors[b]))
            continue
        if bad.size:
            result.append(ConfigError(fail_msg[int(lb[bad[0]])]))
            continue
        if not np.all(finite_x[lb]):
            result.append(FloatingPointError("the closed loop produced a non-finite state; check gains and sample time"))
            continue
        sl = slice(int(offsets[b]), int(offsets[b + 1]))
        shape = it["ref"].r.shape  # (N,) for one joint, (N, n) for n

        def member(a: np.ndarray) -> np.ndarray:
            return a[:, sl].reshape(shape)  # a view of the stacked lanes (copied where it is kept)

        x_b = member(X).copy()
        result.append(Episode.assemble(it["ref"], x=x_b, velocity=member(XD).copy(), noise=it["v"],
                                       u_fb=member(UFB).copy(), u_I=member(UI).copy(), u_open=it["u_open"],
                                       u_ff=it["u_ff"], u_fric=it["u_fric"], u_ilc=it["u_ilc"], injection=it["inj"],
                                       y=_reading(it, x_b)))
    return result


def run_trials(trials: Sequence[dict[str, Any]], *, threads: int | None = None) -> list[Episode | Exception]:
    """`run_episodes` over a list of `run_episode` keyword dictionaries (each with "plant" and "reference"), e.g.
    `[L.trial() for L in learners]` (`mjilc.learning.driver.Learner.trial`)."""
    keys = ("controller", "feedforward", "ilc_input", "injection", "friction_feedforward", "noise_variance", "seed",
            "sensor")
    defaults = {"controller": ControllerParams(), "feedforward": None, "ilc_input": None, "injection": "reference",
                "friction_feedforward": None, "noise_variance": PAPER_NOISE_VARIANCE, "seed": 0, "sensor": None}
    per = {k: [t.get(k, defaults[k]) for t in trials] for k in keys}
    return run_episodes([t["plant"] for t in trials], [t["reference"] for t in trials],
                        controllers=per["controller"], feedforwards=per["feedforward"], ilc_inputs=per["ilc_input"],
                        injections=per["injection"], friction_feedforwards=per["friction_feedforward"],
                        noise_variances=per["noise_variance"], seeds=per["seed"], sensors=per["sensor"],
                        threads=threads)
