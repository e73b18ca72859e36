"""BAM 1.0.2's model of a Dynamixel XL330 in voltage (PWM) position mode, driving a pendulum (docs/servo.md
"The model"). Units: angles [rad], velocities [rad/s], torques [N m], voltages [V], currents [A].

Firmware (the servo's own P loop; the input of the plant is its goal position):

    duty = clip((goal - q) * kp * g, d_c - d_s, d_c + d_s), then clip(duty, -1, 1)
    g   = (4096 / 2 pi) / (256 * 885)     counts per rad / (BAM's measured KP divisor * the PWM limit)
    d_c = k_t v / vin,   d_s = R * 1.75 A / vin     (1.0.2's current-limit window: |i| <= 1.75 A when reachable)
    V   = vin * duty                                  (vin: the log header's supply voltage)

Motor and load:

    tau_m = k_t (V - k_t v) / R   with the torque on, 0 with it off (the windings open: no back-EMF braking)
    tau_e = -m * 9.80665 * l * sin(q + q_offset)      (gravity of the pendulum; q_offset: the bench's zero error)
    I     = m l^2 + armature

Friction budget tau_f (the largest torque friction can give; `friction_budget`), with the Stribeck weight
s = exp(-|v / dtheta_stribeck|^alpha) and a viscous part f_v |v| added by the integrators:

    M1  f_b                                      M2  f_b + s f_s
    M3  f_b + l_b |tau_e - tau_m|                M4  M2 + (l_b + s l_s) |tau_e - tau_m|
    M5  f_b + s f_s + |l_e tau_e - l_m tau_m| + s |l_es tau_e - l_ms tau_m|
    M6  M5 + s [sign tau_e != sign tau_m] ( q_e tau_e^2 if |tau_e| < |tau_m|;  q_m tau_m^2 if |tau_e| > |tau_m| )

M6's quadratic term is written as 1.0.2's `model.py` computes it: it acts only when the motor and the load push
against each other, and the coefficient named `load_friction_external_quad` (q_e) multiplies tau_e^2 on the
motor-driven side, `load_friction_motor_quad` (q_m) tau_m^2 on the load-driven side.

All six are one formula over a coefficient vector (`ServoParams.coefficients`, layout `COEFFICIENTS`): M3/M4's
l_b |tau_e - tau_m| is |l_b tau_e - l_b tau_m|, absent terms are 0. So one batch of parameter sets may mix models.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import ConfigError

# XL330 firmware constants as BAM 1.0.2 uses them (bam/dynamixel/actuator.py of its wheel)
ENCODER_COUNTS = 4096  # counts per revolution
KP_DIVISOR = 256  # BAM's measured divisor of the KP register (the e-Manual says 128)
PWM_LIMIT = 885  # the default PWM limit register
ERROR_GAIN = (ENCODER_COUNTS / (2 * math.pi)) / (KP_DIVISOR * PWM_LIMIT)  # duty per (rad * kp unit)
MAX_CURRENT = 1.75  # [A] 1.0.2's firmware current-limit window
MAX_DUTY = 1.0  # the physical PWM limit, as a duty cycle
GRAVITY = 9.80665  # [m/s^2] BAM's pendulum (bam/testbench.py)
VELOCITY_LIMIT = 100.0  # [rad/s] 1.0.2's simulator clips the speed to this after every step

ModelName = Literal["m1", "m2", "m3", "m4", "m5", "m6", "ours"]
MODELS: tuple[str, ...] = ("m1", "m2", "m3", "m4", "m5", "m6")  # BAM's six
ALL_MODELS: tuple[str, ...] = MODELS + ("ours",)  # and ours (docs/servo.md "Ours")
TITLES = {"m1": "Coulomb-viscous", "m2": "Stribeck", "m3": "load-dependent", "m4": "Stribeck load-dependent",
          "m5": "directional load", "m6": "directional load + quadratic",
          "ours": "load-dependent + temperature-dependent R"}

_MOTOR = ("kt", "R", "armature", "q_offset", "friction_base", "friction_viscous")
_STRIBECK = ("friction_stribeck", "dtheta_stribeck", "alpha")
MODEL_PARAMETERS: dict[str, tuple[str, ...]] = {
    "m1": _MOTOR,
    "m2": _MOTOR + _STRIBECK,
    "m3": _MOTOR + ("load_friction_base",),
    "m4": _MOTOR + _STRIBECK + ("load_friction_base", "load_friction_stribeck"),
    "m5": _MOTOR + _STRIBECK + ("load_friction_motor", "load_friction_external", "load_friction_motor_stribeck",
                                "load_friction_external_stribeck"),
    "m6": _MOTOR + _STRIBECK + ("load_friction_motor", "load_friction_external", "load_friction_motor_stribeck",
                                "load_friction_external_stribeck", "load_friction_motor_quad",
                                "load_friction_external_quad"),
    # ours (docs/servo.md "Ours"): M3's load-dependent friction and a winding resistance that rises with the
    # logged temperature, R (1 + r_temp (T - T_REF)); the current window stays BAM's 1.75 A
    "ours": _MOTOR + ("load_friction_base", "r_temp"),
}
UNITS = {
    "kt": "N m/A", "R": "ohm", "armature": "kg m^2", "q_offset": "rad", "friction_base": "N m",
    "friction_viscous": "N m s/rad", "friction_stribeck": "N m", "dtheta_stribeck": "rad/s", "alpha": "1",
    "load_friction_base": "1", "load_friction_stribeck": "1", "load_friction_motor": "1",
    "load_friction_external": "1", "load_friction_motor_stribeck": "1", "load_friction_external_stribeck": "1",
    "load_friction_motor_quad": "1/(N m)", "load_friction_external_quad": "1/(N m)", "max_current": "A",
    "r_temp": "1/K",
}

# the coefficient vector every integrator reads (index -> meaning in the module docstring's formula)
# (i_max: the firmware's current-limit window [A], MAX_CURRENT for BAM's six models; r_temp: the winding
# resistance's temperature coefficient [1/K], R(T) = R (1 + r_temp (T - T_REF)), 0 for BAM's six models)
COEFFICIENTS = ("kt", "R", "armature", "q_offset", "f_b", "f_v", "f_s", "l_e", "l_m", "l_es", "l_ms", "q_e", "q_m",
                "v_s", "alpha", "i_max", "r_temp")
KT, R_, ARMATURE, Q_OFFSET, FB, FV, FS, LE, LM, LES, LMS, QE, QM, VS, ALPHA, IMAX, RTEMP = range(len(COEFFICIENTS))
T_REF = 30.0  # [deg C] the temperature at which R is stated when r_temp != 0 (the logs span 27-40 deg C)


@dataclass(frozen=True)
class ServoParams:
    """One parameter set of BAM's XL330 model `model` (M1-M6); the parameters a model does not have are None.

    Units in `UNITS`; the meaning of each in the module docstring. Validated: kt, R > 0; armature and every
    friction coefficient >= 0; dtheta_stribeck, alpha > 0; all finite; exactly the model's parameters set.
    """

    model: ModelName
    kt: float
    R: float
    armature: float
    q_offset: float
    friction_base: float
    friction_viscous: float
    friction_stribeck: float | None = None
    dtheta_stribeck: float | None = None
    alpha: float | None = None
    load_friction_base: float | None = None
    load_friction_stribeck: float | None = None
    load_friction_motor: float | None = None
    load_friction_external: float | None = None
    load_friction_motor_stribeck: float | None = None
    load_friction_external_stribeck: float | None = None
    load_friction_motor_quad: float | None = None
    load_friction_external_quad: float | None = None
    max_current: float | None = None
    r_temp: float | None = None
    source: str = "<params>"

    def __post_init__(self) -> None:
        src = self.source
        if self.model not in ALL_MODELS:
            raise ConfigError(f"{src}: model must be one of {', '.join(ALL_MODELS)}, got {self.model!r}")
        wanted = MODEL_PARAMETERS[self.model]
        for name in UNITS:
            value = getattr(self, name)
            if name not in wanted:
                if value is not None:
                    owners = ", ".join(m for m in ALL_MODELS if name in MODEL_PARAMETERS[m])
                    raise ConfigError(f"{src}: {name} is not a parameter of {self.model} (it is of {owners}); "
                                      "remove it or change the model")
                continue
            if value is None:
                raise ConfigError(f"{src}: {self.model} needs {name} [{UNITS[name]}]; it is missing")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ConfigError(f"{src}: {name} must be a number [{UNITS[name]}], got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(f"{src}: {name} must be finite, got {value!r} {UNITS[name]}")
            if name in ("kt", "R", "dtheta_stribeck", "alpha", "max_current") and not value > 0:
                raise ConfigError(f"{src}: {name} must be > 0, got {value!r} {UNITS[name]}")
            if name not in ("q_offset", "r_temp") and value < 0:
                raise ConfigError(f"{src}: {name} must be >= 0, got {value!r} {UNITS[name]}")
            object.__setattr__(self, name, value)

    def values(self) -> dict[str, float]:
        """The model's parameters, in BAM's order, name -> value (units in `UNITS`)."""
        return {name: getattr(self, name) for name in MODEL_PARAMETERS[self.model]}

    def with_values(self, **changes: float) -> ServoParams:
        """A copy with some values changed (validated again)."""
        return ServoParams(model=self.model, **{**self.values(), **changes}, source=self.source)

    def coefficients(self) -> np.ndarray:
        """The coefficient vector (`COEFFICIENTS`) of the unified friction budget and the current limit, shape
        (17,)."""
        c = np.zeros(len(COEFFICIENTS))
        c[[KT, R_, ARMATURE, Q_OFFSET, FB, FV]] = [self.kt, self.R, self.armature, self.q_offset,
                                                    self.friction_base, self.friction_viscous]
        c[VS], c[ALPHA] = 1.0, 1.0  # harmless when every Stribeck-weighted coefficient is 0
        c[IMAX] = MAX_CURRENT if self.max_current is None else self.max_current
        c[RTEMP] = 0.0 if self.r_temp is None else self.r_temp
        if self.friction_stribeck is not None:
            c[FS], c[VS], c[ALPHA] = self.friction_stribeck, self.dtheta_stribeck, self.alpha
        if self.load_friction_base is not None:  # M3/M4: l_b |tau_e - tau_m| = |l_b tau_e - l_b tau_m|
            c[LE] = c[LM] = self.load_friction_base
            if self.load_friction_stribeck is not None:
                c[LES] = c[LMS] = self.load_friction_stribeck
        if self.load_friction_motor is not None:
            c[LE], c[LM] = self.load_friction_external, self.load_friction_motor
            c[LES], c[LMS] = self.load_friction_external_stribeck, self.load_friction_motor_stribeck
        if self.load_friction_motor_quad is not None:
            c[QE], c[QM] = self.load_friction_external_quad, self.load_friction_motor_quad
        return c


@dataclass(frozen=True)
class Bench:
    """The pendulum bench and the firmware settings of one log (its header).

    mass [kg] at length [m] from the axis; kp: the firmware's P gain [register units]; vin: supply [V]."""

    mass: float
    length: float
    kp: float
    vin: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"bench {f.name} must be a finite number, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if not (self.mass > 0 and self.length > 0 and self.vin > 0 and self.kp >= 0):
            raise ConfigError(f"bench needs mass, length, vin > 0 and kp >= 0, got mass={self.mass!r} kg, "
                              f"length={self.length!r} m, vin={self.vin!r} V, kp={self.kp!r}")

    @classmethod
    def of(cls, log: Any) -> Bench:
        """The bench of a `ServoLog`."""
        return cls(mass=log.mass, length=log.length, kp=log.kp, vin=log.vin)

    def inertia(self, armature: float) -> float:
        """I = m l^2 + armature [kg m^2]."""
        return self.mass * self.length**2 + armature


