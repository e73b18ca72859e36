"""Physical and resource bounds in one table, each with its reason (docs/faults.md, "Bounds").

Every bound here is checked before anything runs (an experiment file's build, a plant's construction or
reset), so an absurd magnitude ends in one `ConfigError` line naming the key and the bound, exit 2, instead of a
MuJoCo warning, a pybind traceback, an overflow mid-run or a process the kernel kills for its memory.

`BOUNDS` maps a name to a `Bound` (value, unit, reason); the module constants are the same numbers. The
first ones repeat `mjilc.io.config`'s (`MAX_TORQUE`, `MAX_ANGLE`, `MAX_RUN_BYTES`), which a test keeps equal.

Checks:

- `check_drift(law)`: a thermal law's ambient at or above 0 K and below `MAX_TEMPERATURE`, its alpha_c and alpha_v at
  most `MAX_THERMAL_COEFFICIENT`; a schedule's f_c at
  most `MAX_TORQUE`, its f_v at most `MAX_VISCOUS`;
- `check_trials(trials, key)`: a count of trials (a drift ramp's length, the iterations) at most `MAX_TRIALS`,
  checked before a list of that length is made;
- `check_friction(plant)`: viscous coefficients (f_v, LuGre's sigma_1, sigma_2) at most `MAX_VISCOUS`;
- `check_mjcf_text(path)`: no NaN or inf written in an MJCF file's attributes (before MuJoCo warns on stderr);
- `check_model(model, where)`: a compiled MuJoCo model's real arrays finite, its lengths (body, joint, site and
  geom positions, geom sizes) within `MAX_LENGTH` and its masses within `MAX_MASS`;
- `check_vector(name, values, bound, unit)`: a pose, a velocity or a torque handed to a plant, finite and within
  its bound;
- `episode_bytes(N, n)`: what one trial's `mjilc.control.episode.Episode` holds for n joints, for the memory estimate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError

__all__ = ["ABSOLUTE_ZERO_C", "BOUNDS", "Bound", "MAX_ANGLE", "MAX_LENGTH", "MAX_MASS", "MAX_RUN_BYTES",
           "MAX_SPEED", "MAX_TEMPERATURE", "MAX_THERMAL_COEFFICIENT", "MAX_TORQUE", "MAX_TRIALS", "MAX_VISCOUS",
           "check_drift",
           "check_friction", "check_mjcf_text", "check_model", "check_trials", "check_vector", "episode_bytes"]


@dataclass(frozen=True)
class Bound:
    """One bound: its value, unit and why it is where it is."""

    value: float
    unit: str
    reason: str

    def __post_init__(self) -> None:
        if not isinstance(self.value, (int, float)) or self.value != self.value:
            raise ConfigError(f"Bound.value must be a number, got {self.value!r}")


ABSOLUTE_ZERO_C = -273.15  # deg C: 0 K
MAX_TEMPERATURE = 1e4  # deg C
MAX_TORQUE = 1e9  # N m (config.MAX_TORQUE)
MAX_VISCOUS = 1e9  # N m s/rad
MAX_ANGLE = 1e6  # rad (config.MAX_ANGLE)
MAX_SPEED = 1e6  # rad/s
MAX_LENGTH = 1e3  # m
MAX_MASS = 1e6  # kg
MAX_TRIALS = 10**6  # trials
MAX_THERMAL_COEFFICIENT = 1.0  # 1/K
MAX_RUN_BYTES = 4 << 30  # B (config.MAX_RUN_BYTES)

BOUNDS: dict[str, Bound] = {
    "temperature_low": Bound(ABSOLUTE_ZERO_C, "deg C", "0 K: no temperature is lower (a thermal ambient of "
                             "-1e6 deg C was once accepted)"),
    "temperature_high": Bound(MAX_TEMPERATURE, "deg C", "above the melting point of every metal (tungsten: "
                              "3422 deg C); a joint that hot is a unit mistake (K for deg C gives < 600)"),
    "torque": Bound(MAX_TORQUE, "N m", "MuJoCo treats a control or state past mjMAXVAL = 1e10 as an instability "
                    "and resets the simulation; 1e9 keeps every loop torque below it"),
    "viscous": Bound(MAX_VISCOUS, "N m s/rad", "a viscous torque of MAX_TORQUE at 1 rad/s"),
    "angle": Bound(MAX_ANGLE, "rad", "160 000 turns: a unit mistake; keeps every loop signal far from overflow"),
    "speed": Bound(MAX_SPEED, "rad/s", "160 000 turns per second: no drive turns that fast"),
    "length": Bound(MAX_LENGTH, "m", "a robot 1 km across: a unit mistake (a 3 m arm written in mm is 3000 and "
                    "is refused); the largest industrial arms reach ~4 m"),
    "mass": Bound(MAX_MASS, "kg", "1000 t: no link weighs that much; above it inertias pass 1e9 kg m^2 at 30 m"),
    "thermal_coefficient": Bound(MAX_THERMAL_COEFFICIENT, "1/K", "friction falling by a factor e per kelvin of "
                                 "warming; a lubricant's measured coefficients are ~0.01-0.05 1/K (a value of "
                                 "1e25 once ran, with the friction gone after the first trial)"),
    "trials": Bound(MAX_TRIALS, "trials", "the memory bound with the shortest useful trial: 50 samples x 13 "
                    "arrays x 8 B = 5.2 kB per trial, so 4 GiB hold ~10^6 trials; a schedule's list of 1e9 levels "
                    "once took 24 GB"),
    "run_bytes": Bound(MAX_RUN_BYTES, "B", "what a run may keep in memory: every trial's Episode and the "
                       "friction regressors (docs/faults.md, Resource bounds)"),
}


def _above(key: str, value: float, bound: str) -> str:
    b = BOUNDS[bound]
    return f"{key} = {value!r} {b.unit} is above the bound of {b.value:g} {b.unit} ({b.reason})"


def check_trials(trials: Any, key: str) -> None:
    """A count of trials at most MAX_TRIALS, or `ConfigError` naming `key`."""
    if isinstance(trials, int) and not isinstance(trials, bool) and trials > MAX_TRIALS:
        raise ConfigError(f"{key} = {trials!r} is above the bound of {MAX_TRIALS} trials "
                          f"({BOUNDS['trials'].reason}); lower it")


def check_drift(law: Any, *, where: str = "plant.drift", given: Any = ()) -> None:
    """The drift law `law` (`mjilc.plants.drift.ScheduleDrift` or `ThermalDrift`, or None) within the physical bounds,
    or `ConfigError` naming the key (`where`.key, or `key_end` when `given`, the keys of the file, has it: a
    ramp) and the bound."""
    if law is None:
        return
    if getattr(law, "thermal", False):
        theta = float(law.theta_amb)
        if theta < ABSOLUTE_ZERO_C:
            raise ConfigError(f"{where}.theta_amb = {theta!r} deg C is below absolute zero ({ABSOLUTE_ZERO_C} deg C "
                              f"= 0 K); give the ambient temperature in deg C, e.g. 20.0")
        if theta > MAX_TEMPERATURE:
            raise ConfigError(f"{_above(f'{where}.theta_amb', theta, 'temperature_high')}; give it in deg C")
        for key in ("alpha_c", "alpha_v"):
            a = float(getattr(law, key))
            if a > MAX_THERMAL_COEFFICIENT:
                raise ConfigError(f"{_above(f'{where}.{key}', a, 'thermal_coefficient')}; check the unit (1/K)")
        return
    for key, bound in (("fc", "torque"), ("fv", "viscous")):
        levels = tuple(getattr(law, key, ()))
        if levels:
            i = int(np.argmax(levels))
            if levels[i] > BOUNDS[bound].value:
                name = f"{where}.{key}_end" if f"{key}_end" in given else f"{where}.{key}[{i}]"
                raise ConfigError(f"{_above(name, levels[i], bound)}; check the unit")


def check_friction(plant: dict[str, Any]) -> None:
    """The plant table's viscous coefficients (fv, sigma1, sigma2) at most MAX_VISCOUS, or `ConfigError`."""
    for key in ("fv", "sigma1", "sigma2"):
        v = plant.get(key)
        if isinstance(v, (int, float)) and v > MAX_VISCOUS:
            raise ConfigError(_above(f"plant.{key}", v, "viscous"))


