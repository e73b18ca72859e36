"""Shared by the tests: short learning runs on the exact plant (plots, recordings), and the helpers that start
processes and wait for conditions (never for a fixed time; docs/testing.md)."""

import contextlib
import os
import signal
import subprocess
import threading
import time

import numpy as np

import mjilc
from mjilc import reference
from mjilc import Approach, learn


def paper_friction(v):
    """The paper plant's friction f_c sign(v) + f_v v [N m] at v [rad/s]."""
    return 0.2 * np.sign(v) + 0.01 * np.asarray(v)


def short_results(iterations: int) -> dict:
    """I, II-1 and III-1 on the paper reference, seed 0."""
    ref = reference.paper()
    approaches = (Approach("conventional", name="I"), Approach("parametric", name="II-1"),
                  Approach("combined", name="III-1"))
    return {a.name: learn(a, plant=mjilc.AnalyticJoint(), reference=ref, iterations=iterations, seed=0)
            for a in approaches}


# ------------------------------------------------------------------ processes and waiting (docs/testing.md)

# Deadlines are generous on purpose: on a 2-core machine with both cores busy a step that takes 1 s quietly can
# take 10-20 s (docs/testing.md, measured). A deadline only turns a hang into a failure; it never decides
# a verdict, so a long one costs nothing when the condition comes true early.
DEADLINE_S = 600.0


def wait_until(condition, what: str, *, timeout: float = DEADLINE_S, poll: float = 0.01, proc=None) -> None:
    """Poll `condition()` until it is true; fail naming `what` after `timeout` seconds. With `proc` (a Popen),
    also fail at once when that process has ended before the condition came true (it never will)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            if condition():  # it came true as the process ended
                return
            raise AssertionError(f"the process ended (exit {proc.returncode}) before {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(poll)


def _default_signals() -> None:
    """In the child before exec: SIGINT and SIGTERM at their defaults. A suite started in the background by a
    non-interactive shell (`pytest &`, nohup) inherits SIGINT ignored, and a child that ignores it would turn
    every signal test into a false failure (docs/testing.md)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def spawned(args, **kwargs):
    """`subprocess.Popen(args, **kwargs)` in a session of its own; on leaving the block (also when the test
    fails) the whole process group is killed by its id (SIGKILL) and reaped, so no test leaves a process or a
    worker of one behind."""
    proc = subprocess.Popen(args, start_new_session=True, preexec_fn=_default_signals, **kwargs)
    try:
        yield proc
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:  # the group is gone: every process in it has ended
            pass
        proc.wait()
        for stream in (proc.stdin, proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()


class StreamReader:
    """Reads a child's pipe on a thread, so a test can wait for what it has printed without blocking."""

    def __init__(self, stream) -> None:
        self._chunks: list[str] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for chunk in iter(lambda: stream.read(1), ""):
            with self._lock:
                self._chunks.append(chunk)

    def text(self) -> str:
        with self._lock:
            return "".join(self._chunks)

    def finish(self, timeout: float = DEADLINE_S) -> str:
        """Everything the stream gave, after it closed (the process ended)."""
        self._thread.join(timeout)
        return self.text()
