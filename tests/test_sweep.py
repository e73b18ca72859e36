"""Sweeps: the same bytes serially, on a process pool and on a Dask cluster; every task is the `mjilc run` of its
grid point and seed; the summary is numpy's statistics of sweep.csv; failures name the task and keep what finished;
bad [sweep] input is one ConfigError line naming the key, before anything is written."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import re
import textwrap
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from mjilc import plots
from mjilc.io.config import build
from mjilc.errors import ConfigError
from mjilc.experiments.runner import simulate
from mjilc.experiments.sweep import QUICK_ITERATIONS, SweepError, load_sweep, run_sweep
from support import DEADLINE_S, StreamReader, spawned, wait_until

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sweep.toml"
APPROACHES = ["I", "II-1", "II-2", "III-1", "III-2"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Path:
    """examples/sweep.toml --quick, serially: analytic plant, 2 seeds x 2 noise variances x 3 iterations."""
    out = tmp_path_factory.mktemp("sweep") / "serial"
    summary = run_sweep(EXAMPLE, out, workers=1, quick=True, progress=False)
    assert summary["status"] == "completed"
    return out


def test_quick_example_layout(serial):
    header, rows = read_csv(serial / "sweep.csv")
    assert header == ["grid_index", "noise.variance", "seed", "approach", "iteration", "error_norm"]
    # fixed order: grid point, then seed, then approach (file order), then iteration
    expected = [(g, v, s, a, k) for g, v in enumerate(["0.0", "2.5e-06"]) for s in (0, 1) for a in APPROACHES
                for k in range(QUICK_ITERATIONS)]
    assert [(int(r[0]), r[1], int(r[2]), r[3], int(r[4])) for r in rows] == expected
    s = json.loads((serial / "sweep.json").read_text())
    assert s["status"] == "completed" and s["quick"] and s["seeds"] == [0, 1]
    assert s["grid"] == {"noise.variance": [0.0, 2.5e-6]}
    assert s["counts"] == {"grid_points": 2, "seeds": 2, "tasks": 4, "finished": 4, "diverged": 0, "failed": 0,
                           "unfinished": 0}
    assert s["execution"]["mode"] == "serial" and s["wall_time_s"] > 0
    assert set(s["points"][1]["final"]) == set(APPROACHES)
    with open(serial / "fig4_band.png", "rb") as fh:
        assert fh.read(8) == PNG_MAGIC
    assert imread(serial / "fig4_band.png").std() > 0


def test_every_task_is_the_run_of_its_grid_point_and_seed(serial):
    """Twin: the sweep's rows equal `simulate` of a hand-written experiment with that variance and seed."""
    _, rows = read_csv(serial / "sweep.csv")
    got = defaultdict(list)
    for g, v, s, a, k, e in rows:
        got[(float(v), int(s), a)].append(float(e))
    for variance in (0.0, 2.5e-6):
        for seed in (0, 1):
            exp = build({"experiment": {"name": "fig4-noise", "iterations": QUICK_ITERATIONS, "seed": seed},
                         "plant": {"kind": "analytic"}, "noise": {"variance": variance}})
            for name, res in simulate(exp).items():
                assert got[(variance, seed, name)] == res.error_norms.tolist()  # bit for bit (repr round-trips)


def test_summary_is_numpy_on_sweep_csv(serial):
    _, rows = read_csv(serial / "sweep.csv")
    groups = defaultdict(list)
    for g, v, s, a, k, e in rows:  # rows are in seed order within (grid point, approach, iteration)
        groups[(int(g), a, int(k))].append(float(e))
    header, summary = read_csv(serial / "sweep_summary.csv")
    assert header == ["grid_index", "noise.variance", "approach", "iteration", "n", "mean", "std", "p5", "p95"]
    assert len(summary) == len(groups) == 2 * len(APPROACHES) * QUICK_ITERATIONS
    for g, v, a, k, n, mean, std, p5, p95 in summary:
        values = np.array(groups[(int(g), a, int(k))])
        assert int(n) == values.size == 2
        assert float(mean) == np.mean(values) and float(std) == np.std(values, ddof=1)
        assert float(p5) == np.percentile(values, 5) and float(p95) == np.percentile(values, 95)


