"""Sweeps: Monte Carlo over noise seeds and parameter studies over a grid, on local cores or a Dask cluster.

A sweep file is an experiment file (the `mjilc run` schema) plus a ``[sweep]`` table::

    [sweep]
    seed_count = 20                  # seeds 0..19; or: seeds = [0, 7, 42]
    [sweep.grid]                     # optional; every combination of the listed values is one grid point
    "noise.variance" = [0.0, 2.5e-6, 2.5e-5, 1e-4]
    "controller.kp" = [10.0, 12.7]

``[sweep]`` keys:

- ``seeds``: a non-empty list of distinct integers >= 0; or ``seed_count``: an integer >= 1, meaning seeds
  0 .. seed_count - 1 (not both). Neither: the single seed ``experiment.seed`` (a pure parameter study).
  The sweep's seeds replace ``experiment.seed``.
- ``grid``: a table whose keys are dotted experiment keys ``"table.key"`` (``"noise.variance"``,
  ``"plant.fc"``, ``"plant.mujoco.timestep"``, ``"approach.gamma"``, ...; quoted, or written as nested
  tables) and whose values are non-empty lists of distinct values for that key. A grid value replaces the
  file's value; an ``"approach.KEY"`` applies to every ``[[approach]]`` that uses KEY (of the paper's five
  when the file has none), and is an error only if none does. Not allowed: ``experiment.seed`` (use seeds) and ``outputs.*`` (a sweep writes its own
  files). Grid points are the Cartesian product in file order, the last key varying fastest; ``grid_index``
  counts them from 0. No grid: one grid point, the file as written.

The code is in three modules: `sweep_plan` (reading and validating the file into tasks), `sweep_exec` (running
the tasks) and `sweep_outputs` (the files); this one runs a sweep with them.

Everything is validated before anything runs: every grid key against `config.SCHEMA`, every value on its
own, and the Experiment of every grid point is built (`config.build`); bad input is one `ConfigError` line.

One task = one (grid point, seed). Its experiment is the grid point's with ``experiment.seed`` = the seed
value, so the noise of its trial k is ``numpy.random.default_rng((seed, k))`` (`mjilc.learning.driver`), the same for
every approach, and the task's error norms equal those of ``mjilc run`` on that grid point with that seed,
however and wherever it ran. The same seeds are used at every grid point (common random numbers: grid
points are compared on the same noise realisations; noise at another variance is the same draw scaled).
Results are gathered by (grid point, seed index), never in completion order, so the output files are
byte-identical for serial, process-pool and Dask runs.

``quick=True`` (``--quick``): the first 2 seeds, the first 2 values of every grid key, and
iterations = min(experiment.iterations, 3) at every grid point.

Execution: ``workers=1`` runs the tasks in this process; ``workers=N`` (default: the CPUs this process may
use) in a `concurrent.futures.ProcessPoolExecutor` with the "spawn" start method (fresh interpreters: no
fork of a process holding MuJoCo, BLAS or client threads); ``scheduler="tcp://host:port"`` on that Dask
distributed cluster (the optional extra ``mjilc[distributed]``; every worker needs the same mjilc, and any
``plant.mjcf`` / ``reference.file`` at the same path). A task that raises stops the sweep: no new tasks start,
the finished ones are written, and `SweepError` names the grid point and seed. Ctrl-C / SIGTERM: no new
tasks start, running pool tasks finish (a second Ctrl-C stops them), the finished ones are written, and the
summary's status is "interrupted". A task that diverges (``simulate`` stops all its approaches) is a
finished task with fewer iterations; it is listed in sweep.json.

Outputs (atomic, `mjilc.io.outputs`): sweep.csv (every finished task: grid_index, the grid keys, seed, approach,
iteration, error_norm ||r - x_k||_2 [rad]; floats as repr, so they round-trip exactly), sweep_summary.csv
(per grid point, approach and iteration over the seeds: n, mean, std with ddof = 1 (empty when n = 1), p5 and
p95 by `numpy.percentile`'s default linear method), fig4_band.png (`plots.fig4_band`, the first 4 grid
points) and sweep.json (the resolved sweep, execution, counts, status, wall time, and "outputs": the sweep's
files on disk as "written", the expected ones not there as "missing"). sweep.csv is also rewritten every 30 s
while the sweep runs; the summary and figure are written only when it completes. SIGINT or SIGTERM while they
are written ends the sweep "interrupted" too, sweep.json naming what is missing (it said "running" before), and
a second signal is held until sweep.json is written (docs/faults.md, "Endings").
"""

from __future__ import annotations

import time
import traceback
from pathlib import Path
from typing import Any

