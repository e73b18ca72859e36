"""`mjilc paper`: a short run on the analytic plant leaves every output, and they say what the paper says."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.image import imread

from mjilc.cli import main
from recordings import read_entity_paths

APPROACHES = ["I", "II-1", "II-2", "III-1", "III-2"]


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "out"
    assert main(["paper", "--plant", "analytic", "--iterations", "6", "--out", str(out), "--quiet"]) == 0
    return out


def test_files_and_csv(short_run):
    for name in ("error_norms.csv", "summary.json", "fig3.png", "fig4.png", "fig5.png", "paper.rrd"):
        assert (short_run / name).is_file(), name
    header, data = read_csv(short_run / "error_norms.csv")
    assert header == ["iteration", *APPROACHES]
    assert data.shape == (6, 6) and list(data[:, 0]) == list(range(6))
    assert np.all(data[0, 1:] == data[0, 1])  # iteration 0 is the same trial for every approach


def test_claims_that_hold_at_six_iterations(short_run):
    _, d = read_csv(short_run / "error_norms.csv")
    col = {n: d[:, i + 1] for i, n in enumerate(APPROACHES)}
    assert col["II-1"][1] < 0.6 * col["I"][0] and col["III-1"][1] < col["I"][1]  # II, III cut the error far more
    assert col["I"][5] < 0.5 * col["I"][0] and col["III-1"][5] < 0.5 * col["III-1"][0]  # iteration 5 << 0
    tail = col["II-1"][1:]
    # II flat after its estimation: the noise alone moves the norm by up to ~+-16 % between trials (measured over
    # 50 iterations); the noise-free equality and the 30-iteration trend are tested in test_learn.py
    assert np.ptp(tail) < 0.35 * tail.mean()


def test_summary(short_run):
    s = json.loads((short_run / "summary.json").read_text())
    assert s["status"] == "completed" and s["iterations_done"] == 6
    assert s["config"]["plant"]["kind"] == "analytic" and s["config"]["controller"]["T"] == 0.01
    assert s["plant_settings"]["mujoco"]["timestep"] == 1e-4
    r = s["results"]["analytic"]
    assert set(r) == set(APPROACHES)
    assert len(r["II-2"]["fc_per_estimation"]) == 2 and r["II-1"]["fc_per_estimation"][0] == pytest.approx(0.2, rel=0.1)
    assert {"norm_0", "norm_1", "norm_5", "final"} <= set(r["I"])
    assert "mujoco" in s["versions"] and s["wall_time_s"]["total"] > 0


def test_pngs_are_images(short_run):
    for name in ("fig3.png", "fig4.png", "fig5.png"):
        assert (short_run / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        img = imread(short_run / name)
        assert img.shape[0] >= 400 and img.shape[1] >= 600 and img.std() > 0


def test_recording_entities(short_run):
    paths = read_entity_paths(short_run / "paper.rrd")
    for name in APPROACHES:
        assert f"error_norms/{name}" in paths
        for sig in ("r", "x", "y", "e", "u", "u_fric"):
            assert f"trajectories/{name}/{sig}/k0" in paths
    assert "friction/true" in paths and "friction/learned/II-1" in paths and "config" in paths


def test_same_seed_same_csv(short_run, tmp_path):
    out = tmp_path / "again"
    assert main(["paper", "--plant", "analytic", "--iterations", "6", "--out", str(out), "--quiet", "--no-rerun"]) == 0
    assert (out / "error_norms.csv").read_bytes() == (short_run / "error_norms.csv").read_bytes()
    assert not (out / "paper.rrd").exists()


def test_both_plants_agree(tmp_path):
    out = tmp_path / "both"
    assert main(["paper", "--plant", "both", "--iterations", "3", "--out", str(out), "--quiet", "--no-rerun"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (out / "error_norms_analytic.csv").is_file()
    # <= ~2.3 % derived from the closed-loop gap, 0.27 % measured (docs/tolerances.md M6)
    assert 0 <= s["plant_agreement"]["max_relative_difference"] <= 0.02


def test_paper_refuses_bad_arguments_and_existing_output(short_run, capsys):
    assert main(["paper", "--iterations", "0"]) == 2
    assert "--iterations: expected an integer >= 1, got '0'" in capsys.readouterr().err
    assert main(["paper", "--plant", "bullet"]) == 2
    assert "invalid choice: 'bullet'" in capsys.readouterr().err
    before = (short_run / "error_norms.csv").read_bytes()
    assert main(["paper", "--plant", "analytic", "--out", str(short_run)]) == 2
    err = capsys.readouterr().err
    assert "is not empty; choose another --out or pass --force" in err and err.count("\n") == 1
    assert (short_run / "error_norms.csv").read_bytes() == before


def test_script_wrapper(tmp_path):
    p = subprocess.run([sys.executable, "scripts/reproduce_paper.py", "--plant", "analytic", "--iterations", "2",
                        "--out", str(tmp_path / "w"), "--quiet", "--no-rerun"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "w" / "error_norms.csv").is_file()
