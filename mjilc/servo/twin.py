"""Learning on the identified servo (docs/servo.md "Learning on the twin"): the paper's approaches through mjilc's
own pipeline (`mjilc.driver.learn`, `mjilc.loop.run_episode`) with no change to the loop.

The split of the XL330 into mjilc's controller and plant:

* **controller** = the firmware's P loop, from the goal error to a commanded voltage,
      V_c[n] = K (goal[n] - y[n]),   K = kp * g * vin  [V/rad]   (g = mjilc.servo.model.ERROR_GAIN)
  i.e. mjilc's `ControllerParams(kp=K, kd=0, T)` with no model feed-forward (`NoFeedForward`); its output is
  held over the sample, as BAM's discretisation holds the firmware's duty.
* **plant** = the drive and the joint (`VoltageServo`): the commanded voltage clipped to the current-limit window
  V in [k_t v - R i_max, k_t v + R i_max] and to the PWM limit |V| <= vin (both properties of the drive, evaluated
  at every substep from the joint's own q, v), then the motor, the pendulum's gravity and the friction budget of
  the identified model, on MuJoCo (`kind = "mujoco"`) or the scipy reference (`kind = "analytic"`).
* **ILC by reference injection**: the goal is r + u_ilc (the loop's reference injection, [rad]).
* **friction feed-forward**: the loop adds u_fric to the commanded voltage, which is the goal offset
      Delta q = u_fric / K   (u_fric in V),   i.e.  Delta q = u_fric_Nm / (K k_t / R)  with u_fric_Nm = u_fric k_t / R
  the torque it stands for at rest; the friction learner regresses u_p = u_fb + u_fric [V] on the velocity, so
  its Coulomb level is in volts. |duty| <= 1 is enforced by the plant's PWM limit (the clip docs/servo.md names).

The share of samples at the duty limit (|V_c| >= vin, or V_c outside the current window at the sample's
velocity) is reported per trial (`duty_limited_share`).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .logs import data_dir, read_log, resample
from .model import ERROR_GAIN, IMAX, KT, MAX_DUTY, R_, T_REF, Bench, ServoParams, at_temperature, read_params
from .plants import DEFAULT_TIMESTEP, MujocoServo, ReferenceServo

SERVO_NOISE_VARIANCE = (2 * math.pi / 4096) ** 2 / 12  # [rad^2] the encoder's quantisation (1 count = 1.53 mrad)


class _VoltageInput:
    """Mixin: the plant's input is the commanded voltage V_c [V] (held over the step), not a goal position."""

    def _motor(self, volts_cmd: float, q: float, v: float, enable: bool) -> tuple[float, float]:
        """(V, tau_m): V_c clipped to the current window about the back-EMF and to the PWM limit."""
        c, vin = self._c, self.bench.vin  # type: ignore[attr-defined]
        kt, R = c[KT], c[R_]
        volts = min(max(volts_cmd, kt * v - R * c[IMAX]), kt * v + R * c[IMAX])
        volts = min(max(volts, -MAX_DUTY * vin), MAX_DUTY * vin)
        return volts, ((kt * volts / R - kt**2 * v / R) if enable else 0.0)

    @property
    def position(self) -> float:
        return float(self.state()[0])  # type: ignore[attr-defined]

    @property
    def velocity(self) -> float:
        return float(self.state()[1])  # type: ignore[attr-defined]


class VoltageMujocoServo(_VoltageInput, MujocoServo):
    """The drive and the joint on MuJoCo; `step(V_c, T)` (module docstring)."""


class VoltageReferenceServo(_VoltageInput, ReferenceServo):
    """The drive and the joint on the scipy reference; `step(V_c, T)` (module docstring)."""


def voltage_servo(kind: str, params: ServoParams, bench: Bench, *, timestep: float = DEFAULT_TIMESTEP,
                  temperature: float = T_REF) -> Any:
    """The servo plant with a voltage input: kind "mujoco" or "analytic" (the scipy reference). A model with a
    temperature coefficient of R runs at R(temperature) (`at_temperature`)."""
    if not math.isfinite(temperature):
        raise ConfigError(f"plant.temperature must be finite, got {temperature!r} deg C")
    params = at_temperature(params, temperature)
    if kind == "mujoco":
        plant = VoltageMujocoServo(params, bench, timestep=timestep)
    elif kind == "analytic":
        plant = VoltageReferenceServo(params, bench)
    else:
        raise ConfigError(f"plant.kind must be 'mujoco' or 'analytic' for the xl330, got {kind!r}")
    return plant





def loop_gain(bench: Bench) -> float:
    """K = kp g vin [V/rad]: the firmware's P law from goal error to voltage."""
    return bench.kp * ERROR_GAIN * bench.vin