# ---- the model's pieces, elementwise over numpy arrays (broadcasting) ------------------------------------------

def firmware_duty(goal: Any, q: Any, v: Any, kp: Any, vin: Any, kt: Any, R: Any, i_max: Any = MAX_CURRENT) -> Any:
    """The firmware's duty cycle in [-1, 1] (module docstring), from the goal and the measured q, v; i_max [A] the
    current-limit window (1.75 A in BAM's models, fitted in ours)."""
    duty = (goal - q) * kp * ERROR_GAIN
    center = kt * v / vin
    span = R * i_max / vin
    return np.clip(np.clip(duty, center - span, center + span), -MAX_DUTY, MAX_DUTY)


def motor_torque(volts: Any, v: Any, kt: Any, R: Any, enable: Any = True) -> Any:
    """tau_m = k_t V / R - k_t^2 v / R with the torque on, 0 with it off [N m]."""
    return (kt * volts / R - kt**2 * v / R) * enable


def gravity_torque(q: Any, q_offset: Any, mass: Any, length: Any) -> Any:
    """tau_e = -m g l sin(q + q_offset) [N m]."""
    return mass * -GRAVITY * length * np.sin(q + q_offset)


def friction_budget(c: np.ndarray, tau_m: Any, tau_e: Any, v: Any) -> Any:
    """The static part of the friction budget tau_f [N m] (without f_v |v|) for coefficient vectors `c`
    (`COEFFICIENTS` on the last axis, broadcast against the torques)."""
    c = np.asarray(c)
    s = np.exp(-(np.abs(v / c[..., VS]) ** c[..., ALPHA]))
    budget = c[..., FB] + np.abs(tau_e * c[..., LE] - tau_m * c[..., LM])
    budget = budget + s * c[..., FS]
    budget = budget + np.abs(tau_e * c[..., LES] - tau_m * c[..., LMS]) * s
    abs_e, abs_m = np.abs(tau_e), np.abs(tau_m)
    quad = (abs_e < abs_m) * (c[..., QE] * abs_e**2) + (abs_e > abs_m) * (c[..., QM] * abs_m**2)
    return budget + s * quad * (np.sign(tau_e) != np.sign(tau_m))


