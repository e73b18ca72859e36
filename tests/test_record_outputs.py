"""What a run's recording keeps, chosen by the experiment file (`[outputs] record`), and what a drifting plant adds
to it (its f_c and temperature per trial): read back from the `.rrd` files with `tests/recordings.py`."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from mjilc import record
from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.io.schema import SCHEMA

import recordings
from support import paper_friction, short_results

ITERATIONS = 8  # chosen_iterations(8) = 0, 1, 2, 3, 4, 6, 7: iteration 5 is kept only with record = "all"


def test_the_schema_key_is_the_recordings_choice():
    key = SCHEMA["outputs"]["record"]
    assert key.type == "choice" and key.choices == record.KEEP and key.default == "selected"
    assert record.chosen_iterations(ITERATIONS) == [0, 1, 2, 3, 4, 6, 7]
    assert record.record_choice({"outputs": {"record": "all"}}) == "all"
    assert record.record_choice({}) == "selected" and record.record_choice({"outputs": {}}) == "selected"
    assert record.record_choice({"outputs": {"record": "all"}}, "selected") == "selected"  # an explicit keep wins


def experiment(tmp_path, record_line: str) -> str:
    path = tmp_path / "exp.toml"
    path.write_text(textwrap.dedent(f"""\
        [experiment]
        name = "rec"
        iterations = {ITERATIONS}

        [plant]
        kind = "analytic"

        [[approach]]
        name = "I"
        kind = "conventional"

        [outputs]
        figures = false
        {record_line}
        """))
    return str(path)


@pytest.mark.parametrize("line, kept", [("", [0, 1, 2, 3, 4, 6, 7]), ('record = "selected"', [0, 1, 2, 3, 4, 6, 7]),
                                        ('record = "all"', list(range(ITERATIONS)))])
def test_an_experiment_files_record_key_reaches_its_recording(tmp_path, capsys, line, kept):
    out = tmp_path / "out"
    assert main(["run", experiment(tmp_path, line), "--out", str(out), "--quiet"]) == 0
    entities = recordings.read_entity_paths(out / "rec.rrd")
    ks = sorted({int(e.rsplit("/k", 1)[1]) for e in entities if e.startswith("trajectories/I/e/")})
    assert ks == kept
    assert ("trajectories/I/e/k5" in entities) == (line == 'record = "all"')  # iteration 5: only with "all"
    scalars = recordings.read_scalars(out / "rec.rrd")
    bars = recordings.read_bar_charts(out / "rec.rrd")
    assert bars["error_norms/I"]["values"].size == ITERATIONS  # every iteration's error norm either way
    import csv

    with open(out / "error_norms.csv", newline="") as fh:
        norms = [float(row["I"]) for row in csv.DictReader(fh)]
    np.testing.assert_array_equal(bars["error_norms/I"]["values"], norms)
    assert scalars["trajectories/I/e/k7"]["scalars"].size == 400  # the paper reference's N = 4 s / 0.01 s


def test_a_bad_record_value_is_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", experiment(tmp_path, 'record = "every"'), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "outputs.record" in err[0] and "selected, all" in err[0], err
    assert not out.exists()


def drift_records(n: int, thermal: bool) -> list[dict]:
    """Per-trial records as `mjilc.plants.drift` writes them (drift.csv's columns), with known values."""
    return [{"trial": k, "fc": 0.2 * math.exp(-0.01 * k), "fv": 0.01, "heat": 1.0,
             "temperature_start": 20.0 + k if thermal else math.nan,
             "temperature_end": 21.0 + k if thermal else math.nan} for k in range(n)]


@pytest.fixture(scope="module")
def results():
    return short_results(4)


@pytest.mark.parametrize("thermal", [True, False])
def test_a_drifting_plants_fc_and_temperature_per_trial(results, tmp_path, thermal):
    drift = {name: drift_records(4, thermal) for name in results}
    drift["II-1"] = [{**r, "fc": 0.15 + 0.01 * r["trial"]} for r in drift["II-1"]]  # each approach its own plant

    def friction_at(fc, fv):  # the plant's law at those levels: Coulomb + viscous (eq. 28)
        return lambda v: fc * np.sign(v) + fv * v

    path = record.write_recording(tmp_path / "d.rrd", results, true_friction=paper_friction, config={},
                                  drift=(drift, friction_at))
    bars = recordings.read_bar_charts(path)
    scalars = recordings.read_scalars(path)
    # the last trial's friction: each learner's own plant in that trial (not the cold plant of trial 0)
    assert "friction_trial/plant" not in scalars
    for name in ("II-1", "III-1"):
        last = results[name].episodes[-1]
        fc = drift[name][-1]["fc"]
        np.testing.assert_array_equal(scalars[f"friction_trial/plant/{name}"]["scalars"],
                                      fc * np.sign(last.velocity) + 0.01 * last.velocity)
        np.testing.assert_array_equal(scalars[f"friction_trial/{name}"]["scalars"], last.u_fric)
    assert "friction_trial/plant/I" not in scalars  # I learns no friction: nothing to compare
    for name, rows in drift.items():
        np.testing.assert_array_equal(bars[f"drift/fc/{name}"]["values"], [r["fc"] for r in rows])
        # side by side within 0.4 of the trial, as the error norms
        np.testing.assert_array_equal(np.rint(bars[f"drift/fc/{name}"]["abscissa"]), np.arange(4))
        assert np.max(np.abs(bars[f"drift/fc/{name}"]["abscissa"] - np.arange(4))) < 0.4
        if thermal:
            np.testing.assert_array_equal(bars[f"drift/temperature_start/{name}"]["values"],
                                          [r["temperature_start"] for r in rows])
        else:  # a schedule has no temperature: nothing drawn rather than NaN bars
            assert f"drift/temperature_start/{name}" not in bars
    views = {v["origin"]: v for v in recordings.read_blueprint(path)["views"]}
    expected = {"drift/fc", "drift/temperature_start"} if thermal else {"drift/fc"}
    assert {o for o in views if o.startswith("drift/")} == expected
    entities = recordings.read_entity_paths(path)
    for origin in expected:  # each drift view shows one bar chart per approach, on open (bars need no timeline)
        assert views[origin]["kind"] == "BarChart"
        assert recordings.view_entities(views[origin], entities) == {f"{origin}/{n}" for n in results}


def test_without_drift_the_recording_has_no_drift_views(results, tmp_path):
    path = record.write_recording(tmp_path / "n.rrd", results, true_friction=paper_friction, config={})
    assert not any(e.startswith("drift/") for e in recordings.read_entity_paths(path))
    assert "friction_trial/plant" in recordings.read_entity_paths(path)
    with pytest.raises(ConfigError, match="drift must be"):
        record.write_recording(tmp_path / "bad.rrd", results, true_friction=paper_friction, config={},
                               drift=({"I": drift_records(4, True)}, None))
    assert not any(v["origin"].startswith("drift") for v in recordings.read_blueprint(path)["views"])
