"""Reference trajectories on the sample grid t[n] = n T, n = 0 ... N-1.

A `Reference` carries the positions r [rad] and the reference velocity r' [rad/s] (the input of the
learned friction feed-forward, paper Section 5-6). The default is the paper's back-and-forth motion
(docs/assumptions.md, A3): r(t) = (A/2)(1 - cos(2 pi t / P)), A = 1 rad, P = 2 s, over 4 s (N = 400 at T = 10 ms).
"""

from __future__ import annotations

import math
from typing import Any
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, finite, require


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


MAX_SAMPLES = 10_000_000  # samples in one trial: 27.8 h at T = 10 ms; one (N,) array is then 80 MB


def samples_in(duration: float, T: float, what: str = "duration") -> int:
    """duration / T as a whole number >= 2 and <= MAX_SAMPLES, or `ConfigError`."""
    ratio = duration / T
    require(math.isfinite(ratio) and ratio <= MAX_SAMPLES + 0.5,
            f"{what} = {duration!r} s is {ratio:.3g} samples of T = {T!r} s, more than MAX_SAMPLES = {MAX_SAMPLES}; "
            "shorten it or lengthen T")
    n = round(ratio)
    require(
        n >= 2 and abs(n * T - duration) <= 1e-9 * max(duration, T),
        f"{what} = {duration!r} s is not a whole number (>= 2) of samples T = {T!r} s; choose a multiple of T",
    )
    return n


@dataclass(frozen=True)
class Reference:
    """A reference sampled at t[n] = n T. `r` [rad] and `velocity` [rad/s] have shape (N,) for one joint and
    (N, n) for n joints (one column per joint)."""

    T: float
    r: np.ndarray
    velocity: np.ndarray
    name: str = "samples"
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        T = finite("reference T", self.T, "s")
        require(T > 0, f"reference T must be > 0, got {T!r} s")
        object.__setattr__(self, "T", T)
        for key in ("r", "velocity"):
            a = np.asarray(getattr(self, key), dtype=float)
            require(a.ndim in (1, 2) and a.shape[0] >= 2 and a.size >= 2,
                    f"reference {key} must have shape (N,) or (N, n) with N >= 2 samples, got shape {a.shape}")
            require(bool(np.all(np.isfinite(a))), f"reference {key} has non-finite values (first at index {int(np.argmin(np.isfinite(a)))})")
            object.__setattr__(self, key, _readonly(a))
        require(self.r.shape == self.velocity.shape, f"reference r {self.r.shape} and velocity {self.velocity.shape} differ in shape")

    @property
    def N(self) -> int:
        return int(self.r.shape[0])

    @property
    def n_joints(self) -> int:
        return math.prod(self.r.shape[1:])  # (N,): one joint (the edge's shape), (N, n): n

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.N) * self.T

    def describe(self) -> dict:
        return {"name": self.name, "T": self.T, "N": self.N, **self.params}


def _per_joint_values(name: str, value: Any, unit: str) -> np.ndarray:
    """A 1-D sequence of finite values (one per joint) as a float array, or `ConfigError` naming `name`."""
    a = np.asarray(value, dtype=float)
    require(a.ndim == 1 and a.size >= 1, f"{name} must be a number or one number per joint, got {value!r}")
    for j, x in enumerate(a.tolist()):
        finite(f"{name}[{j}]", x, unit)
    return a


