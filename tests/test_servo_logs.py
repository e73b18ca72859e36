"""The log reader (mjilc.servo.logs) against hand-made logs and the shipped data: the 16-bit wrap, torque-off
segments, resampling onto BAM's processed grid, .json.gz, malformed files (one line naming file and field)."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.servo.logs import data_dir, load_logs, read_log, resample, unwrap_register

DATA = data_dir()
NAMES = sorted(p.name for p in (DATA / "processed").glob("*.json"))


def _entry(t, q, *, load=0, te=True, goal=None, speed=0.0):
    return {"timestamp": t, "position": q, "speed": speed, "load": load, "input_volts": 7.4, "temp": 30,
            "goal_position": q if goal is None else goal, "torque_enable": te}


def _log(entries, **header):
    return {"mass": 0.49, "length": 0.1, "kp": 100, "vin": 7.4, "motor": "xl330", "trajectory": "hand",
            **header, "entries": entries}


def _write(tmp_path: Path, data, name="log.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_the_data_ships_twelve_raw_and_processed_logs_with_license_and_notice():
    assert len(NAMES) == 12
    assert sorted(p.name for p in (DATA / "raw").glob("*.json")) == NAMES
    assert sorted(p.name for p in (DATA / "bam-params").glob("*.json")) == [f"m{i}.json" for i in range(1, 7)]
    notice = (DATA / "NOTICE").read_text()
    assert "Rhoban/bam" in notice and "af22604" in notice and "Duclusaud" in notice and "Passault" in notice
    assert "Apache License" in (DATA / "LICENSE").read_text()


def test_unwrap_register_is_twos_complement_of_16_bits():
    assert unwrap_register(np.array([0, 1, 32767, 32768, 65535, 65534])).tolist() == [0, 1, 32767, -32768, -1, -2]


def test_a_raw_log_has_its_load_unwrapped(tmp_path):
    loads = [3, 0, 65535, 65000, 885, 65536 - 885]
    path = _write(tmp_path, _log([_entry(0.004 + 0.005 * i, 0.0, load=x) for i, x in enumerate(loads)]))
    log = read_log(path)
    assert not log.processed
    assert log.load.tolist() == [3, 0, -1, -536, 885, -885]


def test_torque_off_segments_are_half_open_index_ranges(tmp_path):
    te = [True, False, False, True, True, False, True, False]
    log = read_log(_write(tmp_path, _log([_entry(0.005 * i, 0.0, te=x) for i, x in enumerate(te)], dt=0.005)))
    assert log.torque_off_segments() == [(1, 3), (5, 6), (7, 8)]
    assert read_log(_write(tmp_path, _log([_entry(0.005 * i, 0.0) for i in range(3)], dt=0.005),
                           "on.json")).torque_off_segments() == []


def test_resampling_a_hand_made_raw_log_is_exact_on_linear_signals(tmp_path):
    # irregular timestamps, starting after 0; position and goal linear in t, so the linear resampling (and the
    # extrapolation to t = 0 from the first two entries) must give the line itself, to rounding (1e-15 rad)
    rng = np.random.default_rng(0)
    ts = 0.0035 + np.cumsum(rng.uniform(0.004, 0.006, 60))
    pos = lambda t: 0.2 + 3.0 * t  # noqa: E731
    te = ts < 0.15
    raw = _log([_entry(float(t), pos(float(t)), goal=-1.0 * float(t), te=bool(e), speed=3.0)
                for t, e in zip(ts, te)])
    log = resample(read_log(_write(tmp_path, raw)))
    grid = np.arange(0.0, ts[-1], 0.005)
    assert log.processed and log.dt == 0.005
    np.testing.assert_array_equal(log.t, grid)
    np.testing.assert_allclose(log.position, pos(grid), rtol=0, atol=1e-14)
    np.testing.assert_allclose(log.goal, -grid, rtol=0, atol=1e-14)
    assert log.position[0] == pytest.approx(0.2, abs=1e-14)  # t = 0 extrapolated
    # torque_enable is interpolated as 0/1 and kept where > 0.5: off from the first grid point past the midpoint
    # of the two raw entries around the switch
    k = int(np.argmin(te))
    mid = 0.5 * (ts[k - 1] + ts[k])
    np.testing.assert_array_equal(log.torque_enable, grid < mid)


def test_resampled_load_is_interpolated_after_the_unwrap(tmp_path):
    raw = _log([_entry(0.0, 0.0, load=2), _entry(0.01, 0.0, load=65534), _entry(0.02, 0.0, load=65534)])
    log = resample(read_log(_write(tmp_path, raw)))
    np.testing.assert_allclose(log.load, [2.0, 0.0, -2.0, -2.0][: log.N])  # through 0, never near 32768


@pytest.mark.parametrize("name", NAMES)
def test_resampled_raw_logs_equal_the_processed_ones(name):
    raw, processed = resample(read_log(DATA / "raw" / name)), read_log(DATA / "processed" / name)
    assert raw.N == processed.N
    np.testing.assert_array_equal(raw.t, processed.t)
    # BAM's processed files are this interpolation in double precision: agreement to rounding, far within 1e-9
    assert np.max(np.abs(raw.position - processed.position)) <= 1e-9
    assert np.max(np.abs(raw.goal - processed.goal)) <= 1e-9
    assert np.max(np.abs(raw.speed - processed.speed)) <= 1e-9
    np.testing.assert_array_equal(raw.torque_enable, processed.torque_enable)
    # processed load: unwrapped too; where it is not marked as straddling the wrap it is mostly the raw one
    assert np.all(np.abs(processed.load[processed.load_valid]) <= 885)


def test_lift_and_drop_logs_turn_the_torque_off_at_2_s_until_the_end():
    for name in NAMES:
        log = read_log(DATA / "processed" / name)
        segs = log.torque_off_segments()
        if log.trajectory == "lift_and_drop":
            assert len(segs) == 1 and segs[0][1] == log.N and log.t[segs[0][0]] == pytest.approx(2.0, abs=0.01)
        else:
            assert segs == []


def test_gzipped_logs_read_like_plain_ones(tmp_path):
    name = NAMES[1]
    gz = tmp_path / (name + ".gz")
    gz.write_bytes(gzip.compress((DATA / "processed" / name).read_bytes()))
    a, b = read_log(gz), read_log(DATA / "processed" / name)
    np.testing.assert_array_equal(a.position, b.position)
    assert a.name == name + ".gz" and a.kp == b.kp == 100


def test_load_logs_resamples_raw_and_keeps_the_order():
    logs = load_logs([DATA / "raw" / NAMES[3], DATA / "processed" / NAMES[0]])
    assert [log.name for log in logs] == [NAMES[3], NAMES[0]] and all(log.processed for log in logs)


BAD = [
    ("not json", "{", "not valid JSON"),
    ("a list", [], "must be a JSON object"),
    ("no kp", {k: v for k, v in _log([_entry(0, 0), _entry(1, 0)]).items() if k != "kp"}, "'kp' is missing"),
    ("no entries", {k: v for k, v in _log([]).items() if k != "entries"}, "'entries' is missing"),
    ("kp text", _log([_entry(0, 0), _entry(1, 0)], kp="100"), "kp must be a number"),
    ("one entry", _log([_entry(0, 0)]), "at least 2 entries"),
    ("no position", _log([_entry(0, 0), {k: v for k, v in _entry(1, 0).items() if k != "position"}]),
     "entries[1].position is missing"),
    ("nan speed", _log([_entry(0, 0), _entry(1, 0, speed=float("nan"))]), "entries[1].speed must be finite"),
    ("torque 1", _log([_entry(0, 0), _entry(1, 0, te=1)]), "entries[1].torque_enable must be true or false"),
    ("time back", _log([_entry(0, 0), _entry(1, 0), _entry(0.5, 0)]), "entries[2].timestamp"),
    ("off grid", _log([_entry(0, 0), _entry(0.006, 0)], dt=0.005), "off the processed grid"),
    ("negative mass", _log([_entry(0, 0), _entry(1, 0)], mass=-1), "mass must be > 0"),
]


@pytest.mark.parametrize("what,data,message", BAD, ids=[b[0] for b in BAD])
def test_a_malformed_log_is_one_line_naming_file_and_field(tmp_path, what, data, message):
    path = tmp_path / "bad.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    with pytest.raises(ConfigError) as exc:
        read_log(path)
    text = str(exc.value)
    assert str(path) in text and message in text and "\n" not in text


def test_a_missing_or_unreadable_log_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="no such log file"):
        read_log(tmp_path / "nope.json")
    (tmp_path / "broken.json.gz").write_bytes(b"not gzip")
    with pytest.raises(ConfigError, match="cannot read the log"):
        read_log(tmp_path / "broken.json.gz")


def test_the_cli_refuses_a_malformed_log_with_exit_2_and_one_line(tmp_path, capsys):
    bad = _write(tmp_path, _log([_entry(0, 0), {"timestamp": 1}]), "bad.json")
    code = main(["replay", str(DATA / "bam-params" / "m1.json"), str(bad), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert str(bad) in err and "entries[1].position is missing" in err
    assert not (tmp_path / "out").exists()  # refused before anything runs