_LENGTHS = ("body_pos", "body_ipos", "jnt_pos", "site_pos", "geom_pos", "geom_size")
_MASSES = ("body_mass",)


def _element(model: Any, field: str, row: int) -> str:
    import mujoco

    kind = {"body": mujoco.mjtObj.mjOBJ_BODY, "jnt": mujoco.mjtObj.mjOBJ_JOINT, "site": mujoco.mjtObj.mjOBJ_SITE,
            "geom": mujoco.mjtObj.mjOBJ_GEOM, "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
            "dof": None}.get(field.split("_")[0])
    name = mujoco.mj_id2name(model, kind, row) if kind is not None else None
    return f"{field.split('_')[0]} {name!r}" if name else f"{field.split('_')[0]} {row}"


def check_model(model: Any, where: str) -> None:
    """A compiled `mujoco.MjModel`: its geometry, masses and the other real arrays of its bodies, joints, dofs,
    sites, geoms and actuators finite; lengths within MAX_LENGTH, masses within MAX_MASS. `ConfigError` naming
    `where` (the file), the field and the element otherwise. (MuJoCo only warns "XML contains a 'NaN'" and
    compiles; a site 1e30 m away compiles too.)"""
    prefixes = ("body_", "jnt_", "dof_", "site_", "geom_", "actuator_")
    for field in dir(model):
        if not field.startswith(prefixes):
            continue
        a = getattr(model, field, None)
        if not isinstance(a, np.ndarray) or a.dtype.kind != "f" or a.size == 0:
            continue
        bad = ~np.isfinite(a)
        if field.startswith("actuator_") and field.endswith("range"):
            continue  # the limits mjilc turns off; +-inf is how "none" is written
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ConfigError(f"{where}: {_element(model, field, row)} has a non-finite {field} = "
                              f"{a[row].tolist()!r}; give finite numbers")
    for fields, bound in ((_LENGTHS, "length"), (_MASSES, "mass")):
        b = BOUNDS[bound]
        for field in fields:
            a = np.abs(np.asarray(getattr(model, field)))
            if a.size and float(a.max()) > b.value:
                row = int(np.unravel_index(int(np.argmax(a)), a.shape)[0])
                raise ConfigError(f"{where}: {_element(model, field, row)} has {field} = "
                                  f"{np.asarray(getattr(model, field))[row].tolist()!r} {b.unit}, above the bound of "
                                  f"{b.value:g} {b.unit} ({b.reason})")