def _joints(amplitude: Any, start: Any, what: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(A, q0) per joint when either is a sequence (the other broadcast), None for the single joint's floats."""
    if np.ndim(amplitude) == 0 and np.ndim(start) == 0:
        return None
    A = _per_joint_values(what, amplitude, "rad") if np.ndim(amplitude) else None
    q0 = _per_joint_values("start", start, "rad") if np.ndim(start) else None
    n = (A if A is not None else q0).size
    A = A if A is not None else np.full(n, finite(what, amplitude, "rad"))
    q0 = q0 if q0 is not None else np.full(n, finite("start", start, "rad"))
    require(A.size == q0.size, f"{what} has {A.size} values and start {q0.size}; give one per joint")
    return A, q0


def paper(T: float = 0.01, *, amplitude: Any = 1.0, period: float = 2.0, duration: float = 4.0,
          start: Any = 0.0) -> Reference:
    """The paper's back-and-forth motion: r = (A/2)(1 - cos 2 pi t/P), r' = (A pi/P) sin 2 pi t/P, shape (N,).

    Per joint when `amplitude` or `start` is a sequence (one value per joint, the other broadcast): r_j = q0_j +
    A_j (1 - cos 2 pi t/P) / 2, shape (N, n), what the arm's `cosine_reference` builds (the same doubles: the
    halving is exact, so (A/2) x and (A x)/2 agree to the bit).

    Parameters
    ----------
    T : float, default 0.01
        Sample time [s], > 0.
    amplitude : float or sequence of float, default 1.0
        A [rad], one value or one per joint.
    period : float, default 2.0
        P [s], > 0.
    duration : float, default 4.0
        The trial length [s]; N = duration / T samples, t[n] = n T.
    start : float or sequence of float, default 0.0
        q0 [rad], one value or one per joint.

    Returns
    -------
    mjilc.control.reference.Reference
        r [rad] and r' [rad/s] at t = 0, T, ..., (N-1) T, shape (N,) or (N, n).

    Raises
    ------
    mjilc.ConfigError
        If T, period or duration is not positive and finite, or an amplitude or start is not finite.

    Examples
    --------
    >>> from mjilc.control.reference import paper
    >>> ref = paper(0.01, duration=0.5)
    >>> ref.N, ref.T, ref.r.shape, round(float(ref.r[-1]), 4)  # r(0.49 s) = (1 - cos(0.49 pi)) / 2
    (50, 0.01, (50,), 0.4843)
    >>> paper(0.01, amplitude=[1.0, 0.5], duration=0.5).r.shape  # two joints
    (50, 2)
    """
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s")
    P = finite("period", period, "s")
    require(P > 0, f"period must be > 0, got {P!r} s")
    joints = _joints(amplitude, start, "amplitude")
    if joints is not None:
        A, q0 = joints
        N = samples_in(finite("duration", duration, "s"), T)
        t = (np.arange(N) * T)[:, None]
        w = 2 * math.pi / P
        return Reference(T, q0 + A * (1 - np.cos(w * t)) / 2, A * w * np.sin(w * t) / 2, "paper",
                         {"amplitude": A.tolist(), "start": q0.tolist(), "period": P, "duration": N * T})
    A = finite("amplitude", amplitude, "rad")
    x0 = finite("start", start, "rad")
    n = samples_in(finite("duration", duration, "s"), T)
    t = np.arange(n) * T
    w = 2 * math.pi / P
    r = 0.5 * A * (1 - np.cos(w * t))
    params = {"amplitude": A, "period": P, "duration": n * T}
    if x0 != 0.0:  # (a start at 0 adds nothing, not even to the description)
        r = x0 + r
        params["start"] = x0
    return Reference(T, r, 0.5 * A * w * np.sin(w * t), "paper", params)


def quintic(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk blend on s in [0, 1]: p = 10 s^3 - 15 s^4 + 6 s^5 and dp/ds."""
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2


_quintic = quintic  # (the former private name)


def out_and_back(T: float, move_time: float, dwell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normalised point-to-point profile s(t) in [0, 1] and its first and second time derivatives over
    3 dwell + 2 move_time: rest, a quintic move 0 -> 1 in `move_time`, rest, the move back, rest."""
    tm = finite("move_time", move_time, "s")
    tw = finite("dwell", dwell, "s")
    require(tm > 0, f"move_time must be > 0, got {tm!r} s")
    require(tw >= 0, f"dwell must be >= 0, got {tw!r} s")
    N = samples_in(3 * tw + 2 * tm, T, "3 dwell + 2 move_time")
    t = np.arange(N) * T
    s, ds, dds = np.zeros(N), np.zeros(N), np.zeros(N)
    for t0, sign, base in ((tw, 1.0, 0.0), (2 * tw + tm, -1.0, 1.0)):
        inside = (t >= t0) & (t < t0 + tm)
        x = (t[inside] - t0) / tm
        p, dp = quintic(x)
        s[inside] = base + sign * p
        ds[inside] = sign * dp / tm
        dds[inside] = sign * 60 * x * (1 - x) * (1 - 2 * x) / tm ** 2
        s[t >= t0 + tm] = base + sign
    return s, ds, dds


def point_to_point(
    T: float = 0.01, *, distance: Any = 1.0, move_time: float = 1.0, dwell: float = 0.5, start: Any = 0.0
) -> Reference:
    """Out and back with dwells: rest `dwell`, quintic move of `distance` in `move_time`, rest, move back, rest.

    Starts and ends at `start` [rad] with zero velocity and acceleration; total 3 dwell + 2 move_time. Per joint
    when `distance` or `start` is a sequence: r_j = q0_j + D_j s(t) (`out_and_back`), shape (N, n), what the
    arm's `quintic_reference` builds.
    """
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s")
    joints = _joints(distance, start, "distance")
    if joints is not None:
        D, q0 = joints
        s, ds, _ = out_and_back(T, move_time, dwell)
        return Reference(T, q0 + D * s[:, None], D * ds[:, None], "point_to_point",
                         {"distance": D.tolist(), "move_time": float(move_time), "dwell": float(dwell),
                          "start": q0.tolist()})
    D = finite("distance", distance, "rad")
    tm = finite("move_time", move_time, "s")
    tw = finite("dwell", dwell, "s")
    x0 = finite("start", start, "rad")
    require(tm > 0, f"move_time must be > 0, got {tm!r} s")
    require(tw >= 0, f"dwell must be >= 0, got {tw!r} s")
    n = samples_in(3 * tw + 2 * tm, T, "3 dwell + 2 move_time")
    t = np.arange(n) * T
    r = np.full(n, x0)
    v = np.zeros(n)
    for t0, sign, base in ((tw, 1.0, x0), (2 * tw + tm, -1.0, x0 + D)):
        inside = (t >= t0) & (t < t0 + tm)
        p, dp = quintic((t[inside] - t0) / tm)
        r[inside] = base + sign * D * p
        v[inside] = sign * D * dp / tm
        r[t >= t0 + tm] = base + sign * D
    return Reference(T, r, v, "point_to_point", {"distance": D, "move_time": tm, "dwell": tw, "start": x0})


def from_samples(r: np.ndarray, T: float, *, velocity: np.ndarray | None = None, name: str = "samples") -> Reference:
    """Any sampled trajectory; without `velocity`, r' is np.gradient(r, T) (second-order central difference)."""
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s")
    r = np.asarray(r, dtype=float)
    require(r.ndim == 1 and r.size >= 2, f"reference samples must be a 1-D array of >= 2 values, got shape {r.shape}")
    require(bool(np.all(np.isfinite(r))), "reference samples must be finite")
    v = np.gradient(r, T) if velocity is None else np.asarray(velocity, dtype=float)
    return Reference(T, r, v, name)


def load_csv(path: str, T: float | None = None) -> Reference:
    """A reference from a UTF-8 CSV file with a header: columns `t` and `r` (and optionally `velocity`).

    t must start at 0 and be uniformly spaced; its spacing is the sample time (it must equal `T` if given).
    The file is read row by row into float arrays (memory 8 bytes per number) and refused past MAX_SAMPLES rows.
    """
    import array
    import csv
    import os

    try:
        if os.path.exists(path) and not os.path.isfile(path):
            raise ConfigError(f"reference file {path!r} is not a regular file; check the path")
        fh = open(path, "rb")
    except OSError as exc:
        raise ConfigError(f"reference file {path!r} cannot be read: {exc.strerror}; check the path") from None

    def lines():  # decoded one line at a time (a UTF-8 sequence never contains b"\n"), so errors have a line
        for number, raw in enumerate(fh, start=1):
            try:
                yield raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise ConfigError(f"reference file {path!r} is not UTF-8 text: byte 0x{raw[exc.start]:02x} at line "
                                  f"{number}, column {exc.start + 1}; save it as UTF-8") from None

    line = 1
    with fh:
        reader = csv.reader(lines())
        try:
            try:
                header = [h.strip().lstrip("\ufeff") for h in next(reader)]
            except StopIteration:
                header = []
            require("t" in header and "r" in header, f"reference file {path!r} needs columns 't' and 'r', has {header}")
            cols: dict[str, array.array] = {h: array.array("d") for h in header}
            for line, row in enumerate(reader, start=2):
                require(line - 1 <= MAX_SAMPLES, f"reference file {path!r} has more than MAX_SAMPLES = {MAX_SAMPLES} "
                        "rows; shorten it or sample it more coarsely")
                require(len(row) == len(header), f"reference file {path!r} line {line}: {len(row)} fields, expected "
                        f"{len(header)}")
                for h, cell in zip(header, row):
                    try:
                        cols[h].append(float(cell))
                    except ValueError:
                        raise ConfigError(f"reference file {path!r} line {line}: {h} = {cell[:40]!r} is not a number") \
                            from None
        except csv.Error as exc:
            raise ConfigError(f"reference file {path!r} line {line + 1}: not CSV ({exc}); give columns t, r") from None
    rows = len(cols["t"])
    require(rows >= 2, f"reference file {path!r} needs a header and >= 2 rows, has {rows + 1} line(s)")
    t = np.frombuffer(cols["t"], dtype=float)
    require(bool(np.all(np.isfinite(t))) and bool(np.all(np.isfinite(np.frombuffer(cols["r"], dtype=float)))),
            f"reference file {path!r} has non-finite values")
    dt = np.diff(t)
    require(abs(t[0]) <= 1e-12 and bool(np.all(dt > 0)), f"reference file {path!r}: t must start at 0 and increase")
    spacing = float(np.mean(dt))
    require(bool(np.all(np.abs(dt - spacing) <= 1e-6 * spacing)), f"reference file {path!r}: t must be uniformly spaced")
    if T is not None:
        require(abs(spacing - T) <= 1e-6 * T, f"reference file {path!r}: sample spacing {spacing!r} s differs from T = {T!r} s")
        spacing = T
    vel = np.frombuffer(cols["velocity"], dtype=float) if "velocity" in cols else None
    return from_samples(np.frombuffer(cols["r"], dtype=float), spacing, velocity=vel, name=f"csv:{path}")


__all__ = ["MAX_SAMPLES", "Reference", "from_samples", "load_csv", "out_and_back", "paper", "point_to_point", "quintic",
           "samples_in"]