def at_temperature(params: ServoParams, temperature: float) -> ServoParams:
    """`params` with R = R (1 + r_temp (temperature - T_REF)) and r_temp = 0: the model at one temperature
    [deg C] (unchanged for a model without r_temp). The bam engine reads each sample's logged temperature; the
    plants (MuJoCo, reference) run at one temperature through this."""
    if params.r_temp is None or params.r_temp == 0:
        return params
    R = params.R * (1.0 + params.r_temp * (temperature - T_REF))
    if not R > 0:
        raise ConfigError(f"{params.source}: R({temperature!r} deg C) = {R!r} ohm is not > 0")
    return params.with_values(R=R, r_temp=0.0)


# ---- parameter files ----------------------------------------------------------------------------------------

def params_from_mapping(data: Any, source: str) -> ServoParams:
    """`ServoParams` from BAM's JSON dict (`model`, `actuator`, values) or our TOML's `values` plus `model`."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a parameter file must hold a table/object, got {type(data).__name__}")
    model = data.get("model")
    if model not in ALL_MODELS:
        raise ConfigError(f"{source}: model must be one of {', '.join(ALL_MODELS)}, got {model!r}")
    actuator = data.get("actuator", "xl330")
    if actuator != "xl330":
        raise ConfigError(f"{source}: actuator {actuator!r} is not modelled; only BAM's 'xl330' is")
    values = {k: v for k, v in data.items() if k not in ("model", "actuator")}
    unknown = sorted(set(values) - set(UNITS))
    if unknown:
        raise ConfigError(f"{source}: unknown parameter {unknown[0]!r}; {model} has {', '.join(MODEL_PARAMETERS[model])}")
    missing = [k for k in MODEL_PARAMETERS[model] if k not in values]
    if missing:
        raise ConfigError(f"{source}: {model} needs {missing[0]} [{UNITS[missing[0]]}]; it is missing")
    return ServoParams(model=model, source=source, **values)


def read_params(path: str | os.PathLike) -> ServoParams:
    """Read a parameter file: BAM's JSON (e.g. `bam-params/m1.json`) or our TOML (docs/servo.md "Parameter
    files"), told apart by content (a JSON object starts with '{')."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such parameter file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read the parameter file: {exc}") from None
    if text.lstrip().startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{p}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
        return params_from_mapping(data, str(p))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: neither a BAM JSON object nor valid TOML ({exc})") from None
    unknown = sorted(set(data) - {"model", "actuator", "values", "fit"})
    if unknown:
        raise ConfigError(f"{p}: unknown key {unknown[0]!r}; a parameter TOML has model, actuator, [values] and "
                          "an optional [fit]")
    if not isinstance(data.get("values"), dict):
        raise ConfigError(f"{p}: the [values] table is missing (name = value in the units of docs/servo.md)")
    return params_from_mapping({"model": data.get("model"), "actuator": data.get("actuator", "xl330"),
                                **data["values"]}, str(p))


