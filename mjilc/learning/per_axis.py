"""Learning on the arm per axis: the friction basis whose parameters are the drive table's, each joint's own
single-joint loop model for norm-optimal ILC, and the learned-friction record of a run (docs/arm-learning.md).

Per-axis model of joint j (what an industrial controller's per-axis ILC assumes): the joint alone as

    m_j x'' = u - d_j x',   m_j = M̂(q0)_jj (the nominal model's inertia at the start pose, armature included),
                            d_j = the nominal table's viscous coefficient (G² B),

with its own discrete PID (kp_j, kd_j, ki_j at T, `mjilc.control.feedforward.PID`), gravity, Coriolis, friction and the
coupling through the off-diagonal M̂(q)_ij left out. With u held over T (exact ZOH, `mjilc.analysis.lifted.plant_zoh`),
the map from the ILC input (a position added to the reference, or a torque) to x is z[n+1] = A z[n] + B u[n],
x[n] = C z[n] with z = (δx, δx', δe_c[n-1], δI[n-1]):

    δe_c[n] = δu[n] - δx[n]                           (reference injection; δe_c = -δx for torque)
    δu_fb[n] = g0 δe_c[n] - g1 δe_c[n-1] + δI[n-1],   g0 = kp + kd/T + ki T,  g1 = kd/T
    δI[n]   = δI[n-1] + ki T δe_c[n]

(`mjilc.analysis.lifted.axis_loop_model`, re-exported here; for ki = 0 it reduces to the PD loop of
`mjilc.analysis.lifted.loop_model`). Norm-optimal ILC on these models is `NormOptimalILC.per_axis`
(`per_axis_norm_optimal`; `PerAxisNormOptimal` is its former name). The constrained, gradient and model-free
learners run per axis as `PerAxisILC` / `PerAxisModelFree` (`per_axis_learner`): joint j's column of a, e and
the total input u goes to joint j's own single-axis learner on `per_axis_models()[j]`, with the total-input
bound per joint checked against `per_axis_feedforward_need` (docs/constrained.md, section 6).
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..errors import require
from .friction_model import velocity_samples
from .ilc import NormOptimalILC
from ..analysis.lifted import LoopModel, axis_loop_model, total_input_row
from ..control.loop import signal

__all__ = ["AsymmetricViscousBasis", "PerAxisILC", "PerAxisModelFree", "PerAxisNormOptimal", "per_axis_feedforward_need",
           "axis_inertia", "axis_loop_model", "learned_friction", "per_axis_norm_optimal", "parameter_names",
           "per_axis_guard", "per_axis_learner", "per_axis_models", "true_friction_parameters"]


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
    for j, b in enumerate(friction.bases(n)):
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
    from ..plants.arm import MujocoArm

    return np.diag(MujocoArm(params.name, params=params, friction="none").mass_matrix(np.asarray(q0, float))).copy()


def per_axis_models(nominal: Any, q0, controller: Any, *, injection: str = "reference") -> list[LoopModel]:
    """Each joint's own loop model (`mjilc.analysis.lifted.axis_loop_model`) of the nominal arm at q0 under the PID
    `controller` (kp, kd, ki per joint, T): inertia M̂(q0)_jj, damping the table's G² B."""
    m = axis_inertia(nominal, q0)
    gains = _gains(controller, m.size)
    return [axis_loop_model(m[j], nominal.damping[j], gains[0][j], gains[1][j], gains[2][j], controller.T, injection)
            for j in range(m.size)]


def per_axis_norm_optimal(nominal: Any, q0, controller: Any, N: int, *, injection: str = "reference",
                         Q: float = 1.0, R1: float = 0.0, R2: float = 10.0) -> NormOptimalILC:
    """Norm-optimal ILC per axis (`NormOptimalILC.per_axis`) on `per_axis_models` of the nominal arm."""
    return NormOptimalILC.per_axis(per_axis_models(nominal, q0, controller, injection=injection), N,
                                   Q=Q, R1=R1, R2=R2)


