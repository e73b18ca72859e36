"""The exact solution of the paper's joint (eq. 28-29) under a piecewise-constant torque.

Between events the motion is a closed form. With s = sign of the motion (+1 or -1) and a torque u held
constant, eq. 28 reads J v' = (u - s f_c) - f_v v, a linear first-order ODE. With a = t/tau, tau = J/f_v
(a = 0 for f_v = 0) and the net acceleration b = (u - s f_c)/J:

    v(t) = v0 e^{-a} + b t g(a),            g(a) = (1 - e^{-a})/a
    x(t) = x0 + v0 t g(a) + b t^2 h(a),     h(a) = (a - 1 + e^{-a})/a^2

the same expressions as v_inf + (v0 - v_inf) e^{-t/tau} etc., written so that they stay accurate for any
f_v >= 0 (no cancellation when tau >> t; g(0) = 1, h(0) = 1/2 give the f_v = 0 parabola).

Events, taken exactly (no step-size error):
  * the velocity reaches zero, at t* = tau log1p(-v0/v_inf) (or -v0/a for f_v = 0), when the net torque
    opposes the motion; the joint then sticks (eq. 29) if |u| <= f_c, or reverses (s -> -s) if |u| > f_c;
  * at rest the joint breaks away only when |u| > f_c, in the direction of u; it stays at rest otherwise.
Each interval has at most two events (stop, then reverse), so `step` costs O(1).
"""

from __future__ import annotations

import math

from ..core import ExactJointLanes
from ..errors import ConfigError
from .checks import StateJoint, check_duration, check_torque
from ..model.joint import JointParams
from ..model.friction import Coulomb

_SERIES = tuple((1.0 / math.factorial(k + 1), 1.0 / math.factorial(k + 2)) for k in range(9, -1, -1))


def _g_h(a: float) -> tuple[float, float]:
    """g(a) = (1 - e^{-a})/a and h(a) = (a - 1 + e^{-a})/a^2 for a >= 0, accurate to ~1e-15 relative.

    Below a = 0.1 both use their Taylor series (sum of (-a)^k/(k+1)! and (-a)^k/(k+2)!, to a^9: the
    truncation is < 0.1^10/10! ~ 3e-17); above it the direct forms lose at most ~1e-14 to cancellation.
    """
    if a < 0.1:
        g = h = 0.0
        for cg, ch in _SERIES:  # Horner from the highest term
            g = cg - a * g
            h = ch - a * h
        return g, h
    em = math.expm1(-a)
    return -em / a, (a + em) / (a * a)


class AnalyticJoint(StateJoint):
    """Exact plant of eq. 28-29: `step(torque, duration)` holds the torque and integrates in closed form.

    J x'' = u - f_c sign(x') - f_v x' while moving; at rest the joint sticks while |u| <= f_c. Between the
    events where the velocity reaches zero the motion is the exponential solution of the linear ODE, and each
    stop is found exactly, so the result is exact to rounding for any `duration`.

    Parameters
    ----------
    params : JointParams, default JointParams()
        The joint's J [kg m^2], f_c [N m] and f_v [N m s/rad].

    Raises
    ------
    mjilc.ConfigError
        If `params` is not a `JointParams`; `step` raises it for a non-finite torque or a duration <= 0.

    Examples
    --------
    >>> import math
    >>> from mjilc import AnalyticJoint, JointParams
    >>> plant = AnalyticJoint(JointParams(J=0.0094, fc=0.2, fv=0.01))
    >>> plant.reset(0.0, 0.0)
    >>> plant.step(0.1, 0.01)  # |u| <= f_c: stuck
    (0.0, 0.0)
    >>> x, v = plant.step(0.3, 0.01)  # v = (u - f_c)/f_v (1 - e^{-f_v t/J})
    >>> round(v, 4), round(10.0 * (1.0 - math.exp(-0.01 * 0.01 / 0.0094)), 4)
    (0.1058, 0.1058)
    """

    def __init__(self, params: JointParams = JointParams()) -> None:
        if not isinstance(params, JointParams):
            raise ConfigError(f"params must be a JointParams, got {type(params).__name__}")
        self.params = params
        self._x = 0.0
        self._v = 0.0

    @property
    def friction(self) -> Coulomb:
        """The plant friction, Coulomb(params.fc, params.fv) (see `mjilc.model.friction`)."""
        return Coulomb.from_joint(self.params)

    def lockstep(self) -> ExactJointLanes | None:
        """J, f_c, f_v for the lock-step batch's vectorised closed form (`mjilc.core.ExactJointLanes`), or None
        for a subclass that overrides `step`."""
        if type(self).step is not AnalyticJoint.step:
            return None
        p = self.params
        return ExactJointLanes(p.J, p.fc, p.fv)

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        """Hold `torque` [N m] for `duration` [s]; return the new (position, velocity)."""
        check_torque(torque)
        check_duration(duration)
        p = self.params
        J, fc, fv = p.J, p.fc, p.fv
        x, v, rest = self._x, self._v, float(duration)
        u = float(torque)
        while True:
            if v == 0.0:
                if abs(u) <= fc:  # eq. 29: stuck for the rest of the interval
                    break
                s = 1.0 if u > 0 else -1.0  # breakaway in the direction of u
            else:
                s = 1.0 if v > 0 else -1.0
            net = u - s * fc
            # v reaches zero only if the net torque opposes the motion: J v' = net - f_v v with s*net < 0.
            if v != 0.0 and s * net < 0.0:
                t_stop = -v * J / net if fv == 0.0 else (J / fv) * math.log1p(-v * fv / net)
            else:
                t_stop = math.inf
            t = min(t_stop, rest)
            b = net / J
            g, hh = _g_h(t * fv / J)
            x = x + v * t * g + b * t * t * hh
            if t_stop >= rest:
                v = v * (1.0 - t * fv / J * g) + b * t * g  # e^{-a} = 1 - a g(a)
                break
            v = 0.0  # the stop event: exactly at rest, then stick or reverse
            rest -= t_stop
        self._x, self._v = x, v
        return x, v


interval_factors = _g_h  # the public name of g(a), h(a) (the lock-step batch evaluates the same factors)

__all__ = ["AnalyticJoint", "interval_factors"]