def duty_limited_share(u: np.ndarray, velocity: np.ndarray, params: ServoParams, bench: Bench,
                       temperature: float = T_REF) -> float:
    """Share of samples whose commanded voltage the drive clips at the sample's start: |V_c| >= vin (the PWM
    limit) or V_c outside [k_t v - R i_max, k_t v + R i_max] (the current window)."""
    c = at_temperature(params, temperature).coefficients()
    R = c[R_]
    lo, hi = c[KT] * velocity - R * c[IMAX], c[KT] * velocity + R * c[IMAX]
    limited = (np.abs(u) >= MAX_DUTY * bench.vin) | (u < lo) | (u > hi)
    return float(np.mean(limited))


@dataclass(frozen=True)
class TwinConfig:
    """What examples/xl330.toml describes (docs/servo.md "Learning on the twin")."""

    params: ServoParams
    bench: Bench
    kinds: tuple[str, ...]
    references: tuple[tuple[str, np.ndarray], ...]  # (name, goal positions [rad] at T)
    T: float
    iterations: int
    seed: int
    noise_variance: float
    timestep: float
    temperature: float
    approaches: tuple[dict[str, Any], ...]


def _get(table: dict, key: str, kind: type | tuple, where: str, default: Any = None) -> Any:
    if key not in table:
        if default is None:
            raise ConfigError(f"{where}: {key} is missing")
        return default
    value = table[key]
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise ConfigError(f"{where}: {key} must be {getattr(kind, '__name__', kind)}, got {value!r}")
    return value


