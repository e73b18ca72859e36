"""What the controller and the learner see of a joint angle: the sensor model (docs/sensors.md).

A sensor turns the true joint angle x [rad] of every sample into the measurement y [rad]:

    noise    y = x + v                        v ~ N(0, sigma^2) per joint, sigma^2 = `variance` (paper eq. 30)
    encoder  y = q * round((x + v) / q)       q = 2 pi / counts_per_rev [rad], the quantum of one count;
                                              v ~ N(0, (noise_counts * q)^2), an optional electrical part

The encoder rounds to the nearest count (a mid-tread quantiser: a reading of 0 for |x| < q/2). For an angle that
varies over many counts, its error y - x is uniform on [-q/2, q/2): zero mean, standard deviation q / sqrt(12).
With noise_counts = 0 it is deterministic: seeds then change nothing a sensor sees. A small Gaussian part (a
fraction of a count) dithers the quantiser, so seeds still differ.

v is drawn exactly as `measurement_noise` draws it (one `numpy.random.default_rng(seed)`, the same numbers for any
variance), so the Gaussian sensor reproduces the former `noise_variance` path bit for bit, and an encoder at a
seed sees the same dither realisation at every noise level.

Counts are given per revolution or per degree of the joint (`Encoder.per_degree`), positive and finite; a
direction convention (the PUMA 560 table's negative counts on joints 1 and 3) is not part of the quantum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError, require
from .edge import joint_value

PAPER_NOISE_VARIANCE: float = 2.5e-5  # [rad^2], paper Section 6 (eq. 30's variance); typed here only
# The PUMA 560's default sensor's Gaussian part, in counts (docs/sensors.md, "The arm's default sensor")
PUMA560_NOISE_COUNTS: float = 0.25

# The PUMA 560's encoder counts per joint degree, joints 1-6, from the Unimate controller's conversion table
# (docs/sensors.md gives the source and its caveats; magnitudes: the table's signs are directions).
PUMA560_COUNTS_PER_DEGREE = (173.92, 239.59, 149.18, 211.21, 199.79, 106.51)


def _per_joint(name: str, value: Any, n: int, unit: str) -> np.ndarray:
    """`value` (a number or n numbers) as an array (n,), or ConfigError naming `name`."""
    a = np.asarray(value, dtype=float) if not isinstance(value, bool) else np.asarray(np.nan)
    if a.ndim == 0:
        a = np.full(n, float(a))
    require(a.shape == (n,), f"{name} must be a number or {n} values (one per joint), got {value!r}")
    return a


@dataclass(frozen=True)
class GaussianNoise:
    """y = x + v, v ~ N(0, variance) per joint (paper eq. 30).

    Parameters
    ----------
    variance : float or tuple of float
        [rad^2], one value for every joint or one per joint; finite and >= 0. The paper's is 2.5e-5.
    """

    variance: float | tuple[float, ...] = PAPER_NOISE_VARIANCE

    def __post_init__(self) -> None:
        v = np.atleast_1d(np.asarray(self.variance, dtype=float)) if not isinstance(self.variance, bool) else None
        if v is None or v.ndim != 1 or not np.all(np.isfinite(v)) or not np.all(v >= 0):
            raise ConfigError(f"sensor variance = {self.variance!r} rad^2 must be finite and >= 0 (one value, or one "
                              "per joint), e.g. 2.5e-5")

    kind = "noise"

    def variances(self, n: int) -> np.ndarray:
        """The Gaussian part's variance per joint [rad^2], shape (n,)."""
        return _per_joint("sensor variance", self.variance, n, "rad^2")

    def quanta(self, n: int) -> None:
        """No quantisation."""
        return None

    def noise_variance(self, n: int) -> Any:
        """The variance as `measurement_noise` takes it: `variance` as given (a number or n values) [rad^2]."""
        return self.variance if np.ndim(self.variance) == 0 else tuple(float(x) for x in self.variance)

    def noise_torque(self, kp: float, kd_T: float, n: int = 1) -> float:
        """What the PD answers to this sensor's error, (|K_P| + 2 |K_D|/T) times 5 standard deviations [N m]
        (the largest over joints): the up-front bound of `mjilc.io.config`."""
        return (abs(kp) + 2 * abs(kd_T)) * 5 * float(np.sqrt(np.max(self.variances(n))))


