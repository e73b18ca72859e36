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
  file's value; an ``"approach.KEY"`` applies to every ``[[approach]]`` (or to each of the paper's five when
  the file has none). Not allowed: ``experiment.seed`` (use seeds) and ``outputs.*`` (a sweep writes its own
  files). Grid points are the Cartesian product in file order, the last key varying fastest; ``grid_index``
  counts them from 0. No grid: one grid point, the file as written.

Everything is validated before anything runs: every grid key against `config.SCHEMA`, every value on its
own, and the Experiment of every grid point is built (`config.build`); bad input is one `ConfigError` line.

One task = one (grid point, seed). Its experiment is the grid point's with ``experiment.seed`` = the seed
value, so the noise of its trial k is ``numpy.random.default_rng((seed, k))`` (`mjilc.driver`), the same for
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

Outputs (atomic, `mjilc.outputs`): sweep.csv (every finished task: grid_index, the grid keys, seed, approach,
iteration, error_norm ||r - x_k||_2 [rad]; floats as repr, so they round-trip exactly), sweep_summary.csv
(per grid point, approach and iteration over the seeds: n, mean, std with ddof = 1 (empty when n = 1), p5 and
p95 by `numpy.percentile`'s default linear method), fig4_band.png (`plots.fig4_band`, the first 4 grid
points) and sweep.json (the resolved sweep, execution, counts, status, wall time). sweep.csv is also
rewritten every 30 s while the sweep runs; the summary and figure are written only when it completes.
"""

from __future__ import annotations

import copy
import difflib
import itertools
import math
import multiprocessing
import os
import platform
import signal
import time
import tomllib
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..config import PAPER_APPROACHES, SCHEMA, Experiment, approach_keys, build, check_value
from ..errors import ConfigError
from ..outputs import prepare_output_dir, write_csv, write_json
from ..progress import Progress
from .runner import learners_for, sigterm_as_interrupt, Terminated, simulate, versions

QUICK_SEEDS = 2
QUICK_VALUES = 2
QUICK_ITERATIONS = 3
QUICK_RULE = (f"first {QUICK_SEEDS} seeds, first {QUICK_VALUES} values of every grid key, "
              f"iterations = min(experiment.iterations, {QUICK_ITERATIONS})")
SEED_RULE = ("task (grid point g, seed s) runs grid point g's experiment with experiment.seed = s: the noise of "
             "its trial k is numpy.random.default_rng((s, k)), the same at every grid point and for every approach")
FIGURE_PANELS = 4  # fig4_band.png shows the first 4 grid points
START_METHOD = "spawn"
CHECKPOINT_S = 30.0  # sweep.csv is rewritten at most this often while a sweep runs
OUTPUT_FILES = ("sweep.csv", "sweep_summary.csv", "fig4_band.png", "sweep.json")
SWEEP_KEYS = ("seeds", "seed_count", "grid")
_NOT_GRID = {"experiment.seed": "list the seeds in sweep.seeds or give sweep.seed_count instead",
             "outputs": "a sweep writes sweep.csv, sweep_summary.csv, fig4_band.png and sweep.json; remove it"}


class SweepError(RuntimeError):
    """A sweep task raised (not bad input: the input was validated). The message is one line naming the
    grid point and seed; the finished tasks are in sweep.csv and sweep.json says "failed"."""


@dataclass(frozen=True)
class GridPoint:
    """One grid point: `values` = ((dotted key, value as validated), ...) in grid-key order; `raw` the experiment
    file with those values applied (what the tasks build); `iterations` and `approaches` of its Experiment."""

    index: int
    values: tuple[tuple[str, Any], ...]
    raw: dict[str, Any]
    iterations: int
    approaches: tuple[str, ...]

    def describe(self, *, units: bool = False) -> str:
        """ "noise.variance = 2.5e-05" (with units: "... rad^2"); "the file as written" without a grid."""
        text = ", ".join(f"{k} = {_show(v)}{_unit(k) if units else ''}" for k, v in self.values)
        return text or "the file as written"


@dataclass(frozen=True)
class Task:
    """One (grid point, seed): small and picklable, built into an Experiment inside the worker (`run_task`)."""

    index: int
    grid_index: int
    seed_index: int
    seed: int
    raw: dict[str, Any]
    base: str | None


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: the grid points, the seeds and the tasks (grid point major, then seed index)."""

    path: Path
    name: str
    keys: tuple[str, ...]
    grid: dict[str, list[Any]]
    seeds: tuple[int, ...]
    points: tuple[GridPoint, ...]
    tasks: tuple[Task, ...]
    quick: bool
    base_config: dict[str, Any]


