"""The joint with any plant friction (`mjilc.plants.friction`), integrated accurately with stick/slip events.

Eq. 6 in eq. 28 has no closed form. Under a torque u held over a sample, the joint is in one of two modes:

  * at rest (v = 0): it stays at rest while -breakaway(-1) <= u <= breakaway(+1) (no integration at all),
    otherwise it breaks away in the direction s = sign(u);
  * moving in direction s: J v' = u - tau_s(v), x' = v, with tau_s = `friction.branch(s)` (tau_F on that
    side, smooth through v = 0), until v reaches 0 (the stop event); there it sticks or reverses as above.

Because u is constant within a sample, v' = g(v) is a one-dimensional autonomous ODE, so v is monotone
between events and a sample holds at most two events (stop, then reverse), as in `AnalyticJoint`.

The moving mode is integrated by Dormand-Prince 8(5,3) (DOP853, the coefficients of Hairer's code as in
`scipy.integrate.DOP853`) written out for the two scalar states, with its adaptive step control at
`rtol`/`atol`. The stop is located by a safeguarded Newton iteration on the length of the last step
(d v/d tau = g(v) at its end), to |v| <= 1e-15 rad/s; the joint is then set exactly at rest. The default
tolerances make the position accurate to ~1e-11 rad over a 4 s closed-loop episode (tests compare
rtol 1e-10, 1e-12 and 1e-13 and an independent `scipy.integrate.solve_ivp`).
"""

from __future__ import annotations

import math
from operator import mul

from ..errors import ConfigError, finite, require
from .checks import StateJoint, check_duration, check_torque
from ..params import JointParams
from .friction import LuGre, PlantFriction, as_plant_friction

# DOP853 (Hairer, Norsett & Wanner), the 12 stages of one step: A (strictly lower), B (8th-order weights),
# E5 and E3 (5th- and 3rd-order error estimators). The same doubles as scipy.integrate._ivp.dop853_coefficients
# (a test checks that).
_A = (
    (),
    (0.05260015195876773,),
    (0.0197250569845379, 0.0591751709536137),
    (0.02958758547680685, 0.0, 0.08876275643042054),
    (0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792),
    (0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242),
    (0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125),
    (0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402,
     0.008273789163814023),
    (0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
     20.154067550477894, -43.48988418106996),
    (0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193,
     15.279233632882423, -33.28821096898486, -0.020331201708508627),
    (-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
     -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196),
    (2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
     27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636),
)
_B = (0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
      0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259)
_E3 = (-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
       -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082)
_E5 = (0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864,
       -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294)
_ROWS = _A[1:]

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0  # scipy's step-size control
_ERROR_EXPONENT = -1.0 / 8.0  # error ~ h^8 for DOP853's estimator


