"""Learning on the arm per axis: the friction basis whose parameters are the drive table's, each joint's own
single-joint loop model for norm-optimal ILC, and the learned-friction record of a run (docs/arm-learning.md).

Per-axis model of joint j (what an industrial controller's per-axis ILC assumes): the joint alone as

    m_j x'' = u - d_j x',   m_j = M̂(q0)_jj (the nominal model's inertia at the start pose, armature included),
                            d_j = the nominal table's viscous coefficient (G² B),

with its own discrete PID (kp_j, kd_j, ki_j at T, `mjilc.controllers.PID`), gravity, Coriolis, friction and the
coupling through the off-diagonal M̂(q)_ij left out. With u held over T (exact ZOH, `mjilc.lifted.plant_zoh`),
the map from the ILC input (a position added to the reference, or a torque) to x is z[n+1] = A z[n] + B u[n],
x[n] = C z[n] with z = (δx, δx', δe_c[n-1], δI[n-1]):

    δe_c[n] = δu[n] - δx[n]                           (reference injection; δe_c = -δx for torque)
    δu_fb[n] = g0 δe_c[n] - g1 δe_c[n-1] + δI[n-1],   g0 = kp + kd/T + ki T,  g1 = kd/T
    δI[n]   = δI[n-1] + ki T δe_c[n]

(`mjilc.lifted.axis_loop_model`, re-exported here; for ki = 0 it reduces to the PD loop of
`mjilc.lifted.loop_model`). Norm-optimal ILC on these models is `NormOptimalILC.per_axis`
(`norm_optimal_for_arm`; `PerAxisNormOptimal` is its former name).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .friction import velocity_samples
from .ilc import NormOptimalILC
from .lifted import LoopModel, axis_loop_model

__all__ = ["AsymmetricViscousBasis", "PerAxisNormOptimal", "axis_inertia", "axis_loop_model", "learned_friction",
           "norm_optimal_for_arm", "parameter_names", "per_axis_models", "true_friction_parameters"]


@dataclass(frozen=True)
class AsymmetricViscousBasis:
    """Direction-dependent Coulomb plus viscous friction: phi(v) = ([v > 0], -[v < 0], v),
    theta = (f_c+, f_c-, f_v) [N m, N m, N m s/rad]: the torque f_c+ + f_v v for v > 0, -f_c- + f_v v for v < 0.
    On the arm its parameters are the drive table's |G| Tc+, |G| Tc- and G² B (`ArmParams.fc_pos`, `fc_neg`,
    `damping`)."""

    n: ClassVar[int] = 3
    names: ClassVar[tuple[str, ...]] = ("fc_pos", "fc_neg", "fv")

    def regressors(self, v) -> np.ndarray:
        """Phi of shape (len(v), 3) for velocities `v` [rad/s]."""
        v = velocity_samples(v)
        return np.column_stack([(v > 0).astype(float), -(v < 0).astype(float), v])

    def describe(self) -> dict[str, Any]:
        return {"kind": "asymmetric_viscous"}


_NAMES = {"coulomb": ("fc",), "coulomb_viscous": ("fc", "fv"), "asymmetric_coulomb": ("fc_pos", "fc_neg"),
          "asymmetric_viscous": AsymmetricViscousBasis.names}


def parameter_names(basis: Any) -> tuple[str, ...]:
    """The names of a basis's parameters: fc, fv, fc_pos, fc_neg for the parametric bases, w0, w1, ... for
    B-splines (their weights)."""
    names = _NAMES.get(basis.describe().get("kind"))
    return names if names is not None else tuple(f"w{i}" for i in range(basis.n))


def learned_friction(friction: Any, estimates: tuple) -> list[dict[str, Any]]:
    """One entry per joint: {"joint", "basis", "parameters": {name: [value after estimation 1, 2, ...]}}."""
    if not estimates:
        return []
    n = len(estimates[0]) if isinstance(estimates[0], tuple) else 1
    per = [tuple(t) if isinstance(t, tuple) else (t,) for t in estimates]
    out = []
    for j, b in enumerate(friction.bases(n) if n > 1 else (friction.basis,)):
        names = parameter_names(b)
        out.append({"joint": j + 1, "basis": b.describe(),
                    "parameters": {name: [float(np.asarray(t[j])[i]) for t in per] for i, name in enumerate(names)}})
    return out


def true_friction_parameters(params: Any) -> list[dict[str, float]]:
    """The table's values the asymmetric basis estimates, per joint: fc_pos = |G| Tc+, fc_neg = |G| Tc-,
    fv = G² B [N m, N m, N m s/rad]."""
    return [{"fc_pos": float(a), "fc_neg": float(b), "fv": float(c)}
            for a, b, c in zip(params.fc_pos, params.fc_neg, params.damping)]


def axis_inertia(params: Any, q0) -> np.ndarray:
    """m_j = M̂(q0)_jj [kg m^2] of the nominal table `params` at the start pose q0, armature included."""
    from .plants.arm import MujocoArm

    return np.diag(MujocoArm(params.name, params=params, friction="none").mass_matrix(np.asarray(q0, float))).copy()


def per_axis_models(nominal: Any, q0, controller: Any, *, injection: str = "reference") -> list[LoopModel]:
    """Each joint's own loop model (`mjilc.lifted.axis_loop_model`) of the nominal arm at q0 under the PID
    `controller` (kp, kd, ki per joint, T): inertia M̂(q0)_jj, damping the table's G² B."""
    m = axis_inertia(nominal, q0)
    n = m.size
    gains = [np.broadcast_to(np.asarray(getattr(controller, k), dtype=float), (n,)) for k in ("kp", "kd", "ki")]
    return [axis_loop_model(m[j], nominal.damping[j], gains[0][j], gains[1][j], gains[2][j], controller.T, injection)
            for j in range(n)]


def norm_optimal_for_arm(nominal: Any, q0, controller: Any, N: int, *, injection: str = "reference",
                         Q: float = 1.0, R1: float = 0.0, R2: float = 10.0) -> NormOptimalILC:
    """Norm-optimal ILC per axis (`NormOptimalILC.per_axis`) on `per_axis_models` of the nominal arm."""
    return NormOptimalILC.per_axis(per_axis_models(nominal, q0, controller, injection=injection), N,
                                   Q=Q, R1=R1, R2=R2)


class PerAxisNormOptimal(NormOptimalILC):
    """Former name of norm-optimal ILC per axis, kept as an alias: `PerAxisNormOptimal(models, N, q=, r1=, r2=)`
    is `NormOptimalILC.per_axis(models, N, Q=q, R1=r1, R2=r2)` (default r2 = 10, as before), and
    `PerAxisNormOptimal.for_arm(...)` is `norm_optimal_for_arm(..., Q=q, R1=r1, R2=r2)`."""

    def __init__(self, models: list[LoopModel], N: int, *, q: float = 1.0, r1: float = 0.0, r2: float = 10.0) -> None:
        self._init_per_axis(models, N, Q=q, R1=r1, R2=r2, solver="auto")

    @classmethod
    def for_arm(cls, nominal: Any, q0, controller: Any, N: int, *, injection: str = "reference",
                q: float = 1.0, r1: float = 0.0, r2: float = 10.0) -> "PerAxisNormOptimal":
        return cls(per_axis_models(nominal, q0, controller, injection=injection), N, q=q, r1=r1, r2=r2)

    @property
    def q(self) -> float:
        return self.Q

    @property
    def r1(self) -> float:
        return self.R1

    @property
    def r2(self) -> float:
        return self.R2
