"""`mjilc replay` and `mjilc crosscheck --robot xl330` end to end from the CLI; the logs and parameter files in
the wheel."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from mjilc.cli import main
from mjilc.servo.logs import data_dir
from mjilc.servo.model import params_toml, read_params

ROOT = Path(__file__).resolve().parents[1]
DATA = data_dir()
ANCHOR = {r["log"]: r for r in csv.DictReader((Path(__file__).parent / "data" / "bam_replay_mae.csv").open())}
LOGS = ["2026-01-15_10h29m54.json", "2026-01-15_10h28m32.json"]  # lift_and_drop kp 800, sin_time_square kp 100


def test_replay_writes_the_table_json_and_one_figure_per_log(tmp_path, capsys):
    out = tmp_path / "replay"
    args = ["replay", str(DATA / "bam-params" / "m3.json"), *[str(DATA / "processed" / n) for n in LOGS],
            "--out", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    data = json.loads((out / "replay.json").read_text())
    assert set(data) == {"params", "integrator", "logs", "mean_mae"}
    assert data["integrator"] == "bam" and data["params"]["model"] == "m3"
    assert data["params"]["file"] == str(DATA / "bam-params" / "m3.json")
    assert data["params"]["values"] == read_params(DATA / "bam-params" / "m3.json").values()
    assert [r["file"] for r in data["logs"]] == LOGS  # in the order given
    assert [(r["kp"], r["trajectory"]) for r in data["logs"]] == [(800, "lift_and_drop"), (100, "sin_time_square")]
    for r in data["logs"]:
        assert set(r) == {"file", "kp", "trajectory", "mae"}
        assert r["mae"] == pytest.approx(float(ANCHOR[r["file"]]["m3_rad"]), rel=5e-3)  # the anchor's bound
        assert f"{1e3 * r['mae']:8.2f}" in printed
        img = imread(out / (Path(r["file"]).stem + ".png"))
        assert img.shape[0] > 400 and img.shape[1] > 600 and img[..., :3].std() > 0.05  # drawn, not blank
    assert data["mean_mae"] == pytest.approx(np.mean([r["mae"] for r in data["logs"]]), rel=1e-15)
    assert f"{1e3 * data['mean_mae']:8.2f}" in printed.splitlines()[-2]


def test_replay_refuses_a_non_empty_folder_unless_forced(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    args = ["replay", str(DATA / "bam-params" / "m1.json"), str(DATA / "processed" / LOGS[1]), "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is not empty" in err and "--force" in err
    assert not (out / "replay.json").exists()
    assert main([*args, "--force"]) == 0 and (out / "replay.json").exists() and (out / "keep.txt").exists()


def test_a_raw_log_replays_like_its_processed_twin_and_our_toml_like_bams_json(tmp_path):
    toml = tmp_path / "m2.toml"
    toml.write_text(params_toml(read_params(DATA / "bam-params" / "m2.json")))
    assert main(["replay", str(toml), str(DATA / "raw" / LOGS[0]), "--out", str(tmp_path / "a")]) == 0
    assert main(["replay", str(DATA / "bam-params" / "m2.json"), str(DATA / "processed" / LOGS[0]),
                 "--out", str(tmp_path / "b")]) == 0
    a, b = (json.loads((tmp_path / x / "replay.json").read_text()) for x in "ab")
    # the resampled raw log equals the processed one to rounding (1e-16 rad); the stable closed loop keeps that
    assert a["logs"][0]["mae"] == pytest.approx(b["logs"][0]["mae"], rel=1e-9)
    assert a["params"]["values"] == b["params"]["values"]


def test_replay_on_mujoco_and_on_the_reference_agree(tmp_path):
    log = DATA / "processed" / LOGS[1]
    maes = {}
    for integrator in ("mujoco", "reference"):
        out = tmp_path / integrator
        assert main(["replay", str(DATA / "bam-params" / "m4.json"), str(log), "--integrator", integrator,
                     "--out", str(out)]) == 0
        data = json.loads((out / "replay.json").read_text())
        assert data["integrator"] == integrator
        maes[integrator] = data["mean_mae"]
    # |MAE_a - MAE_b| <= mean |q_a - q_b| <= max gap <= GAP_PER_TIMESTEP * h = 8 rad/s * 2.5e-4 s = 2 mrad
    # (mjilc.servo.crosscheck; measured 0.1 mrad here). BAM's 5 ms explicit step is a different discretisation:
    # 18.2 mrad against 11.2 here (docs/servo.md, The engines)
    assert abs(maes["mujoco"] - maes["reference"]) <= 2e-3
    assert abs(maes["reference"] - float(ANCHOR[LOGS[1]]["m4_rad"])) > 2e-3


def test_replay_refuses_an_unknown_integrator(tmp_path, capsys):
    code = main(["replay", str(DATA / "bam-params" / "m1.json"), str(DATA / "processed" / LOGS[1]),
                 "--integrator", "euler", "--out", str(tmp_path / "x")])
    assert code == 2 and "invalid choice" in capsys.readouterr().err


def test_crosscheck_xl330_passes_from_the_cli(capsys):
    assert main(["crosscheck", "--robot", "xl330"]) == 0
    out = capsys.readouterr().out
    assert "3 passed, 0 failed" in out and "FAIL" not in out


def test_crosscheck_xl330_refuses_a_timestep_whose_ladder_does_not_divide_the_sample(capsys):
    assert main(["crosscheck", "--robot", "xl330", "--timestep", "3e-4"]) == 2
    assert "does not" in capsys.readouterr().err


def test_the_wheel_ships_the_logs_and_parameter_files(tmp_path):
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(tmp_path), str(ROOT)],
                   check=True, capture_output=True)
    (wheel,) = tmp_path.glob("mjilc-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        base = "mjilc/data/bam-xl330/"
        for folder in ("raw", "processed"):
            for p in (DATA / folder).glob("*.json"):
                assert z.read(f"{base}{folder}/{p.name}") == p.read_bytes()
        assert {f"{base}bam-params/m{i}.json" for i in range(1, 7)} <= names
        assert {f"{base}LICENSE", f"{base}NOTICE", "mjilc/servo/bam.py"} <= names
