"""Sensors (mjilc.model.sensors, docs/sensors.md): the encoder's quantisation against closed forms, the Gaussian sensor
against eq. 30's draws, bad counts refused in one line."""

import math

import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.control.loop import measurement_noise
from mjilc.model.sensors import PAPER_NOISE_VARIANCE, PUMA560_COUNTS_PER_DEGREE, Encoder, GaussianNoise, measure, quantize


def test_a_ramp_reads_as_a_staircase_of_one_count_per_quantum():
    enc = Encoder(counts_per_rev=4096)
    q = 2 * math.pi / 4096
    x = np.linspace(-3.3 * q, 7.6 * q, 10_001)  # a slow ramp over 10.9 counts
    y = measure(enc, x, np.zeros_like(x))
    # closed form: the reading is the nearest count, and it changes exactly where x crosses (k + 1/2) q
    k = np.floor(x / q + 0.5)
    assert np.array_equal(y, k * q)
    steps = np.flatnonzero(np.diff(y))
    assert np.allclose(np.diff(y)[steps], q, rtol=1e-12)  # every step is one count up (rounding of k q only)
    assert np.all(x[steps] < (k[steps] + 0.5) * q) and np.all(x[steps + 1] >= (k[steps] + 0.5) * q)
    assert len(steps) == 11  # the levels -3 .. 8: 12 levels, 11 steps
    assert np.all(np.abs(y - x) <= q / 2 * (1 + 1e-12))


@pytest.mark.parametrize("x0", [0.0, 0.123456, -2.5])
def test_the_error_of_a_dense_sweep_over_one_quantum_is_uniform(x0):
    """x = x0 + (j / M) q, j = 0 .. M-1: the errors e = y - x are M points spaced q/M across [-q/2, q/2), so
    (closed form, for any x0) their variance is q^2 (1 - 1/M^2) / 12 and their mean lies within q / (2M) of 0."""
    enc = Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE[0])
    q = enc.quanta(1)[0]
    M = 4000
    x = x0 + np.arange(M) / M * q
    e = measure(enc, x, np.zeros(M)) - x
    assert np.all(np.abs(e) <= q / 2 * (1 + 1e-9))
    assert abs(e.mean()) <= q / (2 * M) * (1 + 1e-6)
    # 1e-6 relative: the M errors carry the rounding of x0 + j q / M (|x0| / q up to ~2.5e4 counts here)
    assert e.var() == pytest.approx(q**2 * (1 - 1 / M**2) / 12, rel=1e-6)


def test_puma560_joint_1_counts_give_the_tabled_quantum():
    enc = Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE)
    q = enc.quanta(6)
    assert q[0] == pytest.approx(1.0035e-4, rel=1e-4)  # 2 pi / (173.92 * 360) = 1.0035e-4 rad
    assert np.allclose(q, np.radians(1.0) / np.array(PUMA560_COUNTS_PER_DEGREE), rtol=1e-15)
    # the uniform error's standard deviation, q / sqrt(12), against the paper's sigma = 5 mrad: about 170 x below
    assert math.sqrt(2.5e-5) / (q[0] / math.sqrt(12)) == pytest.approx(172.6, rel=1e-3)


def test_the_gaussian_sensor_is_eq_30_bit_for_bit():
    x = np.linspace(0.0, 1.0, 400)
    v = measurement_noise(400, GaussianNoise().variances(1)[0], 7)
    assert np.array_equal(measure(GaussianNoise(), x, v), x + v)
    assert GaussianNoise().quanta(1) is None


def test_the_encoders_gaussian_part_is_in_counts_and_dithers():
    enc = Encoder(counts_per_rev=1000, noise_counts=0.5)
    q = 2 * math.pi / 1000
    assert enc.variances(2) == pytest.approx([(0.5 * q) ** 2] * 2)
    x = np.full(200_000, 0.3 * q)  # a constant angle 0.3 counts from a level
    v = measurement_noise(x.size, enc.variances(1)[0], 3)
    y = measure(enc, x, v)
    assert set(np.unique(np.round(y / q))) <= set(range(-4, 5))  # readings on the count grid only
    # dithered, the mean reading is close to x: the quantiser's bias for Gaussian dither is, to first order,
    # (q / pi) exp(-2 pi^2 sigma^2) sin(2 pi x / q) = 2.2e-3 q at sigma = 0.5 counts, x = 0.3 q; the sample mean's
    # own scatter is sqrt(sigma^2 + 1/12) q / sqrt(2e5) = 1.3e-3 q, 5 standard errors 6.5e-3 q: bound 9e-3 q
    assert abs(y.mean() - x[0]) <= 9e-3 * q
    # without dither the same angle always reads the level below it: a bias of the whole 0.3 counts
    assert np.all(measure(Encoder(counts_per_rev=1000), x[:10], np.zeros(10)) == 0.0)


