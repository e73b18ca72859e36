"""Experiment files: one TOML file (stdlib `tomllib`) describes a whole experiment.

The schema (`mjilc.io.schema`) is the single source of truth: every table is checked against it here and each value
is then validated by the dataclass that owns it (`JointParams`, `ControllerParams`, `MujocoSettings`,
`ConventionalILC`, ...), with this layer adding the key's path to its message; `schema_markdown` documents it
(the README's schema section is generated from it). Every bad value raises `ConfigError` with one line naming the
key, the value and the fix, before anything is simulated.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

from ..learning import friction_model as fr
from ..control import reference as refs
from ..errors import ConfigError
from .outputs import check_name
from .run_outputs import run_outputs
from ..learning.approach import KINDS, PRESETS, Approach, ILCSpec, LearningContext, imported_spec, is_import_path
from ..model.sensors import PAPER_NOISE_VARIANCE, Encoder, GaussianNoise, Sensor
from ..control.feedback import ControllerDesign, ControllerParams
from ..model.joint import JointParams
from ..model.friction import Coulomb, PlantFriction, plant_friction
from ..model.robot import Robot, arm_params, single_joint
from ..plants.mujoco import LUGRE_SETTINGS, MujocoSettings
from ..analysis.stability import check_loop
from .schema import (APPROACH_DEFAULTS, PAPER_APPROACHES, SCHEMA, Key, check_approach_names, check_table, check_value,
                     schema_markdown, show_value, suggestion)

# Resource bounds, checked before anything is allocated (docs/faults.md): a run keeps every trial's Episode
# (memory linear in N times the iterations); only the dense norm-optimal fallback is quadratic in N.
MAX_RUN_BYTES = 4 << 30  # the trials and regressors a run keeps in memory
MAX_DENSE_BYTES = 2 << 30  # the N x N float64 matrices of the dense norm-optimal solver together
DENSE_MATRICES = 8  # G, G'Q, G'QG + R2, M, its factor, and the pseudo-inverse's stacked X, U, V' (ilc.py)
MAX_ANGLE = 1e6  # rad: a reference beyond 160 000 turns is a unit mistake; it keeps every loop signal far from overflow
MAX_TORQUE = 1e9  # N m: the inertia feed-forward's peak; no joint is driven harder (the loop's torques then stay finite)
MAX_SUBSTEPS = 10_000  # MuJoCo steps per sample: 100x the default; 1e-9 s at T = 10 ms would take days per run
MAX_FILE_BYTES = 16 << 20  # an experiment file; a larger one is not an experiment file
MAX_BREAKPOINTS = 1000  # a friction basis's breakpoints: ~100x the defaults (4 signed, 11 plain), p x p stays small
LIFTED_MAX_N = 4096  # mjilc analyze's lifted matrices (T_u, T_r, Q, L, M, ... ~10 dense N x N float64: 1.3 GiB)


@dataclass(frozen=True)
class Experiment:
    """A validated experiment: everything `run_experiment` needs. `config` is the resolved file (every key)."""

    name: str
    iterations: int
    seed: int
    plant_kind: str
    robot: Robot  # the `mjilc.model.robot.Robot` simulated: `single_joint(J, law)` or an arm's table (plant.robot)
    mujoco: MujocoSettings
    mjcf: Path | None
    controller: ControllerDesign  # the robot's controller: the paper's PD/PID (eq. 31), or an arm's design-rule PID
    noise_variance: Any  # [rad^2]: a float, or one per joint: the sensor's Gaussian part (`sensor.noise_variance`)
    reference: refs.Reference
    approaches: tuple[Approach, ...]
    outputs: dict[str, bool]
    config: dict[str, Any] = field(repr=False)
    drift: Any = None  # a `mjilc.plants.drift` law (ScheduleDrift, ThermalDrift) or None: friction that drifts
    start: tuple[float, ...] | None = None  # an arm's start pose [rad] (reference.start_pose); None: r[0]
    sensor: Sensor = GaussianNoise()  # what the joints' sensors read ([sensor], docs/sensors.md)
    drive_limit: tuple[float, float] | None = None  # [plant] u_min, u_max [N m]: the drive clips the torque
    cogging: Any = None  # [plant] cogging: a `mjilc.plants.disturbances.Cogging` or None
    delay: int = 0  # [plant] delay (or delay_time / T): the actuator delay [samples]
    model: Any = None  # the learners' nominal model (an arm's `Robot` with its model error); None: the plant's own
    feedforward: Any = None  # makes a learner's feed-forward (a fresh one each); None: the controller's eq. 32
    servo: Any = None  # the XL330 servo's `mjilc.servo.experiment.ServoSetup`, None for other plants

    @property
    def n_joints(self) -> int:
        """Joints of the robot (1 for the paper's joint)."""
        return self.robot.n_joints

    @property
    def joint(self) -> JointParams:
        """Former field, kept for old callers (read-only): a one-link robot's `JointParams(J, fc, fv)`, the
        Coulomb-viscous summary of its law (`Robot.joint_params`, whose ConfigError an arm meets: it has no
        such view; read `robot` instead)."""
        return self.robot.joint_params

    @property
    def friction(self) -> PlantFriction | None:
        """Former field, kept for old callers (read-only): a one-link robot's friction law, None for Coulomb
        friction of its own f_c, f_v (eq. 28) (`mjilc.plants.choice.coulomb_or_law`; an arm meets
        `Robot.joint_params`' ConfigError, as for `joint`: its laws are `robot.friction`)."""
        from ..plants.choice import coulomb_or_law

        return coulomb_or_law(self.robot)

    @property
    def arm(self) -> "ArmSetup | None":
        """Former field, kept for old callers (read-only): an arm's `ArmSetup` (its table, the learners'
        nominal model, the start pose, the design-rule PID), the summary's "arm" table, written when "arm" is
        one of the run's per-joint outputs (`mjilc.io.run_outputs.run_outputs`); None for the single joint."""
        if "arm" not in run_outputs(self.robot.n_joints).per_joint:
            return None
        return ArmSetup(self.robot.name, self.robot, self.model, self.start, self.controller,
                        self.config["controller"]["gravity_in_feedforward"])

    def with_overrides(self, **changes: Any) -> "Experiment":
        """A copy with experiment/plant/output fields replaced (e.g. by CLI options), `config` kept in step."""
        from dataclasses import replace

        config = {k: dict(v) if isinstance(v, dict) else [dict(a) for a in v] for k, v in self.config.items()}
        for name in ("iterations", "seed"):
            if name in changes:
                config["experiment"][name] = check_value(f"experiment.{name}", SCHEMA["experiment"][name], changes[name])
        if "iterations" in changes:  # the bounds `build` holds the file's count to (--iterations 1e9 ran, unbounded)
            from ..model import limits

            limits.check_trials(changes["iterations"], "experiment.iterations (--iterations)")
            check_resources(self.reference.N, changes["iterations"], self.approaches, n_joints=self.reference.n_joints)
        if "plant_kind" in changes:
            config["plant"]["kind"] = check_value("plant.kind", SCHEMA["plant"]["kind"], changes["plant_kind"])
        if "outputs" in changes:
            config["outputs"] = dict(changes["outputs"])
        return replace(self, config=config, **changes)


def _basis(path: str, a: dict[str, Any]):
    kind = a["basis"]
    if kind == "coulomb":
        return fr.CoulombBasis()
    if kind == "coulomb_viscous":
        return fr.CoulombViscousBasis()
    if kind == "asymmetric":
        return fr.AsymmetricCoulombBasis()
    if kind == "asymmetric_viscous":
        from ..learning.per_axis import AsymmetricViscousBasis

        return AsymmetricViscousBasis()
    bp = a["breakpoints"]
    signed = kind == "signed_bspline"
    count = len(bp) if bp else a["n_breakpoints"]
    if count is not None and count > MAX_BREAKPOINTS:
        key = "breakpoints" if bp else "n_breakpoints"
        raise ConfigError(f"{path}.{key} asks for {count} breakpoints; at most {MAX_BREAKPOINTS} (the regressors are "
                          f"an N x p matrix and eq. 19 a p x p system; the defaults use 4 to 11)")
    if bp:
        if len(bp) < 2 or any(b >= c for b, c in zip(bp, bp[1:])):
            raise ConfigError(f"{path}.breakpoints = {bp!r} rad/s must be >= 2 strictly increasing numbers")
        if signed and bp[0] < 0:
            raise ConfigError(f"{path}.breakpoints = {bp!r} rad/s are speeds for signed_bspline and must be >= 0")
    elif signed:
        v_max = a["v_max"] if a["v_max"] is not None else 1.6
        if a["v_min"] >= v_max:
            raise ConfigError(f"{path}.v_min = {a['v_min']!r} rad/s must be < v_max = {v_max!r} rad/s")
        bp = fr.speed_breakpoints(v_max, a["n_breakpoints"] or 4, v_min=a["v_min"]).tolist()
    else:
        n = a["n_breakpoints"] or 11
        if n % 2 == 0:
            raise ConfigError(f"{path}.n_breakpoints = {n} must be odd for bspline (0 is a breakpoint)")
        bp = fr.symmetric_breakpoints(a["v_max"] if a["v_max"] is not None else 2.0, n,
                                      concentration=a["concentration"]).tolist()
    if signed:
        return fr.SignedBSplineBasis(bp, degree=a["degree"], symmetric=a["symmetric"])
    return fr.BSplineBasis(bp, degree=a["degree"])


_FRICTION_KEYS = ("estimations", "basis", "V", "W1", "W2", "velocity_window", "W2_scale", "measurement")
_BASIS_KEYS = {"coulomb": (), "coulomb_viscous": (), "asymmetric": (), "asymmetric_viscous": (),
               "bspline": ("breakpoints", "v_max", "n_breakpoints", "concentration", "degree"),
               "signed_bspline": ("breakpoints", "v_max", "n_breakpoints", "v_min", "symmetric", "degree")}
_ILC_KEYS = {"conventional": ("cutoff", "order", "gamma", "delta"), "norm-optimal": ("q", "r1", "r2"),
             "constrained": ("q", "r1", "r2", "a_min", "a_max", "u_min", "u_max", "du_min", "du_max", "base_cutoff"),
             "gradient": ("beta",), "model-free": ("alpha", "beta")}
@dataclass(frozen=True)
class ArmSetup:
    """An arm experiment's plant table, the learner's nominal model and the controller built from them.

    robot: "puma560" or "two_link"; params: the plant's table; nominal: the learner's (with its model error);
    start: the start pose [rad]; design: the PID of the design rule (`mjilc.control.design.design_pid`) on the
    nominal model at the start pose; gravity_in_feedforward: whether ĝ(r) is in the feed-forward."""

    robot: str
    params: Any
    nominal: Any
    start: tuple[float, ...]
    design: Any
    gravity_in_feedforward: bool

    def controller(self):
        """A fresh PID (its own filter memory) with the design's gains."""
        return self.design.controller()

    def feedforward(self):
        from ..control.design import InverseDynamicsFeedForward

        return InverseDynamicsFeedForward(self.nominal, gravity_in_feedforward=self.gravity_in_feedforward)

    def describe(self) -> dict:
        return {"robot": self.robot, "start": list(self.start), "pid": self.design.describe(),
                "feedforward": self.feedforward().describe()}


_SINGLE_JOINT_PLANT = ("J", "fc", "fv", "friction", "fs", "vs", "fc_pos", "fc_neg", "sigma0", "sigma1", "sigma2")
_ARM_CONTROLLER = ("bandwidth", "damping_ratio", "gravity_in_feedforward", "integral_scale", "mass_scale", "payload")
_ARM_REFERENCE = ("amplitudes", "start_pose")
_AN_ARM = "set plant.robot = \"puma560\" or \"two_link\", or remove it"


def _given_key(table: str, key: str):
    return lambda raw, cfg: key in _given(raw, table)


# Which keys a robot may carry (`_check_robot_keys`): (what the key is, is it given, the message's fix). The one-link
# robot's description in [plant] (J, its friction law, drift, cogging, delay, drive limit, eq. 32's J_ff, the
# reference's amplitude) is foreign to an arm's table; the table's model error, design rule, poses and per-joint
# noise are foreign to a one-link robot.
_ONE_LINK_KEYS = (
    *((f"plant.{k}", _given_key("plant", k), "is for the single joint; an arm (plant.robot = \"{robot}\") takes its "
       "masses, gears and friction from its table; remove it") for k in _SINGLE_JOINT_PLANT),
    ("controller.J_ff", _given_key("controller", "J_ff"), "is the single joint's eq. 32; an arm's feed-forward is "
     "the inverse dynamics of its nominal model (controller.mass_scale, payload); remove it"),
    ("reference.amplitude", lambda raw, cfg: cfg["reference"]["kind"] == "paper" and "amplitude" in
     _given(raw, "reference"), "is the single joint's; an arm takes reference.amplitudes (one per joint, {n} for "
     "{robot})"),
    *((f"reference.{k}", (lambda k: lambda raw, cfg: cfg["reference"]["kind"] == "point_to_point" and
                          k in _given(raw, "reference"))(k),
       "is the single joint's; an arm moves by reference.amplitudes from reference.start_pose")
      for k in ("distance", "start")),
    ("plant.drift", lambda raw, cfg: cfg["plant.drift"]["kind"] != "none",
     "is for the single joint; remove [plant.drift] or plant.robot = \"{robot}\""),
    ("plant.cogging and plant.delay", lambda raw, cfg: bool(cfg["plant"]["cogging"] or cfg["plant"]["delay"] or
                                                          cfg["plant"]["delay_time"] is not None),
     "are the single joint's; remove them or plant.robot = \"{robot}\""),
)
_TABLE_KEYS = (
    *((f"{t}.{k}", _given_key(t, k), "is for an arm; " + _AN_ARM) for t, keys in
      (("controller", _ARM_CONTROLLER), ("reference", _ARM_REFERENCE)) for k in keys),
    ("noise.per_joint", lambda raw, cfg: bool(cfg["noise"]["per_joint"]),
     "is for an arm; set plant.robot, or give noise.variance"),
)


#: the reference keys that set a one-link robot's angles, by reference kind (what a magnitude error names)
_ONE_LINK_ANGLE_KEYS = {"paper": "reference.amplitude", "point_to_point": "reference.distance / reference.start",
                        "csv": "reference.file"}
_TABLE_ANGLE_KEYS = "reference.amplitudes / start_pose"  # a table robot's, whatever the kind


def _robot_keys(table: str) -> tuple[tuple, Callable[[str], str]]:
    """The keys a robot reads, by where it is described: (the keys it refuses, as `_check_robot_keys` takes
    them; the reference keys that set its angles, for a reference kind). A robot of a table (`table`, the
    file's plant.robot) refuses the keys of the [plant] joint; the joint [plant] describes (`table` empty, a
    one-link robot) refuses the tables' keys."""
    if table:
        return _ONE_LINK_KEYS, lambda kind: _TABLE_ANGLE_KEYS
    return _TABLE_KEYS, _ONE_LINK_ANGLE_KEYS.__getitem__


def _check_robot_keys(robot, raw: dict, cfg: dict) -> None:
    """Every key the file gives must be one `robot` (described by the file's plant.robot, or by [plant])
    carries: ConfigError naming the first foreign one."""
    for what, given, fix in _robot_keys(cfg["plant"]["robot"])[0]:
        if given(raw, cfg):
            raise ConfigError(f"{what} {fix.format(robot=robot.name, n=robot.n_joints)}")


def _given(raw: dict, table: str) -> dict:
    t = raw.get(table, {})
    return t if isinstance(t, dict) else {}


def _one_or_many(values: list[float]) -> Any:
    """A floats key: one number for every joint, or the list."""
    return values[0] if len(values) == 1 else values


def _robot_setup(raw: dict, cfg: dict, T: float, params) -> tuple[ArmSetup, refs.Reference]:
    """The arm of `plant.robot`: its tables, the PID by the design rule, the reference; every key the single
    joint uses is an error here."""
    from ..control.design import cosine_reference, design_pid, quintic_reference, start_pose

    robot = cfg["plant"]["robot"]
    c_raw = _given(raw, "controller")
    c, r = cfg["controller"], cfg["reference"]
    n = params.n_joints
    try:
        nominal = params.with_model_error(_one_or_many(c["mass_scale"]) if c["mass_scale"] else 1.0, c["payload"])
    except ConfigError as exc:
        raise ConfigError(f"controller.{exc}") from None
    q0 = start_pose(params, r["start_pose"] or None)
    overrides = {k: c[k] for k in ("kp", "kd", "ki") if k in c_raw}
    design = design_pid(nominal, q0, bandwidth=_one_or_many(c["bandwidth"]) if c["bandwidth"] else None,
                        damping_ratio=_one_or_many(c["damping_ratio"]) if c["damping_ratio"] else 1.0, T=T,
                        **overrides)
    if c["integral_scale"] != 1.0:
        design = design_pid(nominal, q0, bandwidth=list(design.bandwidth), damping_ratio=list(design.damping_ratio),
                            T=T, kp=list(design.kp), kd=list(design.kd),
                            ki=[k * c["integral_scale"] for k in design.ki])
    amps = _one_or_many(r["amplitudes"]) if r["amplitudes"] else None
    if r["kind"] == "paper":
        reference = cosine_reference(params, q0, amplitude=amps, period=r["period"], duration=r["duration"], T=T)
    elif r["kind"] == "point_to_point":
        reference = quintic_reference(params, q0, amplitude=amps, move_time=r["move_time"], dwell=r["dwell"], T=T)
    else:
        raise ConfigError('reference.kind = "csv" is for the single joint; an arm takes "paper" (cosine per joint) '
                          'or "point_to_point" (quintic per joint)')
    setup = ArmSetup(robot, params, nominal, tuple(float(v) for v in q0), design, c["gravity_in_feedforward"])
    return setup, reference


def _no_learning(context: LearningContext, options: dict):
    return _Hold()


class _Hold:
    """The ILC update of `kind = "none"`: u_{k+1} = u_k (zero from the start), so nothing is ever learned."""

    def update(self, u_k, e_k):
        return u_k


def approach_keys(kind: str, basis: str = "coulomb") -> tuple[str, ...]:
    """The [[approach]] keys an approach of `kind` (and friction `basis`) uses; every other key is an error."""
    if is_import_path(kind):
        return ("name", "kind", "injection", "options")
    learns, ilc = PRESETS[kind]
    keys = ["name", "kind", "injection"]
    if learns:
        keys += [*_FRICTION_KEYS, *_BASIS_KEYS.get(basis, ())]
    if ilc is not None:
        keys += _ILC_KEYS[ilc]
    return tuple(keys)


def _approach_kind(path: str, a_raw: dict[str, Any]) -> str:
    kind = a_raw.get("kind", SCHEMA["approach"]["kind"].default)
    if not isinstance(kind, str):
        raise ConfigError(f"{path}.kind = {show_value(kind)} must be a string: one of {', '.join(KINDS)}, or "
                          '"package.module:ClassName" / "file.py:ClassName"')
    if kind not in KINDS and not is_import_path(kind):
        close = difflib.get_close_matches(kind, KINDS, n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else \
            '; or your own ILC update as "package.module:ClassName" or "file.py:ClassName"'
        raise ConfigError(f'{path}.kind = "{kind}" must be one of {", ".join(KINDS)}{hint}')
    return kind


def _approach(path: str, a_raw: Any, N: int, T: float, base: Path | None,
              context: LearningContext) -> tuple[Approach, dict[str, Any]]:
    """One [[approach]] table -> (Approach, its resolved entry: the keys it uses, defaults filled in)."""
    if not isinstance(a_raw, dict):
        raise ConfigError(f"{path} must be a table ([[approach]]), got {show_value(a_raw)}")
    if a_raw.get("kind") == "none":
        extra = [k for k in a_raw if k not in ("name", "kind")]
        if extra:
            raise ConfigError(f"{path}.{extra[0]} is not used by a 'none' approach (no learning); remove it")
        name = check_value(f"{path}.name", SCHEMA["approach"]["name"], a_raw.get("name", "")) or "none"
        return Approach(name=name, ilc=ILCSpec("none", {}, _no_learning)), {"name": name, "kind": "none"}
    kind = _approach_kind(path, a_raw)
    a = check_table(path, a_raw, SCHEMA["approach"], nested=("options",))
    basis = a["basis"]
    uses = approach_keys(kind, basis)
    for key in a_raw:
        if key not in uses:
            what = f"a {kind!r} approach" + (f" with basis {basis!r}" if key in sum(_BASIS_KEYS.values(), ()) and
                                             "basis" in uses else "")
            raise ConfigError(f"{path}.{key} is not used by {what}; remove it (it uses: "
                              f"{', '.join(k for k in uses if k not in ('name', 'kind'))})")
    if is_import_path(kind):
        options = a_raw.get("options", {})
        if not isinstance(options, dict):
            raise ConfigError(f"{path}.options must be a table ([approach.options]) of keyword arguments, "
                              f"got {show_value(options)}")
        spec = imported_spec(kind, options, base=base, key=f"{path}.kind")
        spec.build(replace(context, injection=a["injection"]))  # the class accepts its options: checked up front
        ap = Approach(name=a["name"] or kind.rpartition(":")[2], ilc=spec, injection=a["injection"])
        return ap, {"name": ap.name, "kind": kind, "injection": a["injection"], "options": dict(options)}
    options = {k: a[k] for k in uses if k not in ("name", "kind", "injection") and k in APPROACH_DEFAULTS}
    if "basis" in uses:
        options["basis"] = _basis(path, a)
    try:
        ap = Approach(kind, a["name"] or None, injection=a["injection"], **options)
        if ap.ilc_kind in ("conventional", "constrained", "gradient", "model-free"):
            # conventional: cut-off below Nyquist at T, delta < N; the others: the single joint's PD, the torque
            # bound against the reference's need, beta sigma^2 < 2 (their guard)
            ap.build_ilc(replace(context, injection=a["injection"]))
    except ConfigError as exc:  # the owners validate; the message gets the key's path
        raise ConfigError(f"{path}.{exc}") from None
    resolved = {k: a[k] for k in uses}
    resolved["name"] = ap.name
    if "cutoff" in resolved:
        resolved["cutoff"] = "none" if a["cutoff"] is None else a["cutoff"]
    return ap, resolved


_DRIFT_KEYS = {"none": (), "schedule": ("fc", "fv", "fc_end", "fv_end", "trials"),
               "thermal": ("C", "R", "theta_amb", "rest", "alpha_c", "alpha_v")}


def _drift(d: dict[str, Any], given: Any, plant: dict[str, Any], iterations: int):
    """[plant.drift] -> a `mjilc.plants.drift` law, or None; a key its kind does not use is an error."""
    from ..plants import drift as dr

    kind = d["kind"]
    uses = _DRIFT_KEYS[kind]
    for key in given:
        if key != "kind" and key not in uses:
            raise ConfigError(f"plant.drift.{key} is not used by drift kind {kind!r}; remove it (it uses: "
                              f"{', '.join(uses) or 'nothing'})")
    if kind == "none":
        return None
    if plant["friction"] not in ("coulomb", "stribeck"):
        raise ConfigError(f"plant.drift needs plant.friction = \"coulomb\" or \"stribeck\", got "
                          f"\"{plant['friction']}\"; remove [plant.drift] or change the friction")
    from ..model import limits  # a ramp of `trials` levels is a list that long (docs/faults.md, Bounds)
    limits.check_trials(d["trials"] if d["trials"] is not None else iterations,
                        "plant.drift.trials" if d["trials"] is not None else "experiment.iterations")
    for end in ("fc_end", "fv_end"):  # named as written: the ramp's own check would name its last level
        if end in uses and d[end] is not None and d[end] < 0:
            raise ConfigError(f"plant.drift.{end} = {d[end]!r} {'N m' if end == 'fc_end' else 'N m s/rad'} must "
                              f"be >= 0: a friction level is a magnitude")
    try:
        if kind == "thermal":
            return dr.ThermalDrift(**{k: d[k] for k in uses})
        for level, end in (("fc", "fc_end"), ("fv", "fv_end")):
            if d[level] and d[end] is not None:
                raise ConfigError(f"drift.{level} and drift.{end} both given; a schedule is a list or a ramp")
        trials = d["trials"] if d["trials"] is not None else iterations
        if d["fc_end"] is not None or d["fv_end"] is not None:
            ramp = dr.ScheduleDrift.ramp(fc=(plant["fc"], d["fc_end"]) if d["fc_end"] is not None else None,
                                         fv=(plant["fv"], d["fv_end"]) if d["fv_end"] is not None else None,
                                         trials=trials)
            return dr.ScheduleDrift(fc=d["fc"] or ramp.fc, fv=d["fv"] or ramp.fv)
        return dr.ScheduleDrift(fc=d["fc"], fv=d["fv"])
    except ConfigError as exc:
        raise ConfigError(f"plant.{exc}") from None


def _check_approaches_run(approaches, T: float, N: int) -> None:
    """Options that are valid alone but fail once run with this T and N: checked here, naming the key."""
    import numpy as np

    checked = set()
    for i, a in enumerate(approaches):
        window = getattr(a.friction, "velocity_window", None)  # None: a user's learner, or no friction learned
        if window is not None and window not in checked:
            checked.add(window)
            try:  # 16 samples suffice: a longer window only shrinks to fit, a too short one fails at any length
                fr.estimate_velocity(np.zeros(min(N, 16)), T, window=window)
            except ConfigError as exc:
                raise ConfigError(f"approach[{i}].velocity_window = {window!r} s at controller.T = {T!r} s: "
                                  f"{exc}") from None


def _check_magnitudes(reference, controller: ControllerParams, robot, kind: str, sensor: Sensor,
                      plant: dict[str, Any], *, eq32: bool) -> None:
    """The reference, the friction levels, the PD's answer to the noise and, for eq. 32 (`eq32`), the inertia
    feed-forward within MAX_ANGLE and MAX_TORQUE, for any number of joints (the largest over joints): past them
    the loop's torques overflow to inf mid-run ("torque must be finite", naming no key), or MuJoCo meets a
    control past its 1e10 limit and resets the simulation."""
    import numpy as np

    for key in ("fc", "fs", "fc_pos", "fc_neg"):
        if plant[key] > MAX_TORQUE:
            raise ConfigError(f"plant.{key} = {plant[key]!r} N m is above the bound of {MAX_TORQUE:g} N m on torques "
                              "(MuJoCo treats values past 1e10 as an instability and resets the simulation)")
    keys = _robot_keys(plant["robot"])[1](kind)
    r = np.asarray(reference.r, dtype=float)
    peak = float(np.max(np.abs(r)))
    if peak > MAX_ANGLE:
        raise ConfigError(f"the reference reaches |r| = {peak:.3g} rad, above the bound of {MAX_ANGLE:g} rad; "
                          f"check {keys} (radians)")
    # the PD's answer to the measurement: (|K_P| + 2 |K_D|/T) times 5 standard deviations of eq. 30's noise, or
    # times an encoder's error bound q (1/2 + 5 noise_counts) (`Sensor.noise_torque`, docs/sensors.md)
    noise_torque = sensor.noise_torque(float(np.max(np.abs(controller.kp))),
                                       float(np.max(np.abs(np.divide(controller.kd, controller.T)))), robot.n_joints)
    if not noise_torque <= MAX_TORQUE:
        if isinstance(sensor, Encoder):
            raise ConfigError(f"sensor counts_per_rev = {sensor.counts_per_rev!r} (quantum {sensor.quanta(1)[0]:.3g} "
                              f"rad) with noise_counts = {sensor.noise_counts!r} makes the PD's torque reach "
                              f"~{noise_torque:.3g} N m, above the bound of {MAX_TORQUE:g} N m; use more counts")
        raise ConfigError(f"noise.variance = {sensor.variance!r} rad^2 makes the PD's torque reach ~{noise_torque:.3g} N m "
                          f"(5 standard deviations), above the bound of {MAX_TORQUE:g} N m; the paper's is "
                          f"{PAPER_NOISE_VARIANCE!r}")
    if not eq32:  # an arm's inverse dynamics: its torque is the nominal model's, bounded by its design
        return
    J_ff = controller.feedforward_inertia(robot.joint_params)
    with np.errstate(over="ignore", invalid="ignore"):
        ff = float(np.max(np.abs(J_ff * np.diff(r, 2)))) / controller.T**2 if r.size >= 3 else 0.0
    if not ff <= MAX_TORQUE:
        who = "controller.J_ff" if controller.J_ff is not None else "plant.J (the feed-forward's J*)"
        raise ConfigError(f"the inertia feed-forward J* r'' peaks at {ff:.3g} N m, above the bound of {MAX_TORQUE:g} "
                          f"N m; check {who} = {J_ff!r} kg m^2 and {keys}")


def _basis_size(a) -> int:
    """Basis functions of an approach's friction learner (summed over joints); 0 if it has none we can count."""
    basis = getattr(a.friction, "basis", None)
    bases = basis if isinstance(basis, tuple) else (basis,)
    return sum(int(getattr(b, "n", 0)) for b in bases if b is not None)


def _gib(n_bytes: float) -> str:
    return f"{n_bytes / (1 << 30):.3g} GiB"


def episode_arrays() -> int:
    """How many (N,) float arrays one trial's `Episode` holds."""
    import dataclasses

    from ..control.loop import Episode

    return sum(1 for f in dataclasses.fields(Episode) if "ndarray" in str(f.type)) or 12


def check_resources(N: int, iterations: int, approaches, *, plants: int = 1,
                    controller: ControllerParams | None = None, joint: JointParams | None = None,
                    n_joints: int = 1) -> int:
    """Estimated bytes a run keeps in memory, or `ConfigError` past MAX_RUN_BYTES / MAX_DENSE_BYTES naming the key.

    Trials: plants x approaches x iterations x `limits.episode_bytes(N, n_joints)` (t, and 12 arrays of (N, n)); friction regressors: 3 N n x 8 B
    per learning approach (n basis functions); the dense norm-optimal fallback: DENSE_MATRICES x 8 N^2 B."""
    from ..model import limits  # t (N,) and the other arrays (N, n) of an Episode (docs/faults.md, Resource bounds)
    per_trial = limits.episode_bytes(N, n_joints, episode_arrays())
    trials = plants * len(approaches) * iterations * per_trial
    sizes = [_basis_size(a) for a in approaches]
    regressors = sum(3 * 8 * N * n + 8 * n ** 2 for n in sizes)
    total = trials + regressors
    if total > MAX_RUN_BYTES:
        worst = max(range(len(approaches)), key=lambda i: sizes[i])
        hint = (f"; or fewer basis functions (approach[{worst}].n_breakpoints / breakpoints: "
                f"{sizes[worst]} now)" if regressors > trials else "")
        both = f" x {plants} plants (--plant both)" if plants > 1 else ""
        raise ConfigError(f"this run would keep about {_gib(total)} in memory (N = {N} samples x experiment.iterations "
                          f"= {iterations} x {len(approaches)} approaches{both}), above the bound of "
                          f"{_gib(MAX_RUN_BYTES)}; shorten reference.duration or lower experiment.iterations{hint}")
    dense = DENSE_MATRICES * 8 * N * N
    if dense > MAX_DENSE_BYTES:
        from ..learning.ilc import NormOptimalILC

        for i, a in enumerate(approaches):
            w = getattr(a.ilc, "options", None)
            if getattr(a.ilc, "kind", None) != "norm-optimal" or controller is None or w is None:
                continue
            try:  # the O(N) solver the learner uses when it can; otherwise it falls back to the dense one
                NormOptimalILC.from_loop(N, params=joint, controller=controller, injection=a.injection, Q=w["q"],
                                         R1=w["r1"], R2=w["r2"], solver="riccati")
            except ConfigError:
                raise ConfigError(f"approach[{i}] (norm-optimal, r1 = {w['r1']!r}, r2 = {w['r2']!r}) needs the dense solver: "
                                  f"{DENSE_MATRICES} N x N matrices = {_gib(dense)} at N = {N}, above the bound of "
                                  f"{_gib(MAX_DENSE_BYTES)}; set approach[{i}].r2 > 0 (the O(N) solver) or shorten "
                                  "reference.duration") from None
    return total


def _relative(base: Path | None, name: str) -> Path:
    p = Path(name).expanduser()
    return p if p.is_absolute() or base is None else base / p


def build(raw: dict[str, Any], *, base: Path | None = None) -> Experiment:
    """Validate a parsed TOML document (a dict) and resolve it into an `Experiment`.

    `base`: the folder relative paths (plant.mjcf, reference.file) are taken from."""
    from ..servo.experiment import is_servo, servo_experiment  # the XL330 twin (docs/servo.md)

    if is_servo(raw):
        return servo_experiment(raw, base=base, approach=_approach, experiment=Experiment)
    known = {"experiment", "plant", "controller", "sensor", "noise", "reference", "approach", "outputs"}
    for name in raw:
        if name == "sweep":
            raise ConfigError("[sweep] belongs to a sweep file; run it with: mjilc sweep FILE.toml")
        if name not in known:
            raise ConfigError(f"unknown table [{name}]{suggestion(name, sorted(known))}")
    cfg: dict[str, Any] = {}
    cfg["experiment"] = check_table("experiment", raw.get("experiment", {}), SCHEMA["experiment"])
    check_name(cfg["experiment"]["name"], "experiment.name")
    plant_raw = raw.get("plant", {})
    cfg["plant"] = check_table("plant", plant_raw, SCHEMA["plant"], nested=("mujoco", "drift"))
    cfg["plant.mujoco"] = check_table("plant.mujoco", plant_raw.get("mujoco", {}) if isinstance(plant_raw, dict) else {},
                                 SCHEMA["plant.mujoco"])
    drift_raw = plant_raw.get("drift", {}) if isinstance(plant_raw, dict) else {}
    cfg["plant.drift"] = check_table("plant.drift", drift_raw, SCHEMA["plant.drift"])
    for name in ("controller", "sensor", "noise", "reference", "outputs"):
        cfg[name] = check_table(name, raw.get(name, {}), SCHEMA[name])

    robot = cfg["plant"]["robot"]
    joint = JointParams(cfg["plant"]["J"], cfg["plant"]["fc"], cfg["plant"]["fv"])
    pl = cfg["plant"]
    friction = None
    try:
        if pl["friction"] == "stribeck":
            friction = plant_friction("stribeck", fc=pl["fc"], fs=pl["fs"], vs=pl["vs"], fv=pl["fv"])
        elif pl["friction"] == "asymmetric":
            friction = plant_friction("asymmetric", fc_pos=pl["fc_pos"], fc_neg=pl["fc_neg"], fv=pl["fv"])
        elif pl["friction"] == "lugre":
            friction = plant_friction("lugre", fc=pl["fc"], fs=pl["fs"], vs=pl["vs"], sigma0=pl["sigma0"],
                                      sigma1=pl["sigma1"], sigma2=pl["sigma2"])
    except ConfigError as exc:
        raise ConfigError(f"plant.{exc}") from None
    # the robot simulated: the arm's table (plant.robot), or the paper's joint as a one-link robot with its law
    described = arm_params(robot) if robot else single_joint(joint.J, friction or Coulomb.from_joint(joint))
    _check_robot_keys(described, raw, cfg)
    drift = _drift(cfg["plant.drift"], drift_raw, pl, cfg["experiment"]["iterations"])
    from ..model import limits  # 0 K, the friction bounds, the trial count (docs/faults.md, Bounds)
    limits.check_drift(drift, given=drift_raw if isinstance(drift_raw, dict) else {})
    limits.check_friction(pl)
    c = cfg["controller"]
    controller = ControllerParams(c["kp"], c["kd"], c["T"], c["J_ff"], c["ki"])
    cogging, delay = _disturbances(pl, controller)
    if drift is not None and (cogging is not None or delay):
        raise ConfigError("plant.drift with plant.cogging or plant.delay is not supported (the drifting plant "
                          "rebuilds the joint each trial); remove one")
    if not robot:  # an arm's sampled loop is checked by its design rule (`mjilc.control.design.design_pid`)
        # closed-loop poles inside the unit circle (PD or PID, with the actuator delay), before simulating
        check_loop(joint, controller, delay=delay)
    T = controller.T
    m = cfg["plant.mujoco"]
    if pl["friction"] == "lugre":  # the LuGre element's integrator unless the file chooses (docs/lugre.md)
        given = plant_raw.get("mujoco", {}) if isinstance(plant_raw, dict) else {}
        for key in ("timestep", "integrator"):
            if key not in given:
                m[key] = getattr(LUGRE_SETTINGS, key)
    ts = m["timestep"]
    if not T / ts <= MAX_SUBSTEPS + 0.5:
        raise ConfigError(f"plant.mujoco.timestep = {ts!r} s is {T / ts:.3g} MuJoCo steps per sample of controller.T = "
                          f"{T!r} s, above the bound of {MAX_SUBSTEPS}; choose a timestep >= T/{MAX_SUBSTEPS}, "
                          f"e.g. {T / 100:.6g}")
    try:  # MujocoSettings validates its fields and the timestep against T; the message gets the table's path
        mujoco_settings = MujocoSettings(ts, m["integrator"], tuple(m["solref_friction"]) or None,
                                         tuple(m["solimp_friction"]), m["noslip_iterations"])
        mujoco_settings.substeps(T, "controller.T")
    except ConfigError as exc:
        raise ConfigError(f"plant.mujoco.{exc}") from None
    mjcf = None
    if cfg["plant"]["mjcf"]:
        mjcf = _relative(base, cfg["plant"]["mjcf"])
        where = f"plant.mjcf = \"{cfg['plant']['mjcf']}\""
        if not mjcf.is_file():
            raise ConfigError(f"{where}: no such file {str(mjcf)!r}")
        if robot:
            from ..plants.arm import MujocoArm

            try:  # loads, checks the joints, motors and tool site
                MujocoArm(robot, mjcf=mjcf, settings=mujoco_settings)
            except ConfigError as exc:
                raise ConfigError(f"{where}: {exc}") from None
        else:
            from ..plants.mjcf_checks import check_spec, load_spec
            from ..plants.mujoco import build_model

            try:
                check_spec(load_spec(mjcf), mjcf)  # parses, and refuses what is not the joint of eq. 28-29
                build_model(joint, mujoco_settings, mjcf)  # compiles, and checks the motor and the inertia
            except ConfigError as exc:
                raise ConfigError(f"{where}: {exc}") from None

    r = cfg["reference"]
    start = nominal = feedforward = None  # the single joint: the plant's own model and the design's eq. 32
    if robot:  # the arm: its design-rule PID (`mjilc.control.design.design_pid`), nominal model, inverse dynamics
        arm, reference = _robot_setup(raw, cfg, T, described)
        controller, nominal, feedforward, start = arm.design, arm.nominal, arm.feedforward, arm.start
    else:
        try:
            if r["kind"] == "paper":
                reference = refs.paper(T, amplitude=r["amplitude"], period=r["period"], duration=r["duration"])
            elif r["kind"] == "point_to_point":
                reference = refs.point_to_point(T, distance=r["distance"], move_time=r["move_time"],
                                                dwell=r["dwell"], start=r["start"])
        except ConfigError as exc:  # the messages start with the parameter's name: give it its table
            raise ConfigError(f"reference.{exc}") from None
    if r["kind"] == "csv":  # (an arm's reference kind is refused by `_robot_setup`)
        if not r["file"]:
            raise ConfigError('reference.file is required when reference.kind = "csv"; give a CSV with columns t, r')
        try:
            reference = refs.load_csv(str(_relative(base, r["file"])), T)
        except ConfigError as exc:
            raise ConfigError(f"reference.file = \"{r['file']}\": {exc}") from None

    approaches_raw = raw.get("approach", list(PAPER_APPROACHES))
    if not isinstance(approaches_raw, list) or not approaches_raw:
        raise ConfigError("approach must be one or more [[approach]] tables")
    approaches, resolved = [], []
    context = LearningContext(T=T, N=reference.N, n_joints=reference.n_joints, model=joint if nominal is None else nominal,
                              controller=controller, injection="reference", start=reference.r[0], reference=reference)
    drive_limit = _drive_limit(pl, reference, joint, controller, nominal)
    if cogging is not None:  # its amplitude against the reference's torque need and the drive (docs/disturbances.md)
        import numpy as np

        from ..learning.constrained import feedforward_need

        try:
            cogging.check_scale(float(np.max(np.abs(feedforward_need(reference, joint, controller)))), drive_limit)
        except ConfigError as exc:
            raise ConfigError(f"plant.{exc} (plant.cogging = [A, p, phi])") from None
    for i, a_raw in enumerate(approaches_raw):
        ap, entry = _approach(f"approach[{i}]", a_raw, reference.N, T, base, context)
        approaches.append(ap)
        resolved.append(entry)
    check_approach_names([a.name for a in approaches])
    cfg["approach"] = resolved
    noise_variance: Any = cfg["noise"]["variance"]
    per_joint = cfg["noise"]["per_joint"]
    if per_joint:  # (an arm's: `_check_robot_keys`)
        n = described.n_joints
        if len(per_joint) != n or min(per_joint) < 0:
            raise ConfigError(f"noise.per_joint = {per_joint!r} rad^2 must be {n} variances >= 0 (one per joint of "
                              f"{described.name})")
        noise_variance = tuple(per_joint)
    sensor = _sensor(raw, cfg, noise_variance, described)
    noise_variance = sensor.noise_variance(described.n_joints)
    sensor_config = cfg.pop("sensor")
    if _given(raw, "sensor") or isinstance(sensor, Encoder):  # (absent and Gaussian: the file's [noise], as before)
        cfg["sensor"] = sensor_config
    _check_approaches_run(approaches, T, reference.N)
    _check_magnitudes(reference, controller, described, r["kind"], sensor, cfg["plant"], eq32=feedforward is None)
    if cfg["controller"]["J_ff"] is None:
        cfg["controller"]["J_ff"] = "plant J" if feedforward is None else "inverse dynamics"
    check_resources(reference.N, cfg["experiment"]["iterations"], approaches, controller=controller, joint=joint,
                    n_joints=reference.n_joints)
    for key in _DISTURBANCE_KEYS:  # absent from the resolved file at their defaults: earlier summaries stay as they were
        if cfg["plant"].get(key) == SCHEMA["plant"][key].default:
            del cfg["plant"][key]
    return Experiment(
        name=cfg["experiment"]["name"], iterations=cfg["experiment"]["iterations"], seed=cfg["experiment"]["seed"],
        plant_kind=cfg["plant"]["kind"], robot=described, mujoco=mujoco_settings, mjcf=mjcf, controller=controller,
        noise_variance=noise_variance, reference=reference, approaches=tuple(approaches),
        outputs=dict(cfg["outputs"]), config=cfg, start=start, drift=drift,
        sensor=sensor, drive_limit=drive_limit, cogging=cogging, delay=delay, model=nominal, feedforward=feedforward,
    )


def _sensor(raw: dict[str, Any], cfg: dict[str, Any], noise_variance: Any, robot) -> Sensor:
    """The joints' sensor: [sensor] if given (its kind's keys only), else [noise] (the Gaussian sensor's former
    table) if given, else the robot's own (`Robot.sensor`: the single joint's eq. 30, the PUMA 560's encoders).
    `cfg["sensor"]` is filled in with what was resolved."""
    import numpy as np

    s, given = cfg["sensor"], _given(raw, "sensor")
    n = robot.n_joints
    if given and _given(raw, "noise"):
        raise ConfigError("give [sensor] or its former table [noise], not both; e.g. [sensor] kind = \"noise\", "
                          "variance = [2.5e-5]")
    if given and not s["kind"]:
        raise ConfigError('sensor.kind is required with [sensor]: "noise" (eq. 30) or "encoder"')
    own = robot.sensor
    kind = s["kind"] or ("noise" if _given(raw, "noise") or not isinstance(own, Encoder) else "encoder")
    foreign = ("counts_per_rev", "counts_per_degree", "noise_counts") if kind == "noise" else ("variance",)
    for key in foreign:
        if key in given:
            raise ConfigError(f"sensor.{key} is not a key of kind = \"{kind}\"; remove it, or set sensor.kind = "
                              f"\"{'encoder' if kind == 'noise' else 'noise'}\"")
    for key in ("variance", "counts_per_rev", "counts_per_degree"):
        if s[key] and len(s[key]) not in (1, n):
            raise ConfigError(f"sensor.{key} = {s[key]!r} must have one value or {n} (one per joint)")
    one = (lambda v: v[0] if len(v) == 1 else tuple(v))
    try:
        if kind == "noise":
            if "variance" in given:
                if any(v < 0 for v in s["variance"]) or not s["variance"]:
                    raise ConfigError(f"sensor.variance = {s['variance']!r} rad^2 must be >= 0, one value or one "
                                      "per joint, e.g. [2.5e-5]")
                sensor = GaussianNoise(one(s["variance"]))
            else:
                sensor = GaussianNoise(noise_variance) if not isinstance(own, GaussianNoise) or _given(raw, "noise") \
                    else own
            s["kind"], s["variance"] = "noise", list(np.atleast_1d(sensor.variance).astype(float).tolist())
            return sensor
        if s["counts_per_rev"] and s["counts_per_degree"]:
            raise ConfigError("give sensor.counts_per_rev or sensor.counts_per_degree, not both")
        base = own if isinstance(own, Encoder) else None
        noise_counts = s["noise_counts"] if s["noise_counts"] is not None else (base.noise_counts if base else 0.0)
        if s["counts_per_rev"] or "counts_per_rev" in given:
            sensor = Encoder(one(s["counts_per_rev"]) if s["counts_per_rev"] else 0.0, noise_counts)
        elif s["counts_per_degree"] or "counts_per_degree" in given:
            sensor = Encoder.per_degree(one(s["counts_per_degree"]) if s["counts_per_degree"] else 0.0, noise_counts)
        elif base is not None:
            sensor = Encoder(base.counts_per_rev, noise_counts)
        else:
            raise ConfigError("sensor.counts_per_rev or sensor.counts_per_degree is required for kind = \"encoder\" "
                              "(this robot has no encoder table); e.g. counts_per_rev = [4096]")
        sensor.quanta(n)  # one value or one per joint
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith("sensor.") else f"[sensor]: {msg}") from None
    s["kind"], s["noise_counts"] = "encoder", float(sensor.noise_counts)
    s["counts_per_rev"] = [float(c) for c in np.broadcast_to(np.atleast_1d(sensor.counts_per_rev), (n,))]
    s["counts_per_degree"] = [float(f"{c / 360.0:.12g}") for c in s["counts_per_rev"]]  # (as typed: 239.59)
    return sensor


_DISTURBANCE_KEYS = ("u_max", "u_min", "cogging", "cogging_gear", "delay", "delay_time")  # [plant]: drive limit and disturbances (docs/disturbances.md)


def _disturbances(pl: dict[str, Any], controller: ControllerParams):
    """[plant] cogging, cogging_gear, delay, delay_time -> (Cogging or None, delay in samples)."""
    from ..plants.disturbances import Cogging

    cogging = None
    if pl["cogging"]:
        if pl["friction"] == "lugre":
            raise ConfigError("plant.cogging with plant.friction = \"lugre\": the exact LuGre plant has no cogging "
                              "term; choose another friction or remove plant.cogging")
        A, p, phi = pl["cogging"]
        try:
            cogging = Cogging(A, p, phi, gear=pl["cogging_gear"])
        except ConfigError as exc:
            raise ConfigError(f"plant.{exc} (plant.cogging = [A, p, phi])") from None
    delay = pl["delay"]
    if pl["delay_time"] is not None:
        if delay:
            raise ConfigError(f"plant.delay = {delay} and plant.delay_time = {pl['delay_time']!r} ms both given; "
                              "give one")
        samples = pl["delay_time"] * 1e-3 / controller.T
        delay = round(samples)
        if abs(samples - delay) > 1e-9 * max(1.0, samples):
            raise ConfigError(f"plant.delay_time = {pl['delay_time']!r} ms is {samples:.6g} samples of controller.T = "
                              f"{controller.T!r} s; give a whole number of samples, e.g. {max(delay, 1) * controller.T * 1e3:.6g} ms")
    return cogging, int(delay)


def _drive_limit(pl: dict[str, Any], reference, joint: JointParams, controller: ControllerParams, nominal: Any = None):
    """[plant] u_min, u_max -> (u_min, u_max) [N m] or None, refused when it excludes the torque the reference's
    feed-forward needs (eq. 32's inertia term + the model's friction at r', `feedforward_need`): the drive
    could then not follow r even with perfect learning. On an arm (`nominal` given, n joints) the one limit holds
    for every joint and each joint's need is the nominal arm's (`mjilc.learning.per_axis.per_axis_feedforward_need`)."""
    import numpy as np

    from ..learning.constrained import feedforward_need
    from ..plants.drive import drive_limits

    limits = drive_limits(pl["u_min"], pl["u_max"])
    if limits is None:
        return None
    if nominal is not None:  # the learners' nominal robot (an arm's): every joint, against that model's need
        from ..learning.per_axis import per_axis_feedforward_need

        need = per_axis_feedforward_need(nominal, reference)
        for side, bound in (("u_max", limits[1]), ("u_min", limits[0])):
            worst = need.max(axis=0) if side == "u_max" else need.min(axis=0)
            j = int(np.argmax(worst) if side == "u_max" else np.argmin(worst))
            v = float(worst[j])
            if (v > bound) if side == "u_max" else (v < bound):
                i = int(np.argmax(need[:, j]) if side == "u_max" else np.argmin(need[:, j]))
                raise ConfigError(f"plant.{side} = {bound!r} N m excludes the {v:.6g} N m joint {j + 1} needs at t = "
                                  f"{i * controller.T:.6g} s (the nominal arm's inverse dynamics + friction at r'); "
                                  f"{'raise' if side == 'u_max' else 'lower'} plant.{side} past {v:.6g} N m")
        return limits
    need = feedforward_need(reference, joint, controller)
    for side, i, bound in (("u_max", int(np.argmax(need)), limits[1]), ("u_min", int(np.argmin(need)), limits[0])):
        v = float(need[i])
        if (v > bound) if side == "u_max" else (v < bound):
            raise ConfigError(f"plant.{side} = {bound!r} N m excludes the {v:.6g} N m the reference's feed-forward "
                              f"needs at t = {i * controller.T:.6g} s (eq. 32 + the friction at r'); "
                              f"{'raise' if side == 'u_max' else 'lower'} plant.{side} past {v:.6g} N m")
    return limits


def load(path: str | Path) -> Experiment:
    """Read and validate an experiment file."""
    p = Path(path)
    if p.exists() and not p.is_file():
        raise ConfigError(f"experiment file {str(p)!r} is not a regular file; give the path of a .toml file")
    try:
        if p.is_file() and p.stat().st_size > MAX_FILE_BYTES:
            raise ConfigError(f"experiment file {str(p)!r} has {p.stat().st_size} bytes, more than an experiment "
                              f"file needs ({MAX_FILE_BYTES} at most); check the path")
        data = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"experiment file {str(p)!r} cannot be read: {exc.strerror}; check the path") from None
    text = decode_utf8(data, f"experiment file {str(p)!r}")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p.name}: malformed TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise ConfigError(f"{p.name}: TOML nested too deeply for Python's parser; an experiment file needs at most "
                          "3 levels of tables") from None
    return build(raw, base=p.resolve().parent)