@dataclass(frozen=True)
class Encoder:
    """y = q round((x + v) / q): a quantising encoder, q = 2 pi / counts_per_rev, plus an optional Gaussian part.

    Parameters
    ----------
    counts_per_rev : float or tuple of float
        Counts per revolution of the joint, one value for every joint or one per joint; finite and > 0.
    noise_counts : float
        Standard deviation of the electrical noise before quantisation, in counts (>= 0, e.g. 0.1); 0 makes the
        sensor deterministic.
    """

    counts_per_rev: float | tuple[float, ...]
    noise_counts: float = 0.0

    kind = "encoder"

    def __post_init__(self) -> None:
        c = self.counts_per_rev
        a = np.atleast_1d(np.asarray(c, dtype=float)) if not isinstance(c, bool) else None
        if a is None or a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or not np.all(a > 0):
            raise ConfigError(f"sensor counts = {c!r} must be finite and > 0 (counts per revolution, or per degree "
                              "with counts_per_degree), one value or one per joint; e.g. counts_per_rev = 4096")
        s = self.noise_counts
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not math.isfinite(s) or s < 0:
            raise ConfigError(f"sensor noise_counts = {s!r} must be a finite number >= 0 (a standard deviation in "
                              "counts, e.g. 0.1)")

    @classmethod
    def per_degree(cls, counts_per_degree: float | tuple[float, ...], noise_counts: float = 0.0) -> Encoder:
        """An encoder from counts per degree of the joint (e.g. `PUMA560_COUNTS_PER_DEGREE`)."""
        c = counts_per_degree
        a = np.atleast_1d(np.asarray(c, dtype=float)) if not isinstance(c, bool) else None
        if a is None or a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or not np.all(a > 0):
            raise ConfigError(f"sensor counts_per_degree = {c!r} must be finite and > 0, one value or one per joint; "
                              "e.g. 173.92")
        rev = a * 360.0
        return cls(counts_per_rev=float(rev[0]) if np.ndim(c) == 0 else tuple(float(x) for x in rev),
                   noise_counts=noise_counts)

    def quanta(self, n: int) -> np.ndarray:
        """The quantum q = 2 pi / counts_per_rev of each joint [rad], shape (n,)."""
        return 2.0 * math.pi / _per_joint("sensor counts_per_rev", self.counts_per_rev, n, "")

    def variances(self, n: int) -> np.ndarray:
        """The Gaussian part's variance per joint [rad^2]: (noise_counts q)^2, shape (n,)."""
        return (self.noise_counts * self.quanta(n)) ** 2

    def noise_variance(self, n: int) -> Any:
        """The Gaussian part's variance as `measurement_noise` takes it: a float for n = 1, else (n,) [rad^2]."""
        v = self.variances(n)
        return joint_value(v, n)

    def noise_torque(self, kp: float, kd_T: float, n: int = 1) -> float:
        """What the PD answers to the reading [N m], the largest over joints: the reading's error is at most half
        a quantum q plus 5 standard deviations of the Gaussian part, |y - x| <= q (1/2 + 5 noise_counts), so the
        PD's answer is (|K_P| + 2 |K_D|/T) q (1/2 + 5 noise_counts): the quantum, not 5 sigma of eq. 30."""
        q = float(np.max(self.quanta(n)))
        return (abs(kp) + 2 * abs(kd_T)) * q * (0.5 + 5.0 * self.noise_counts)


Sensor = GaussianNoise | Encoder
SENSOR_KINDS: tuple[str, ...] = ("noise", "encoder")


def check_sensor(sensor: Any, name: str = "sensor") -> Sensor:
    """`sensor` if it is a `GaussianNoise` or an `Encoder`, else ConfigError naming `name`."""
    if not isinstance(sensor, (GaussianNoise, Encoder)):
        raise ConfigError(f"{name} must be an mjilc.model.sensors.GaussianNoise or Encoder, got {type(sensor).__name__}")
    return sensor


def puma560_encoders(noise_counts: float = PUMA560_NOISE_COUNTS) -> Encoder:
    """The PUMA 560's encoders (`PUMA560_COUNTS_PER_DEGREE`) with a Gaussian part of `noise_counts` counts."""
    return Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE, noise_counts=noise_counts)


def quantize(y: np.ndarray, quantum: np.ndarray | float) -> np.ndarray:
    """q round(y / q), elementwise (numpy's round: halves to even, a set of measure zero) [rad]."""
    q = np.asarray(quantum, dtype=float)
    return q * np.round(np.asarray(y, dtype=float) / q)


def measure(sensor: Sensor, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The measurement y of true angles x given the Gaussian part v (same shape; (N,) or (N, n)) [rad]."""
    x = np.asarray(x, dtype=float)
    n = math.prod(x.shape[1:])  # (N,): one joint, (N, n): n
    q = sensor.quanta(n)
    y = x + v
    if q is None:
        return y
    return quantize(y, q)  # (n,) against the last axis; for one joint's (N,) the one quantum broadcasts


__all__ = ["Encoder", "GaussianNoise", "PAPER_NOISE_VARIANCE", "PUMA560_COUNTS_PER_DEGREE", "PUMA560_NOISE_COUNTS",
           "SENSOR_KINDS", "Sensor", "check_sensor", "measure", "puma560_encoders", "quantize"]