from ..io.config import SCHEMA
from ..io.outputs import prepare_output_dir, write_json
from ..io.progress import Progress
from ..learning.driver import Terminated, held_signals, interrupts
from ..errors import PluginError, SimulationError
from .sweep_plan import QUICK_ITERATIONS, SweepError, Task, SweepPlan, read_sweep_file, load_sweep
from .sweep_exec import (START_METHOD, run_task, run_tasks, Failure, run_serial, run_pool, connect_dask, run_dask,
                         cpu_count, threads_per_worker, execution_mode)
from .sweep_outputs import (OUTPUT_FILES, write_sweep_csv, seed_statistics, grid_summaries, write_summary_csv,
                            write_sweep_figure, sweep_summary, format_summary)

CHECKPOINT_S = 30.0  # sweep.csv is rewritten at most this often while a sweep runs


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "(no message)"
    if isinstance(exc, (PluginError, SimulationError)):  # their message names the class/approach and the cause
        return f"{text[:300]}{'...' if len(text) > 300 else ''}"
    return f"{type(exc).__name__}: {text[:300]}{'...' if len(text) > 300 else ''}"


# -------------------------------------------------------------------------------------------------- sweep

def default_out(path: str | Path) -> Path:
    """results/<experiment.name>-sweep for the sweep file at `path` (the CLI's default --out)."""
    raw = read_sweep_file(Path(path))
    name = raw.get("experiment", {}).get("name", SCHEMA["experiment"]["name"].default) \
        if isinstance(raw.get("experiment"), dict) else SCHEMA["experiment"]["name"].default
    return Path("results") / f"{name if isinstance(name, str) and name else 'experiment'}-sweep"


