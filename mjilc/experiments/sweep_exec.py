"""Sweep execution: running tasks (one grid point and seed each) in lock-step batches, in this process, on a process
pool (spawn) or on a Dask cluster, gathering results by task index (format and rules: `mjilc.experiments.sweep`)."""

from __future__ import annotations

import copy
import math
import multiprocessing
import os
import platform
import signal
import sys
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..io.config import Experiment, build
from ..learning.driver import rounds
from ..errors import ConfigError
from .runner import learners_for, simulate
from .sweep_plan import Task


START_METHOD = "spawn"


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
    failed = [r for r in results.values() if r.status == "failed"]
    if failed:  # a plug-in or the physics failed (mjilc.plugin, mjilc.sanity): the task fails, as in a batch
        raise RuntimeError(failed[0].message)
    diverged = [r for r in results.values() if r.status == "diverged"]
    return {"index": task.index, "status": "diverged" if diverged else "completed",
            "message": diverged[0].message if diverged else "",
            "norms": {name: r.error_norms.tolist() for name, r in results.items()},
            "versions": _task_versions()}


def run_tasks(tasks: Sequence[Task], threads: int | None = None) -> list[dict[str, Any] | BaseException]:
    """Run several tasks as one lock-step batch (`mjilc.control.batch`): every round, the trials of all their running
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
    """The tasks' learners as the groups of one `mjilc.learning.driver.rounds` (batched): each task stops on its own."""
    exps = [task_experiment(t) for t in tasks]
    groups = [learners_for(e, e.plant_kind) for e in exps]
    errors: list[BaseException | None] = [None] * len(tasks)

    def on_error(g: int, exc: BaseException) -> None:
        errors[g] = exc

    learners = [L for Ls in groups for L in Ls]
    labels = [g for g, Ls in enumerate(groups) for _ in Ls]
    counts = [exps[g].iterations for g in labels]
    for _ in rounds(learners, counts, groups=labels, on_error=on_error, batch=True, threads=threads):
        pass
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
    """Ctrl-C reaches the whole process group; only the parent decides what stops."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _sigint_blocked():
    """Block SIGINT in this thread while the pool's workers are spawned. A spawned worker inherits the mask, so
    a Ctrl-C to the process group during its first seconds (importing numpy, scipy and MuJoCo, before
    `_worker_init` can ignore SIGINT) never reaches it; before, each worker printed a KeyboardInterrupt
    traceback from its imports beside the parent's one line. The parent's own SIGINT of that moment stays
    pending and is delivered as the block ends. Where `pthread_sigmask` is missing this does nothing."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int) -> str:
    """Make this process end when `parent` does, also after a kill -9 of the parent (no orphan workers). On
    Linux `prctl(PR_SET_PDEATHSIG, SIGKILL)`: the kernel kills this process when the thread that created it
    ends (the parent's main thread, which submits the tasks); a parent already gone is checked right after.
    Elsewhere (or if prctl is refused) a daemon thread polls `os.getppid()` every 0.5 s. Returns the means."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died before prctl took effect
                    os._exit(1)
                return "prctl"
        except (OSError, AttributeError):
            pass
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="mjilc-parent-watch", daemon=True).start()
    return "thread"


def _worker_init(parent: int) -> None:
    """Pool worker initializer: SIGINT ignored (`_ignore_sigint`) and the worker dies with its parent."""
    _ignore_sigint()
    die_with_parent(parent)


# ---------------------------------------------------------------------------------------------- execution

OnResult = Callable[[int, dict[str, Any]], None]
Failure = tuple[int, BaseException]


def run_serial(tasks: Sequence[Task], on_result: OnResult, threads: int | None = None) -> Failure | None:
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


def _take_batch(batch: Sequence[Task], results: Sequence, on_result: OnResult, seen: set[int],
                failure: Failure | None) -> Failure | None:
    """Hand a finished batch's results to `on_result` (each task once: `seen`), in task order; return the
    first failure so far (`failure`, else this batch's first failing task). Every finished task is kept."""
    for task, result in zip(batch, results):
        if isinstance(result, BaseException):
            failure = failure or (task.index, result)
        elif task.index not in seen:
            seen.add(task.index)
            on_result(task.index, result)
    return failure


def run_pool(tasks: Sequence[Task], on_result: OnResult, workers: int, threads: int | None = None
              ) -> Failure | None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(START_METHOD),
                               initializer=_worker_init, initargs=(os.getpid(),))
    batches = _batches(tasks, workers)
    with _sigint_blocked():  # the workers are spawned by these submits: they start deaf to Ctrl-C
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
        failure = _take_batch(index[f], f.result(), on_result, seen, failure)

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
    import time

    start, connected = time.monotonic(), False
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as sock:
            connected = True
            # A Dask server writes its handshake as soon as it accepts (distributed.comm.core.Listener.
            # on_connection writes before it reads); a listener that accepts and stays silent would hold
            # distributed.Client past its timeout (minutes for --scheduler-timeout 3, docs/faults.md), so the rest of
            # the timeout waits for that first byte.
            sock.settimeout(max(0.05, timeout - (time.monotonic() - start)))
            if not sock.recv(1, socket.MSG_PEEK):
                return "the connection was closed without a Dask handshake"
            return ""
    except TimeoutError:
        return "connected, but no Dask handshake came" if connected else "timed out"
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