def test_process_pool_gives_the_same_bytes(serial, tmp_path):
    summary = run_sweep(EXAMPLE, tmp_path / "pool", workers=2, quick=True, progress=False)
    assert summary["execution"] == {"mode": "processes", "workers": 2, "threads": 1, "scheduler": None, "start_method": "spawn"}
    for name in ("sweep.csv", "sweep_summary.csv"):
        assert (tmp_path / "pool" / name).read_bytes() == (serial / name).read_bytes(), name


def test_dask_cluster_gives_the_same_bytes(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        summary = run_sweep(EXAMPLE, tmp_path / "dask", scheduler=cluster.scheduler_address, quick=True,
                            progress=False, scheduler_timeout=DEADLINE_S)  # a deadline: generous on a busy machine
    assert summary["execution"]["mode"] == "dask" and summary["execution"]["workers"] == 2
    assert summary["execution"]["threads"] == 1  # as the tasks ran (run_dask: threads=1)
    for name in ("sweep.csv", "sweep_summary.csv"):
        assert (tmp_path / "dask" / name).read_bytes() == (serial / name).read_bytes(), name


def test_the_example_is_fig4_over_20_seeds_and_four_noise_levels():
    plan = load_sweep(EXAMPLE)
    assert plan.seeds == tuple(range(20)) and plan.keys == ("noise.variance",)
    assert [dict(p.values)["noise.variance"] for p in plan.points] == [0.0, 2.5e-6, 2.5e-5, 1e-4]
    assert len(plan.tasks) == 80 and {p.iterations for p in plan.points} == {50}
    assert plan.points[0].approaches == tuple(APPROACHES) and plan.base_config["plant"]["kind"] == "analytic"


# ------------------------------------------------------------------------------------- grid and seeds

def test_grid_is_the_product_in_file_order_last_key_fastest(tmp_path):
    quoted = write(tmp_path, """
        [sweep]
        seeds = [3, 1]
        [sweep.grid]
        "controller.kp" = [10, 12.7]
        "approach.gamma" = [0.25, 0.5, 0.75]
        "plant.mujoco.timestep" = [1e-4]
        """)
    plan = load_sweep(quoted)
    assert [tuple(v for _, v in p.values) for p in plan.points] == [
        (10.0, 0.25, 1e-4), (10.0, 0.5, 1e-4), (10.0, 0.75, 1e-4), (12.7, 0.25, 1e-4), (12.7, 0.5, 1e-4),
        (12.7, 0.75, 1e-4)]
    assert [(t.grid_index, t.seed_index, t.seed) for t in plan.tasks[:3]] == [(0, 0, 3), (0, 1, 1), (1, 0, 3)]
    # an approach key applies to every approach that uses it (here I, III-1 and III-2 of the paper's five)
    raw = plan.points[4].raw
    assert [a.get("gamma") for a in raw["approach"]] == [0.5, None, None, 0.5, 0.5] and raw["controller"]["kp"] == 12.7
    nested = write(tmp_path, """
        [sweep]
        seeds = [3, 1]
        [sweep.grid]
        controller.kp = [10, 12.7]
        approach.gamma = [0.25, 0.5, 0.75]
        plant.mujoco.timestep = [1e-4]
        """, "nested.toml")
    assert [p.values for p in load_sweep(nested).points] == [p.values for p in plan.points]


def test_seed_rules_and_quick(tmp_path):
    assert load_sweep(write(tmp_path, "[sweep]\nseed_count = 3\n")).seeds == (0, 1, 2)
    assert load_sweep(write(tmp_path, "[experiment]\nseed = 7\n[sweep]\n")).seeds == (7,)  # neither: experiment.seed
    plan = load_sweep(write(tmp_path, """
        [experiment]
        seed = 7
        iterations = 20
        [sweep]
        seeds = [5, 4, 9]
        [sweep.grid]
        "plant.fc" = [0.1, 0.2, 0.3]
        "experiment.iterations" = [2, 10]
        """), quick=True)
    assert plan.seeds == (5, 4) and [dict(p.values)["plant.fc"] for p in plan.points] == [0.1, 0.1, 0.2, 0.2]
    assert [p.iterations for p in plan.points] == [2, 3, 2, 3]  # min(iterations, 3)
    assert {t.raw["experiment"].get("seed") for t in plan.tasks} == {7}  # replaced in the worker by the task's seed


@pytest.mark.parametrize("text, needle", [
    ('[sweep.grid]\n"noise.varience" = [0.0]',
     'unknown sweep.grid key "noise.varience"; did you mean "noise.variance"?'),
    ('[sweep.grid]\n"nosie.variance" = [0.0]', 'did you mean "noise.variance"?'),
    ('[sweep.grid]\n"wobble" = [1]', 'unknown sweep.grid key "wobble"; use a dotted experiment key'),
    ('[sweep.grid]\n"noise.variance" = []', 'sweep.grid."noise.variance" = [] is empty'),
    ('[sweep.grid]\n"noise.variance" = 2.5e-5', 'sweep.grid."noise.variance" = 2.5e-05 must be a list of values'),
    ('[sweep.grid]\n"noise.variance" = [0.0, -1.0]',
     'sweep.grid."noise.variance" = -1.0 rad^2 is out of range: must be >= 0'),
    ('[sweep.grid]\n"controller.kp" = ["stiff"]', 'sweep.grid."controller.kp" = "stiff" N m/rad must be a number'),
    ('[sweep.grid]\n"plant.kind" = ["analytc"]', "must be one of mujoco, analytic; did you mean 'analytic'?"),
    ('[sweep.grid]\n"noise.variance" = [0.0, 0]', 'sweep.grid."noise.variance" lists 0.0 twice'),
    ('[sweep.grid]\n"experiment.seed" = [1, 2]', 'sweep.grid."experiment.seed" cannot be a grid key'),
    ('[sweep.grid]\n"outputs.csv" = [true]', 'sweep.grid."outputs.csv" cannot be a grid key'),
    ('[sweep.grid]\n"plant.mujoco.timestep" = [1e-4, 0.003]',
     'sweep.grid point 1 (plant.mujoco.timestep = 0.003): plant.mujoco.timestep = 0.003 s does not divide'),
    ("[sweep]\nseed_cout = 2", "unknown key sweep.seed_cout; did you mean 'seed_count'?"),
    ("[sweep]\nseeds = [0]\nseed_count = 2", "sweep.seeds and sweep.seed_count are both given"),
    ("[sweep]\nseed_count = 0", "sweep.seed_count = 0 must be an integer >= 1"),
    ("[sweep]\nseeds = []", "sweep.seeds = [] must be a non-empty list"),
    ("[sweep]\nseeds = 3", "sweep.seeds = 3 must be a non-empty list"),
    ("[sweep]\nseeds = [0, -1]", "sweep.seeds contains -1; every seed must be an integer >= 0"),
    ("[sweep]\nseeds = [2, 2]", "sweep.seeds lists 2 2 times"),
    ("[sweep]\ngrid = 3", "sweep.grid must be a table"),
    ("sweep = 3", "sweep must be a table"),
    ("[experiment]\nname = 'no sweep table'", "has no [sweep] table"),
    ("[sweep]\n[noise]\nvarianse = 0.0", "unknown key noise.varianse; did you mean 'variance'?"),
])
def test_bad_sweep_input_is_one_line_before_anything_is_written(tmp_path, text, needle):
    path = write(tmp_path, text if text.startswith(("[sweep]", "[experiment]", "sweep =")) else f"[sweep]\n{text}")
    with pytest.raises(ConfigError) as info:
        run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert needle in str(info.value) and "\n" not in str(info.value)
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------------------------- failures

FAILING = """
    [experiment]
    name = "failing"
    iterations = 3
    [plant]
    kind = "analytic"
    [[approach]]
    kind = "boom.py:Boom"
    [sweep]
    seed_count = 2
    [sweep.grid]
    # boom.py (written beside this file by write_failing) raises in trial 0 when N = 300: a task that passes
    # validation and fails while it runs (an unstable gain, which used to do that, is now refused up front)
    "reference.duration" = [4.0, 3.0]
    """

BOOM = """
import numpy as np


class Boom:
    def __init__(self, *, T, N, n_joints, model):
        self.N = N

    def update(self, u, e):
        if self.N == 300:
            raise RuntimeError(f"boom at N = {self.N}")
        return np.asarray(u) + 0.5 * np.asarray(e)
"""


def write_failing(tmp_path: Path, text: str = FAILING, name: str = "sweep.toml") -> Path:
    (tmp_path / "boom.py").write_text(BOOM)
    return write(tmp_path, text, name)


def _whole_tasks(rows: list[list[str]], approaches=APPROACHES) -> dict[tuple[str, str], list[list[str]]]:
    tasks = defaultdict(list)
    for r in rows:
        tasks[(r[0], r[2])].append(r)
    for rs in tasks.values():  # each kept task is complete: every approach, every iteration
        assert [(r[3], r[4]) for r in rs] == [(a, str(k)) for a in approaches for k in range(3)]
    return tasks


def test_a_failing_task_fails_the_sweep_and_keeps_what_finished(tmp_path):
    path = write_failing(tmp_path)
    with pytest.raises(SweepError) as info:
        run_sweep(path, tmp_path / "out", workers=1, progress=False)
    msg = str(info.value)
    assert "\n" not in msg and isinstance(info.value, RuntimeError)
    assert "grid point 1 (reference.duration = 3.0), seed 0: Boom.update raised RuntimeError: boom at N = 300" in msg  # mjilc.plugin
    s = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert s["status"] == "failed" and s["message"] == msg
    assert s["failure"]["grid_index"] == 1 and s["failure"]["seed"] == 0 and "Traceback" in s["failure"]["traceback"]
    assert s["counts"]["finished"] == 2 and s["counts"]["failed"] == 1 and s["counts"]["unfinished"] == 1
    assert not (tmp_path / "out" / "sweep_summary.csv").exists()
    # serially, the finished tasks are exactly grid point 0: the same bytes as a sweep of that point alone
    write_failing(tmp_path, FAILING.replace("[4.0, 3.0]", "[4.0]"), "good.toml")
    run_sweep(tmp_path / "good.toml", tmp_path / "good", workers=1, progress=False)
    assert (tmp_path / "out" / "sweep.csv").read_bytes() == (tmp_path / "good" / "sweep.csv").read_bytes()


def test_a_failing_task_on_the_pool_names_it_and_keeps_whole_tasks(tmp_path):
    path = write_failing(tmp_path)
    with pytest.raises(SweepError, match=r"grid point 1 \(reference\.duration = 3\.0\), seed [01]: Boom.update raised RuntimeError"):
        run_sweep(path, tmp_path / "out", workers=2, progress=False)
    _, rows = read_csv(tmp_path / "out" / "sweep.csv")
    tasks = _whole_tasks(rows, ("Boom",))
    assert set(tasks) <= {("0", "0"), ("0", "1")} and list(tasks) == sorted(tasks)  # fixed order, no failed point
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["status"] == "failed"


def test_interrupt_keeps_the_finished_tasks(tmp_path):
    path = write(tmp_path, """
        [experiment]
        iterations = 50
        [plant]
        kind = "analytic"
        [sweep]
        seed_count = 400
        """)
    out = tmp_path / "out"
    code = ("from mjilc.experiments.sweep import run_sweep; "
            f"print(run_sweep({str(path)!r}, {str(out)!r}, workers=1, progress=True)['status'])")
    with spawned([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as proc:
        err = StreamReader(proc.stderr)
        # the progress line ("... 3/400 ...") says how many tasks have finished: wait until a few have
        wait_until(lambda: max(map(int, re.findall(r"(\d+)/400", err.text())), default=0) >= 3,
                   "3 finished tasks in the sweep's progress line", proc=proc)
        proc.send_signal(signal.SIGINT)
        stdout = proc.stdout.read()
        proc.wait()
        stderr = err.finish()
    assert proc.returncode == 0 and stdout.strip() == "interrupted", stderr
    s = json.loads((out / "sweep.json").read_text())
    assert s["status"] == "interrupted" and 0 < s["counts"]["finished"] < 400
    _, rows = read_csv(out / "sweep.csv")
    assert len(rows) == s["counts"]["finished"] * len(APPROACHES) * 50
    assert sorted({int(r[1]) for r in rows}) == list(range(s["counts"]["finished"]))  # no grid: r[1] is the seed


# ------------------------------------------------------------------------------------ execution options

def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_unreachable_scheduler_is_one_line_naming_it(tmp_path):
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(ConfigError) as info:  # how long the refusal takes is a bench figure, not a test
        run_sweep(EXAMPLE, tmp_path / "out", scheduler=address, quick=True, scheduler_timeout=0.5, progress=False)
    assert str(info.value) == (f"cannot reach the Dask scheduler at {address} within 0.5 s (Connection refused); "
                               "check the address and that `dask scheduler` is running there")
    assert not (tmp_path / "out").exists()


def test_a_silent_listener_is_refused_within_the_scheduler_timeout(tmp_path):
    """Something that accepts TCP connections and never speaks held distributed.Client for minutes
    past --scheduler-timeout; a Dask server writes its handshake on accept, so silence is refused."""
    pytest.importorskip("distributed")
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)  # the kernel accepts connections into the backlog; nothing is ever written back
        address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        with pytest.raises(ConfigError) as info:
            run_sweep(EXAMPLE, tmp_path / "out", scheduler=address, quick=True, scheduler_timeout=0.5,
                      progress=False)
    assert str(info.value) == (f"cannot reach the Dask scheduler at {address} within 0.5 s (connected, but no "
                               "Dask handshake came); check the address and that `dask scheduler` is running there")
    assert not (tmp_path / "out").exists()


def test_missing_extra_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(ConfigError) as info:
        run_sweep(EXAMPLE, tmp_path / "out", scheduler="tcp://127.0.0.1:8786", quick=True, progress=False)
    assert str(info.value) == "--scheduler needs the optional extra: pip install 'mjilc[distributed]'"


def test_dask_is_imported_only_for_a_scheduler():
    code = ("import sys, mjilc.experiments.sweep; "
            "print(any(m.split('.')[0] in ('dask', 'distributed') for m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.strip() == "False"


@pytest.mark.parametrize("kwargs, needle", [
    ({"workers": 0}, "--workers = 0 must be an integer >= 1"),
    ({"workers": 2, "scheduler": "tcp://127.0.0.1:8786"}, "exclude each other"),
    ({"scheduler": ""}, "must be a Dask scheduler address"),
])
def test_bad_execution_options(tmp_path, kwargs, needle):
    with pytest.raises(ConfigError, match=needle):
        run_sweep(EXAMPLE, tmp_path / "out", quick=True, progress=False, **kwargs)


def test_output_folder_rules_and_progress(serial, tmp_path, capsys):
    out = tmp_path / "out"
    shutil.copytree(serial, out)
    with pytest.raises(ConfigError, match="is not empty; choose another --out or pass --force"):
        run_sweep(EXAMPLE, out, workers=1, quick=True, progress=False)
    (out / "keep.txt").write_text("not the sweep's")
    failing = write_failing(tmp_path)
    with pytest.raises(SweepError):
        run_sweep(failing, out, workers=1, force=True, progress=True)
    # the previous sweep's summary and figure are gone (they would describe other data); other files stay
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt", "sweep.csv", "sweep.json"]
    err = capsys.readouterr().err
    assert "sweep (serial)" in err and "2/4" in err  # tasks done / total


# ------------------------------------------------------------------------------------------ the figure

def test_fig4_band_panels_and_bad_input(tmp_path):
    k = np.arange(12.0)
    mean = 0.3 * 0.7 ** k
    panels = {"a": {"I": (mean, 0.9 * mean, 1.1 * mean), "II-1": (mean[:3], mean[:3], mean[:3])},
              "b": {"II-1": (mean[:4], 0.8 * mean[:4], 1.2 * mean[:4])}}  # fewer than 5 iterations: a note
    path = plots.fig4_band(panels, tmp_path / "band.png", title="test")
    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_MAGIC
    assert imread(path).shape[1] == round(2 * 4.2 * plots.DPI)  # one column per panel
    with pytest.raises(ConfigError, match="at least one panel"):
        plots.fig4_band({}, tmp_path / "x.png")
    with pytest.raises(ConfigError, match="must be non-empty 1-D arrays of one shape"):
        plots.fig4_band({"a": {"I": (mean, mean[:3], mean)}}, tmp_path / "x.png")
    with pytest.raises(ConfigError, match=r"must be \(mean, low, high\)"):
        plots.fig4_band({"a": {"I": (mean, mean)}}, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists() and os.listdir(tmp_path) == ["band.png"]