def read_twin_config(path: str | os.PathLike) -> TwinConfig:
    """Read examples/xl330.toml's layout (paths relative to the file). Refuses unknown keys."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such experiment file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    allowed = {"experiment": {"name", "iterations", "seed"},
               "plant": {"robot", "kind", "params", "bench", "temperature", "mujoco"},
               "controller": {"kind", "T"}, "noise": {"variance"}, "reference": {"kind", "logs"},
               "approach": None}
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{p}: unknown table [{key}]; an xl330 experiment has {', '.join(allowed)}")
        if allowed[key] is not None:
            extra = sorted(set(data[key]) - allowed[key])
            if extra:
                raise ConfigError(f"{p}: [{key}] has unknown key {extra[0]!r}; it takes {', '.join(sorted(allowed[key]))}")
    exp, plant, ctl = data.get("experiment", {}), data.get("plant", {}), data.get("controller", {})
    if plant.get("robot") != "xl330":
        raise ConfigError(f"{p}: plant.robot must be 'xl330', got {plant.get('robot')!r}")
    kind = plant.get("kind", "mujoco")
    kinds = tuple(kind) if isinstance(kind, list) else (kind,)
    for k in kinds:
        if k not in ("mujoco", "analytic"):
            raise ConfigError(f"{p}: plant.kind must be 'mujoco' or 'analytic' (or a list of them), got {k!r}")
    params = read_params(p.parent / _get(plant, "params", str, f"{p} [plant]"))
    b = _get(plant, "bench", dict, f"{p} [plant]")
    extra = sorted(set(b) - {"mass", "length", "kp", "vin"})
    if extra:
        raise ConfigError(f"{p}: plant.bench has unknown key {extra[0]!r}; it takes mass, length, kp, vin")
    bench = Bench(**{k: b.get(k) for k in ("mass", "length", "kp", "vin")})
    if ctl.get("kind", "firmware") != "firmware":
        raise ConfigError(f"{p}: controller.kind must be 'firmware' (the servo's own P loop), got {ctl.get('kind')!r}")
    T = float(_get(ctl, "T", (int, float), f"{p} [controller]"))
    if not (math.isfinite(T) and T > 0):
        raise ConfigError(f"{p}: controller.T must be finite and > 0, got {T!r} s")
    ref = data.get("reference", {})
    if ref.get("kind") != "log-goals":
        raise ConfigError(f"{p}: reference.kind must be 'log-goals' (the goal positions of logs), got {ref.get('kind')!r}")
    refs = []
    for name in _get(ref, "logs", list, f"{p} [reference]"):
        if not isinstance(name, str):
            raise ConfigError(f"{p}: reference.logs must be file names, got {name!r}")
        log = resample(read_log(p.parent / name), T)
        refs.append((f"{log.trajectory} ({log.name})", np.asarray(log.goal, dtype=float)))
    if not refs:
        raise ConfigError(f"{p}: reference.logs is empty; give at least one log")
    approaches = data.get("approach", [])
    if not isinstance(approaches, list) or not approaches:
        raise ConfigError(f"{p}: give at least one [[approach]] (name, kind and its options)")
    mj = plant.get("mujoco", {})
    timestep = float(mj.get("timestep", DEFAULT_TIMESTEP))
    noise = float(data.get("noise", {}).get("variance", SERVO_NOISE_VARIANCE))
    iterations = int(_get(exp, "iterations", int, f"{p} [experiment]", 10))
    if iterations < 1:
        raise ConfigError(f"{p}: experiment.iterations must be >= 1, got {iterations}")
    return TwinConfig(params=params, bench=bench, kinds=kinds, references=tuple(refs), T=T, iterations=iterations,
                      seed=int(exp.get("seed", 0)), noise_variance=noise, timestep=timestep,
                      temperature=float(plant.get("temperature", T_REF)), approaches=tuple(approaches))


def _basis(name: Any) -> Any:
    from .. import friction as fr

    bases = {"coulomb": fr.CoulombBasis, "coulomb_viscous": fr.CoulombViscousBasis}
    if name not in bases:
        raise ConfigError(f"approach basis must be one of {', '.join(bases)} for the xl330 twin, got {name!r}")
    return bases[name]()


def run_twin(config: TwinConfig, *, iterations: int | None = None, samples: int | None = None) -> dict[str, Any]:
    """Run every approach on every reference and plant kind of `config` through `mjilc.driver.learn`.

    iterations, samples: overrides (a shorter run; samples cuts each reference to its first `samples`).
    Returns {kind: {reference: {approach: {"error_norms" [rad], "rms_first", "rms_last" [rad] of r - x,
    "duty_limited_share_first", "duty_limited_share_last", "status"}}}}."""
    from ..approach import Approach
    from ..controllers import NoFeedForward
    from ..driver import learn
    from ..params import ControllerParams
    from ..reference import from_samples

    K = loop_gain(config.bench)
    controller = ControllerParams(kp=K, kd=0.0, T=config.T)
    out: dict[str, Any] = {"loop_gain_V_per_rad": K, "T": config.T}
    for kind in config.kinds:
        out[kind] = {}
        for name, goal in config.references:
            r = goal if samples is None else goal[:samples]
            reference = from_samples(r, config.T, name=name)
            out[kind][name] = {}
            for spec in config.approaches:
                spec = dict(spec)
                label = spec.pop("name", spec.get("kind"))
                if "basis" in spec:
                    spec["basis"] = _basis(spec["basis"])
                approach = Approach(spec.pop("kind"), name=label, **spec)
                plant = voltage_servo(kind, config.params, config.bench, timestep=config.timestep,
                                      temperature=config.temperature)
                res = learn(approach, plant=plant, reference=reference, iterations=iterations or config.iterations,
                            seed=config.seed, controller=controller, feedforward=NoFeedForward(),
                            noise_variance=config.noise_variance)
                eps = res.episodes
                share = [duty_limited_share(ep.u, ep.velocity, config.params, config.bench, config.temperature)
                         for ep in eps]
                rms = [float(np.sqrt(np.mean((ep.r - ep.x) ** 2))) for ep in eps]
                out[kind][name][label] = {
                    "status": res.status if hasattr(res, "status") else "completed",
                    "error_norms": [float(x) for x in res.error_norms], "rms": rms,
                    "rms_first": rms[0], "rms_last": rms[-1], "duty_limited_share": share,
                    "duty_limited_share_first": share[0], "duty_limited_share_last": share[-1]}
    return out


def format_twin(result: dict[str, Any]) -> str:
    """One line per (kind, reference, approach): RMS of r - x at the first and last trial and the duty-limited
    share."""
    lines = [f"the paper's approaches on the XL330 twin (K = {result['loop_gain_V_per_rad']:.3f} V/rad, "
             f"T = {result['T']:g} s): RMS of r - x [mrad], share of samples at the duty limit"]
    for kind, refs in result.items():
        if not isinstance(refs, dict):
            continue
        for ref, approaches in refs.items():
            for name, a in approaches.items():
                lines.append(f"  {kind:<8} {ref:<42} {name:<6} {1e3 * a['rms_first']:8.2f} -> {1e3 * a['rms_last']:8.2f}"
                             f"   duty-limited {100 * a['duty_limited_share_first']:5.1f} % -> "
                             f"{100 * a['duty_limited_share_last']:5.1f} %")
    return "\n".join(lines)


def example_path() -> Path:
    """examples/xl330.toml of a source checkout."""
    return data_dir().parents[2] / "examples" / "xl330.toml"


__all__ = ["SERVO_NOISE_VARIANCE", "TwinConfig", "VoltageMujocoServo", "VoltageReferenceServo", "duty_limited_share",
           "example_path", "format_twin", "loop_gain", "main", "read_twin_config", "run_twin", "voltage_servo"]


def main(argv: list[str] | None = None) -> int:
    """`python -m mjilc.servo.twin EXPERIMENT.toml [--iterations N] [--out FILE.json]`: run it, print the table."""
    import argparse
    import sys

    from ..outputs import write_json

    parser = argparse.ArgumentParser(prog="python -m mjilc.servo.twin", description=__doc__.splitlines()[0])
    parser.add_argument("experiment")
    parser.add_argument("--iterations", type=int, default=None)
    parser.add_argument("--out", default=None, help="write the result as JSON here")
    args = parser.parse_args(argv)
    try:
        if args.iterations is not None and args.iterations < 1:
            raise ConfigError(f"--iterations must be >= 1, got {args.iterations}")
        result = run_twin(read_twin_config(args.experiment), iterations=args.iterations)
    except ConfigError as exc:
        print(f"mjilc: error: {exc}", file=sys.stderr)
        return 2
    print(format_twin(result))
    if args.out:
        write_json(args.out, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