class PerAxisNormOptimal(NormOptimalILC):
    """Former name of norm-optimal ILC per axis, kept as an alias: `PerAxisNormOptimal(models, N, q=, r1=, r2=)`
    is `NormOptimalILC.per_axis(models, N, Q=q, R1=r1, R2=r2)` (default r2 = 10, as before), and
    `PerAxisNormOptimal.for_robot(...)` is `per_axis_norm_optimal(..., Q=q, R1=r1, R2=r2)`."""

    def __init__(self, models: list[LoopModel], N: int, *, q: float = 1.0, r1: float = 0.0, r2: float = 10.0) -> None:
        self._init_per_axis(models, N, Q=q, R1=r1, R2=r2, solver="auto")

    @classmethod
    def for_robot(cls, nominal: Any, q0, controller: Any, N: int, *, injection: str = "reference",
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


def _gains(controller: Any, n: int) -> list[np.ndarray]:
    return [np.broadcast_to(np.asarray(getattr(controller, k), dtype=float), (n,)) for k in ("kp", "kd", "ki")]


def per_axis_feedforward_need(nominal: Any, reference: Any) -> np.ndarray:
    """The torque the reference needs on the nominal arm [N m], shape (N, n): the inverse dynamics
    M̂(r) r'' + ĉ(r, r') + ĝ(r) (`mjilc.control.feedforward.InverseDynamicsFeedForward`, gravity always: the feed-forward
    or the integral part must give it) plus the table's friction at the reference velocity,
    fc_pos [r' > 0] - fc_neg [r' < 0] + damping r'. A total-input bound of joint j that excludes column j cannot
    be met while tracking r; the arm's analogue of `mjilc.learning.constrained.feedforward_need`."""
    from ..control.feedforward import InverseDynamicsFeedForward

    tau = InverseDynamicsFeedForward(nominal, gravity_in_feedforward=True).torque(reference)
    v = np.asarray(reference.velocity, dtype=float).reshape(tau.shape)
    fp, fn, d = (np.asarray(getattr(nominal, k), dtype=float) for k in ("fc_pos", "fc_neg", "damping"))
    return tau + fp * (v > 0) - fn * (v < 0) + d * v


def per_axis_guard(reports: Sequence[Any], law: str) -> Any:
    """One `mjilc.analysis.guard.GuardReport` of per-axis learners from their own reports (one per joint): "converges" only
    if every axis does, else the first axis's "diverges", else "inconclusive"; the value is the largest (the
    slowest axis: beta sigma^2 or the norm-optimal factor, both worst when largest); `figures["axes"]` holds each
    axis's report and the message names every axis."""
    from ..analysis.guard import GuardReport

    reports = list(reports)
    decisions = [r.decision for r in reports]
    decision = "converges" if all(d == "converges" for d in decisions) else \
        "diverges" if "diverges" in decisions else "inconclusive"
    worst = int(np.argmax([r.value for r in reports]))
    text = f"{decision}: {law} per axis, " + "; ".join(f"joint {j + 1}: {r.message}" for j, r in enumerate(reports))
    return GuardReport(decision, reports[worst].criterion, float(reports[worst].value),
                       float(sum(r.wall_time_s for r in reports)), [], "", sum(r.learnable_inputs for r in reports),
                       sum(r.inputs for r in reports),
                       {"law": law, "per_axis": True, "worst_joint": worst + 1,
                        "axes": [r.as_dict(timing=False) for r in reports]}, text)


def _columns(name: str, x: Any, N: int, n: int) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    require(a.shape == (N, n), f"{name} must have shape ({N}, {n}) (samples, joints), got {a.shape}")
    return np.column_stack([signal(f"{name}[:, {j}]", a[:, j], N) for j in range(n)])


class PerAxisILC:
    """Single-axis ILC updates side by side, joint j's on column j (module docstring): each `learners[j]` has
    `update(a, e)` (or `update(a, e, u_total=)` with `needs_total_input`) on shape (N,) arrays. The per-axis
    update of a coupled arm is this decoupled one: the coupling is the model's error (docs/arm-learning.md).

    `update(u_k, e_k, u_total=None)` takes and returns (N, n); `guard` is `per_axis_guard` of the axes' own;
    `last` the axes' solver reports (constrained) and `predicted_total_input` (N, n) their predictions."""

    def __init__(self, learners: Sequence[Any], *, law: str) -> None:
        learners = tuple(learners)
        require(len(learners) >= 1, "a per-axis learner needs one single-axis learner per joint")
        N = {int(L.N) for L in learners}
        require(len(N) == 1, f"the axes' learners have different trial lengths {sorted(N)}")
        self.learners, self.law, self.N, self.n_joints = learners, law, N.pop(), len(learners)
        self.injection = learners[0].injection

    @property
    def needs_total_input(self) -> bool:
        """Whether `update` needs u_total= (`Episode.u`, (N, n)): when any axis has a total-input or rate bound."""
        return any(getattr(L, "needs_total_input", False) for L in self.learners)

    def update(self, u_k: np.ndarray, e_k: np.ndarray, *, u_total: np.ndarray | None = None) -> np.ndarray:
        a = _columns("u_k", u_k, self.N, self.n_joints)
        e = _columns("e_k", e_k, self.N, self.n_joints)
        if self.needs_total_input:
            require(u_total is not None, "a per-axis learner with a total-input bound needs the last trial's total "
                                         "plant input: update(a_k, e_k, u_total=episode.u)")
            u = _columns("u_total", u_total, self.N, self.n_joints)
        cols = [L.update(a[:, j], e[:, j], u_total=u[:, j]) if getattr(L, "needs_total_input", False) else
                L.update(a[:, j], e[:, j]) for j, L in enumerate(self.learners)]
        return np.column_stack(cols)

    @property
    def guard(self) -> Any:
        return per_axis_guard([L.guard for L in self.learners], self.law)

    @property
    def last(self) -> list:
        return [getattr(L, "last", {}) for L in self.learners]

    @property
    def predicted_total_input(self) -> np.ndarray | None:
        p = [getattr(L, "predicted_total_input", None) for L in self.learners]
        return None if any(x is None for x in p) else np.column_stack(p)

    def describe(self) -> dict:
        return {"kind": self.law, "per_axis": True, "N": self.N, "axes": [L.describe() for L in self.learners]}


class PerAxisModelFree(PerAxisILC):
    """Model-free ILC (`mjilc.learning.gradient.ModelFreeILC`) per axis: the three experiments run all joints at once,
    joint j's column of each experiment's input from joint j's learner, so an iteration is still two batched
    rounds and three trials (each axis's experiment 3 probes with its own α J e_1; on the coupled arm the other
    axes' probes are a disturbance to it). `inputs_for_round`, `take`, `input` as `ModelFreeILC`'s, with (N, n)."""

    rounds = 2

    def update(self, u_k: np.ndarray, e_k: np.ndarray, *, u_total: np.ndarray | None = None) -> np.ndarray:
        raise TypeError("model-free ILC learns from its experiments (inputs_for_round, take), not update()")

    def inputs_for_round(self, round: int) -> list[np.ndarray]:
        per = [L.inputs_for_round(round) for L in self.learners]
        return [np.column_stack([p[i] for p in per]) for i in range(len(per[0]))]

    def take(self, round: int, errors: Sequence[np.ndarray]) -> np.ndarray | None:
        errors = [_columns(f"errors[{i}]", E, self.N, self.n_joints) for i, E in enumerate(errors)]
        out = [L.take(round, [E[:, j] for E in errors]) for j, L in enumerate(self.learners)]
        return None if out[0] is None else np.column_stack(out)

    @property
    def input(self) -> np.ndarray:
        return np.column_stack([L.input for L in self.learners])

    @property
    def iteration(self) -> int:
        return self.learners[0].iteration


def per_axis_learner(kind: str, nominal: Any, q0, controller: Any, N: int, *, injection: str = "reference",
                     reference: Any = None, **options: Any) -> PerAxisILC:
    """The arm's per-axis `kind` ("constrained", "gradient" or "model-free") on `per_axis_models` of the nominal
    arm at q0 under the PID `controller`. Every option is one number for all joints or a sequence of one per
    joint (e.g. u_max = [97, 186, 89, 24, 20, 21] N m). The constrained axes get their total-input row
    (`mjilc.analysis.lifted.total_input_row`, the PID's four states) and, with a total-input bound, their column of
    `per_axis_feedforward_need(nominal, reference)`."""
    from .constrained import ConstrainedILC
    from .gradient import GradientILC, ModelFreeILC

    classes = {"constrained": ConstrainedILC, "gradient": GradientILC, "model-free": ModelFreeILC}
    require(kind in classes, f"per-axis kind must be one of {tuple(classes)}, got {kind!r}")
    models = per_axis_models(nominal, q0, controller, injection=injection)
    n = len(models)
    per: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in options.items():
        if value is not None and np.ndim(value) == 1:
            require(len(value) == n, f"{key} has {len(value)} values for {n} joints; give one number or {n}")
            for j in range(n):
                per[j][key] = None if value[j] is None else float(value[j])
        else:
            require(np.ndim(value) == 0 or value is None, f"{key} must be a number or one per joint")
            for j in range(n):
                per[j][key] = value
    gains = _gains(controller, n)
    learners = []
    for j, m in enumerate(models):
        opts = dict(per[j])
        if kind == "constrained":
            opts["input_row"] = total_input_row(gains[0][j], gains[1][j], gains[2][j], controller.T, injection, 4)
            bounded = opts.get("u_max") is not None or opts.get("u_min") is not None
            if bounded:
                require(reference is not None, "a per-axis total-input bound needs reference= to check it against "
                                               "the torque the reference needs")
                need = per_axis_feedforward_need(nominal, reference)[:, j]
                opts["need"] = need
        try:
            learners.append(classes[kind](controller.T, N, 1, m, injection=injection, **opts))
        except Exception as exc:
            from ..errors import ConfigError

            if isinstance(exc, ConfigError):
                raise ConfigError(f"{exc} (joint {j + 1} of the per-axis {kind} learner)") from None
            raise
    return (PerAxisModelFree if kind == "model-free" else PerAxisILC)(learners, law=kind)