# --------------------------------------------------------------------------------------------- the sweep file

def _show(value: Any) -> str:
    if value is None:
        return '"none"'
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def _unit(key: str) -> str:
    table, _, name = key.rpartition(".")
    unit = SCHEMA[table][name].unit
    return f" {unit}" if unit else ""


def _dotted_keys() -> list[str]:
    return [f"{table}.{key}" for table, keys in SCHEMA.items() for key in keys]


def _flatten(table: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """`"noise.variance" = [...]` and `noise.variance = [...]` (a nested table in TOML) name the same key."""
    out: list[tuple[str, Any]] = []
    for name, value in table.items():
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{name}.")
        else:
            out.append((f"{prefix}{name}", value))
    return out


def _grid_key(key: str):
    where = f'sweep.grid."{key}"'
    table, _, name = key.rpartition(".")
    blocked = _NOT_GRID.get(key) or _NOT_GRID.get(table)
    if blocked:
        raise ConfigError(f"{where} cannot be a grid key: {blocked}")
    if table in SCHEMA and name in SCHEMA[table]:
        return SCHEMA[table][name]
    close = difflib.get_close_matches(key, _dotted_keys(), n=1, cutoff=0.6)
    hint = f"; did you mean \"{close[0]}\"?" if close else \
        '; use a dotted experiment key such as "noise.variance", "controller.kp" or "plant.fc" (README schema)'
    raise ConfigError(f"unknown sweep.grid key \"{key}\"{hint}")


def _grid(raw: Any) -> dict[str, tuple[list[Any], list[Any]]]:
    """Dotted key -> (values as written, values as validated)."""
    if not isinstance(raw, dict):
        raise ConfigError(f"sweep.grid must be a table ([sweep.grid]) of key = [values], got {_show(raw)}")
    out: dict[str, tuple[list[Any], list[Any]]] = {}
    for key, values in _flatten(raw):
        spec = _grid_key(key)
        where = f'sweep.grid."{key}"'
        if not isinstance(values, list):
            raise ConfigError(f"{where} = {_show(values)} must be a list of values, e.g. [{_show(values)}]")
        if not values:
            raise ConfigError(f"{where} = [] is empty; list at least one value")
        checked = [check_value(where, spec, v) for v in values]
        for i, v in enumerate(checked):
            if v in checked[:i]:
                raise ConfigError(f"{where} lists {_show(v)} twice; each grid value once")
        out[key] = (values, checked)
    return out


def _seeds(sweep: dict[str, Any], default: int) -> list[int]:
    if "seeds" in sweep and "seed_count" in sweep:
        raise ConfigError("sweep.seeds and sweep.seed_count are both given; keep one (seed_count = n means "
                          "seeds 0..n-1)")
    if "seed_count" in sweep:
        n = sweep["seed_count"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"sweep.seed_count = {_show(n)} must be an integer >= 1 (seeds 0..seed_count-1)")
        return list(range(n))
    if "seeds" in sweep:
        seeds = sweep["seeds"]
        if not isinstance(seeds, list) or not seeds:
            raise ConfigError(f"sweep.seeds = {_show(seeds)} must be a non-empty list of integers >= 0, e.g. [0, 1, 2]")
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ConfigError(f"sweep.seeds contains {_show(s)}; every seed must be an integer >= 0")
        dup = sorted({s for s in seeds if seeds.count(s) > 1})
        if dup:
            raise ConfigError(f"sweep.seeds lists {dup[0]} {seeds.count(dup[0])} times; each seed once")
        return list(seeds)
    return [default]


def _uses(a: dict[str, Any], name: str) -> bool:
    kind = a.get("kind", SCHEMA["approach"]["kind"].default)
    basis = a.get("basis", SCHEMA["approach"]["basis"].default)
    try:
        return name in approach_keys(kind, basis) and name not in ("name", "kind")
    except KeyError:  # an unknown kind: build() reports it with the approach's path
        return True


def _apply(raw: dict[str, Any], key: str, value: Any) -> None:
    """Set dotted `key` to `value` in a raw experiment dict (validated afterwards by `build`)."""
    table, _, name = key.rpartition(".")
    if table == "approach":
        approaches = raw.get("approach", [dict(a) for a in PAPER_APPROACHES])
        if isinstance(approaches, list):
            # the key goes to the approaches that use it (README: sweeps); an error only if none does
            users = [isinstance(a, dict) and _uses(a, name) for a in approaches]
            if not any(users):
                kinds = sorted({str(a.get("kind", "conventional")) for a in approaches if isinstance(a, dict)})
                raise ConfigError(f'sweep.grid."{key}": no approach uses {name!r} (the approaches are of kind '
                                  f"{', '.join(kinds)}); grid a key they use")
            raw["approach"] = [{**a, name: value} if use else a for a, use in zip(approaches, users)]
        return
    node = raw
    for part in table.split("."):  # "plant.mujoco" is the table [plant.mujoco], nested in [plant]
        node = node.setdefault(part, {}) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node[name] = value


def _with_iterations(raw: dict[str, Any], iterations: int) -> dict[str, Any]:
    raw = copy.deepcopy(raw)
    raw.setdefault("experiment", {})["iterations"] = iterations
    return raw


def _read(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"sweep file {str(path)!r} cannot be read: {exc.strerror}; check the path") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name}: malformed TOML: {exc}") from None


