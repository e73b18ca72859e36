"""Identification (`mjilc.servo.identify`, docs/servo.md "Identification"): the twin experiment, the protocol,
the outputs and the refusals."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.servo.bam import LogBatch, mae, rollout
from mjilc.servo.identify import fit, identify, split_logs
from mjilc.servo.logs import data_dir, load_logs
from mjilc.servo.model import ServoParams, read_params

PROCESSED = data_dir() / "processed"
TRAIN = ["2026-01-15_10h28m10.json", "2026-01-15_10h28m49.json", "2026-01-15_10h29m37.json"]  # one per trajectory
NOISE = 2e-3  # [rad] the twin's measurement noise: ~8 encoder counts (4096 per turn: 1.5 mrad per count)


def twin_logs(params: ServoParams, files: list[str], seed: int) -> list:
    """Synthetic logs: the real logs' goals and torque states, the position our bam engine gives with `params`
    plus seeded white noise of standard deviation NOISE (entry 0 kept exact: the free run starts there)."""
    logs = load_logs([PROCESSED / f for f in files])
    q = rollout(params, LogBatch.of(logs))[0]
    rng = np.random.default_rng(seed)
    out = []
    for i, log in enumerate(logs):
        noisy = q[i, : log.N] + NOISE * rng.standard_normal(log.N)
        noisy[0] = log.position[0]
        out.append(replace(log, position=noisy))
    return out


@pytest.mark.parametrize("model", ["m1", "ours"])
def test_twin_experiment_recovers_the_parameters_within_3_sigma(model):
    # known parameters (BAM's published file; ours: M3's with ours' extra terms), a synthetic log with seeded
    # white noise, a fit started 2 % off (and q_offset 4 mrad off; the least-squares fit is local: from 5 % off
    # the M1 twin lands in a local minimum at rms 3.1 mrad, docs/servo.md): with white noise the residuals are
    # independent, so
    # s^2 (J^T J)^-1 is the right covariance and every parameter must land within 3 sigma of the truth (a
    # 0.27 % chance per parameter of a false failure for a normal estimate; the seed is fixed, so the test is
    # deterministic)
    if model == "m1":
        truth = read_params(data_dir() / "bam-params" / "m1.json")
    else:
        m3 = read_params(data_dir() / "bam-params" / "m3.json").values()
        truth = ServoParams(model="ours", **m3, r_temp=0.02)  # R 20 % up over the logs' 10 K
    logs = twin_logs(truth, TRAIN, seed=7)
    start = truth.with_values(**{k: v * 1.02 if k != "q_offset" else v + 0.004 for k, v in truth.values().items()})
    f = fit(logs, model, x0=start)
    assert f.converged
    # the residual is the noise alone: its rms within 2 % of NOISE (10^4 samples: the rms of sigma-normal
    # samples has a relative spread of 1/sqrt(2 m) = 0.7 %)
    assert f.rms == pytest.approx(NOISE, rel=0.02)
    assert abs(f.rho) < 0.05  # white: the lag-1 autocorrelation of 10^4 samples is ~ 1/sqrt(m) = 0.01
    for k, v in truth.values().items():
        assert abs(f.params.values()[k] - v) <= 3 * f.sigma[k], (k, f.params.values()[k], v, f.sigma[k])
        assert f.sigma[k] < 0.05 * max(abs(v), 0.01)  # and the interval is informative (not a huge sigma)


def test_split_by_kp_and_its_refusals():
    logs = load_logs(sorted(PROCESSED.glob("*.json")))
    train, held = split_logs(logs, 800.0)
    assert [log.kp for log in held] == [800.0] * 3 and len(train) == 9
    assert split_logs(logs, None) == (logs, [])
    with pytest.raises(ConfigError, match="no log has that kp"):
        split_logs(logs, 300.0)
    with pytest.raises(ConfigError, match="nothing is left to fit"):
        split_logs(held, 800.0)


def test_identify_writes_what_replay_reads(tmp_path, capsys):
    files = [str(PROCESSED / f) for f in ("2026-01-15_10h28m10.json", "2026-01-15_10h29m47.json")]
    out = tmp_path / "id"
    rc = main(["identify", *files, "--model", "m1", "--out", str(out), "--progress"])
    assert rc == 0
    data = json.loads((out / "identify.json").read_text())
    # --progress: one tqdm line for the fit (stderr is not a terminal here); its last state counts what
    # least_squares reports as nfev (our count of residual calls, scipy's own count: the same calls)
    first = capsys.readouterr()
    err = first.err
    last = err.split("\n")[0].split("\r")[-1]
    assert err.count("\n") == 1 and last.startswith("fit m1, rms "), err
    assert re.search(r"mrad: (\d+) evaluations", last).group(1) == str(data["nfev"]), last
    assert data["model"] == "m1" and data["converged"] and data["status"] >= 1
    assert [r["file"] for r in data["training"]] == ["2026-01-15_10h28m10.json"]
    assert [r["file"] for r in data["held_out"]] == ["2026-01-15_10h29m47.json"]
    for p in data["parameters"].values():
        lo, hi = p["interval95"]
        assert lo < p["value"] < hi
    assert {f.name for f in out.iterdir()} >= {"identified.toml", "identify.json", "identify.rrd",
                                               "2026-01-15_10h28m10.png", "2026-01-15_10h29m47.png"}
    # the TOML replays at the MAE identify.json states (the same engine: to rounding)
    params = read_params(out / "identified.toml")
    logs = load_logs(files)
    b = LogBatch.of(logs)
    maes = mae(rollout(params, b), b)[0]
    assert maes[0] == pytest.approx(data["training"][0]["mae"], rel=1e-12)
    assert maes[1] == pytest.approx(data["held_out"][0]["mae"], rel=1e-12)
    assert main(["replay", str(out / "identified.toml"), *files, "--out", str(tmp_path / "r")]) == 0
    replayed = json.loads((tmp_path / "r" / "replay.json").read_text())
    assert replayed["logs"][1]["mae"] == pytest.approx(data["held_out"][0]["mae"], rel=1e-12)
    from recordings import read_entity_paths

    assert {"servo/2026-01-15_10h29m47/measured", "servo/2026-01-15_10h29m47/simulated"} <= read_entity_paths(
        out / "identify.rrd")
    printed = first.out + capsys.readouterr().out
    assert "identified m1 (converged" in printed


@pytest.mark.parametrize("argv, message", [
    (["identify", "nope.json"], "no such log file"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), "--model", "m9"], "invalid choice"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), "--validate-kp", "-3"], "kp >= 0"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), "--validate-kp", "nan"], "finite"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json")], "no log has that kp"),
    (["identify", str(PROCESSED / "2026-01-15_10h29m47.json")], "nothing is left to fit"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), "--validate-kp", "none", "--loto"],
     "at least 2 trajectories"),
    (["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), str(PROCESSED / "2026-01-15_10h28m10.json"),
      "--validate-kp", "none"], "two logs are named"),
])
def test_bad_logs_and_options_are_one_line_and_exit_2(argv, message, tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()  # refused before anything ran


def test_bad_log_content_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"mass": 0.49, "length": 0.1, "kp": 100, "vin": 7.4, "entries": [{"timestamp": 0}]}')
    assert main(["identify", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.json" in err


def test_a_non_empty_out_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "x").write_text("x")
    assert main(["identify", str(PROCESSED / "2026-01-15_10h28m10.json"), "--validate-kp", "none",
                 "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err


SHIPPED = data_dir() / "identified.toml"
ALL = sorted(PROCESSED.glob("*.json"))


def test_the_shipped_model_replays_at_the_mae_it_and_the_docs_state():
    import tomllib

    fit_table = tomllib.loads(SHIPPED.read_text())["fit"]
    params = read_params(SHIPPED)
    assert params.model == "ours"
    logs = load_logs(ALL)
    train, held = split_logs(logs, 800.0)
    for group, key in ((train, "mean_mae_training_rad"), (held, "mean_mae_held_out_rad")):
        b = LogBatch.of(group)
        assert float(np.mean(mae(rollout(params, b), b)[0])) == pytest.approx(fit_table[key], rel=1e-12)
    # docs/servo.md states 26.78 mrad training, 60.03 mrad on the kp-800 logs (two decimals: 5e-6 rad)
    assert fit_table["mean_mae_training_rad"] == pytest.approx(0.02678, abs=5e-6)
    assert fit_table["mean_mae_held_out_rad"] == pytest.approx(0.06003, abs=5e-6)


@pytest.mark.slow
def test_the_shipped_model_is_what_the_documented_command_makes(tmp_path):
    # docs/servo.md: `mjilc identify mjilc/data/bam-xl330/processed/*.json --out DIR` then copy DIR/identified.toml.
    # The fit is deterministic on one machine (same arithmetic); across BLAS builds the trust-region path may
    # differ in the last bits, which a rough landscape can amplify: parameters to 1e-4 relative
    result = identify(ALL, out=tmp_path / "id", figures=False, recording=False, progress=False)
    assert result["converged"]
    made = read_params(tmp_path / "id" / "identified.toml").values()
    for k, v in read_params(SHIPPED).values().items():
        assert made[k] == pytest.approx(v, rel=1e-4), k


def test_r_of_t_in_the_engine_is_at_temperature_for_a_constant_temperature():
    # a log held at 40 deg C: the engine's per-sample R(T) must equal the model at that one temperature, exactly
    # R (1 + r_temp * 10 K) in both (the same multiplication: equal to rounding, 1e-12 rad)
    from mjilc.servo.model import T_REF, at_temperature

    ours = read_params(SHIPPED)
    log = load_logs([PROCESSED / TRAIN[0]])[0]
    hot = replace(log, temp=np.full(log.N, 40.0))
    q_t = rollout(ours, [hot])[0, 0]
    fixed = at_temperature(ours, 40.0)
    assert fixed.R == pytest.approx(ours.R * (1 + ours.r_temp * (40.0 - T_REF)), rel=1e-15) and fixed.r_temp == 0
    np.testing.assert_allclose(rollout(fixed, [hot])[0, 0], q_t, rtol=0, atol=1e-12)
    assert not np.allclose(rollout(ours, [log])[0, 0], q_t, atol=1e-3)  # the logged temperature matters
    assert at_temperature(read_params(data_dir() / "bam-params" / "m3.json"), 40.0).R == pytest.approx(
        read_params(data_dir() / "bam-params" / "m3.json").R, rel=0)  # BAM's models have no R(T)
