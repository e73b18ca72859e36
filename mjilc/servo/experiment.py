"""`mjilc run` on the XL330 servo's twin (docs/servo.md "Learning on the twin"): the experiment file's servo tables
(`mjilc.io.schema.SERVO_SCHEMA`) into an `mjilc.io.config.Experiment`, and the run once per log reference.

`mjilc.io.config.build` hands a servo file here (`is_servo`, `servo_experiment`); the runner asks the experiment's
`ServoSetup` for the plant (`ServoSetup.plant`), for what a servo summary adds (`approach_extras`,
`summary_extras`) and, for a file of several logs, to run each log into a folder of its own (`ServoSetup.run`).
This module does not import the config or the runner (they import it): what it needs of them is passed in.

The Experiment's fields for the servo (the split of `mjilc.servo.twin`, signals in N m):

* controller: `ControllerParams(kp=K, kd=0, T)`, K = kp g vin k_t / R(T) [N m/rad], feed-forward none;
* plant: `mjilc.servo.twin.drive_servo(kind, ...)` (the drive's current window and PWM limit, the motor, the
  pendulum's gravity, the identified friction budget);
* joint and learner's model: the servo's linear part seen from u, J = m l^2 + armature [kg m^2],
  f_c = f_b [N m] (the friction budget at zero load), f_v = f_v + k_t^2 / R [N m s/rad] (the viscous friction
  and the back-EMF) -- what the convergence guard and a model-based learner use (no gravity, no clip);
* the "true friction" of figures and recordings: that f_c sign(v) + f_v v.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..learning.approach import LearningContext
from ..control.feedforward import NoFeedForward
from ..errors import ConfigError
from ..model.friction import Coulomb
from ..io.outputs import check_name, prepare_output_dir, write_json
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..control.reference import Reference, from_samples
from ..io.schema import PAPER_APPROACHES, check_approach_names, servo_tables
from ..model.robot import single_joint
from ..model.sensors import GaussianNoise
from .logs import read_log, resample
from .model import FB, FV, KT, R_, Bench, ServoParams, at_temperature, read_params
from .twin import drive_servo, duty_limited_share, firmware_gain, loop_gain, torque_per_volt

SERVO_PLANT_KEYS = frozenset({"params", "bench", "temperature"})  # keys of [plant] only a servo file has
MAX_SUBSTEPS = 10_000  # MuJoCo substeps per sample (as mjilc.io.config's bound for the joint)


def is_servo(raw: dict[str, Any]) -> bool:
    """True when a parsed experiment file is a servo file: plant.robot = "xl330", or a servo-only [plant] key (so
    a misspelt robot still gets the servo's message)."""
    plant = raw.get("plant")
    return isinstance(plant, dict) and (plant.get("robot") == "xl330" or bool(SERVO_PLANT_KEYS & set(plant)))


@dataclass(frozen=True)
class LogReference:
    """One log's goals as a reference: `name` the run's folder (the trajectory, with the log's stem when two logs
    share one), `log` the path as the file gives it, `reference` the goals [rad] at T."""

    name: str
    log: str
    reference: Reference

    def __post_init__(self) -> None:
        check_name(self.name, "reference.logs")
        if not isinstance(self.reference, Reference):
            raise ConfigError(f"LogReference.reference must be a Reference, got {type(self.reference).__name__}")


@dataclass(frozen=True)
class ServoSetup:
    """The servo's side of an `Experiment`: the identified model, the bench, the plant settings, the log
    references (one run each). `part`: this setup is one log's run inside a file of several."""

    params: ServoParams
    params_file: str
    bench: Bench
    temperature: float  # [deg C] R(T) of a model with r_temp
    timestep: float  # [s] MuJoCo's substep
    kinds: tuple[str, ...]
    references: tuple[LogReference, ...]
    part: bool = False
    joint: JointParams = field(init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.params, ServoParams) or not isinstance(self.bench, Bench):
            raise ConfigError("ServoSetup needs a ServoParams and a Bench")
        if not (isinstance(self.temperature, float) and math.isfinite(self.temperature)):
            raise ConfigError(f"plant.temperature = {self.temperature!r} deg C must be a finite number")
        if not self.kinds or any(k not in ("mujoco", "analytic") for k in self.kinds):
            raise ConfigError(f"plant.kind = {list(self.kinds)!r} must be mujoco, analytic or a list of both")
        if not self.references:
            raise ConfigError("reference.logs must name at least one log")
        c = at_temperature(self.params, self.temperature).coefficients()
        joint = JointParams(J=self.bench.inertia(self.params.armature), fc=float(c[FB]),
                            fv=float(c[FV] + c[KT] ** 2 / c[R_]))
        object.__setattr__(self, "joint", joint)

    @property
    def gain(self) -> float:
        """K = kp g vin k_t / R(T) [N m/rad] (`mjilc.servo.twin.firmware_gain`)."""
        return firmware_gain(self.params, self.bench, self.temperature)

    def plant(self, kind: str) -> Any:
        """A fresh servo plant of `kind` ("mujoco" | "analytic")."""
        return drive_servo(kind, self.params, self.bench, timestep=self.timestep, temperature=self.temperature)

    def approach_extras(self, res: Any) -> dict[str, Any]:
        """What a servo approach's summary adds: per trial the share of samples at the duty limit
        (`duty_limited_share`) and the RMS of r - x [rad]."""
        eps = res.episodes
        share = [duty_limited_share(ep.u, ep.velocity, self.params, self.bench, self.temperature) for ep in eps]
        rms = [float(np.sqrt(np.mean((ep.r - ep.x) ** 2))) for ep in eps]
        return {"duty_limited_share": share, "rms_error": rms,
                "rms_error_definition": "sqrt(mean((r - x_k)^2)) [rad] per trial"}

    def describe(self) -> dict[str, Any]:
        """The servo's settings for the summary (JSON)."""
        return {"robot": "xl330", "params_file": self.params_file, "model": self.params.model,
                "params": self.params.values(), "bench": {"mass": self.bench.mass, "length": self.bench.length,
                                                          "kp": self.bench.kp, "vin": self.bench.vin},
                "temperature": self.temperature, "loop_gain_V_per_rad": loop_gain(self.bench),
                "torque_per_volt": torque_per_volt(self.params, self.temperature),
                "firmware_gain_N_m_per_rad": self.gain,
                "input": "u [N m] = (k_t/R) V_c, the stall torque of the commanded voltage (docs/servo.md)",
                "references": [{"name": r.name, "log": r.log, "samples": r.reference.N} for r in self.references]}

    def summary_extras(self) -> dict[str, Any]:
        """What a servo run's summary.json says instead of the joint's plant description."""
        from mujoco import __version__ as mujoco_version

        return {"servo": self.describe(),
                "plant_friction": {**Coulomb(fc=self.joint.fc, fv=self.joint.fv).describe(),
                                   "meaning": "the servo's friction budget at zero load (f_b) and its viscous "
                                              "friction plus the back-EMF (f_v + k_t^2/R), as u sees them"},
                "plant_settings": {"mujoco": {"version": mujoco_version, "timestep": self.timestep,
                                              "integrator": "implicitfast",
                                              "mjcf": "built by mjilc.servo.plants.servo_spec"}}}

    def part_of(self, exp: Any, i: int) -> Any:
        """The experiment `exp` restricted to log reference i (its own name, reference and config)."""
        lr = self.references[i]
        config = {k: dict(v) if isinstance(v, dict) else [dict(a) for a in v] for k, v in exp.config.items()}
        config["reference"]["logs"] = [lr.log]
        config["experiment"]["name"] = f"{exp.name}-{lr.name}"
        return replace(exp, name=f"{exp.name}-{lr.name}", reference=lr.reference, config=config,
                       servo=replace(self, references=(lr,), part=True))

    def run(self, run: Callable[..., dict[str, Any]], exp: Any, out: str | Path, *, force: bool = False,
            plants: tuple[str, ...] | None = None, guard: Any = None, **options: Any) -> dict[str, Any]:
        """Run `exp` (whose `servo` is this setup) with `run` (`mjilc.experiments.runner.run_experiment`) on each
        plant of `plants` (default: the file's plant.kind): one log into `out` itself; several logs each into
        `out/<name>/` (the usual outputs of `mjilc run`), then `out/summary.json` over them, its "results" keyed
        plant -> "<approach> <name>". Stops at the first run that does not complete (its status is the whole's)."""
        plants = tuple(plants or self.kinds)
        if len(self.references) == 1:
            return run(self.part_of(exp, 0), out, force=force, plants=plants, guard=guard, **options)
        folder = prepare_output_dir(out, force=force)
        parts: dict[str, dict[str, Any]] = {}
        for i, lr in enumerate(self.references):  # the folder was checked: a sub-folder is ours to rewrite
            parts[lr.name] = run(self.part_of(exp, i), folder / lr.name, force=True, plants=plants,
                                 guard=guard if i == 0 else None, **options)
            if parts[lr.name]["status"] != "completed":
                break
        summary = combined_summary(exp, parts, plants)
        if exp.outputs["summary"]:
            write_json(folder / "summary.json", summary)
        return summary


def combined_summary(exp: Any, parts: dict[str, dict[str, Any]], plants: tuple[str, ...]) -> dict[str, Any]:
    """out/summary.json of a run over several logs: each log's run summary under "runs", the results side by
    side (plant -> "<approach> <log name>" -> that run's approach summary), the worst plant agreement."""
    last = list(parts.values())[-1]
    status = last["status"]
    name = list(parts)[-1]
    message = last["message"] if status == "completed" else f"{name}: {last['message']}"
    if status == "completed" and len(parts) < len(exp.servo.references):
        status, message = "failed", f"{name}: stopped"
    results: dict[str, dict[str, Any]] = {p: {} for p in plants}
    for ref, s in parts.items():
        for p, res in s["results"].items():
            for approach, a in res.items():
                results[p][f"{approach} {ref}"] = a
    summary: dict[str, Any] = {
        "status": status, "message": message if status != "completed" else
        f"{exp.iterations} iterations on {', '.join(plants)}, {len(parts)} logs",
        "iterations_done": min(s["iterations_done"] for s in parts.values()),
        "iterations_requested": exp.iterations, "plants": list(plants),
        "outputs": {"written": [f"{ref}/{f}" for ref, s in parts.items() for f in s["outputs"]["written"]] +
                    (["summary.json"] if exp.outputs["summary"] else []),
                    "missing": [f"{ref}/{f}" for ref, s in parts.items() for f in s["outputs"]["missing"]]},
        "config": exp.config, "results": results, "runs": parts,
        "servo": exp.servo.describe(),
        "wall_time_s": {"total": sum(s["wall_time_s"]["total"] for s in parts.values()),
                        **{ref: s["wall_time_s"]["total"] for ref, s in parts.items()}},
    }
    agreements = [s["plant_agreement"] for s in parts.values() if "plant_agreement" in s]
    if agreements:
        summary["plant_agreement"] = max(agreements, key=lambda a: a["max_relative_difference"])
    return summary


def _relative(base: Path | None, name: str) -> Path:
    p = Path(name).expanduser()
    return p if p.is_absolute() or base is None else base / p


def log_reference(base: Path | None, name: str, T: float, duration: float | None, where: str) -> tuple[Any, Reference]:
    """(the log, its goals [rad] resampled at T as a Reference, the first `duration` seconds); `ConfigError`
    naming `where` for a file that is not a servo log, a duration past the log's end or not a whole number of T,
    and a log that turns the torque off inside it (the twin runs the torque on)."""
    try:
        log = resample(read_log(_relative(base, name)), T)
    except ConfigError as exc:
        raise ConfigError(f"{where} = \"{name}\": {exc}") from None
    goal = np.asarray(log.goal, dtype=float)
    n = goal.size
    if duration is not None:
        n = round(duration / T)
        if abs(n * T - duration) > 1e-9 * max(1.0, duration) or n < 2:
            raise ConfigError(f"reference.duration = {duration!r} s is not a whole number (>= 2) of controller.T = "
                              f"{T!r} s; use e.g. {max(2, n) * T:.6g}")
        if n > goal.size:
            raise ConfigError(f"reference.duration = {duration!r} s is longer than {where} = \"{name}\" "
                              f"({goal.size * T:.6g} s at T = {T!r} s); shorten it or remove it")
    off = np.flatnonzero(~np.asarray(log.torque_enable[:n], dtype=bool))
    if off.size:
        raise ConfigError(f"{where} = \"{name}\" turns the torque off at t = {off[0] * T:.6g} s; the twin runs "
                          f"with the torque on: give reference.duration <= {off[0] * T:.6g} s or another log")
    return log, from_samples(goal[:n], T, name=f"{log.trajectory} ({log.name})")


def servo_experiment(raw: dict[str, Any], *, base: Path | None, approach: Callable[..., tuple[Any, dict]],
                     experiment: Callable[..., Any]) -> Any:
    """The `Experiment` of a servo file (a parsed TOML dict; paths relative to `base`). `approach`: the config's
    [[approach]] reader, (path, table, N, T, base, LearningContext) -> (Approach, resolved table); `experiment`:
    the Experiment class. Every bad value is one `ConfigError` naming the key, before anything runs."""
    cfg = servo_tables(raw)
    check_name(cfg["experiment"]["name"], "experiment.name")
    pl, b = cfg["plant"], cfg["plant.bench"]
    try:
        params = read_params(_relative(base, pl["params"]))
    except ConfigError as exc:
        raise ConfigError(f"plant.params = \"{pl['params']}\": {exc}") from None
    bench = Bench(mass=b["mass"], length=b["length"], kp=b["kp"], vin=b["vin"])
    T, ts = cfg["controller"]["T"], cfg["plant.mujoco"]["timestep"]
    substeps = round(T / ts)
    if abs(substeps * ts - T) > 1e-9 * T or substeps < 1:
        raise ConfigError(f"plant.mujoco.timestep = {ts!r} s does not divide controller.T = {T!r} s; choose T/n, "
                          f"e.g. {T / max(1, substeps):.6g}")
    if substeps > MAX_SUBSTEPS:
        raise ConfigError(f"plant.mujoco.timestep = {ts!r} s is {substeps} substeps per sample, above the bound of "
                          f"{MAX_SUBSTEPS}; choose a timestep >= T/{MAX_SUBSTEPS}")
    kinds = tuple(pl["kind"]) if isinstance(pl["kind"], list) else (pl["kind"],)
    loaded = [log_reference(base, name, T, cfg["reference"]["duration"], f"reference.logs[{i}]")
              for i, name in enumerate(cfg["reference"]["logs"])]
    trajectories = [log.trajectory for log, _ in loaded]
    refs = []
    for (log, ref), name in zip(loaded, cfg["reference"]["logs"]):
        folder = log.trajectory if trajectories.count(log.trajectory) == 1 else f"{log.trajectory}_{Path(name).stem}"
        if folder in [r.name for r in refs]:
            raise ConfigError(f"reference.logs names {name!r} twice; give each log once")
        refs.append(LogReference(folder, name, ref))
    setup = ServoSetup(params=params, params_file=pl["params"], bench=bench, temperature=float(pl["temperature"]),
                       timestep=ts, kinds=kinds, references=tuple(refs))
    controller = ControllerParams(kp=setup.gain, kd=0.0, T=T)
    first = refs[0].reference
    context = LearningContext(T=T, N=first.N, n_joints=1, model=setup.joint, controller=controller,
                              injection="reference", start=first.r[0], reference=first)
    approaches_raw = raw.get("approach", list(PAPER_APPROACHES))
    if not isinstance(approaches_raw, list) or not approaches_raw:
        raise ConfigError("approach must be one or more [[approach]] tables")
    approaches, resolved = [], []
    for i, a_raw in enumerate(approaches_raw):
        ap, entry = approach(f"approach[{i}]", a_raw, first.N, T, base, context)
        if ap.injection != "reference":
            raise ConfigError(f"approach[{i}].injection = \"{ap.injection}\": the servo's firmware takes a goal "
                              "position, so its ILC injects at the reference; remove the key")
        approaches.append(ap)
        resolved.append(entry)
    check_approach_names([a.name for a in approaches])
    variance = cfg["noise"]["variance"]
    config = {"experiment": cfg["experiment"], "plant": {**pl, "bench": dict(b)}, "plant.mujoco": cfg["plant.mujoco"],
              "controller": cfg["controller"], "noise": cfg["noise"], "reference": cfg["reference"],
              "approach": resolved, "outputs": cfg["outputs"]}
    from ..plants.mujoco import MujocoSettings

    return experiment(
        name=cfg["experiment"]["name"], iterations=cfg["experiment"]["iterations"], seed=cfg["experiment"]["seed"],
        plant_kind=kinds[0], robot=single_joint(setup.joint.J, Coulomb(fc=setup.joint.fc, fv=setup.joint.fv)),
        mujoco=MujocoSettings(timestep=ts), mjcf=None, controller=controller, noise_variance=variance,
        reference=first, approaches=tuple(approaches), outputs=dict(cfg["outputs"]), config=config,
        sensor=GaussianNoise(variance), model=setup.joint, feedforward=NoFeedForward, servo=setup)


__all__ = ["LogReference", "MAX_SUBSTEPS", "SERVO_PLANT_KEYS", "ServoSetup", "combined_summary", "is_servo",
           "log_reference", "servo_experiment"]