def load_sweep(path: str | Path, *, quick: bool = False) -> SweepPlan:
    """Read and validate a sweep file (see the module docstring) into a `SweepPlan`; simulates nothing.

    Raises `ConfigError` (one line: key, value, fix) for any bad input, including a grid point whose
    Experiment does not build."""
    path = Path(path)
    raw = _read(path)
    if "sweep" not in raw:
        raise ConfigError(f"{path.name} has no [sweep] table; add one with seeds = [...] or seed_count = n "
                          "(and optionally [sweep.grid])")
    sweep = raw.pop("sweep")
    if not isinstance(sweep, dict):
        raise ConfigError(f"sweep must be a table ([sweep]), got {_show(sweep)}")
    for name in sweep:
        if name not in SWEEP_KEYS:
            close = difflib.get_close_matches(name, SWEEP_KEYS, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else f"; known keys: {', '.join(SWEEP_KEYS)}"
            raise ConfigError(f"unknown key sweep.{name}{hint}")
    base = path.resolve().parent
    exp = build(raw, base=base)  # the file without [sweep] must be a valid experiment by itself
    seeds = _seeds(sweep, exp.seed)
    grid = _grid(sweep.get("grid", {}))
    if quick:
        seeds = seeds[:QUICK_SEEDS]
        grid = {k: (w[:QUICK_VALUES], c[:QUICK_VALUES]) for k, (w, c) in grid.items()}
    keys = tuple(grid)
    points = []
    combos = zip(itertools.product(*(w for w, _ in grid.values())), itertools.product(*(c for _, c in grid.values())))
    for g, (written, checked) in enumerate(combos):
        point_raw = copy.deepcopy(raw)
        for key, value in zip(keys, written):
            _apply(point_raw, key, value)
        values = tuple(zip(keys, checked))
        try:
            point = build(point_raw, base=base)
            if quick and point.iterations > QUICK_ITERATIONS:
                point_raw = _with_iterations(point_raw, QUICK_ITERATIONS)
                point = build(point_raw, base=base)
        except ConfigError as exc:
            desc = ", ".join(f"{k} = {_show(v)}" for k, v in values)
            raise ConfigError(f"sweep.grid point {g} ({desc}): {exc}") from None
        points.append(GridPoint(g, values, point_raw, point.iterations, tuple(a.name for a in point.approaches)))
    tasks = tuple(Task(p.index * len(seeds) + j, p.index, j, s, p.raw, str(base))
                  for p in points for j, s in enumerate(seeds))
    return SweepPlan(path=path, name=exp.name, keys=keys, grid={k: c for k, (_, c) in grid.items()},
                     seeds=tuple(seeds), points=tuple(points), tasks=tasks, quick=quick, base_config=exp.config)


# ------------------------------------------------------------------------------------------------- one task

def _task_versions() -> dict[str, str]:
    import mujoco
    import scipy

    return {"mjilc": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "mujoco": mujoco.__version__}


def task_experiment(task: Task) -> Experiment:
    """The Experiment a task runs: its grid point's file with experiment.seed = the task's seed."""
    raw = copy.deepcopy(task.raw)
    raw.setdefault("experiment", {})["seed"] = task.seed
    return build(raw, base=Path(task.base) if task.base else None)


def run_task(task: Task) -> dict[str, Any]:
    """Run one (grid point, seed): `simulate` its Experiment and return plain data only: the error norms
    ||r - x_k||_2 [rad] per approach (lists of floats, in approach order), status and the versions used.

    Top level, so process pools and Dask pickle it by reference (workers need mjilc installed)."""
    return _task_record(task, simulate(task_experiment(task), threads=1))


BATCH_TASKS = 4  # tasks per lock-step batch (x 5 approaches: B = 20); an interrupt loses the batch in progress


def _task_record(task: Task, results: dict[str, Any]) -> dict[str, Any]:
    diverged = [r for r in results.values() if r.status == "diverged"]
    return {"index": task.index, "status": "diverged" if diverged else "completed",
            "message": diverged[0].message if diverged else "",
            "norms": {name: r.error_norms.tolist() for name, r in results.items()},
            "versions": _task_versions()}


def run_tasks(tasks: Sequence[Task], threads: int | None = None) -> list[dict[str, Any] | BaseException]:
    """Run several tasks as one lock-step batch (`mjilc.batch`): every round, the trials of all their running
    approaches together (MuJoCo on `threads` threads), each task stopping on its own as `simulate` stops it (at
    its iterations, or after the round in which one of its approaches diverged). Returns, per task, what
    `run_task` returns, or the exception its trial raised (that task stops; the others go on). Top level, so
    process pools pickle it by reference."""
    try:
        return _run_tasks(tasks, threads)
    except Exception:  # noqa: BLE001 -- not one task's own: run them one by one, each failing for itself
        out: list[dict[str, Any] | BaseException] = []
        for task in tasks:
            try:
                out.append(run_task(task))
            except Exception as exc:  # noqa: BLE001
                out.append(exc)
        return out


def _run_tasks(tasks: Sequence[Task], threads: int | None) -> list[dict[str, Any] | BaseException]:
    from ..batch import run_trials

    exps = [task_experiment(t) for t in tasks]
    groups = [learners_for(e, e.plant_kind) for e in exps]
    errors: list[BaseException | None] = [None] * len(tasks)
    while True:
        running = [(g, L) for g, Ls in enumerate(groups)
                   if errors[g] is None and not any(L.status == "diverged" for L in Ls)
                   for L in Ls if L.status == "running" and L.k < exps[g].iterations]
        if not running:
            break
        episodes = run_trials([L.trial() for _, L in running], threads=threads)
        for (g, L), ep in zip(running, episodes):
            if isinstance(ep, Exception) and errors[g] is None:
                try:  # raised here so that it carries a traceback, as a serial task's error does
                    raise ep
                except Exception as exc:  # noqa: BLE001 -- the task's own error, reported for it
                    errors[g] = exc
        for (g, L), ep in zip(running, episodes):
            if errors[g] is None:
                try:
                    L.learn_from(ep)
                except Exception as exc:  # noqa: BLE001 -- e.g. a user's ILC update: that task's failure
                    errors[g] = exc
    out: list[dict[str, Any] | BaseException] = []
    for task, Ls, err in zip(tasks, groups, errors):
        done = min(L.k for L in Ls)
        out.append(err if err is not None else _task_record(task, {L.approach.name: L.result(done) for L in Ls}))
    return out


def _batches(tasks: Sequence[Task], workers: int) -> list[list[Task]]:
    """Consecutive tasks in batches of at most BATCH_TASKS, at least one batch per worker when there are enough."""
    size = max(1, min(BATCH_TASKS, -(-len(tasks) // max(1, workers))))
    return [list(tasks[i:i + size]) for i in range(0, len(tasks), size)]


def _ignore_sigint() -> None:
    """Pool worker initializer: Ctrl-C reaches the whole process group; only the parent decides what stops."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ---------------------------------------------------------------------------------------------- execution

OnResult = Callable[[int, dict[str, Any]], None]
Failure = tuple[int, BaseException]


def _run_serial(tasks: Sequence[Task], on_result: OnResult, threads: int | None = None) -> Failure | None:
    for batch in _batches(tasks, 1):
        try:
            results = run_tasks(batch, threads)
        except Exception as exc:  # noqa: BLE001 -- any task failure; KeyboardInterrupt propagates
            return batch[0].index, exc
        for task, result in zip(batch, results):  # in task order: the first failure ends the sweep
            if isinstance(result, BaseException):
                return task.index, result
            on_result(task.index, result)
    return None


def _run_pool(tasks: Sequence[Task], on_result: OnResult, workers: int, threads: int | None = None
              ) -> Failure | None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(START_METHOD),
                               initializer=_ignore_sigint)
    batches = _batches(tasks, workers)
    futures = [pool.submit(run_tasks, b, threads) for b in batches]
    index = {f: b for f, b in zip(futures, batches)}
    seen: set[int] = set()
    failure: Failure | None = None

    def take(f) -> None:
        nonlocal failure
        exc = f.exception()
        if exc is not None:
            failure = failure or (index[f][0].index, exc)
            return
        for task, result in zip(index[f], f.result()):
            if isinstance(result, BaseException):
                failure = failure or (task.index, result)
            elif task.index not in seen:
                seen.add(task.index)
                on_result(task.index, result)

    try:
        for f in as_completed(futures):
            take(f)
            if failure is not None:
                break
    finally:
        try:
            pool.shutdown(wait=True, cancel_futures=True)  # running tasks finish; their results are kept
        except KeyboardInterrupt:  # a second Ctrl-C: stop the running tasks too
            for p in list(getattr(pool, "_processes", {}).values()):
                p.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
        for f in futures:
            if f.done() and not f.cancelled():
                take(f)
    return failure


def _tcp_probe(address: str, timeout: float) -> str:
    """For a tcp:// (or scheme-less host:port) address: "" if a TCP connection opens within `timeout` [s],
    else the reason. Other schemes (tls://, ws://, ...) are left to Dask."""
    import socket

    rest = address.strip()
    if rest.startswith("tcp://"):
        rest = rest[len("tcp://"):]
    elif "://" in rest:
        return ""
    host, _, port = rest.rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit():
        return ""  # Dask explains a malformed address
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            return ""
    except TimeoutError:
        return "timed out"
    except OSError as exc:
        return exc.strerror or type(exc).__name__


def _collect_quietly() -> None:
    """Collect a Client whose constructor failed now, without the traceback its __del__ would print at exit."""
    import gc
    import sys

    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = hook


def _connect(address: str, timeout: float):
    if not isinstance(address, str) or not address.strip():
        raise ConfigError(f"--scheduler = {address!r} must be a Dask scheduler address, e.g. tcp://host:8786")
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise ConfigError(f"scheduler_timeout = {timeout!r} s must be a finite number > 0")
    try:
        import dask  # noqa: F401 -- distributed needs it; a missing one is the same missing extra
        import distributed
    except ImportError:
        raise ConfigError("--scheduler needs the optional extra: pip install 'mjilc[distributed]'") from None
    unreachable = (f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({{}}); check the address "
                   "and that `dask scheduler` is running there")
    reason = _tcp_probe(address, timeout)
    if reason:  # fail fast and quietly (a Client that never connected complains again at exit)
        raise ConfigError(unreachable.format(reason))
    failure = ""
    try:
        client = distributed.Client(address, timeout=timeout, set_as_default=False)
    except ValueError as exc:
        failure = f"--scheduler {address!r} is not a Dask scheduler address ({exc}); give e.g. tcp://host:8786"
    except (OSError, TimeoutError) as exc:
        failure = unreachable.format(" ".join(str(exc).split()) or type(exc).__name__)
    except Exception as exc:  # noqa: BLE001 -- something else answers there (e.g. not Dask, or another protocol version)
        failure = (f"no Dask scheduler answers at {address} (the handshake failed: {type(exc).__name__}); "
                   "check the address, and that the scheduler runs the same Dask version")
    if failure:
        _collect_quietly()
        raise ConfigError(failure)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError):
        client.close()
        raise ConfigError(f"the Dask scheduler at {address} has no workers after {timeout:g} s; start some with "
                          f"`dask worker {address}`") from None
    return client


def _run_dask(tasks: Sequence[Task], on_result: OnResult, client) -> Failure | None:
    from concurrent.futures import CancelledError

    from distributed import as_completed

    futures = client.map(run_task, list(tasks), pure=False)
    index = {f.key: t.index for f, t in zip(futures, tasks)}
    seen: set[int] = set()
    failure: Failure | None = None
    try:
        for f in as_completed(futures, loop=client.loop):
            i = index[f.key]
            if f.status == "finished":
                seen.add(i)
                on_result(i, f.result())
            else:
                exc = f.exception() if f.status == "error" else CancelledError(f"task {f.key} was {f.status}")
                failure = (i, exc)
                break
    finally:
        client.cancel([f for f in futures if not f.done()])
        for f in futures:
            i = index[f.key]
            if f.status == "finished" and i not in seen:
                seen.add(i)
                on_result(i, f.result())
    return failure


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))  # the CPUs this process may use (containers, taskset)
    except AttributeError:
        return os.cpu_count() or 1


def _threads_per_worker(threads: int | None, workers: int | None) -> int:
    """--threads: default the cores shared among the workers; threads x workers must fit the cores."""
    cores, workers = _cpu_count(), max(1, workers or 1)
    if threads is None:
        return max(1, cores // workers)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ConfigError(f"--threads = {threads!r} must be an integer >= 1")
    if threads * workers > cores:
        raise ConfigError(f"--threads {threads} x {workers} workers = {threads * workers} exceeds the {cores} cores; "
                          f"use --threads {max(1, cores // workers)} or fewer workers")
    return threads


def _execution(workers: int | None, scheduler: str | None, n_tasks: int) -> tuple[str, int | None]:
    if scheduler is not None:
        if workers is not None:
            raise ConfigError(f"--workers {workers} and --scheduler {scheduler} exclude each other; the cluster's "
                              "workers run the tasks")
        return "dask", None
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"--workers = {workers!r} must be an integer >= 1 (1 = serial, in this process)")
    n = min(workers if workers is not None else _cpu_count(), n_tasks)
    return ("serial" if n <= 1 else "processes"), max(n, 1)


# ------------------------------------------------------------------------------------------------ outputs

def _cell(value: Any) -> Any:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


def _rows(plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> list[list[Any]]:
    rows = []
    for task, res in zip(plan.tasks, results):
        if res is None:
            continue
        cells = [_cell(v) for _, v in plan.points[task.grid_index].values]
        for name, norms in res["norms"].items():
            rows += [[task.grid_index, *cells, task.seed, name, k, v] for k, v in enumerate(norms)]
    return rows


def _write_sweep_csv(folder: Path, plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> None:
    header = ["grid_index", *plan.keys, "seed", "approach", "iteration", "error_norm"]
    write_csv(folder / "sweep.csv", header, _rows(plan, results))


def seed_statistics(values: Sequence[float]) -> dict[str, float]:
    """n, mean, std (ddof = 1; NaN when n = 1), p5 and p95 (numpy.percentile, linear) of `values`."""
    a = np.asarray(values, dtype=float)
    return {"n": int(a.size), "mean": float(np.mean(a)),
            "std": float(np.std(a, ddof=1)) if a.size >= 2 else math.nan,
            "p5": float(np.percentile(a, 5)), "p95": float(np.percentile(a, 95))}


def _summaries(plan: SweepPlan, results: Sequence[dict[str, Any] | None]) -> dict[int, dict[str, list[dict]]]:
    """grid_index -> approach -> [statistics over the seeds at iteration k, for k = 0..]."""
    out: dict[int, dict[str, list[dict]]] = {}
    for point in plan.points:
        runs = [r for t, r in zip(plan.tasks, results) if t.grid_index == point.index and r is not None]
        per: dict[str, list[dict]] = {}
        for name in (runs[0]["norms"] if runs else {}):
            curves = [r["norms"][name] for r in runs]
            per[name] = [seed_statistics([c[k] for c in curves if len(c) > k]) for k in range(max(map(len, curves)))]
        out[point.index] = per
    return out


def _write_summary_csv(folder: Path, plan: SweepPlan, summaries: dict[int, dict[str, list[dict]]]) -> None:
    header = ["grid_index", *plan.keys, "approach", "iteration", "n", "mean", "std", "p5", "p95"]
    rows = []
    for point in plan.points:
        cells = [_cell(v) for _, v in point.values]
        for name, stats in summaries[point.index].items():
            rows += [[point.index, *cells, name, k, s["n"], s["mean"], s["std"], s["p5"], s["p95"]]
                     for k, s in enumerate(stats)]
    write_csv(folder / "sweep_summary.csv", header, rows)


def _write_figure(folder: Path, plan: SweepPlan, summaries: dict[int, dict[str, list[dict]]]) -> None:
    from .. import plots

    panels = {}
    for point in plan.points[:FIGURE_PANELS]:
        panels[f"grid point {point.index}: {point.describe(units=True)}"] = {
            name: tuple(np.array([s[q] for s in stats]) for q in ("mean", "p5", "p95"))
            for name, stats in summaries[point.index].items()}
    shown = "" if len(plan.points) <= FIGURE_PANELS else f" (grid points 0-{FIGURE_PANELS - 1} of {len(plan.points)})"
    plots.fig4_band(panels, folder / "fig4_band.png", band_label="5-95 % over seeds",
                    title=f"{plan.name}: error norm, mean over {len(plan.seeds)} seeds{shown}")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "(no message)"
    return f"{type(exc).__name__}: {text[:300]}{'...' if len(text) > 300 else ''}"


# -------------------------------------------------------------------------------------------------- sweep

def default_out(path: str | Path) -> Path:
    """results/<experiment.name>-sweep for the sweep file at `path` (the CLI's default --out)."""
    raw = _read(Path(path))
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
    mode, n_workers = _execution(workers, scheduler, len(plan.tasks))
    threads = _threads_per_worker(threads, n_workers if mode != "dask" else 1)
    out = Path(out) if out is not None else Path("results") / f"{plan.name}-sweep"  # = default_out(path)
    client = _connect(scheduler, scheduler_timeout) if mode == "dask" else None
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
                _write_sweep_csv(folder, plan, results)
                last_write = time.perf_counter()

        execution = {"mode": mode, "workers": n_workers, "threads": threads, "scheduler": scheduler,
                     "start_method": START_METHOD if mode == "processes" else None}
        summary = _summary(plan, results, execution, "running", f"{len(plan.tasks)} tasks", None, start)
        write_json(folder / "sweep.json", summary)
        bar.update(0, len(plan.tasks), label)
        failure: Failure | None = None
        interrupted = ""
        with sigterm_as_interrupt():
            try:
                if mode == "serial":
                    failure = _run_serial(plan.tasks, on_result, threads)
                elif mode == "processes":
                    failure = _run_pool(plan.tasks, on_result, n_workers, threads)
                else:
                    failure = _run_dask(plan.tasks, on_result, client)
            except KeyboardInterrupt as exc:
                interrupted = "SIGTERM" if isinstance(exc, Terminated) else "interrupted (SIGINT)"
        bar.close()
    finally:
        if client is not None:
            client.close()

    _write_sweep_csv(folder, plan, results)
    finished = sum(r is not None for r in results)
    if failure is not None:
        i, exc = failure
        task = plan.tasks[i]
        message = (f"sweep task {i} failed: grid point {task.grid_index} "
                   f"({plan.points[task.grid_index].describe()}), seed {task.seed}: {_one_line(exc)}; "
                   f"the {finished} finished tasks are in {folder / 'sweep.csv'}")
        fail = {"task": i, "grid_index": task.grid_index, "seed": task.seed, "error": _one_line(exc),
                "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))}
        write_json(folder / "sweep.json", _summary(plan, results, execution, "failed", message, fail, start))
        raise SweepError(message) from exc
    if interrupted:
        message = f"{interrupted}: {finished} of {len(plan.tasks)} tasks finished; they are in {folder / 'sweep.csv'}"
        summary = _summary(plan, results, execution, "interrupted", message, None, start)
        write_json(folder / "sweep.json", summary)
        return {**summary, "out": str(folder)}
    summaries = _summaries(plan, results)
    _write_summary_csv(folder, plan, summaries)
    if plan.base_config["outputs"]["figures"]:
        _write_figure(folder, plan, summaries)
    message = f"{len(plan.points)} grid points x {len(plan.seeds)} seeds = {len(plan.tasks)} tasks"
    summary = _summary(plan, results, execution, "completed", message, None, start, summaries)
    write_json(folder / "sweep.json", summary)
    return {**summary, "out": str(folder)}


def _summary(plan: SweepPlan, results: Sequence[dict[str, Any] | None], execution: dict[str, Any], status: str,
             message: str, failure: dict[str, Any] | None, start: float,
             summaries: dict[int, dict[str, list[dict]]] | None = None) -> dict[str, Any]:
    finished = [(t, r) for t, r in zip(plan.tasks, results) if r is not None]
    diverged = [{"task": t.index, "grid_index": t.grid_index, "seed": t.seed, "message": r["message"]}
                for t, r in finished if r["status"] == "diverged"]
    worker_versions = []
    for _, r in finished:
        if r["versions"] not in worker_versions:
            worker_versions.append(r["versions"])
    points = []
    for p in plan.points:
        entry: dict[str, Any] = {"grid_index": p.index, "values": dict(p.values), "iterations": p.iterations,
                                 "approaches": list(p.approaches),
                                 "tasks_finished": sum(t.grid_index == p.index for t, _ in finished)}
        if summaries is not None:
            entry["final"] = {name: {"iteration": len(stats) - 1, **stats[-1]}
                              for name, stats in summaries[p.index].items()}
        points.append(entry)
    summary: dict[str, Any] = {
        "status": status, "message": message, "file": str(plan.path), "name": plan.name,
        "quick": plan.quick, **({"quick_rule": QUICK_RULE} if plan.quick else {}),
        "grid": plan.grid, "seeds": list(plan.seeds), "seed_rule": SEED_RULE,
        "points": points, "execution": execution,
        "counts": {"grid_points": len(plan.points), "seeds": len(plan.seeds), "tasks": len(plan.tasks),
                   "finished": len(finished), "diverged": len(diverged), "failed": 0 if failure is None else 1,
                   "unfinished": len(plan.tasks) - len(finished) - (0 if failure is None else 1)},
        "diverged": diverged, "failure": failure,
        "statistics": "per grid point, approach and iteration over the seeds: mean, std (ddof = 1), "
                      "p5 and p95 (numpy.percentile, linear)",
        "base_config": plan.base_config, "versions": versions(), "worker_versions": worker_versions,
        "wall_time_s": time.perf_counter() - start,
    }
    if len(worker_versions) > 1:
        summary["warning"] = "tasks ran with different package versions; results may not be byte-identical"
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    """The table the CLI prints: per grid point, the last iteration's error norm over the seeds."""
    ex, c = summary["execution"], summary["counts"]
    how = {"serial": "serial", "processes": f"{ex['workers']} processes", "dask": f"dask at {ex['scheduler']}"}
    head = (f"sweep {summary['name']}: {c['grid_points']} grid points x {c['seeds']} seeds = {c['tasks']} tasks "
            f"({how[ex['mode']]}), {summary['wall_time_s']:.1f} s")
    lines = [head]
    if c["diverged"]:
        lines.append(f"{c['diverged']} tasks diverged (stopped early); see sweep.json")
    lines.append("final ||r - x_k||_2 [rad] over the seeds: mean (std) [p5, p95]")
    for p in summary["points"]:
        desc = ", ".join(f"{k} = {_show(v)}" for k, v in p["values"].items()) or "the file as written"
        lines.append(f"grid point {p['grid_index']}: {desc}")
        for name, s in p.get("final", {}).items():
            std = f"{s['std']:.4f}" if s["std"] is not None and math.isfinite(s["std"]) else "-"
            lines.append(f"  {name:<12} k={s['iteration']:<3} {s['mean']:.4f} ({std}) [{s['p5']:.4f}, {s['p95']:.4f}]")
    return "\n".join(lines)
