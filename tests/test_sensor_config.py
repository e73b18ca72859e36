"""[sensor] in experiment files (docs/sensors.md): the keys, the defaults (the robot's own sensor), [noise] as the
Gaussian sensor's alias, one-line refusals with exit 2 before anything runs, and the PD's answer to an encoder in
the up-front checks."""

import math
import textwrap

import numpy as np
import pytest

from mjilc.cli import main
from mjilc.io.config import build
from mjilc.errors import ConfigError
from mjilc.model.robot import puma560, single_joint, two_link
from mjilc.model.sensors import (PAPER_NOISE_VARIANCE, PUMA560_COUNTS_PER_DEGREE, PUMA560_NOISE_COUNTS, Encoder,
                           GaussianNoise)

SHORT = {"experiment": {"iterations": 1}, "reference": {"duration": 0.5}}


def exp_of(**tables):
    return build({**SHORT, **tables})


def test_the_defaults_are_the_robots_own_sensor():
    assert exp_of().sensor == GaussianNoise(PAPER_NOISE_VARIANCE) == single_joint().sensor  # eq. 30
    assert exp_of().noise_variance == PAPER_NOISE_VARIANCE
    assert "sensor" not in exp_of().config  # the single joint's resolved file is as before (regression records)
    arm = exp_of(plant={"robot": "puma560"})
    assert arm.sensor == puma560().sensor == Encoder.per_degree(PUMA560_COUNTS_PER_DEGREE, PUMA560_NOISE_COUNTS)
    np.testing.assert_allclose(arm.sensor.quanta(6), np.radians(1.0 / np.array(PUMA560_COUNTS_PER_DEGREE)),
                               rtol=1e-15)  # q = 1 degree / counts per degree, in rad (2 pi/(360 c))
    assert arm.config["sensor"]["kind"] == "encoder" and arm.config["sensor"]["noise_counts"] == 0.25
    assert exp_of(plant={"robot": "two_link"}).sensor == two_link().sensor == GaussianNoise()


def test_noise_is_the_gaussian_sensors_alias():
    a = exp_of(noise={"variance": 1e-6})
    b = exp_of(sensor={"kind": "noise", "variance": [1e-6]})
    assert a.sensor == b.sensor == GaussianNoise(1e-6) and a.noise_variance == b.noise_variance == 1e-6
    arm = exp_of(plant={"robot": "puma560"}, noise={"variance": 2.5e-5})  # the arm's paper-noise option
    assert arm.sensor == GaussianNoise(2.5e-5)
    per = exp_of(plant={"robot": "puma560"}, sensor={"kind": "noise", "variance": [1e-6] * 6})
    assert per.sensor == GaussianNoise((1e-6,) * 6) and per.noise_variance == (1e-6,) * 6


def test_encoder_keys():
    e = exp_of(sensor={"kind": "encoder", "counts_per_rev": [4096], "noise_counts": 0.1}).sensor
    assert e == Encoder(4096.0, 0.1)
    d = exp_of(sensor={"kind": "encoder", "counts_per_degree": [10.0]}).sensor
    assert d == Encoder(3600.0, 0.0)  # noise_counts absent: Encoder's default 0 (no robot encoders)
    arm = exp_of(plant={"robot": "puma560"}, sensor={"kind": "encoder", "noise_counts": 0.0}).sensor
    assert arm == Encoder(puma560().sensor.counts_per_rev, 0.0)  # the robot's counts, this Gaussian part
    per = exp_of(plant={"robot": "puma560"}, sensor={"kind": "encoder", "counts_per_rev": [1000, 2000, 3000, 4000,
                                                                                          5000, 6000]}).sensor
    assert per.counts_per_rev == (1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0)
    assert per.noise_counts == PUMA560_NOISE_COUNTS  # the robot's encoders' Gaussian part unless given


@pytest.mark.parametrize("table, match", [
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [0]', "sensor counts = 0.0 must be finite and > 0"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [-4096]', "must be finite and > 0"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [nan]', "sensor.counts_per_rev = [nan]  must contain finite"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [inf]', "must contain finite numbers only"),
    ('[sensor]\nkind = "encoder"\ncounts_per_degree = [0.0]', "sensor counts_per_degree = 0.0 must be finite and > 0"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [4096]\nnoise_counts = -0.1', "noise_counts = -0.1 must be"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [4096]\nnoise_counts = nan', "sensor.noise_counts = nan"),
    ('[sensor]\nkind = "encoder"', "sensor.counts_per_rev or sensor.counts_per_degree is required"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [4096]\ncounts_per_degree = [10]', "not both"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [4096, 2048]', "must have one value or 1"),
    ('[sensor]\nkind = "noise"\ncounts_per_rev = [4096]', "sensor.counts_per_rev is not a key of kind"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [4096]\nvariance = [1e-6]', "sensor.variance is not a key"),
    ('[sensor]\nkind = "noise"\nvariance = [-1e-6]', "sensor.variance = [-1e-06] rad^2 must be >= 0"),
    ('[sensor]\nkind = "laser"', "sensor.kind = \"laser\" must be one of"),
    ('[sensor]\ncounts_per_rev = [4096]', "sensor.kind is required"),
    ('[sensor]\nkind = "noise"\n[noise]\nvariance = 1e-6', "not both"),
    ('[sensor]\nkind = "encoder"\ncounts_per_rev = [1e-12]', "makes the PD's torque reach"),
])
def test_a_bad_sensor_is_one_line_and_exit_2_before_anything_runs(tmp_path, capsys, table, match):
    path = tmp_path / "bad.toml"
    path.write_text('[experiment]\niterations = 1\n' + table + "\n")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: "), err
    assert match.replace("  ", " ") in err, err
    assert "Traceback" not in err and not out.exists()


def test_bad_counts_are_refused_on_the_arm_too(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[plant]\nrobot = "puma560"\n[sensor]\nkind = "encoder"\n'
                    'counts_per_degree = [173.92, 239.59, 0, 211.21, 199.79, 106.51]\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "must be finite and > 0" in err, err


def test_the_pds_answer_to_an_encoder_is_its_quantum():
    # (|K_P| + 2 |K_D|/T) q (1/2 + 5 noise_counts) against the paper's (|K_P| + 2 |K_D|/T) 5 sigma
    kp, kd, T = 1000.0, 60.0, 0.01
    gain = kp + 2 * kd / T
    q = 2 * math.pi / 4096
    assert Encoder(4096, 0.2).noise_torque(kp, kd / T) == pytest.approx(gain * q * 1.5, rel=1e-15)
    assert GaussianNoise(2.5e-5).noise_torque(kp, kd / T) == pytest.approx(gain * 5 * 5e-3, rel=1e-15)
    # the PUMA 560's joint 6 (the coarsest, 106.51 counts per degree) at the default Gaussian part: its bound is
    # 1.75 q6 = 2.9e-4 rad against the paper's 5 sigma = 2.5e-2 rad, 87x less
    enc = puma560().sensor
    ratio = GaussianNoise().noise_torque(kp, kd / T, 6) / enc.noise_torque(kp, kd / T, 6)
    assert ratio == pytest.approx(5 * 5e-3 / (math.radians(1 / 106.51) * 1.75), rel=1e-12) and ratio > 80


def test_the_example_files_sensors():
    from mjilc.io.config import load

    assert load("examples/puma560.toml").sensor == puma560().sensor  # the default: the encoders
    assert load("examples/puma560-pid.toml").sensor == GaussianNoise(2.5e-5)  # its [noise] table
    assert load("examples/paper.toml").sensor == GaussianNoise()
