"""The joint with LuGre friction, integrated by a stiff solver: the exact side for `MujocoJoint(friction=LuGre)`.

State s = (x, x', z): angle [rad], velocity [rad/s], bristle deflection [rad]. Under a torque u held over a
sample (docs/lugre.md has the model, the parameters and the passivity discussion):

    x' = v
    J v' = u - (sigma0 z + sigma1 z' + sigma2 v)
    z' = v - sigma0 |v| z / g(v),   g(v) = f_c + (f_s - f_c) e^{-(v/v_s)^2}

The bristle equation is stiff while sliding (its relaxation rate sigma0 |v| / g(v) is ~1.6e4 1/s at
1.6 rad/s with the default parameters) and its right-hand side has a kink at v = 0 (|v|). Each sample is
one stiff integration with the analytic Jacobian, restarted at every sample boundary where u jumps: by
default ODEPACK's LSODA (`scipy.integrate.odeint`: Adams/BDF with automatic stiffness switching) at
rtol = 1e-12, atol = 1e-14, which follows the implicit Radau IIA method (order 5, `solve_ivp`) at
rtol = 1e-12 to ~1e-11 rad over the closed-loop paper episode at a small fraction of its cost (0.25 s
against 5-9 s, measured). tests/test_lugre.py holds both against an independent fixed-step integration
(classical RK4 at h = 2e-6 s): <= 1e-9 rad.

`state()` is the flat vector (x, x', z); further internal states (e.g. a temperature) will be appended.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.integrate import ODEintWarning, odeint, solve_ivp

from ..errors import ConfigError, finite, require
from ..model.joint import JointParams
from .checks import check_duration, check_state, check_torque
from ..model.friction import LuGre

STATE_NAMES = ("x", "velocity", "z")  # the entries of `state()`: [rad], [rad/s], [rad]


def lugre_rhs(friction: LuGre, J: float):
    """(f, jac) of the LuGre joint for a torque u: f(t, s, u) -> s' and jac(t, s, u) -> ds'/ds (3 x 3),
    s = (x, v, z). Plain floats inside: one call costs a few microseconds."""
    fc, dfs, k, s0, s1, s2 = friction.fc, friction.fs - friction.fc, 1.0 / friction.vs, friction.sigma0, \
        friction.sigma1, friction.sigma2
    exp = math.exp

    def f(t, s, u):
        v, z = float(s[1]), float(s[2])
        w = v * k
        g = fc + dfs * exp(-w * w)
        zd = v - s0 * abs(v) * z / g
        return np.array((v, (u - s0 * z - s1 * zd - s2 * v) / J, zd))

    def jac(t, s, u):
        v, z = float(s[1]), float(s[2])
        w = v * k
        e = exp(-w * w)
        g = fc + dfs * e
        dg = -2.0 * w * k * dfs * e
        sgn = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
        dzd_dv = 1.0 - s0 * z * (sgn / g - abs(v) * dg / (g * g))
        dzd_dz = -s0 * abs(v) / g
        return np.array(((0.0, 1.0, 0.0),
                         (0.0, -(s1 * dzd_dv + s2) / J, -(s0 + s1 * dzd_dz) / J),
                         (0.0, dzd_dv, dzd_dz)))

    return f, jac


def lugre_torque(friction: LuGre, v, z):
    """tau_F = sigma0 z + sigma1 z' + sigma2 v [N m] at velocity v [rad/s] and bristle deflection z [rad]
    (floats or arrays), with z' = v - sigma0 |v| z / g(v): the friction in J v' = u - tau_F."""
    v = np.asarray(v, dtype=float)
    z = np.asarray(z, dtype=float)
    zd = v - friction.sigma0 * np.abs(v) * z / np.asarray(friction.level(v))
    out = friction.sigma0 * z + friction.sigma1 * zd + friction.sigma2 * v
    return float(out) if out.ndim == 0 else out


class LuGreJoint:
    """J x'' = u - tau_F with LuGre friction (see the module docstring), integrated by a stiff solver.

    Parameters
    ----------
    params : JointParams
        J [kg m^2]; its fc and fv are replaced by the friction's (`params` becomes `friction.joint_params(J)`).
    friction : LuGre
        The friction parameters.
    rtol, atol : float
        Solver tolerances per sample on (x [rad], v [rad/s], z [rad]).
    method : str
        "LSODA" (default, `odeint`), or a stiff `solve_ivp` method, "Radau" or "BDF".
    """

    n_joints = 1

    def __init__(self, params: JointParams = JointParams(), friction: LuGre | None = None, *,
                 rtol: float = 1e-12, atol: float = 1e-14, method: str = "LSODA") -> None:
        if not isinstance(params, JointParams):
            raise ConfigError(f"params must be a JointParams, got {type(params).__name__}")
        friction = LuGre() if friction is None else friction
        if not isinstance(friction, LuGre):
            raise ConfigError(f"friction must be a LuGre, got {type(friction).__name__}; other friction models "
                              "have no bristle state (use analytic_plant)")
        self.friction = friction
        self.params = friction.joint_params(params.J)
        self.rtol = finite("rtol", rtol)
        self.atol = finite("atol", atol)
        require(1e-14 <= self.rtol <= 1e-3, f"rtol must be in [1e-14, 1e-3], got {rtol!r}")
        require(self.atol > 0, f"atol must be > 0, got {atol!r}")
        require(method in ("Radau", "BDF", "LSODA"), f"method must be Radau, BDF or LSODA, got {method!r}")
        self.method = method
        self._f, self._jac = lugre_rhs(friction, self.params.J)
        self._s = np.zeros(3)
        self._h = None  # the last accepted step size, the next sample's first step [s]

    def reset(self, position: float = 0.0, velocity: float = 0.0, bristle: float = 0.0) -> None:
        """Place the joint at `position` [rad] with `velocity` [rad/s] and bristle deflection `bristle` [rad]
        (0: unloaded)."""
        position, velocity = check_state(position, velocity)
        z = finite("bristle", bristle, "rad")
        self._s = np.array((position, velocity, z))
        self._h = None

    def state(self) -> np.ndarray:
        """(x [rad], x' [rad/s], z [rad]) as a new array (`STATE_NAMES`)."""
        return self._s.copy()

    def set_state(self, s) -> None:
        """Set (x, x', z) from `state()`'s layout."""
        a = np.asarray(s, dtype=float)
        require(a.shape == (3,) and bool(np.all(np.isfinite(a))),
                f"state must be 3 finite numbers (x, velocity, z), got {np.asarray(s).tolist()!r}")
        self._s = a.copy()
        self._h = None

    @property
    def position(self) -> float:
        return float(self._s[0])

    @property
    def velocity(self) -> float:
        return float(self._s[1])

    @property
    def bristle(self) -> float:
        """The bristle deflection z [rad]."""
        return float(self._s[2])

    @property
    def friction_torque(self) -> float:
        """tau_F = sigma0 z + sigma1 z' + sigma2 v [N m] at the current state (`lugre_torque`)."""
        return lugre_torque(self.friction, self._s[1], self._s[2])

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        """Hold `torque` [N m] for `duration` [s]; return the new (position, velocity)."""
        u = check_torque(torque)
        duration = check_duration(duration)
        s = self._s
        if s[1] == 0.0 and s[2] == 0.0 and u == 0.0:  # at rest, unloaded, unforced: an equilibrium
            return float(s[0]), 0.0
        if self.method == "LSODA":  # ODEPACK's LSODA in one Fortran call (solve_ivp's LSODA steps from Python)
            with warnings.catch_warnings():  # a failure is the one message below (the run ends "failed");
                warnings.simplefilter("ignore", ODEintWarning)  # ODEPACK's warning was two more lines on stderr
                y, info = odeint(self._f, s, (0.0, duration), args=(u,), Dfun=self._jac, rtol=self.rtol,
                                 atol=self.atol, tfirst=True, full_output=True, mxstep=100_000)
            if info["message"] != "Integration successful.":
                raise FloatingPointError(f"the LuGre integration failed: {info['message']} (u = {u!r} N m)")
            self._s = np.array(y[-1], dtype=float)
            return float(self._s[0]), float(self._s[1])
        sol = solve_ivp(self._f, (0.0, duration), s, method=self.method, jac=self._jac, args=(u,),
                        rtol=self.rtol, atol=self.atol, first_step=None if self._h is None else min(duration, self._h))
        if not sol.success:
            raise FloatingPointError(f"the LuGre integration failed: {sol.message} (u = {u!r} N m)")
        self._s = sol.y[:, -1].copy()
        if sol.t.size >= 2:
            self._h = float(sol.t[-1] - sol.t[-2])
        return float(self._s[0]), float(self._s[1])

    def describe(self) -> dict:
        """JSON-able: the plant, the method and its tolerances, J, the friction."""
        return {"plant": "lugre", "method": f"solve_ivp {self.method}", "rtol": self.rtol, "atol": self.atol,
                "J": self.params.J, "friction": self.friction.describe()}


__all__ = ["STATE_NAMES", "LuGreJoint", "lugre_rhs", "lugre_torque"]
