"""The learners' velocity estimate (mjilc.learning.friction_model.estimate_velocity) from quantised positions: the RMS error
against the true velocity, encoder readings against the paper's noise (docs/sensors.md, "The velocity estimate").

    python scripts/sensor_velocity.py

The paper's setting (estimate_velocity's docstring): x = 0.5 (1 - cos pi t), T = 0.01 s, 400 samples; the PUMA
560's joint-1 and joint-6 quanta (the finest and the coarsest), with the default 0.25 counts of Gaussian part and
with none; the paper's sigma = 5 mrad; 50 seeds each. Windows: the default 0.4 s and shorter ones. The noise
part's prediction for a linear filter h: sigma_e ||h|| with sigma_e^2 = q^2/12 + (noise_counts q)^2.
"""

from __future__ import annotations

import math

import numpy as np

from mjilc.learning.friction_model import estimate_velocity
from mjilc.control.loop import measurement_noise
from mjilc.model.sensors import PAPER_NOISE_VARIANCE, PUMA560_COUNTS_PER_DEGREE, Encoder, GaussianNoise, measure

__all__ = ["rms_errors"]

T, N = 0.01, 400
t = np.arange(N) * T
x = 0.5 * (1 - np.cos(np.pi * t))
xd = 0.5 * np.pi * np.sin(np.pi * t)
SEEDS = range(50)


def rms_errors(sensor, window: float, method: str = "savgol") -> tuple[float, float]:
    """(mean over seeds of the RMS error of the estimate [rad/s], its worst seed)."""
    errs = []
    for s in SEEDS:
        v = measurement_noise(N, sensor.noise_variance(1), s)
        y = measure(sensor, x, v)
        est = estimate_velocity(y, T, window=window) if method == "savgol" else estimate_velocity(y, T, method=method)
        errs.append(math.sqrt(float(np.mean((est - xd) ** 2))))
    return float(np.mean(errs)), float(np.max(errs))


def main() -> None:
    sensors = {
        "paper noise 5 mrad": GaussianNoise(PAPER_NOISE_VARIANCE),
        "PUMA j1 encoder, 0.25 counts": Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE[0], 0.25),
        "PUMA j1 encoder, 0 counts": Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE[0], 0.0),
        "PUMA j6 encoder, 0.25 counts": Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE[5], 0.25),
        "PUMA j6 encoder, 0 counts": Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE[5], 0.0),
    }
    cols = [("savgol", 0.4), ("savgol", 0.2), ("savgol", 0.1), ("gradient", None)]
    print("| sensor | " + " | ".join(f"{m} {w} s" if w else "central difference" for m, w in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for name, sensor in sensors.items():
        cells = [rms_errors(sensor, w or 0.4, m) for m, w in cols]
        print(f"| {name} | " + " | ".join(f"{a:.2e} (worst {b:.2e})" for a, b in cells) + " |")


if __name__ == "__main__":
    main()
