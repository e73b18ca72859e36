"""How a run ends is told truthfully (README, "Promises"): summary.json is written last, after every output, and
says "interrupted" or "failed" with what is missing when a signal or an output error stops the run; exit 130 for
SIGINT/SIGTERM in every phase, a second signal included; exit 1 for an output error, naming the path.

Signals go to a real `mjilc paper --plant analytic` subprocess (its last ~2 s of ~4 s are outputs: the figures and
a ~20 MB recording), sent when a file of the phase under test appears. A full disk is a private tmpfs where the
machine allows it (`unshare -m`), and an OSError(ENOSPC) injected at the output layer otherwise (docs/faults.md).
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjilc.cli import main
from support import DEADLINE_S, spawned, wait_until

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _start(out: Path, *extra: str):
    """`mjilc paper --plant analytic --iterations 4` as a context manager (`support.spawned`: killed and reaped by
    its process group when the test ends, also when it fails)."""
    return spawned([sys.executable, "-m", "mjilc.cli", "paper", "--plant", "analytic", "--iterations", "4",
                    "--out", str(out), "--quiet", *extra], env=ENV, stdout=subprocess.DEVNULL,
                   stderr=subprocess.PIPE, text=True)


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_writing_the_outputs_is_told(tmp_path, sig):
    out = tmp_path / "out"
    with _start(out) as proc:
        wait_until((out / "fig3.png").exists, "fig3.png (the output phase)", proc=proc, poll=0.005)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=DEADLINE_S)
    s = _summary(out)
    if s["status"] == "completed":  # the signal came after the last output: then it must say so, and exit 130
        pytest.fail("a signal during the outputs was not recorded")
    assert proc.returncode == 130, err
    assert s["status"] == "interrupted" and ("while writing the outputs" in s["message"] or
                                             "after every output" in s["message"]), s["message"]
    assert s["outputs"]["written"][-1] == "summary.json" and "fig3.png" in s["outputs"]["written"]
    name = signal.Signals(sig).name
    assert name in s["message"] and len(err.strip().splitlines()) == 1, err
    for missing in s["outputs"]["missing"]:
        assert not (out / missing).exists()


@pytest.mark.parametrize("phase", ["error_norms.csv", "fig3.png"])  # while learning; while writing outputs
def test_a_second_signal_10_ms_later_still_leaves_the_summary(tmp_path, phase):
    out = tmp_path / "out"
    with _start(out) as proc:
        wait_until((out / phase).exists, phase, proc=proc, poll=0.005)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.01)  # the case under test is a second signal 10 ms after the first, not a wait for work
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=DEADLINE_S)
    assert proc.returncode == 130, err  # never killed by the signal itself (that would be -2)
    s = _summary(out)
    assert s["status"] == "interrupted" and s["iterations_done"] >= 1
    rows = (out / "error_norms.csv").read_text().splitlines()
    assert len(rows) == 1 + s["iterations_done"]  # the CSV holds exactly the completed iterations


def test_summary_is_written_last(tmp_path):
    out = tmp_path / "out"
    assert main(["paper", "--plant", "analytic", "--iterations", "2", "--out", str(out), "--quiet"]) == 0
    s = _summary(out)
    assert s["status"] == "completed" and s["outputs"]["missing"] == []
    on_disk = sorted(p.name for p in out.iterdir())
    assert sorted(s["outputs"]["written"]) == on_disk
    newest = max((p for p in out.iterdir()), key=lambda p: p.stat().st_mtime_ns)
    assert newest.name == "summary.json" or newest.stat().st_mtime_ns == (out / "summary.json").stat().st_mtime_ns


def test_an_output_error_is_one_line_exit_1_and_keeps_the_iterations(tmp_path, monkeypatch, capsys):
    from mjilc import record

    def no_space(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(record, "write_recording", no_space)
    out = tmp_path / "out"
    assert main(["paper", "--plant", "analytic", "--iterations", "3", "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err and "paper.rrd" in err, err
    s = _summary(out)
    assert s["status"] == "failed" and s["outputs"]["missing"] == ["paper.rrd"] and s["iterations_done"] == 3
    assert len((out / "error_norms.csv").read_text().splitlines()) == 4
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left behind


def test_a_full_disk_during_the_outputs(tmp_path):
    out = tmp_path / "disk"
    out.mkdir()
    # 1.5 MiB: past the up-front free-space check (1 MiB), enough for the CSV and figures (~0.33 MB at 3 iterations),
    # not for the recording (~1.4 MB, measured)
    script = (f"mount -t tmpfs -o size=1536k tmpfs {out} && {sys.executable} -m mjilc.cli paper --plant analytic "
              f"--iterations 3 --out {out}/o --quiet; echo \"rc=$?\"; cat {out}/o/summary.json")
    r = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, env=ENV, timeout=300)
    if "rc=" not in r.stdout:
        pytest.skip(f"no private tmpfs here: {r.stderr.strip()[:200]}")
    rc_line, _, text = r.stdout.partition("\n")
    assert rc_line == "rc=1", r.stderr
    s = json.loads(text)
    assert s["status"] == "failed" and "paper.rrd" in s["message"] and "paper.rrd" in s["outputs"]["missing"]
    # the recording's own writer (Rerun's file sink, a background thread) does not raise: the check of its footer
    # reports it; a figure that hits the full disk raises ENOSPC itself
    assert ("disk full" in r.stderr or "No space left on device" in r.stderr), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