class IntegratedJoint(StateJoint):
    """The joint J x'' = u - tau_F(x') with any `PlantFriction`, integrated accurately (see the module docstring).

    Parameters
    ----------
    params : JointParams
        J [kg m^2] is the inertia; with `friction=None` the friction is Coulomb(params.fc, params.fv), so
        `IntegratedJoint(p)` is a numerical twin of `AnalyticJoint(p)`.
    friction : PlantFriction or None
        The plant friction; when given it replaces params.fc and params.fv.
    rtol, atol : float
        DOP853 tolerances on (x [rad], v [rad/s]) per step.

    `params` is `friction.joint_params(J)` (J and the Coulomb-viscous summary of the friction), `friction`
    the friction model; `stats` counts accepted and rejected steps and stop events.
    """

    def __init__(self, params: JointParams = JointParams(), friction: PlantFriction | None = None, *,
                 rtol: float = 1e-12, atol: float = 1e-13) -> None:
        if not isinstance(params, JointParams):
            raise ConfigError(f"params must be a JointParams, got {type(params).__name__}")
        self.friction = as_plant_friction(friction, params)
        require(not isinstance(self.friction, LuGre), "IntegratedJoint has no bristle state; LuGre friction needs "
                                                      "LuGreJoint (analytic_plant chooses it)")
        self.params = params if friction is None else self.friction.joint_params(params.J)
        self.rtol = finite("rtol", rtol)
        self.atol = finite("atol", atol)
        require(1e-15 <= self.rtol <= 1e-3, f"rtol must be in [1e-15, 1e-3], got {rtol!r}")
        require(self.atol > 0, f"atol must be > 0, got {atol!r}")
        self._J = self.params.J
        self._branch = {1: self.friction.branch(1), -1: self.friction.branch(-1)}
        self._band = (-self.friction.breakaway(-1), self.friction.breakaway(1))
        self._x = 0.0
        self._v = 0.0
        self._h = math.nan  # the step size the controller proposes next [s]
        self.stats = {"steps": 0, "rejected": 0, "stops": 0}

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None:
        """Place the joint at `position` [rad] with `velocity` [rad/s]."""
        super().reset(position, velocity)
        self._h = math.nan

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        """Hold `torque` [N m] for `duration` [s]; return the new (position, velocity)."""
        check_torque(torque)
        check_duration(duration)
        u = float(torque)
        lo, hi = self._band
        x, v, rest = self._x, self._v, float(duration)
        for _ in range(4):  # at most stop + reverse per sample (v is monotone between events)
            if v == 0.0:
                if lo <= u <= hi:  # stuck for the rest of the interval: nothing to integrate
                    break
                s = 1 if u > hi else -1  # breakaway in the direction of u
                if s * (u - self._branch[s](0.0)) <= 0.0:  # u beyond the band by rounding only: stays stuck
                    break
            else:
                s = 1 if v > 0 else -1
            x, v, used = self._move(s, u, x, v, rest)
            if used >= rest:
                break
            rest -= used  # the stop event: exactly at rest, then stick or reverse
        else:
            raise RuntimeError(f"more than 3 stick/slip events in one sample (u = {u!r} N m); please report")
        self._x, self._v = x, v
        return x, v

    def describe(self) -> dict:
        """JSON-able: the plant, the method and its tolerances, the friction."""
        return {"plant": "integrated", "method": "DOP853 with stop events", "rtol": self.rtol, "atol": self.atol,
                "J": self.params.J, "friction": self.friction.describe()}

    # --- the moving mode ------------------------------------------------------------------------------------

    def _move(self, s: int, u: float, x: float, v: float, duration: float) -> tuple[float, float, float]:
        """Integrate J v' = u - tau_s(v) from (x, v) for `duration` or until v = 0.

        Returns (x, v, time used): time used < duration means the stop event, with v = 0.0 exactly.
        """
        tau, J = self._branch[s], self._J
        rtol, atol = self.rtol, self.atol

        def accel(w: float) -> float:
            return (u - tau(w)) / J

        h = self._h
        if not h > 0:  # first step after reset: ~the time to change v by 1 % (the controller adapts it)
            a0 = abs(accel(v))
            h = duration if a0 == 0 else min(duration, 0.01 * (abs(v) + 1e-3) / a0 + 1e-6)
        t = 0.0
        k0 = accel(v)
        while True:
            last = h >= duration - t
            hs = duration - t if last else h
            x1, v1, k1, err = _dop853_step(accel, x, v, k0, hs, rtol, atol)
            factor = _MAX_FACTOR if err == 0 else min(_MAX_FACTOR, max(_MIN_FACTOR, _SAFETY * err ** _ERROR_EXPONENT))
            if err > 1.0:
                self.stats["rejected"] += 1
                h = hs * max(_MIN_FACTOR, min(1.0, factor))
                if h <= 1e-13 * duration:
                    raise FloatingPointError(f"step size fell to {h!r} s at v = {v!r} rad/s, u = {u!r} N m; the "
                                             "friction branch must be smooth")
                continue
            self.stats["steps"] += 1
            if s * v1 <= 0.0:  # v reached 0 inside this step: locate the stop
                self.stats["stops"] += 1
                h_stop, x_stop = _locate_stop(accel, x, v, k0, hs, v1, rtol, atol)
                self._h = max(h, hs)
                return x_stop, 0.0, t + h_stop
            t += hs
            x, v, k0 = x1, v1, k1
            if not last:
                h = hs * factor
            else:
                self._h = max(h, hs * factor) if hs < h else hs * factor
                return x, v, duration


def _dop853_step(accel, x: float, v: float, k0: float, h: float, rtol: float, atol: float):
    """One DOP853 step of (x' = v, v' = accel(v)) of length h: (x1, v1, accel(v1), scaled error norm)."""
    K = [k0]  # v' at the stages
    V = [v]  # x' at the stages
    for row in _ROWS:
        vi = v + h * sum(map(mul, row, K))
        V.append(vi)
        K.append(accel(vi))
    v1 = v + h * sum(map(mul, _B, K))
    x1 = x + h * sum(map(mul, _B, V))
    sx = atol + rtol * max(abs(x), abs(x1))
    sv = atol + rtol * max(abs(v), abs(v1))
    e5x = sum(map(mul, _E5, V)) / sx
    e5v = sum(map(mul, _E5, K)) / sv
    e3x = sum(map(mul, _E3, V)) / sx
    e3v = sum(map(mul, _E3, K)) / sv
    e5 = e5x * e5x + e5v * e5v
    e3 = e3x * e3x + e3v * e3v
    err = 0.0 if e5 == 0 and e3 == 0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * 2)
    return x1, v1, accel(v1), err


def _locate_stop(accel, x: float, v: float, k0: float, h: float, v_end: float,
                 rtol: float, atol: float) -> tuple[float, float]:
    """The step length tau in (0, h] at which the DOP853 step from (x, v) ends at v = 0, and x there.

    v(tau) is monotone (the ODE is autonomous and one-dimensional), v(0) = v and v(h) = v_end on the other
    side of 0 (or at it). Newton on tau with d v/d tau = accel(v(tau)), kept inside the bracket by bisection.
    """
    if v_end == 0.0:
        x1, _, _, _ = _dop853_step(accel, x, v, k0, h, rtol, atol)
        return h, x1
    lo, hi = 0.0, h  # sign(v(lo)) = sign(v), sign(v(hi)) = -sign(v)
    tau = h * v / (v - v_end)  # secant start
    x_tau = x
    for _ in range(60):
        x_tau, v_tau, a_tau, _ = _dop853_step(accel, x, v, k0, tau, rtol, atol)
        if v_tau == 0.0 or abs(v_tau) <= 1e-15:
            return tau, x_tau
        if (v_tau > 0) == (v > 0):
            lo = tau
        else:
            hi = tau
        nxt = tau - v_tau / a_tau if a_tau != 0 else 0.5 * (lo + hi)
        if not lo < nxt < hi:
            nxt = 0.5 * (lo + hi)
        if hi - lo <= 4e-16 * h or nxt == tau:
            return tau, x_tau
        tau = nxt
    return tau, x_tau


__all__ = ["IntegratedJoint"]