def test_quantize_per_joint():
    q = np.array([0.1, 0.25])
    y = quantize(np.array([[0.14, 0.13], [0.16, 0.37]]), q)
    assert np.allclose(y, [[0.1, 0.25], [0.2, 0.25]])


@pytest.mark.parametrize("counts", [0, -4096, math.nan, math.inf, True, (4096, 0), ()])
def test_bad_counts_are_one_line(counts):
    with pytest.raises(ConfigError) as info:
        Encoder(counts_per_rev=counts)
    msg = str(info.value)
    assert "\n" not in msg and "must be finite and > 0" in msg and repr(counts) in msg


@pytest.mark.parametrize("counts", [0.0, -173.92, math.nan])
def test_bad_counts_per_degree_are_one_line(counts):
    with pytest.raises(ConfigError, match=r"counts_per_degree = .* must be finite and > 0"):
        Encoder.per_degree(counts)


@pytest.mark.parametrize("sigma", [-0.1, math.nan, math.inf, "0.1"])
def test_bad_noise_counts_are_one_line(sigma):
    with pytest.raises(ConfigError, match=r"noise_counts = .* must be a finite number >= 0"):
        Encoder(counts_per_rev=4096, noise_counts=sigma)


@pytest.mark.parametrize("variance", [-1e-5, math.nan, True])
def test_bad_variance_is_one_line(variance):
    with pytest.raises(ConfigError, match=r"sensor variance = .* must be finite and >= 0"):
        GaussianNoise(variance)


def test_per_joint_counts_must_match_the_joints():
    with pytest.raises(ConfigError, match="must be a number or 6 values"):
        Encoder(counts_per_rev=(4096, 4096)).quanta(6)


def test_the_velocity_estimate_from_encoder_readings_is_within_its_closed_form_bound():
    # estimate_velocity is linear in y (a Savitzky-Golay derivative), so est(y) - est(x) = H (y - x) with H its
    # matrix (columns: the estimates of unit impulses); with noise_counts = 0 the reading's error is at most q/2
    # in every sample, hence |est(y) - est(x)| <= max_n sum_m |H[n, m]| q/2 sample by sample (a hard bound)
    from mjilc.learning.friction_model import estimate_velocity

    T, N = 0.01, 400
    t = np.arange(N) * T
    x = 0.5 * (1 - np.cos(np.pi * t))  # the paper's reference (docs/sensors.md, "The velocity estimate")
    H = np.stack([estimate_velocity(np.eye(N)[k], T) for k in range(N)], axis=1)
    for counts in PUMA560_COUNTS_PER_DEGREE:
        enc = Encoder.per_degree(counts)
        q = enc.quanta(1)[0]
        y = measure(enc, x, np.zeros(N))
        np.testing.assert_allclose(estimate_velocity(y, T) - estimate_velocity(x, T), H @ (y - x), rtol=0,
                                   atol=1e-12)  # linearity, to rounding (|H| ~ 1/T, |y - x| ~ 1e-4)
        bound = np.abs(H).sum(axis=1) * q / 2
        assert np.all(np.abs(estimate_velocity(y, T) - estimate_velocity(x, T)) <= bound * (1 + 1e-9))
        # the paper's sigma = 5 mrad gives an estimate error of sigma ||H[n]||_2 (RMS): the encoder's bound is
        # below it at every interior sample (the ends use one-sided fits with larger gains, but so does the noise)
        sigma = math.sqrt(PAPER_NOISE_VARIANCE)
        assert np.all(bound < sigma * np.sqrt((H ** 2).sum(axis=1)))
