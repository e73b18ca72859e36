""""the summary is the disk's truth": summary.json lists as written only files on disk, the stale
outputs of an earlier run kept by --force are listed as such, `iterations_done` equals the CSV's rows, and the
command prints where it wrote (docs/faults.md, "Outputs")."""

import csv
import json
import textwrap

from mjilc.cli import main
from mjilc.io.outputs import reconcile_outputs, stale_outputs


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
