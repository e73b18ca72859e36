"""The experiment-file schema: every key of every table, with its TOML type, default, unit, meaning and range, and
the one check of a value against its key (`check_value`). `mjilc.io.config` builds experiments from files validated
against it; `schema_markdown` documents it (the README's schema section is generated from it).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, fields
from typing import Any

from ..analysis.criteria import FINAL_DEFINITION
from ..errors import ConfigError
from ..learning.approach import KINDS, preset_options
from ..plants.drift import ThermalDrift
from ..control.loop import INJECTIONS, PAPER_NOISE_VARIANCE
from ..model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..plants.mujoco import INTEGRATORS, MujocoSettings

APPROACH_DEFAULTS = {**preset_options("combined"), **preset_options("norm-optimal"), **preset_options("constrained"),
      **preset_options("gradient"), **preset_options("model-free")}  # the learners' defaults (one place)


@dataclass(frozen=True)
class Key:
    """One key of the schema: its TOML type, default, unit, meaning and range."""

    type: str  # float | int | bool | str | choice | floats | cutoff
    default: Any
    unit: str = ""
    doc: str = ""
    choices: tuple[str, ...] = ()
    low: float | None = None  # inclusive lower bound
    above: float | None = None  # exclusive lower bound
    length: int | None = None  # for floats: required length (None = any, >= 1)
    owner: str = ""  # "Class.field" whose default this key's is (read from it, never typed twice); "" = none


def _f(default, unit="", doc="", **kw) -> Key:
    return Key("float", default, unit, doc, **kw)


def _of(cls: type, name: str, unit: str = "", doc: str = "", *, type: str = "float", **kw) -> Key:
    """The key whose default is the default of dataclass field `cls.name` (a tuple as a TOML list)."""
    default = {f.name: f for f in fields(cls)}[name].default
    if isinstance(default, tuple):
        default = list(default)
    return Key(type, default, unit, doc, owner=f"{cls.__name__}.{name}", **kw)


SCHEMA: dict[str, dict[str, Key]] = {
    "experiment": {
        "name": Key("str", "experiment", doc="label in outputs"),
        "iterations": Key("int", 50, doc="trials per approach, iteration 0 included", low=1),
        "seed": Key("int", 0, doc="noise seed; trial k of every approach uses the noise of (seed, k)", low=0),
    },
    "plant": {
        "kind": Key("choice", "mujoco", doc="the plant that produces the data; for an arm, analytic = the reference "
                    "arm (Pinocchio + exact stick-slip)", choices=("mujoco", "analytic")),
        "robot": Key("choice", "", doc="an arm instead of the single joint: puma560 or two_link (its table's masses, "
                     "gears and friction; the single-joint keys J, fc, fv, friction, ... are then errors)",
                     choices=("", "puma560", "two_link")),
        "J": _of(JointParams, "J", "kg m^2", "inertia about the axis", above=0),
        "fc": _of(Coulomb, "fc", "N m", "Coulomb friction f_c (MuJoCo frictionloss)", low=0),
        "fv": _of(Coulomb, "fv", "N m s/rad", "viscous friction f_v (MuJoCo damping)", low=0),
        "friction": Key("choice", "coulomb", doc="plant friction: coulomb (eq. 28: fc, fv); stribeck (eq. 6: fc, fs, "
                        "vs, fv); asymmetric (fc_pos, fc_neg, fv); lugre (dynamic, docs/lugre.md: fc, fs, vs, "
                        "sigma0, sigma1, sigma2)", choices=("coulomb", "stribeck", "asymmetric", "lugre")),
        "fs": _of(Stribeck, "fs", "N m", "stribeck, lugre: static (breakaway) friction f_s >= fc", low=0),
        "vs": _of(Stribeck, "vs", "rad/s", "stribeck, lugre: Stribeck velocity v_s", above=0),
        "sigma0": _of(LuGre, "sigma0", "N m/rad", "lugre: bristle stiffness sigma_0 (fc/sigma0 = pre-sliding deflection)",
                     above=0),
        "sigma1": _of(LuGre, "sigma1", "N m s/rad", "lugre: bristle damping sigma_1 (critical near rest: 2 sqrt(J sigma0) - "
                     "sigma2)", low=0),
        "sigma2": _of(LuGre, "sigma2", "N m s/rad", "lugre: viscous friction sigma_2 (replaces fv)", low=0),
        "fc_pos": _of(AsymmetricCoulomb, "fc_pos", "N m", "asymmetric: Coulomb level moving positive f_c+", low=0),
        "fc_neg": _of(AsymmetricCoulomb, "fc_neg", "N m", "asymmetric: Coulomb level moving negative f_c-", low=0),
        "mjcf": Key("str", "", doc="another MJCF file (one hinge joint and a motor), relative to this file; "
                                    "empty = the bundled assets/robot_joint.xml"),
        "u_max": _f(None, "N m", "drive limit: the drive clips the torque to [u_min, u_max] (absent: no limit; "
                    "docs/constrained.md)", above=0),
        "u_min": _f(None, "N m", "drive limit's lower side (absent: -u_max)"),
        "cogging": Key("floats", [], "N m, -, rad", "cogging torque G A sin(p G q + phi) as [A, p, phi] "
                       "(docs/disturbances.md; MuJoCo: a dcmotor input=\"none\"); empty = none", length=3),
        "cogging_gear": _f(1.0, "", "cogging: the gear G (motor angle G q)", above=0),
        "delay": Key("int", 0, "samples", "actuator delay: the torque asked for at sample n acts over sample n + "
                     "delay (MuJoCo: the actuator's delay and nsample); 0 = none", low=0),
        "delay_time": _f(None, "ms", "actuator delay in ms instead of samples (a whole number of controller.T)",
                         low=0),
    },
    "plant.mujoco": {
        "timestep": _of(MujocoSettings, "timestep", "s", "MuJoCo timestep; must divide controller.T (absent with lugre "
                       "friction: 5e-05)", above=0),
        "integrator": _of(MujocoSettings, "integrator", type="choice", doc="MuJoCo integrator (absent with lugre friction: "
                          "euler)", choices=tuple(sorted(INTEGRATORS))),
        "solref_friction": Key("floats", [], "s, -", "friction constraint (timeconst, dampratio); "
                                                      "empty = (2 timestep, 1)", length=2),
        "solimp_friction": _of(MujocoSettings, "solimp_friction", type="floats", doc="friction constraint impedance "
                               "(d0, dwidth, width, midpoint, power)", length=5),
        "noslip_iterations": _of(MujocoSettings, "noslip_iterations", type="int", doc="MuJoCo noslip iterations (0 = off)",
                                 low=0),
    },
    "plant.drift": {
        "kind": Key("choice", "none", doc="friction that drifts over trials (docs/drift.md; coulomb and stribeck "
                    "plants): none; schedule (f_c(k), f_v(k), the same for every approach); thermal (a temperature "
                    "carried across trials, each approach heating its own plant)", choices=("none", "schedule", "thermal")),
        "fc": Key("floats", [], "N m", "schedule: f_c of trials 0, 1, ... (the last held); empty = plant.fc or the "
                  "ramp below"),
        "fv": Key("floats", [], "N m s/rad", "schedule: f_v of trials 0, 1, ... (the last held); empty = plant.fv or "
                  "the ramp below"),
        "fc_end": _f(None, "N m", "schedule: ramp f_c linearly from plant.fc (trial 0) to fc_end (trial trials - 1)"),
        "fv_end": _f(None, "N m s/rad", "schedule: ramp f_v linearly from plant.fv to fv_end"),
        "trials": Key("int", None, doc="schedule: length of the ramp (absent: experiment.iterations)"),
        "C": _of(ThermalDrift, "C", "J/K", "thermal: heat capacity C"),
        "R": _of(ThermalDrift, "R", "K/W", "thermal: thermal resistance R to ambient"),
        "theta_amb": _of(ThermalDrift, "theta_amb", "deg C", "thermal: ambient and initial temperature"),
        "rest": _of(ThermalDrift, "rest", "s", "thermal: rest (cooling) time between trials"),
        "alpha_c": _of(ThermalDrift, "alpha_c", "1/K", "thermal: f_c = plant.fc exp(-alpha_c (Theta - theta_amb)); the defaults make "
                      "f_c fall ~30 % over 50 paper trials"),
        "alpha_v": _of(ThermalDrift, "alpha_v", "1/K", "thermal: f_v = plant.fv exp(-alpha_v (Theta - theta_amb))"),
    },
    "controller": {
        "kp": _of(ControllerParams, "kp", "N m/rad", "PD proportional gain K_P (eq. 31)"),
        "kd": _of(ControllerParams, "kd", "N m s/rad", "PD derivative gain K_D (eq. 31)"),
        "T": _of(ControllerParams, "T", "s", "sample time of controller and learner", above=0),
        "J_ff": _of(ControllerParams, "J_ff", "kg m^2", "J* of the feed-forward (eq. 32); absent = the plant's J", low=0),
        "ki": _of(ControllerParams, "ki", "N m/(rad s)", "integral gain K_I: 0 = the paper's PD; > 0 a PID whose integral part u_I is "
                 "recorded and left out of the friction measurement u_p = u_fb - u_I + u_fric", low=0),
        "bandwidth": Key("floats", [], "rad/s", "arm: PID bandwidth w per joint (one number for all, or one per "
                         "joint); empty = 20 (puma560), 10 (two_link); gains kd = (1 + 2 zeta) m w, kp = (1 + 2 zeta) "
                         "m w^2, ki = m w^3 with m = M(q0)_jj (docs/arm.md); kp, kd, ki given replace the rule's"),
        "damping_ratio": Key("floats", [1.0], "", "arm: PID damping ratio zeta per joint (one for all, or one per "
                             "joint)"),
        "gravity_in_feedforward": Key("bool", False, doc="arm: add the learner's gravity torque to the inverse-"
                                      "dynamics feed-forward (default: gravity is left to the integral part, "
                                      "preloaded with g(r[0]))"),
        "integral_scale": _f(1.0, "", "arm: the design rule's ki times this (e.g. 0.01: an integral part slow enough "
                             "to carry gravity but not friction, so u_p measures friction; docs/arm-learning.md)",
                             above=0),
        "mass_scale": Key("floats", [1.0], "", "arm: the learner's model error, each link's mass and inertia times "
                          "this (one for all, or one per link), in (0, 10]"),
        "payload": _f(0.0, "kg", "arm: the learner's model error, a point mass at the tool frame", low=0),
    },
    "sensor": {
        "kind": Key("choice", "", doc="what the joints' sensors read (docs/sensors.md): noise = y = x + v (eq. 30), "
                    "encoder = y = q round((x + v)/q); empty = the robot's own (the single joint: noise; puma560: its "
                    "encoders with 0.25 counts of Gaussian noise; two_link: noise). [noise] is the Gaussian sensor's "
                    "former table, still accepted", choices=("", "noise", "encoder")),
        "variance": Key("floats", [], "rad^2", "noise: sigma^2, one for every joint or one per joint; empty = "
                        f"{PAPER_NOISE_VARIANCE!r} (the paper's)"),
        "counts_per_rev": Key("floats", [], "", "encoder: counts per joint revolution, one for all joints or one "
                              "per joint, > 0; empty = counts_per_degree, or the robot's encoders"),
        "counts_per_degree": Key("floats", [], "", "encoder: counts per joint degree (e.g. the PUMA 560's 173.92, "
                                 "...), one for all or one per joint, > 0"),
        "noise_counts": Key("float", None, "counts", "encoder: standard deviation of the Gaussian part before "
                            "quantisation, in counts (>= 0); absent = the robot's encoders' (puma560: 0.25), else 0"),
    },
    "noise": {
        "variance": _f(PAPER_NOISE_VARIANCE, "rad^2", "measurement-noise variance (eq. 30); the Gaussian sensor "
                       "(alias of [sensor] kind = \"noise\")", low=0),
        "per_joint": Key("floats", [], "rad^2", "arm: one variance per joint instead of `variance` for all; "
                         "empty = `variance` on every joint"),
    },
    "reference": {
        "kind": Key("choice", "paper", doc="paper: (A/2)(1 - cos 2 pi t/P); point_to_point: quintic out and back "
                    "with dwells; csv: samples from a file", choices=("paper", "point_to_point", "csv")),
        "amplitude": _f(1.0, "rad", "paper: A"),
        "period": _f(2.0, "s", "paper: P", above=0),
        "duration": _f(4.0, "s", "paper: length of the trial (a multiple of T)", above=0),
        "distance": _f(1.0, "rad", "point_to_point: size of the move"),
        "move_time": _f(1.0, "s", "point_to_point: duration of each move", above=0),
        "dwell": _f(0.5, "s", "point_to_point: rest before, between and after the moves", low=0),
        "start": _f(0.0, "rad", "point_to_point: rest angle"),
        "amplitudes": Key("floats", [], "rad", "arm (paper, point_to_point): per-joint amplitude A_j (or the move); "
                          "empty = 0.5, 0.4, 0.4, 0.8, 0.6, 1.0 (the first n)"),
        "start_pose": Key("str", "", doc="arm: the named start pose (puma560: qz, qr, qs, qn; two_link: down, "
                          "horizontal, up); empty = qn (puma560), down (two_link)"),
        "file": Key("str", "", doc="csv: path (relative to this file) with columns t, r [, velocity]; "
                                    "t uniformly spaced by T from 0"),
    },
    "approach": {
        "name": Key("str", "", doc="column name in outputs; default: the kind (and estimations)"),
        "kind": Key("str", "conventional", doc="the learner: " + ", ".join(KINDS) + "; none (no learning: the "
                    "feedback and feed-forward alone); or your own ILC update, "
                    "\"package.module:ClassName\" (from sys.path) or \"file.py:ClassName\" (relative to this file), "
                    "built as ClassName(**options, T=, N=, n_joints=, model=) from the table [approach.options]"),
        "injection": Key("choice", "reference", doc="where the ILC input enters", choices=INJECTIONS),
        "estimations": Key("int", APPROACH_DEFAULTS["estimations"], doc="friction: trials of model correction", low=1),
        "basis": Key("choice", "coulomb", doc="friction model: sign(v); sign(v), v; f_c+/f_c-; B-splines over v; "
                     "B-splines over |v| times sign(v) (the Coulomb step built in)",
                     choices=("coulomb", "coulomb_viscous", "asymmetric", "asymmetric_viscous", "bspline",
                              "signed_bspline")),
        "breakpoints": Key("floats", [], "rad/s", "bspline: increasing velocities; signed_bspline: increasing speeds "
                                                  ">= 0; empty = automatic (below)"),
        "v_max": _f(None, "rad/s", "automatic breakpoints up to v_max; absent = 2.0 (bspline), 1.6 (signed_bspline, "
                                   "the paper reference's peak speed)", above=0),
        "n_breakpoints": Key("int", None, doc="automatic breakpoints: how many; absent = 11 (bspline, odd), "
                                               "4 (signed_bspline)", low=2),
        "concentration": _f(5.5, "", "bspline: crowding of automatic breakpoints near v = 0", above=0),
        "v_min": _f(0.1, "rad/s", "signed_bspline: first automatic speed breakpoint (geometric spacing)", above=0),
        "symmetric": Key("bool", True, doc="signed_bspline: one curve for both directions (false: one per direction)"),
        "degree": Key("int", 3, doc="bspline, signed_bspline: spline degree", low=0),
        "V": _f(APPROACH_DEFAULTS["V"], "", "eq. 19 weight on the data fit", low=0),
        "W1": _f(APPROACH_DEFAULTS["W1"], "", "eq. 19 weight on ||theta|| (forgetting)", low=0),
        "W2": _f(APPROACH_DEFAULTS["W2"], "", "eq. 19 weight on ||theta - theta_prev|| (slowness)", low=0),
        "velocity_window": _f(APPROACH_DEFAULTS["velocity_window"], "s", "Savitzky-Golay window of the velocity estimate", above=0),
        "measurement": Key("choice", APPROACH_DEFAULTS["measurement"], doc="friction data: u_p = u_fb - u_I + u_fric (Section 3) "
                           "or u_c = u_fb + u_fric (integral part included: the ablation)", choices=("u_p", "u_c")),
        "W2_scale": _f(None, "", "tracking: W2 of every estimate after the first = W2_scale x trace(Phi'V Phi)/p "
                       "(the first: W2 = 0); use with a large estimations and W2 = 0", low=0),
        "cutoff": Key("cutoff", APPROACH_DEFAULTS["cutoff"], "rad/s", "Q's Butterworth cut-off; \"none\" = Q = 1"),
        "order": Key("int", APPROACH_DEFAULTS["order"], doc="Q's Butterworth order", low=1),
        "gamma": _f(APPROACH_DEFAULTS["gamma"], "", "L = gamma q^delta: learning gain"),
        "delta": Key("int", APPROACH_DEFAULTS["delta"], doc="L = gamma q^delta: lead in samples (< N)", low=0),
        "q": _f(APPROACH_DEFAULTS["q"], "", "norm-optimal error weight Q (eq. 15)", low=0),
        "r1": _f(APPROACH_DEFAULTS["r1"], "", "norm-optimal input weight R1 (eq. 15)", low=0),
        "r2": _f(APPROACH_DEFAULTS["r2"], "", "norm-optimal change weight R2 (eq. 15)", low=0),
        "a_min": _f(None, "rad or N m", "constrained: lower bound of the learned input (absent: -a_max)"),
        "a_max": _f(None, "rad or N m", "constrained: bound of the learned input (alone: +-a_max)"),
        "u_min": _f(None, "N m", "constrained: lower bound of the total plant input (absent: -u_max)"),
        "u_max": _f(None, "N m", "constrained: bound of the total plant input (alone: +-u_max; typically "
                    "plant.u_max)"),
        "du_min": _f(None, "N m/s", "constrained: lower bound of the total input's rate (absent: -du_max)"),
        "du_max": _f(None, "N m/s", "constrained: bound of the total input's rate (alone: +-du_max)"),
        "base_cutoff": _f(None, "rad/s", "constrained: zero-phase low-pass of the measured input before it is the "
                          "prediction's base (absent: as measured)", above=0),
        "alpha": _f(APPROACH_DEFAULTS["alpha"], "", "model-free: probing scale of experiment 3", above=0),
        "beta": _f(None, "", "gradient, model-free: step (absent: 1/sigma_max(T)^2 of the learner's model)",
                   above=0),
    },
    "outputs": {
        "csv": Key("bool", True, doc="error_norms.csv"),
        "summary": Key("bool", True, doc="summary.json"),
        "figures": Key("bool", True, doc="fig3.png, fig4.png, fig5.png, and friction.png when a model is learned"),
        "rerun": Key("bool", True, doc="a Rerun recording (.rrd)"),
        "record": Key("choice", "selected", doc="what the recording keeps of the trajectories: selected = every "
                      "iteration's error norm and the full trajectories of iterations 0, 1, the last and 4 "
                      "log-spaced ones between (a file that opens fast, docs/recordings.md); all = every "
                      "iteration's trajectories", choices=("selected", "all")),
    },
}

# The XL330 servo's experiment file (docs/servo.md "Learning on the twin"; read by `mjilc.servo.experiment`): its
# [plant], [plant.bench], [plant.mujoco], [controller], [noise] and [reference] tables replace the single joint's;
# [experiment], [outputs] and [[approach]] are the tables above. Documented in docs/servo.md (`servo_schema_markdown`).
SERVO_NOISE = (2 * math.pi / 4096) ** 2 / 12  # [rad^2] the encoder's quantisation: 1 count of 4096 per turn
SERVO_SCHEMA: dict[str, dict[str, Key]] = {
    "plant": {
        "robot": Key("choice", "xl330", doc="the Dynamixel XL330 servo of BAM's bench", choices=("xl330",)),
        "kind": Key("choice", "mujoco", doc="the plant, or a list of both: MuJoCo, the scipy reference of the same "
                    "model (`mjilc run --plant` overrides)", choices=("mujoco", "analytic")),
        "params": Key("str", None, doc="the identified parameter file (ours TOML or BAM's JSON), relative to this "
                      "file; required"),
        "temperature": _f(30.0, "deg C", "the winding's temperature for R(T) of a model with r_temp (ours)"),
    },
    "plant.bench": {
        "mass": _f(None, "kg", "the pendulum's mass; required", above=0),
        "length": _f(None, "m", "the mass's distance from the axis; required", above=0),
        "kp": _f(None, "", "the firmware's P gain [register units]; required", above=0),
        "vin": _f(None, "V", "the supply; required", above=0),
    },
    "plant.mujoco": {
        "timestep": _f(2.5e-4, "s", "MuJoCo's substep; must divide controller.T", above=0),
    },
    "controller": {
        "kind": Key("choice", "firmware", doc="the servo's own P loop: u = kp g vin (k_t/R) (goal - y)",
                    choices=("firmware",)),
        "T": _f(0.005, "s", "sample time of the loop and the learner (the logs': 5 ms)", above=0),
    },
    "noise": {
        "variance": _f(SERVO_NOISE, "rad^2", "measurement-noise variance; default the encoder's quantisation "
                       "(2 pi/4096)^2/12", low=0),
    },
    "reference": {
        "kind": Key("choice", "log-goals", doc="the goal positions of servo logs, resampled at T", choices=("log-goals",)),
        "logs": Key("strs", None, doc="BAM log files (.json, .json.gz) relative to this file, one run each; "
                    "required"),
        "duration": _f(None, "s", "the first duration seconds of each log (absent: the whole log)", above=0),
    },
}


def servo_tables(raw: dict[str, Any]) -> dict[str, Any]:
    """The servo experiment file's tables checked against `SERVO_SCHEMA` ([experiment] and [outputs] against
    `SCHEMA`), defaults filled in; [[approach]] is left to the caller. `ConfigError` naming the key."""
    known = ("experiment", "plant", "controller", "noise", "reference", "approach", "outputs")
    for name in raw:
        if name not in known:
            raise ConfigError(f"unknown table [{name}] in an xl330 experiment{suggestion(name, known)}")
    cfg: dict[str, Any] = {name: check_table(name, raw.get(name, {}), SCHEMA[name]) for name in ("experiment", "outputs")}
    plant = raw.get("plant", {})
    if not isinstance(plant, dict):
        raise ConfigError(f"plant must be a table ([plant]), got {show_value(plant)}")
    kind = plant.get("kind", "mujoco")
    kinds = kind if isinstance(kind, list) and kind else [kind]
    kinds = [check_value("plant.kind", SERVO_SCHEMA["plant"]["kind"], k) for k in kinds]
    if len(set(kinds)) != len(kinds):
        raise ConfigError(f"plant.kind = {show_value(kind)} names a plant twice; give each of mujoco, analytic once")
    cfg["plant"] = check_table("plant", {**plant, "kind": kinds[0]}, SERVO_SCHEMA["plant"], nested=("bench", "mujoco"))
    cfg["plant"]["kind"] = kinds if isinstance(kind, list) else kinds[0]
    for name, nested in (("plant.bench", "bench"), ("plant.mujoco", "mujoco")):
        cfg[name] = check_table(name, plant.get(nested, {}), SERVO_SCHEMA[name])
    for name in ("controller", "noise"):
        cfg[name] = check_table(name, raw.get(name, {}), SERVO_SCHEMA[name])
    ref = raw.get("reference", {})
    logs = ref.get("logs") if isinstance(ref, dict) else None
    cfg["reference"] = check_table("reference", {k: v for k, v in ref.items() if k != "logs"} if isinstance(ref, dict)
                              else ref, {k: v for k, v in SERVO_SCHEMA["reference"].items() if k != "logs"})
    if not isinstance(logs, list) or not logs or not all(isinstance(x, str) and x for x in logs):
        raise ConfigError(f"reference.logs = {show_value(logs)} must be a list of one or more log file names (strings), "
                          'e.g. ["../mjilc/data/bam-xl330/processed/2026-01-15_10h29m14.json"]')
    cfg["reference"]["logs"] = list(logs)
    for table, name in (("plant", "params"), *(("plant.bench", k) for k in SERVO_SCHEMA["plant.bench"])):
        if cfg[table][name] is None:
            raise ConfigError(f"{table}.{name} is missing: {SERVO_SCHEMA[table][name].doc.removesuffix('; required')}")
    return cfg


PAPER_APPROACHES: tuple[dict[str, Any], ...] = (
    {"name": "I", "kind": "conventional"},
    {"name": "II-1", "kind": "parametric", "estimations": 1},
    {"name": "II-2", "kind": "parametric", "estimations": 2},
    {"name": "III-1", "kind": "combined", "estimations": 1},
    {"name": "III-2", "kind": "combined", "estimations": 2},
)


FINAL_NOTE = ("**\"final\"** in every output that reports one (the tables `mjilc run`, `mjilc paper` and `mjilc sweep` "
              "print, summary.json, sweep.json): the " + FINAL_DEFINITION + " (`mjilc.analysis.criteria.final_norm`); "
              "a sweep gives its statistics over the seeds of each seed's final.")


def suggestion(word: str, options) -> str:
    options = list(options)
    lowered = {o.lower(): o for o in options}
    close = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
    return f"; did you mean {lowered[close[0]]!r}?" if close else f"; known keys: {', '.join(options)}"


def show_value(value: Any) -> str:
    return repr(value) if not isinstance(value, str) else f'"{value}"'


def check_value(path: str, key: Key, value: Any) -> Any:
    """`value` checked against `key` (type, finiteness, range) and converted; `ConfigError` naming `path`."""
    unit = f" {key.unit}" if key.unit and key.type in ("float", "floats", "cutoff") else ""
    where = f"{path} = {show_value(value)}{unit}"
    if key.type == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false")
        return value
    if key.type == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string (in quotes)")
        return value
    if key.type == "choice":
        if not isinstance(value, str) or value not in key.choices:
            close = difflib.get_close_matches(value, key.choices, n=1, cutoff=0.6) if isinstance(value, str) else []
            hint = f"; did you mean {close[0]!r}?" if close else ""
            named = ", ".join(c for c in key.choices if c) + (', or "" (the default)' if "" in key.choices else "")
            raise ConfigError(f"{where} must be one of {named}{hint}")
        return value
    if key.type == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer")
        if key.low is not None and value < key.low:
            raise ConfigError(f"{where} is out of range: must be >= {key.low:g}")
        return value
    if key.type == "cutoff":
        if value == "none":
            return None
        if isinstance(value, str):
            raise ConfigError(f'{where} must be a number [rad/s] or "none" (Q = 1)')
    if key.type in ("float", "cutoff"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where} must be finite")
        if key.low is not None and value < key.low:
            raise ConfigError(f"{where} is out of range: must be >= {key.low:g}")
        if key.above is not None and value <= key.above:
            raise ConfigError(f"{where} is out of range: must be > {key.above:g}")
        if key.type == "cutoff" and value <= 0:
            raise ConfigError(f'{where} is out of range: must be > 0, or "none" for Q = 1')
        return value
    if key.type == "floats":
        if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise ConfigError(f"{where} must be a list of numbers")
        vals = [float(v) for v in value]
        if not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"{where} must contain finite numbers only")
        if vals and key.length is not None and len(vals) != key.length:
            raise ConfigError(f"{where} must have {key.length} numbers (or be empty for the default)")
        return vals
    raise AssertionError(key.type)


def check_table(path: str, raw: Any, schema: dict[str, Key], nested: tuple[str, ...] = ()) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise ConfigError(f"{path} must be a table ([{path}]), got {show_value(raw)}")
    out: dict[str, Any] = {}
    for name, value in raw.items():
        if name in nested:
            continue
        if name not in schema:
            raise ConfigError(f"unknown key {path}.{name}{suggestion(name, list(schema) + list(nested))}")
        out[name] = check_value(f"{path}.{name}", schema[name], value)
    for name, key in schema.items():
        out.setdefault(name, key.default)
    return out


def schema_markdown(schema: dict[str, dict[str, Key]] | None = None) -> str:
    """The schema as Markdown tables (generated into the README; `SERVO_SCHEMA`'s into docs/servo.md)."""
    lines = []
    for table, keys in (SCHEMA if schema is None else schema).items():
        head = "[[approach]] (one table per approach; default: the paper's five, I … III-2)" if table == "approach" \
            else f"[{table}]"
        lines += [f"**{head}**", "", "| key | type | default | unit | meaning |", "|---|---|---|---|---|"]
        for name, k in keys.items():
            typ = {"choice": " \\| ".join(k.choices), "floats": "list of numbers", "cutoff": "number or \"none\"",
                   "strs": "list of strings"}.get(
                k.type, k.type)
            default = "(absent)" if k.default is None else ("\"\"" if k.default == "" else
                                                             ("true" if k.default is True else
                                                              "false" if k.default is False else
                                                              f"{k.default!r}".replace("'", '"')))
            lines.append(f"| `{name}` | {typ} | {default} | {k.unit} | {k.doc} |")
        lines.append("")
    if schema is None:
        lines += [FINAL_NOTE, ""]
    return "\n".join(lines)



def check_approach_names(names: list[str]) -> None:
    """Refuse (ConfigError, one line) approach names that repeat or that the outputs cannot carry: "iteration" is
    error_norms.csv's first column, ',' would split its header and '/' a recording's entity path."""
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"approach names must be unique; {dup[0]!r} appears {names.count(dup[0])} times "
                          "(set approach.name)")
    for n in names:
        if n == "iteration" or "," in n or "/" in n:
            raise ConfigError(f"approach name {n!r} cannot be 'iteration' or contain ',' or '/'")


__all__ = ["APPROACH_DEFAULTS", "FINAL_NOTE", "Key", "PAPER_APPROACHES", "SCHEMA", "SERVO_NOISE", "SERVO_SCHEMA", "check_approach_names",
           "check_table", "check_value", "schema_markdown", "show_value", "suggestion",
           "servo_tables"]
