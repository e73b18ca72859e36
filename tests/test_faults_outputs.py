""""the summary is the disk's truth": summary.json lists as written only files on disk, the stale
outputs of an earlier run kept by --force are listed as such, `iterations_done` equals the CSV's rows, and the
command prints where it wrote; sweep.json lists its files the same way, also when a signal comes while they are
written; replay's closing file is written last (docs/faults.md, "Outputs")."""

import csv
import json
import textwrap

import pytest

from mjilc.cli import main
from mjilc.experiments import sweep as sweep_module
from mjilc.experiments.sweep import run_sweep
from mjilc.io.outputs import reconcile_outputs, stale_outputs
from mjilc.learning.driver import Terminated
from mjilc.servo.logs import data_dir

DATA = data_dir()


def test_reconcile_moves_absent_files_to_missing_and_lists_stale_ones(tmp_path):
    (tmp_path / "error_norms.csv").write_text("iteration\n")
    (tmp_path / "fig3.png").write_bytes(b"old")  # an earlier run's
    (tmp_path / ".fig4.png.abcdefgh.tmp").write_bytes(b"")  # a temporary: never listed
    outputs = {"written": ["error_norms.csv", "tool_path_error.csv", "summary.json"], "missing": ["x.rrd"]}
    assert reconcile_outputs(tmp_path, outputs) is outputs
    assert outputs == {"written": ["error_norms.csv", "summary.json"], "missing": ["x.rrd", "tool_path_error.csv"],
                       "stale": ["fig3.png"]}
    assert stale_outputs(tmp_path / "nowhere", []) == []


def _experiment(tmp_path, csv_on: bool):
    path = tmp_path / f"e{int(csv_on)}.toml"
    path.write_text(textwrap.dedent(f"""
        [experiment]
        name = "p"
        iterations = 2
        [plant]
        kind = "analytic"
        [outputs]
        figures = false
        rerun = false
        csv = {str(csv_on).lower()}
        [[approach]]
        kind = "conventional"
    """))
    return str(path)


def test_a_forced_rerun_lists_the_earlier_runs_files_as_stale(tmp_path, capsys):
    out = str(tmp_path / "out")
    assert main(["run", _experiment(tmp_path, True), "--out", out]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == f"wrote 2 file(s) in {out}: error_norms.csv, summary.json"  # where the outputs are
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    with open(tmp_path / "out" / "error_norms.csv") as f:
        assert len(list(csv.DictReader(f))) == s["iterations_done"] == 2
    assert s["outputs"]["stale"] == []
    # the second run writes no CSV: the first run's stays on disk and must not pass for this run's
    assert main(["run", _experiment(tmp_path, False), "--out", out, "--force", "--quiet"]) == 0
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["outputs"]["written"] == ["summary.json"] and s["outputs"]["stale"] == ["error_norms.csv"]


def test_an_out_name_longer_than_the_file_system_allows_is_one_line_exit_2(tmp_path, capsys):
    long = "x" * 300  # 300 bytes > NAME_MAX = 255 (ext4, tmpfs, xfs): once an OSError traceback
    out = tmp_path / long / "sub"
    assert main(["run", _experiment(tmp_path, True), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "is 300 bytes, longer than the file system's" in err
    assert not any(p.name == long for p in tmp_path.iterdir())


def test_collisions_in_a_reused_folder_are_refused_before_the_first_trial(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "error_norms.csv").mkdir()  # an output's name taken by a folder: once found after the run
    assert main(["run", _experiment(tmp_path, True), "--out", str(out), "--force", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "'error_norms.csv' is a folder or a special file" in err and len(err.strip().splitlines()) == 1
    (out / "error_norms.csv").rmdir()
    (tmp_path / "elsewhere.json").write_text("{}")
    (out / "summary.json").symlink_to(tmp_path / "elsewhere.json")  # a symlink out of --out
    assert main(["run", _experiment(tmp_path, True), "--out", str(out), "--force", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "'summary.json' is a symlink (out of the folder" in err
    assert (tmp_path / "elsewhere.json").read_text() == "{}"  # nothing ran, nothing was replaced


# ------------------------------------------------------------------ a signal while the outputs are written

SWEEP = textwrap.dedent("""
    [experiment]
    name = "s"
    iterations = 2
    [plant]
    kind = "analytic"
    [outputs]
    rerun = false
    [[approach]]
    kind = "conventional"
    [sweep]
    seed_count = 2
""")


@pytest.mark.parametrize("exc, name", [(KeyboardInterrupt, "SIGINT"), (Terminated, "SIGTERM")])
def test_a_signal_while_a_sweep_writes_its_figure_leaves_sweep_json_interrupted_and_true(tmp_path, monkeypatch,
                                                                                       exc, name):
    # the signal's exception raised where the figure is drawn: before, sweep.json stayed at "running" beside a
    # complete sweep_summary.csv (found by scripts/probe_faults.py, endings class)
    (tmp_path / "s.toml").write_text(SWEEP)

    def interrupted(*args, **kwargs):
        raise exc()

    monkeypatch.setattr(sweep_module, "write_sweep_figure", interrupted)
    s = run_sweep(tmp_path / "s.toml", tmp_path / "out", workers=1, progress=False)
    on_disk = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert s["status"] == on_disk["status"] == "interrupted"
    assert on_disk["message"] == f"{name} while writing the outputs; missing: fig4_band.png; 2 of 2 tasks finished"
    assert on_disk["outputs"] == {"written": ["sweep.csv", "sweep_summary.csv", "sweep.json"],
                                  "missing": ["fig4_band.png"]}
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["sweep.csv", "sweep.json", "sweep_summary.csv"]


def test_a_completed_sweep_lists_its_files_and_a_forced_one_keeps_no_earlier_figure(tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP)
    run_sweep(tmp_path / "s.toml", tmp_path / "out", workers=1, progress=False)
    files = ["sweep.csv", "sweep_summary.csv", "fig4_band.png", "sweep.json"]
    s = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert s["status"] == "completed" and s["outputs"] == {"written": files, "missing": []}
    (tmp_path / "s.toml").write_text(SWEEP.replace("rerun = false", "rerun = false\nfigures = false"))
    run_sweep(tmp_path / "s.toml", tmp_path / "out", workers=1, progress=False, force=True)
    s = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert s["outputs"] == {"written": ["sweep.csv", "sweep_summary.csv", "sweep.json"], "missing": []}
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["sweep.csv", "sweep.json", "sweep_summary.csv"]


def test_an_interrupted_replay_writes_no_replay_json(tmp_path, monkeypatch, capsys):
    # replay.json is written last: on disk it means every figure is too (before, it came first, and a replay
    # interrupted while drawing its figures left it beside some of them)
    from mjilc.servo import figures

    drawn = []

    def second_is_interrupted(log, q, path, **kwargs):
        drawn.append(path)
        if len(drawn) == 2:
            raise Terminated()
        path.write_bytes(b"png")

    monkeypatch.setattr(figures, "replay_figure", second_is_interrupted)
    logs = [str(DATA / "processed" / n) for n in ("2026-01-15_10h29m54.json", "2026-01-15_10h28m32.json")]
    out = tmp_path / "r"
    assert main(["replay", str(DATA / "bam-params" / "m1.json"), *logs, "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip() == ("mjilc: interrupted: mjilc replay ended by SIGTERM before it "
                                               "finished; its outputs are not complete")
    assert len(drawn) == 2 and not (out / "replay.json").exists()
    monkeypatch.undo()
    assert main(["replay", str(DATA / "bam-params" / "m1.json"), *logs, "--out", str(out), "--force"]) == 0
    assert (out / "replay.json").exists()
