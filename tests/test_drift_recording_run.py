"""A run with [plant.drift] records the plant's f_c and temperature per trial, as drift.csv holds them, and the
friction of each learner's own plant in its last trial (needs the runner to pass drift= to the recording)."""

import csv
import textwrap

import numpy as np

from mjilc.cli import main

import recordings


def test_the_drift_recording_holds_drift_csv(tmp_path):
    exp = tmp_path / "d.toml"
    exp.write_text(textwrap.dedent("""\
        [experiment]
        name = "d"
        iterations = 4
        [plant]
        kind = "analytic"
        [plant.drift]
        kind = "thermal"
        [[approach]]
        name = "track"
        kind = "parametric"
        estimations = 4
        W2_scale = 1.0
        [outputs]
        figures = false
        """))
    assert main(["run", str(exp), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    with open(tmp_path / "o" / "drift.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    bars = recordings.read_bar_charts(tmp_path / "o" / "d.rrd")
    for q in ("fc", "temperature_start"):
        np.testing.assert_array_equal(bars[f"drift/{q}/track"]["values"], [float(r[q]) for r in rows])
    assert "friction_trial/plant/track" in recordings.read_entity_paths(tmp_path / "o" / "d.rrd")