def params_toml(params: ServoParams, fit: dict[str, Any] | None = None) -> str:
    """Our TOML of `params` (read back by `read_params`): model, actuator, [values] with each unit as a comment,
    and an optional [fit] table of provenance (scalars and strings only)."""
    lines = ["# mjilc servo parameters: BAM's XL330 model (docs/servo.md, Parameter files)",
             f'model = "{params.model}"  # {TITLES[params.model]}', 'actuator = "xl330"', "", "[values]"]
    lines += [f"{name} = {value!r}  # [{UNITS[name]}]" for name, value in params.values().items()]
    if fit:
        lines += ["", "[fit]"]
        for key, value in fit.items():
            if not (isinstance(key, str) and key.replace("_", "").replace("-", "").isalnum() and key.isascii()):
                raise ConfigError(f"params_toml: fit key {key!r} must be letters, digits, '_' or '-'")
            if isinstance(value, str):
                lines.append(f"{key} = {json.dumps(value)}")  # a JSON string is a TOML basic string
            elif isinstance(value, (bool, int, float)):
                lines.append(f"{key} = {str(value).lower() if isinstance(value, bool) else repr(value)}")
            else:
                raise ConfigError(f"params_toml: fit.{key} must be a string or a number, got {value!r}")
    return "\n".join(lines) + "\n"


__all__ = ["ALL_MODELS", "ALPHA", "ARMATURE", "IMAX", "RTEMP", "T_REF", "at_temperature", "COEFFICIENTS", "ENCODER_COUNTS", "ERROR_GAIN", "FB", "FS", "FV", "GRAVITY",
           "KP_DIVISOR", "KT", "LE", "LES", "LM", "LMS", "MAX_CURRENT", "MAX_DUTY", "MODELS", "MODEL_PARAMETERS",
           "Bench", "ModelName", "PWM_LIMIT", "QE", "QM", "Q_OFFSET", "R_", "ServoParams", "TITLES", "UNITS",
           "VELOCITY_LIMIT", "VS", "firmware_duty", "friction_budget", "gravity_torque", "motor_torque",
           "params_from_mapping", "params_toml", "read_params"]