def connect_dask(address: str, timeout: float):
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


def run_dask(tasks: Sequence[Task], on_result: OnResult, client) -> Failure | None:
    """The tasks in lock-step batches (`run_tasks`, one MuJoCo thread each: a Dask worker thread is one core),
    at least one batch per worker thread when there are enough tasks; results in order within a batch, the
    first failing task ending the sweep."""
    from concurrent.futures import CancelledError

    from distributed import as_completed

    slots = max(1, sum(client.nthreads().values()))
    batches = _batches(tasks, slots)
    futures = client.map(run_tasks, batches, threads=1, pure=False)
    index = {f.key: b for f, b in zip(futures, batches)}
    seen: set[int] = set()
    failure: Failure | None = None

    def take(f) -> None:
        nonlocal failure
        if f.status != "finished":
            exc = f.exception() if f.status == "error" else CancelledError(f"task {f.key} was {f.status}")
            failure = failure or (index[f.key][0].index, exc)
            return
        failure = _take_batch(index[f.key], f.result(), on_result, seen, failure)

    try:
        for f in as_completed(futures, loop=client.loop):
            take(f)
            if failure is not None:
                break
    finally:
        client.cancel([f for f in futures if not f.done()])
        for f in futures:
            if f.status == "finished":
                take(f)
    return failure


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))  # the CPUs this process may use (containers, taskset)
    except AttributeError:
        return os.cpu_count() or 1


def threads_per_worker(threads: int | None, workers: int | None) -> int:
    """--threads: default the cores shared among the workers; threads x workers must fit the cores."""
    cores, workers = cpu_count(), max(1, workers or 1)
    if threads is None:
        return max(1, cores // workers)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ConfigError(f"--threads = {threads!r} must be an integer >= 1")
    if threads * workers > cores:
        raise ConfigError(f"--threads {threads} x {workers} workers = {threads * workers} exceeds the {cores} cores; "
                          f"use --threads {max(1, cores // workers)} or fewer workers")
    return threads


def execution_mode(workers: int | None, scheduler: str | None, n_tasks: int) -> tuple[str, int | None]:
    if scheduler is not None:
        if workers is not None:
            raise ConfigError(f"--workers {workers} and --scheduler {scheduler} exclude each other; the cluster's "
                              "workers run the tasks")
        return "dask", None
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"--workers = {workers!r} must be an integer >= 1 (1 = serial, in this process)")
    n = min(workers if workers is not None else cpu_count(), n_tasks)
    return ("serial" if n <= 1 else "processes"), max(n, 1)


__all__ = ["BATCH_TASKS", "START_METHOD", "Failure", "OnResult", "connect_dask", "cpu_count", "execution_mode",
           "die_with_parent", "run_dask", "run_pool", "run_serial", "run_task", "run_tasks", "task_experiment", "threads_per_worker"]
