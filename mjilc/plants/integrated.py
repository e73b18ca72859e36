"""The joint with any plant friction (`mjilc.model.friction`), integrated accurately with stick/slip events.

Eq. 6 in eq. 28 has no closed form. Under a torque u held over a sample, the joint is in one of two modes:

  * at rest (v = 0): it stays at rest while -breakaway(-1) <= u <= breakaway(+1) (no integration at all),
    otherwise it breaks away in the direction s = sign(u);
  * moving in direction s: J v' = u - tau_s(v), x' = v, with tau_s = `friction.branch(s)` (tau_F on that
    side, smooth through v = 0), until v reaches 0 (the stop event); there it sticks or reverses as above.

Because u is constant within a sample, v' = g(v) is a one-dimensional autonomous ODE, so v is monotone
between events and a sample holds at most two events (stop, then reverse), as in `AnalyticJoint`.

The moving mode is integrated by `scipy.integrate.solve_ivp(method="DOP853")` (Dormand-Prince 8(5,3),
adaptive steps at `rtol`/`atol`) with a terminal event at v = 0; scipy locates the stop on the step's
dense output (Brent's method, to ~4 ulp in time); the joint is then set exactly at rest. The default
tolerances make the position accurate to ~1e-11 rad over a 4 s closed-loop episode (docs/integration.md:
the Coulomb special case against the closed form, an independent integration, tolerance tightening).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ConfigError, SimulationError, finite, require
from .checks import StateJoint, check_duration, check_torque
from ..model.joint import JointParams
from ..model.friction import LuGre, PlantFriction, as_plant_friction


MAX_COGGING_EVENTS = 64  # stick/slip events per sample with cogging (the paper joint's reversals take 2-3)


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
    the friction model; `stats` counts solver calls, right-hand-side evaluations and stop events.
    """

    def __init__(self, params: JointParams = JointParams(), friction: PlantFriction | None = None, *,
                 rtol: float = 1e-12, atol: float = 1e-13, cogging=None) -> None:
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
        self.cogging = cogging  # a `mjilc.plants.disturbances.Cogging` or None: tau_cog(x) joins u
        self._x = 0.0
        self._v = 0.0
        self.stats = {"solves": 0, "evaluations": 0, "stops": 0}

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        """Hold `torque` [N m] for `duration` [s]; return the new (position, velocity)."""
        check_torque(torque)
        check_duration(duration)
        u = float(torque)
        lo, hi = self._band
        x, v, rest = self._x, self._v, float(duration)
        cog = self.cogging
        # without cogging at most stop + reverse per sample (v is monotone between events); with cogging the
        # drive u + tau_cog(x) moves with x, v is no longer monotone, and a sample may hold more events
        for _ in range(4 if cog is None else MAX_COGGING_EVENTS):
            if v == 0.0:
                net = u if cog is None else u + cog.torque(x)  # at rest x is fixed: the torque is constant
                if lo <= net <= hi:  # stuck for the rest of the interval: nothing to integrate
                    break
                s = 1 if net > hi else -1  # breakaway in the direction of the net torque
                if s * (net - self._branch[s](0.0)) <= 0.0:  # beyond the band by rounding only: stays stuck
                    break
            else:
                s = 1 if v > 0 else -1
            x, v, used = self._move(s, u, x, v, rest)
            if used >= rest:
                break
            rest -= used  # the stop event: exactly at rest, then stick or reverse
        else:
            raise SimulationError(f"more than {3 if cog is None else MAX_COGGING_EVENTS - 1} stick/slip events in "
                                  f"one sample (u = {u!r} N m): the exact plant cannot resolve this motion; lower "
                                  "the cogging amplitude or the torque")
        self._x, self._v = x, v
        return x, v

    def describe(self) -> dict:
        """JSON-able: the plant, the method and its tolerances, the friction."""
        out = {"plant": "integrated", "method": "DOP853 with stop events", "rtol": self.rtol, "atol": self.atol,
               "J": self.params.J, "friction": self.friction.describe()}
        if self.cogging is not None:
            out["cogging"] = self.cogging.describe()
        return out

    # --- the moving mode ------------------------------------------------------------------------------------

    def _move(self, s: int, u: float, x: float, v: float, duration: float) -> tuple[float, float, float]:
        """Integrate J v' = u - tau_s(v) from (x, v) for `duration` or until v = 0.

        Returns (x, v, time used): time used < duration means the stop event, with v = 0.0 exactly.
        """
        tau, J, cog = self._branch[s], self._J, self.cogging

        def rhs(_t: float, z) -> list[float]:
            if cog is not None:
                return [z[1], (u + cog.torque(float(z[0])) - tau(z[1])) / J]
            return [z[1], (u - tau(z[1])) / J]

        def stop(_t: float, z) -> float:
            return z[1]

        stop.terminal = True
        stop.direction = -s  # v crosses 0 against the motion; leaving rest (v = 0 at t = 0) is no crossing
        with np.errstate(invalid="ignore"):  # a 0/0 error estimate fails the solve (status < 0), handled below
            sol = solve_ivp(rhs, (0.0, duration), [x, v], method="DOP853", rtol=self.rtol, atol=self.atol,
                            events=stop)
        if sol.status < 0:
            # DOP853 scales its error by err5 / sqrt(err5^2 + 0.01 err3^2), which is 0/0 when the motion is exactly
            # a polynomial (a constant acceleration, e.g. no friction and no torque): every step is rejected. RK45's
            # estimate is a plain norm, zero there, and its steps are then exact.
            with np.errstate(invalid="ignore"):
                sol = solve_ivp(rhs, (0.0, duration), [x, v], method="RK45", rtol=self.rtol, atol=self.atol,
                                events=stop)
        if sol.status < 0:
            raise FloatingPointError(f"solve_ivp failed at v = {v!r} rad/s, u = {u!r} N m: {sol.message}")
        self.stats["solves"] += 1
        self.stats["evaluations"] += sol.nfev
        if sol.status == 1:  # the stop event
            self.stats["stops"] += 1
            return float(sol.y_events[0][0][0]), 0.0, float(sol.t_events[0][0])
        return float(sol.y[0, -1]), float(sol.y[1, -1]), duration


__all__ = ["IntegratedJoint", "MAX_COGGING_EVENTS"]
