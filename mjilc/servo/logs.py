"""BAM's servo logs (JSON, docs/servo.md "The data"): read, check, undo the PWM register's wrap, resample.

A log is one recording of the XL330 pendulum bench: a header (`mass` [kg], `length` [m], the firmware gain `kp`
[register units], the supply `vin` [V], `motor`, `trajectory`, and `dt` [s] on a processed log) and a list of
entries, each with `timestamp` [s], `position` [rad], `speed` [rad/s], `goal_position` [rad], `torque_enable`,
and the register readings `load` (the present PWM), `input_volts` [V], `temp` [deg C].

Two kinds of files hold it. A *raw* log (no `dt`) has the timestamps as recorded, irregular near 5 ms, starting a
few ms after 0, and `load` as the unsigned 16-bit register: -1 reads 65535, so the reader undoes the wrap
(x - 65536 when x > 32767). A *processed* log (`dt` = 0.005 s) is BAM's linear resampling of the raw one onto
t[n] = n dt, n = 0 .. while t < the last raw timestamp (so t[0] = 0 is extrapolated from the first two raw
entries); its `load` was interpolated across the wrap and is unusable near +-32768: the reader unwraps it too and
marks the samples that straddled the wrap (|load| > 885, the PWM limit) in `load_valid`.
`resample` reproduces that grid from a raw log (checked against `processed/` on position to <= 1e-9 rad,
tests/test_servo_logs.py), with the wrap undone before interpolating.

A malformed file raises `ConfigError` with one line naming the file and the field.
"""

from __future__ import annotations

import gzip
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError

PROCESSED_DT = 0.005  # [s] BAM's processed grid for these logs
REGISTER_WRAP = 65536  # the 16-bit register's modulus
REGISTER_HALF = 32767  # a raw register value above this is negative (two's complement)
PWM_REGISTER_LIMIT = 885  # the XL330's PWM limit [register units]: no true |load| exceeds it
_HEADER_NUMBERS = ("mass", "length", "kp", "vin")
_ENTRY_NUMBERS = ("timestamp", "position", "speed", "goal_position")
_ENTRY_OPTIONAL = ("load", "input_volts", "temp")


@dataclass(frozen=True, eq=False)
class ServoLog:
    """One log as typed arrays, each of shape (N,), sampled at `t` [s].

    position, speed, goal: [rad], [rad/s], [rad]. torque_enable: bool. load: the present-PWM register as a
    signed integer (raw) or its interpolation (processed), NaN where absent. input_volts [V], temp [deg C].
    load_valid: False on a processed log's samples that certainly straddled the register's wrap (|load| > 885
    once unwrapped, a PWM the firmware never reaches: 885 is its limit); a straddling sample that lands
    within +-885 cannot be told apart, so a processed `load` is never exact near a sign change: use
    `resample(read_log(raw))`, whose `load` is interpolated after the unwrap. Nothing in the replay reads `load`. `dt` is the grid step of a processed (or resampled)
    log, None on a raw one.
    """

    file: str
    mass: float
    length: float
    kp: float
    vin: float
    motor: str
    trajectory: str
    t: np.ndarray
    position: np.ndarray
    speed: np.ndarray
    goal: np.ndarray
    torque_enable: np.ndarray
    load: np.ndarray
    input_volts: np.ndarray
    temp: np.ndarray
    dt: float | None = None
    load_valid: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("position", "speed", "goal", "torque_enable", "load", "input_volts", "temp"):
            if np.shape(getattr(self, name)) != (n,):
                raise ConfigError(f"{self.file}: {name} has shape {np.shape(getattr(self, name))}, expected ({n},)")
        if self.load_valid is None:
            object.__setattr__(self, "load_valid", np.ones(n, dtype=bool))
        for name in ("t", "position", "speed", "goal", "torque_enable", "load", "input_volts", "temp", "load_valid"):
            getattr(self, name).setflags(write=False)

    @property
    def name(self) -> str:
        """The file's basename, e.g. `2026-01-15_10h28m10.json`."""
        return os.path.basename(self.file)

    @property
    def N(self) -> int:
        """Number of entries."""
        return len(self.t)

    @property
    def processed(self) -> bool:
        """True on a log on the regular grid t[n] = n dt."""
        return self.dt is not None

    def torque_off_segments(self) -> list[tuple[int, int]]:
        """The stretches with the motor off, as half-open index ranges [start, stop) of the entries."""
        return _segments(~self.torque_enable)


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def unwrap_register(x: np.ndarray) -> np.ndarray:
    """A 16-bit register read as unsigned, back to signed: x - 65536 where x > 32767."""
    x = np.asarray(x, dtype=float)
    return np.where(x > REGISTER_HALF, x - REGISTER_WRAP, x)


def _open_text(path: Path) -> str:
    try:
        if path.name.endswith(".gz"):
            with gzip.open(path, "rt", encoding="utf-8") as f:
                return f.read()
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such log file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder, not a log file (give the .json files)") from None
    except (OSError, UnicodeDecodeError, EOFError) as exc:
        raise ConfigError(f"{path}: cannot read the log: {exc}") from None