def decode_utf8(data: bytes, what: str) -> str:
    """`data` decoded as UTF-8 (TOML and the CSV files are UTF-8), or `ConfigError` naming the line and byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError(f"{what} is not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line} (offset "
                          f"{exc.start}); save it as UTF-8") from None


def paper_experiment(*, plant: str = "mujoco", iterations: int = 50, seed: int = 0) -> Experiment:
    """The `mjilc paper` defaults (Section 6): the same as examples/paper.toml."""
    return build({"experiment": {"name": "paper", "iterations": iterations, "seed": seed},
                  "plant": {"kind": plant}})


__all__ = ["ArmSetup", "DENSE_MATRICES", "Experiment", "Key", "LIFTED_MAX_N", "MAX_ANGLE", "MAX_BREAKPOINTS",
           "MAX_DENSE_BYTES", "MAX_FILE_BYTES", "MAX_RUN_BYTES", "MAX_SUBSTEPS", "MAX_TORQUE", "PAPER_APPROACHES",
           "SCHEMA", "approach_keys", "build", "check_resources", "check_value", "decode_utf8", "episode_arrays",
           "load", "paper_experiment", "schema_markdown"]


if __name__ == "__main__":  # python -m mjilc.io.config: print the schema section of the README
    print(schema_markdown())
