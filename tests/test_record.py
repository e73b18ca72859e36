"""Rerun recordings: the expected entities and values, reproducible content, no wall clock, atomic writes."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from rerun.chunk import RrdReader

from mjilc import record
from mjilc.errors import ConfigError

import recordings
from support import DEADLINE_S, paper_friction, short_results

ITERATIONS = 4
CONFIG = {"seed": 0, "iterations": ITERATIONS, "plant": {"J": 0.0094, "fc": 0.2, "fv": 0.01}}


true_friction = paper_friction


@pytest.fixture(scope="module")
def results():
    return short_results(ITERATIONS)


@pytest.fixture(scope="module")
def rrd(results, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    assert record.write_recording(path, results, true_friction=true_friction, config=CONFIG) == path
    return path


def test_entity_paths(rrd):
    expected = {"config", "friction/true", "friction/learned/II-1", "friction/learned/III-1"}
    expected |= {"friction_trial/plant", "friction_trial/II-1", "friction_trial/III-1"}
    expected |= {f"error_norms/{name}" for name in ("I", "II-1", "III-1")}
    expected |= {f"trajectories/{name}/{signal}/k{k}" for name in ("I", "II-1", "III-1")
                 for signal in record.SIGNALS for k in range(ITERATIONS)}
    assert recordings.read_entity_paths(rrd) == expected  # no learned curve for I, no __properties


def test_values_round_trip(rrd, results):
    scalars = recordings.read_scalars(rrd)
    res = results["III-1"]
    for k, episode in enumerate(res.episodes):
        for signal in record.SIGNALS:
            series = scalars[f"trajectories/III-1/{signal}/k{k}"]
            np.testing.assert_array_equal(series["scalars"], getattr(episode, signal))
            np.testing.assert_allclose(series["time"], episode.t, rtol=0, atol=1e-15)  # rounded to whole ns
    bars = recordings.read_bar_charts(rrd)
    for name, res_ in results.items():
        norms = bars[f"error_norms/{name}"]
        np.testing.assert_array_equal(norms["values"], res_.error_norms)
        # bars of the approaches sit side by side within 0.4 of their iteration
        np.testing.assert_array_equal(np.rint(norms["abscissa"]), np.arange(ITERATIONS))
        assert np.max(np.abs(norms["abscissa"] - np.arange(ITERATIONS))) < 0.4
    friction = bars["friction/learned/III-1"]
    v = np.linspace(-2.0, 2.0, 81)  # the 0.05 rad/s grid over [-v_max, v_max]
    assert 0.0 in v
    assert np.max(np.abs(friction["abscissa"] - v)) < 0.4 * 0.05  # bars side by side within 0.4 of a step
    np.testing.assert_array_equal(friction["values"], res.friction_model.torque(v))
    np.testing.assert_array_equal(bars["friction/true"]["values"], true_friction(v))
    # the last trial's friction as lines on the trial time: each learner's u_fric, the plant's law at the true velocity
    for name in ("II-1", "III-1"):
        last = results[name].episodes[-1]
        np.testing.assert_array_equal(scalars[f"friction_trial/{name}"]["scalars"], last.u_fric)
    shown = results["III-1"].episodes[-1]
    np.testing.assert_array_equal(scalars["friction_trial/plant"]["scalars"], true_friction(shown.velocity))
    np.testing.assert_allclose(scalars["friction_trial/plant"]["time"], shown.t, rtol=0, atol=1e-15)


def test_timelines_carry_no_wall_clock(rrd):
    timelines = set()
    for chunk in RrdReader(rrd).stream().to_chunks():
        timelines |= set(chunk.timeline_names)
    assert timelines == {"time"}


def test_every_view_shows_data_on_open(rrd, results):
    """What a user sees on opening the file: the active timeline is `time`; every time-series view holds
    scalars on it (a view bound to another timeline draws empty axes), every bar-chart view holds bar charts
    (static, drawn whatever the timeline), the text view its document."""
    blueprint = recordings.read_blueprint(rrd)
    assert blueprint["timeline"] == "time"
    entities = recordings.read_entity_paths(rrd)
    scalars, bars = recordings.read_scalars(rrd), recordings.read_bar_charts(rrd)
    kinds = {}
    for view in blueprint["views"]:
        shown = recordings.view_entities(view, entities)
        assert shown, view["name"]
        kinds[view["kind"]] = kinds.get(view["kind"], 0) + 1
        for entity in shown:
            if view["kind"] == "TimeSeries":
                assert scalars[entity]["time"].size == results["III-1"].episodes[0].N, entity
            elif view["kind"] == "BarChart":
                assert bars[entity]["values"].size > 0, entity
            else:
                assert view["kind"] == "TextDocument" and entity == "config"
    assert kinds == {"TimeSeries": 4, "BarChart": 2, "TextDocument": 1}
    names = {view["name"] for view in blueprint["views"]}
    assert "III-1, iteration 3: r, x, y [rad]" in names and "III-1: e = r - y [rad], iterations 0 and 3" in names
    ((friction_view),) = [v for v in blueprint["views"] if v["origin"] == "friction"]
    assert recordings.view_entities(friction_view, entities) == {"friction/true", "friction/learned/II-1",
                                                             "friction/learned/III-1"}
    ((trial_view),) = [v for v in blueprint["views"] if v["origin"] == "friction_trial"]
    assert recordings.view_entities(trial_view, entities) == {"friction_trial/plant", "friction_trial/II-1",
                                                          "friction_trial/III-1"}


def test_config_and_blueprint(rrd):
    reader = RrdReader(rrd)
    assert len(reader.blueprints()) == 1
    (chunk,) = [c for c in reader.stream().to_chunks() if c.entity_path == "/config"]
    assert chunk.is_static
    batch = chunk.to_record_batch().to_pydict()
    text = batch["TextDocument:text"][0][0]
    assert batch["TextDocument:media_type"][0][0] == "text/markdown"
    assert json.loads(text.split("```json\n")[1].split("```")[0]) == CONFIG


def test_same_results_same_content(rrd, results, tmp_path):
    again = record.write_recording(tmp_path / "again.rrd", results, true_friction=true_friction, config=CONFIG)
    assert again.read_bytes() != rrd.read_bytes()  # chunk and row ids differ: compare semantically
    assert recordings.read_entity_paths(again) == recordings.read_entity_paths(rrd)
    assert recordings.read_blueprint(again) == recordings.read_blueprint(rrd)
    first_bars, second_bars = recordings.read_bar_charts(rrd), recordings.read_bar_charts(again)
    assert first_bars.keys() == second_bars.keys()
    for entity in first_bars:
        for column in ("values", "abscissa"):
            np.testing.assert_array_equal(first_bars[entity][column], second_bars[entity][column], err_msg=entity)
    first, second = recordings.read_scalars(rrd), recordings.read_scalars(again)
    assert first.keys() == second.keys()
    for entity in first:
        assert first[entity].keys() == second[entity].keys()
        for column in first[entity]:
            np.testing.assert_array_equal(first[entity][column], second[entity][column], err_msg=entity)


def test_any_approach_names(results, tmp_path):
    renamed = {"my run/1": results["III-1"], "true": results["II-1"]}
    path = record.write_recording(tmp_path / "names.rrd", renamed, true_friction=true_friction, config={})
    paths = recordings.read_entity_paths(path)
    escaped = record.part("my run/1")
    assert escaped != "my run/1"
    assert {f"error_norms/{escaped}", f"friction/learned/{escaped}", "friction/learned/true",
            "friction/true", f"trajectories/{escaped}/e/k0"} <= paths


def test_failure_midway_leaves_existing_file(results, tmp_path, monkeypatch):
    path = tmp_path / "run.rrd"
    path.write_bytes(b"previous recording")

    def fail(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(record, "log_friction", fail)
    with pytest.raises(RuntimeError, match="interrupted"):
        record.write_recording(path, results, true_friction=true_friction, config=CONFIG)
    assert path.read_bytes() == b"previous recording"
    assert [p.name for p in tmp_path.iterdir()] == ["run.rrd"]


def test_bad_config_and_missing_folder(results, tmp_path):
    with pytest.raises(ConfigError, match="config cannot be written as JSON: object is not JSON"):
        record.write_recording(tmp_path / "x.rrd", results, true_friction=true_friction, config={"a": object()})
    assert not list(tmp_path.iterdir())
    with pytest.raises(FileNotFoundError):
        record.write_recording(tmp_path / "missing" / "x.rrd", results, true_friction=true_friction, config={})
    with pytest.raises(ConfigError, match="at least one"):
        record.write_recording(tmp_path / "x.rrd", {}, true_friction=true_friction, config={})


@pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun executable is not on PATH")
def test_rerun_cli_verifies_and_compares(rrd, results, tmp_path):
    again = record.write_recording(tmp_path / "again.rrd", results, true_friction=true_friction, config=CONFIG)
    # --unordered: the SDK writes chunks from background threads, so two recordings of the same data may hold
    # them in another order, more so on a busy machine (rerun rrd compare --help; measured: a 1-row chunk met a
    # 400-row one at load 9); the comparison is of the data, as the Rerun data model is unordered
    for args in (["verify", str(rrd)], ["compare", "--unordered", str(rrd), str(again)]):
        done = subprocess.run(["rerun", "rrd", *args], capture_output=True, text=True, timeout=DEADLINE_S)
        assert done.returncode == 0, done.stderr