def _number(file: Path, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{file}: {where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{file}: {where} must be finite, got {value!r}")
    return value


def parse_log(data: Any, file: str | os.PathLike) -> ServoLog:
    """A `ServoLog` from BAM's parsed JSON `data`; `file` names it in messages. Raw logs get their `load`
    register unwrapped; nothing is resampled."""
    f = Path(file)
    if not isinstance(data, dict):
        raise ConfigError(f"{f}: a log must be a JSON object with a header and 'entries', got {type(data).__name__}")
    for key in (*_HEADER_NUMBERS, "entries"):
        if key not in data:
            raise ConfigError(f"{f}: header field {key!r} is missing (BAM's logs carry mass, length, kp, vin, "
                              "entries)")
    mass, length, kp, vin = (_number(f, k, data[k]) for k in _HEADER_NUMBERS)
    for key, value in (("mass", mass), ("length", length), ("vin", vin)):
        if not value > 0:
            raise ConfigError(f"{f}: {key} must be > 0, got {value!r}")
    if kp < 0:
        raise ConfigError(f"{f}: kp must be >= 0, got {kp!r}")
    dt = None
    if "dt" in data:
        dt = _number(f, "dt", data["dt"])
        if not dt > 0:
            raise ConfigError(f"{f}: dt must be > 0, got {dt!r} s")
    entries = data["entries"]
    if not isinstance(entries, list) or len(entries) < 2:
        raise ConfigError(f"{f}: 'entries' must be a list of at least 2 entries")
    n = len(entries)
    cols = {k: np.empty(n) for k in (*_ENTRY_NUMBERS, *_ENTRY_OPTIONAL)}
    enable = np.empty(n, dtype=bool)
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            raise ConfigError(f"{f}: entries[{i}] must be an object, got {type(e).__name__}")
        for k in _ENTRY_NUMBERS:
            if k not in e:
                raise ConfigError(f"{f}: entries[{i}].{k} is missing")
            cols[k][i] = _number(f, f"entries[{i}].{k}", e[k])
        for k in _ENTRY_OPTIONAL:
            cols[k][i] = _number(f, f"entries[{i}].{k}", e[k]) if k in e else math.nan
        te = e.get("torque_enable")
        if not isinstance(te, bool):
            raise ConfigError(f"{f}: entries[{i}].torque_enable must be true or false, got {te!r}")
        enable[i] = te
    t = cols["timestamp"]
    steps = np.diff(t)
    if not np.all(steps > 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ConfigError(f"{f}: entries[{i}].timestamp = {t[i]!r} s does not increase (previous {t[i - 1]!r} s)")
    load = cols["load"]
    valid = np.isfinite(load)
    if dt is None:
        load = unwrap_register(load)
    else:  # interpolated from the unsigned register: unwrap, and mark what straddled the wrap
        grid = np.arange(n) * dt
        bad = np.abs(t - grid) > 1e-9 * max(1.0, float(t[-1]))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"{f}: entries[{i}].timestamp = {t[i]!r} s is off the processed grid n*dt = "
                              f"{grid[i]!r} s (dt = {dt!r} s)")
        load = unwrap_register(load)
        valid &= np.abs(load) <= PWM_REGISTER_LIMIT
    return ServoLog(file=str(f), mass=mass, length=length, kp=kp, vin=vin, motor=str(data.get("motor", "")),
                    trajectory=str(data.get("trajectory", "")), t=t, position=cols["position"],
                    speed=cols["speed"], goal=cols["goal_position"], torque_enable=enable, load=load,
                    input_volts=cols["input_volts"], temp=cols["temp"], dt=dt, load_valid=valid)


def read_log(path: str | os.PathLike) -> ServoLog:
    """Read one of BAM's logs (`.json` or `.json.gz`), raw or processed, as a `ServoLog` (not resampled)."""
    p = Path(path)
    text = _open_text(p)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{p}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    return parse_log(data, p)


def resample(log: ServoLog, dt: float = PROCESSED_DT) -> ServoLog:
    """A raw log on BAM's processed grid: t[n] = n dt for n dt < the last raw timestamp, each field linear
    between the raw entries k and k+1 with t_k < t <= t_{k+1} (the first two entries for t <= t_1, so t = 0
    is extrapolated), `torque_enable` interpolated as 0/1 and kept where > 0.5. A processed log is returned
    as it is when its dt equals `dt`."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ConfigError(f"resample: dt must be finite and > 0, got {dt!r} s")
    if log.processed:
        if abs(log.dt - dt) <= 1e-12:
            return log
        raise ConfigError(f"{log.file}: already resampled at dt = {log.dt!r} s; give the raw log to resample at "
                          f"{dt!r} s")
    ts = log.t
    grid = np.arange(0.0, ts[-1], dt)
    k = np.clip(np.searchsorted(ts, grid, side="left"), 1, len(ts) - 1) - 1
    w = (grid - ts[k]) / (ts[k + 1] - ts[k])

    def lerp(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return x[k] + (x[k + 1] - x[k]) * w

    return replace(log, t=grid, position=lerp(log.position), speed=lerp(log.speed), goal=lerp(log.goal),
                   torque_enable=lerp(log.torque_enable.astype(float)) > 0.5, load=lerp(log.load),
                   input_volts=lerp(log.input_volts), temp=lerp(log.temp), dt=float(dt),
                   load_valid=(log.load_valid[k] & log.load_valid[k + 1]))


def load_logs(paths: Sequence[str | os.PathLike], dt: float = PROCESSED_DT) -> list[ServoLog]:
    """Read `paths` in order, each on the processed grid of step `dt` (raw logs resampled)."""
    if not paths:
        raise ConfigError("no log given; pass one or more BAM log files (.json or .json.gz)")
    return [resample(read_log(p), dt) for p in paths]


def data_dir() -> Path:
    """The packaged data folder `mjilc/data/bam-xl330/` (raw/, processed/, bam-params/, LICENSE, NOTICE)."""
    return Path(__file__).resolve().parents[1] / "data" / "bam-xl330"


__all__ = ["PROCESSED_DT", "ServoLog", "data_dir", "load_logs", "parse_log", "read_log", "resample",
           "unwrap_register"]
