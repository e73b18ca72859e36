"""Every command, SIGINT and SIGTERM mid-run: exit 130, one line that says so, and for run, paper and sweep a
summary.json / sweep.json with status "interrupted" (docs/faults.md, "Endings of every command").

"Mid-run" is a condition, not a sleep: for run and paper a trial is done (error_norms.csv is there), for sweep its
tasks have started (sweep.json is there); for the others the process has used the CPU time of importing what
the commands import (numpy, scipy, MuJoCo, matplotlib and mjilc's modules; measured here once, in a child of this
test) plus 0.5 s, so it is past its imports and inside the command's own work. (The CPU time of `import
mjilc.cli` alone plus 1 s, used before, could fall inside the command's own imports on a loaded machine: a run
then ended before it had an output folder.) A signal during those imports is tested by
`tests/test_endings_imports.py` and scripts/probe_faults.py."""

import json
import os
import resource
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from support import spawned, wait_until

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "mjilc" / "data" / "bam-xl330"
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
_IMPORT_CPU: list[float] = []


HEAVY = ("import mjilc.cli as c; c.build_parser(); import mjilc.learning.driver, mjilc.experiments.runner, "
         "mjilc.experiments.crosscheck, mjilc.experiments.bench, mjilc.servo.replay, mjilc.servo.identify, "
         "matplotlib.pyplot, mujoco, scipy.optimize")


def _import_cpu() -> float:
    """CPU seconds (user + system) of a child importing what the commands import, measured once."""
    if not _IMPORT_CPU:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-c", HEAVY], check=True, cwd=ROOT, timeout=300)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        _IMPORT_CPU.append((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return _IMPORT_CPU[0]


def _cpu(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


EXPERIMENT = textwrap.dedent("""
    [experiment]
    name = "long"
    iterations = 400
    [plant]
    kind = "analytic"
    [outputs]
    rerun = false
    """)
SWEEP = EXPERIMENT + "[sweep]\nseed_count = 400\n"


def _command(name: str, tmp: Path) -> tuple[list[str], Path | None]:
    """The command's arguments and the summary file it must leave (None: it writes none)."""
    (tmp / "e.toml").write_text(EXPERIMENT)
    (tmp / "s.toml").write_text(SWEEP)
    logs = [str(p) for p in sorted((DATA / "processed").glob("*.json"))]
    return {
        "run": (["run", str(tmp / "e.toml"), "--out", str(tmp / "out"), "--quiet"], tmp / "out" / "summary.json"),
        "paper": (["paper", "--plant", "analytic", "--out", str(tmp / "out"), "--quiet"], tmp / "out" / "summary.json"),
        "sweep": (["sweep", str(tmp / "s.toml"), "--out", str(tmp / "out"), "--workers", "1", "--quiet"],
                  tmp / "out" / "sweep.json"),
        "crosscheck": (["crosscheck"], None),
        "bench": (["bench", "--quick", "--out", str(tmp / "bench.json")], None),
        "replay": (["replay", str(DATA / "bam-params" / "m1.json"), *logs, "--out", str(tmp / "out")], None),
        "identify": (["identify", *logs, "--out", str(tmp / "out")], None),
    }[name]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("name", ["run", "paper", "sweep", "crosscheck", "bench", "replay", "identify"])
def test_a_signal_mid_run_ends_every_command_with_130_and_a_summary_that_says_so(tmp_path, name, sig):
    args, summary = _command(name, tmp_path)
    mark = {"run": "error_norms.csv", "paper": "error_norms.csv", "sweep": "sweep.json"}.get(name)
    if mark is None:
        busy = _import_cpu() + 0.5
        started = lambda: _cpu(proc.pid) >= busy  # noqa: E731
    else:
        started = (tmp_path / "out" / mark).exists
    with spawned([sys.executable, "-m", "mjilc.cli", *args], cwd=tmp_path, stdout=subprocess.DEVNULL,
                 stderr=subprocess.PIPE, text=True) as proc:
        wait_until(started, f"{name} to be past its imports", proc=proc)
        proc.send_signal(sig)
        err = proc.stderr.read()
        proc.wait()
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 130, err
    assert len(lines) == 1 and "Traceback" not in err, err
    said = lines[0]
    signame = "SIGTERM" if sig == signal.SIGTERM else "SIGINT"
    if summary is None:
        assert said == (f"mjilc: interrupted: mjilc {name} ended by {signame} before it finished; its outputs are "
                        "not complete"), said
        assert not (tmp_path / "bench.json").exists()
    else:
        assert "interrupt" in said.lower() or signame in said, said
        assert json.loads(summary.read_text())["status"] == "interrupted"


SHORT = textwrap.dedent("""
    [experiment]
    name = "short"
    iterations = 3
    [plant]
    kind = "analytic"
    [outputs]
    rerun = false
    figures = false
""")


def test_a_signal_as_a_completed_run_exits_does_not_end_it_by_the_signal(tmp_path):
    # SIGINT the moment summary.json appears (the run's last write, then `main` returns): before, CPython's
    # finalization put the SIGINT handler back to SIG_DFL and the process died by the signal (-2) in most
    # tries after its summary said "completed". Now the exit is 0 with "completed" or 130 with "interrupted".
    (tmp_path / "s.toml").write_text(SHORT)
    summary = tmp_path / "out" / "summary.json"
    for attempt in range(5):
        args = ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out"), "--quiet", "--force"]
        if summary.exists():
            summary.unlink()
        with spawned([sys.executable, "-m", "mjilc.cli", *args], cwd=tmp_path, stdout=subprocess.DEVNULL,
                     stderr=subprocess.PIPE, text=True) as proc:
            wait_until(lambda: summary.exists() or proc.poll() is not None, "the summary", proc=proc, poll=0.002)
            proc.send_signal(signal.SIGINT)
            err = proc.stderr.read()
            proc.wait()
        status = json.loads(summary.read_text())["status"]
        assert (proc.returncode, status) in ((0, "completed"), (130, "interrupted")), (attempt, proc.returncode, err)
        assert "Traceback" not in err, err


def test_a_signal_while_the_completed_summary_is_written_leaves_a_completed_run(tmp_path, monkeypatch, capsys):
    # the race of the test above made certain: SIGINT arrives while summary.json is being written (after the run's
    # status was decided "completed"). The held signal is raised after the write, carrying the written summary;
    # `mjilc run` then exits as the summary says (0, "completed"), not 130 with "outputs are not complete"
    import mjilc.experiments.runner as runner
    from mjilc.cli import main

    real = runner.write_json

    def write_then_signal(path, data):
        real(path, data)
        if Path(path).name == "summary.json":
            os.kill(os.getpid(), signal.SIGINT)  # held by `held_signals` until the block ends

    monkeypatch.setattr(runner, "write_json", write_then_signal)
    (tmp_path / "s.toml").write_text(SHORT)
    out = tmp_path / "out"
    from mjilc.io.config import load

    with pytest.raises(KeyboardInterrupt) as caught:  # a library caller (a sweep) still gets the interrupt
        runner.run_experiment(load(tmp_path / "s.toml"), out, quiet=True)
    assert caught.value.summary["status"] == "completed"
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    status = main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--quiet", "--force"])
    assert status == 0, capsys.readouterr().err
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