_NONFINITE = None


def check_mjcf_text(path: Any) -> None:
    """An MJCF file without a NaN or inf in an attribute, or `ConfigError` naming the element and the attribute:
    MuJoCo loads such a file with "WARNING: XML contains a 'NaN'" on stderr and compiles it. Read only when the
    file is a regular file below the experiment-file bound (16 MiB); `check_model` covers what slips by."""
    import os
    import re
    from pathlib import Path

    global _NONFINITE
    p = Path(path)
    try:
        if not p.is_file() or os.path.getsize(p) > 16 << 20:
            return
        text = p.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return
    if _NONFINITE is None:
        _NONFINITE = (re.compile(r"<\s*([\w:-]+)([^>]*)>"), re.compile(r"([\w:-]+)\s*=\s*(?:\"([^\"]*)\"|'([^']*)')"),
                      re.compile(r"[-+]?(?:nan|inf|infinity)", re.IGNORECASE),
                      re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"))
    tags, attrs, bad, number = _NONFINITE
    for tag in tags.finditer(text):
        for attr in attrs.finditer(tag.group(2)):
            value = attr.group(2) if attr.group(2) is not None else attr.group(3)
            tokens = value.split()
            if any(bad.fullmatch(t) for t in tokens) and all(bad.fullmatch(t) or number.fullmatch(t) for t in tokens):
                line = text.count("\n", 0, tag.start()) + 1
                raise ConfigError(f"MJCF {str(p)!r} line {line}: <{tag.group(1)}> {attr.group(1)}=\"{value}\" is not "
                                  "finite; give finite numbers")


def check_vector(name: str, values: Any, bound: str, unit: str = "") -> np.ndarray:
    """`values` as a float array, finite and within BOUNDS[bound] in magnitude, or `ConfigError` naming `name`."""
    a = np.asarray(values, dtype=float)
    b = BOUNDS[bound]
    if not np.all(np.isfinite(a)):
        i = int(np.argmin(np.isfinite(a).ravel()))
        raise ConfigError(f"{name} must be finite, got {a.ravel()[i]!r} {unit or b.unit} at index {i}")
    if a.size and float(np.max(np.abs(a))) > b.value:
        i = int(np.argmax(np.abs(a).ravel()))
        raise ConfigError(f"{name}[{i}] = {a.ravel()[i]!r} {unit or b.unit} is above the bound of {b.value:g} "
                          f"{b.unit} ({b.reason})")
    return a


def episode_bytes(N: int, n_joints: int, arrays: int) -> int:
    """Bytes one trial's `Episode` of `arrays` array fields holds: t (N,) and every other field (N, n), 8 B each
    (`mjilc.io.config.episode_arrays` counts the fields from the dataclass, so a field added there is counted)."""
    return 8 * N * (1 + (arrays - 1) * max(int(n_joints), 1))