def run_sweep(path: str | Path, out: str | Path | None = None, *, workers: int | None = None,
              scheduler: str | None = None, quick: bool = False, force: bool = False,
              progress: bool | None = None, scheduler_timeout: float = 10.0,
              threads: int | None = None) -> dict[str, Any]:
    """Validate the sweep file at `path`, run every (grid point, seed) task and write the outputs to `out`
    (default `default_out(path)`); see the module docstring for the file, the seeds and the outputs.

    workers: 1 = serial in this process; N = a spawn process pool of N (default: the CPUs available, at most
    the number of tasks). scheduler: a Dask scheduler address ("tcp://host:port"; not with `workers`), reached
    within `scheduler_timeout` [s]. quick: the small sweep of `QUICK_RULE`. force: write into a non-empty
    `out` (the sweep's own files in it are replaced). progress: tasks done / total on stderr (None: when
    stderr is a terminal). threads: MuJoCo threads per worker for its lock-step batches of tasks
    (`run_tasks`; default: the cores / the workers, at least 1); threads x workers must not exceed the cores.

    Returns the summary (also sweep.json) with "status" "completed" or "interrupted" (Ctrl-C / SIGTERM).
    Raises `ConfigError` for bad input (before anything runs) and `SweepError` when a task raises (after
    writing the finished tasks)."""
    start = time.perf_counter()
    plan = load_sweep(path, quick=quick)
    mode, n_workers = execution_mode(workers, scheduler, len(plan.tasks))
    threads = threads_per_worker(threads, n_workers if mode != "dask" else 1)
    out = Path(out) if out is not None else Path("results") / f"{plan.name}-sweep"  # = default_out(path)
    client = connect_dask(scheduler, scheduler_timeout) if mode == "dask" else None
    try:
        if client is not None:
            n_workers = len(client.nthreads())  # at the start; a cluster may grow or shrink
        folder = prepare_output_dir(out, force=force)
        for name in OUTPUT_FILES:
            (folder / name).unlink(missing_ok=True)  # never leave a previous sweep's file beside this one's
        results: list[dict[str, Any] | None] = [None] * len(plan.tasks)
        bar = Progress(enabled=progress)
        label = {"serial": "sweep (serial)", "processes": f"sweep ({n_workers} processes)",
                 "dask": "sweep (dask)"}[mode]
        done, last_write = 0, time.perf_counter()

        def on_result(i: int, result: dict[str, Any]) -> None:
            nonlocal done, last_write
            results[i] = result
            done += 1
            bar.update(done, len(plan.tasks), label)
            if time.perf_counter() - last_write >= CHECKPOINT_S:
                write_sweep_csv(folder, plan, results)
                last_write = time.perf_counter()

        # the threads as the tasks run them: a Dask task's batch runs MuJoCo on 1 thread (`run_dask`), whatever
        # the local default (sweep.json once said 2 where the tasks ran with 1)
        execution = {"mode": mode, "workers": n_workers, "threads": 1 if mode == "dask" else threads,
                     "scheduler": scheduler,
                     "start_method": START_METHOD if mode == "processes" else None}
        failure: Failure | None = None
        interrupted = ""
        with interrupts():
            try:  # from the "running" sweep.json on: a signal even right after it is written ends "interrupted"
                summary = sweep_summary(plan, results, execution, "running", f"{len(plan.tasks)} tasks", None, start)
                summary["outputs"] = sweep_outputs(folder, figures=bool(plan.base_config["outputs"]["figures"]))
                write_json(folder / "sweep.json", summary)
                bar.update(0, len(plan.tasks), label)
                if mode == "serial":
                    failure = run_serial(plan.tasks, on_result, threads)
                elif mode == "processes":
                    failure = run_pool(plan.tasks, on_result, n_workers, threads)
                else:
                    failure = run_dask(plan.tasks, on_result, client)
            except KeyboardInterrupt as exc:
                interrupted = "SIGTERM" if isinstance(exc, Terminated) else "interrupted (SIGINT)"
        bar.close()
    finally:
        if client is not None:
            client.close()

    figures = bool(plan.base_config["outputs"]["figures"])

    def summary_of(status: str, message: str, fail: dict[str, Any] | None = None, summaries=None) -> dict[str, Any]:
        """sweep.json as the disk holds it: "outputs" lists this sweep's files that are there (an earlier
        sweep's were removed when it started) and the expected ones that are not."""
        s = sweep_summary(plan, results, execution, status, message, fail, start, summaries)
        s["outputs"] = sweep_outputs(folder, figures=figures)
        return s

    try:
        write_sweep_csv(folder, plan, results)
        finished = sum(r is not None for r in results)
        if failure is not None:
            i, exc = failure
            task = plan.tasks[i]
            message = (f"sweep task {i} failed: grid point {task.grid_index} "
                       f"({plan.points[task.grid_index].describe()}), seed {task.seed}: {_one_line(exc)}; "
                       f"the {finished} finished tasks are in {folder / 'sweep.csv'}")
            fail = {"task": i, "grid_index": task.grid_index, "seed": task.seed, "error": _one_line(exc),
                    "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))}
            with held_signals():  # a signal now would leave sweep.json at "running"
                write_json(folder / "sweep.json", summary_of("failed", message, fail))
            raise SweepError(message) from exc
        if interrupted:
            message = (f"{interrupted}: {finished} of {len(plan.tasks)} tasks finished; they are in "
                       f"{folder / 'sweep.csv'}")
            with held_signals():
                summary = summary_of("interrupted", message)
                write_json(folder / "sweep.json", summary)
            return {**summary, "out": str(folder)}
        summaries = grid_summaries(plan, results)
        write_summary_csv(folder, plan, summaries)
        if figures:
            write_sweep_figure(folder, plan, summaries)
        message = f"{len(plan.points)} grid points x {len(plan.seeds)} seeds = {len(plan.tasks)} tasks"
        with held_signals():
            summary = summary_of("completed", message, summaries=summaries)
            write_json(folder / "sweep.json", summary)
        return {**summary, "out": str(folder)}
    except KeyboardInterrupt as exc:
        # SIGINT or SIGTERM while the outputs are written: sweep.json said "running"; it now says what the disk
        # holds (a summary or figure not written is listed as missing), and a second signal cannot stop that
        name = "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
        finished = sum(r is not None for r in results)
        with held_signals():
            outputs = sweep_outputs(folder, figures=figures)
            message = (f"{name} while writing the outputs; missing: {', '.join(outputs['missing']) or 'none'}; "
                       f"{finished} of {len(plan.tasks)} tasks finished")
            summary = summary_of("interrupted", message)
            write_json(folder / "sweep.json", summary)
        return {**summary, "out": str(folder)}


def sweep_outputs(folder: Path, *, figures: bool) -> dict[str, list[str]]:
    """{"written": the sweep's files in `folder` (sweep.json, being written, included), "missing": the expected
    ones that are not there (fig4_band.png only with outputs.figures)}."""
    expected = [n for n in OUTPUT_FILES if figures or n != "fig4_band.png"]
    written = [n for n in OUTPUT_FILES if n == "sweep.json" or (folder / n).is_file()]
    return {"written": written, "missing": [n for n in expected if n not in written]}


_cpu_count = cpu_count  # former (private) name, still imported from here

__all__ = ["QUICK_ITERATIONS", "SweepError", "SweepPlan", "Task", "cpu_count", "default_out", "format_summary",
           "load_sweep", "run_sweep", "run_task", "run_tasks", "seed_statistics", "sweep_outputs", "_cpu_count"]
